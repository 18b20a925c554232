"""What the user reads, against where it comes from: every number a command prints (run,
resume, reference, sweep, modes, check-fmu) and every line a figure draws, checked against
results.csv, summary.json, sweep.csv, modes.json or the FMU file, recomputed here from the raw
rows (never by the function that made it); and each rule of the time windows on both sides of
its bound (a run shorter than the summary's 100 s, exactly 100 s, longer, with an output interval
that does not divide it, with fewer rows kept in memory than written, resumed across it).
"""
from __future__ import annotations

import csv
import json
import math
import re
import zipfile
from pathlib import Path

import matplotlib.figure
import numpy as np
import pytest

from umpcosim.cli import main

DEG = 180.0 / math.pi
WINDOW = 100.0          # s: the summary's window, as docs/outputs.md states it
NUM = r"(-|[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"     # a printed number, or "-" for none

# the trajectory's panels as docs/outputs.md describes them: y label -> (column, scale)
PANELS = {"X (m)": ("platform.x", 1.0), "Y (m)": ("platform.y", 1.0), "Z (m)": ("platform.z", 1.0),
          "roll (deg)": ("platform.roll", DEG), "yaw (deg)": ("platform.yaw", DEG),
          "pitch (deg)": ("platform.pitch", DEG)}

# the printed design lines: (pattern, the summary.json `design` keys of its numbers in order).
# Every number of those lines must be matched by one of them (test_design_lines...), so a new
# number printed there needs its row here.
# (pattern, keys, block): the block of summary.json a line's numbers come from; the whole run's
# line first, so that its numbers are not taken for the window's
DESIGN = lambda s: s["design"]                              # noqa: E731
WHOLE = lambda s: s["design_whole_run"]                     # noqa: E731
FATIGUE = lambda s: s["design"]["fatigue"]                  # noqa: E731
DESIGN_NUMBERS = [
    (rf"whole run: top tension max {NUM}(?: N)?, snap events {NUM} \(max {NUM}(?: N)?\), safety factor {NUM}",
     ("top_tension_max_N", "snap_events", "snap_load_max_N", "safety_factor"), WHOLE),
    (rf"design \({NUM}-{NUM} s\):", ("window_start", "window_end"), lambda s: dict(
        zip(("window_start", "window_end"), s["design"]["window_s"]))),
    (rf"top tension {NUM} \.\. {NUM} N", ("top_tension_min_N", "top_tension_max_N"), DESIGN),
    (rf"\(mean {NUM}, std {NUM}\)", ("top_tension_mean_N", "top_tension_std_N"), DESIGN),
    (rf"snap events {NUM}", ("snap_events",), DESIGN),
    (rf"safety factor {NUM}", ("safety_factor",), DESIGN),
    (rf"ULS CC2 {NUM}", ("uls_cc2_utilisation",), DESIGN),
    (rf"slack margin {NUM}(?: N)?", ("slack_margin_N",), DESIGN),
    (rf"pitch forced {NUM} \+ free {NUM} deg, roll {NUM} \+ {NUM} deg",
     ("pitch_forced_amplitude_deg", "pitch_free_amplitude_deg", "roll_forced_amplitude_deg",
      "roll_free_amplitude_deg"), DESIGN),
    (rf"max \|roll\| {NUM}, \|pitch\| {NUM}, \|yaw\| {NUM}, misalignment {NUM} deg",
     ("roll_max_deg", "pitch_max_deg", "yaw_max_deg", "misalignment_max_deg"), DESIGN),
    (rf"DEL m=3 {NUM}(?: N)?", ("del_m3_N",), FATIGUE),
    (rf"damage/year {NUM}", ("damage_per_year",), FATIGUE),
    (rf"mean power {NUM}(?: W)?", ("power_mean_W",), DESIGN),
    (rf"energy {NUM}(?: J)?", ("energy_J",), DESIGN),
]


# -- reading the sources ---------------------------------------------------------------------
def read_rows(path: Path) -> tuple[list[str], np.ndarray]:
    """(columns without time, rows (k, 1 + columns)) of a results.csv, as written."""
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = np.array([[float(x) for x in row] for row in reader])
    assert header[0] == "time"
    return header[1:], rows


def column(columns, rows, name):
    return rows[:, 1 + columns.index(name)]


def window_rows(t: np.ndarray, span: float = WINDOW) -> np.ndarray:
    """The rows of the summary's window, as docs/outputs.md defines it: those at or after
    t_end - 100 s (the whole run when it is shorter)."""
    return t >= t[-1] - span - 1e-9


def as_printed(text: str, value: float, what: str, scale: float = 1.0):
    """The printed text is the value (times scale) rounded to the digits printed."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    x = float(value) * scale
    assert abs(float(text) - x) <= 0.5 * 10.0 ** -decimals + 1e-9 * abs(x) + 1e-12, (what, text, x)


def angle(text: str) -> tuple[str, float]:
    """(the number, the whole turns in degrees) of an angle printed as `A deg` or `A deg (+n turns)`."""
    m = re.fullmatch(r"(-?\d+\.\d+) deg(?: \(\+?(-?\d+) turns\))?", text)
    assert m, text
    return m.group(1), 360.0 * int(m.group(2) or 0)


class Drawn:
    """What every figure saved during a test draws, by the name of its file: per axes its y
    label, x label and lines' (x, y) data (matplotlib's artists, before the file is written)."""

    def __init__(self, monkeypatch):
        self.figures: dict[str, list[dict]] = {}
        real = matplotlib.figure.Figure.savefig
        drawn = self

        def savefig(fig, fname, *args, **kw):
            from umpcosim.sweeps.files import _user_path
            name = str(_user_path(Path(fname)))
            drawn.figures[name] = [{"ylabel": ax.get_ylabel(), "xlabel": ax.get_xlabel(),
                                    "lines": [(np.asarray(line.get_xdata(), dtype=float),
                                               np.asarray(line.get_ydata(), dtype=float), line.get_label())
                                              for line in ax.get_lines()]}
                                   for ax in fig.axes if ax.get_lines()]
            return real(fig, fname, *args, **kw)
        monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)

    def of(self, path: Path) -> list[dict]:
        assert str(path) in self.figures, (path, list(self.figures))
        return self.figures[str(path)]


# -- the checks ------------------------------------------------------------------------------
def check_trajectory_drawn(axes: list[dict], columns, rows, label=None, every_row: bool = True):
    """Each panel draws its column of the rows against their times (scaled as labelled); with
    every_row, every row (a run of fewer rows than a figure has points), else rows of it only."""
    assert sorted(a["ylabel"] for a in axes) == sorted(PANELS)
    t = rows[:, 0]
    for ax in axes:
        name, scale = PANELS[ax["ylabel"]]
        lines = [ln for ln in ax["lines"] if label is None or ln[2] == label]
        assert len(lines) == 1, (ax["ylabel"], [ln[2] for ln in ax["lines"]])
        x, y, _ = lines[0]
        expected = column(columns, rows, name) * scale
        if every_row:
            np.testing.assert_allclose(x, t, rtol=0, atol=1e-9, err_msg=ax["ylabel"])
            np.testing.assert_allclose(y, expected, rtol=1e-10, atol=1e-12, err_msg=ax["ylabel"])
        else:
            idx = np.searchsorted(t, x - 1e-9)           # the rows as written carry 12 digits
            assert np.all(idx < len(t)) and np.allclose(t[idx], x, rtol=0, atol=1e-9), ax["ylabel"]
            np.testing.assert_allclose(y, expected[idx], rtol=1e-10, atol=1e-12, err_msg=ax["ylabel"])
            assert x[0] == pytest.approx(t[0]) and x[-1] <= t[-1]


def check_cable_drawn(axes: list[dict], columns, rows, label=None):
    """The cable figure draws the last row's 21 stations in the X-Y plane."""
    assert len(axes) == 1
    lines = [ln for ln in axes[0]["lines"] if label is None or ln[2] == label]
    assert len(lines) == 1
    x, y, _ = lines[0]
    last = rows[-1]
    np.testing.assert_allclose(x, [last[1 + columns.index(f"cable.shape[{k}].x")] for k in range(21)], rtol=1e-10)
    np.testing.assert_allclose(y, [last[1 + columns.index(f"cable.shape[{k}].y")] for k in range(21)], rtol=1e-10)


def check_summary_printed(text: str, out: Path, step: float | None = None):
    """Every number of the summary `umpcosim run` (resume, reference) prints, against summary.json
    and against results.csv's rows recomputed here. Returns the printed lines."""
    s = json.loads((out / "summary.json").read_text())
    columns, rows = read_rows(out / "results.csv")
    t = rows[:, 0]
    lines = text.strip().splitlines()
    m = re.fullmatch(rf"case (\S+): {NUM} s at {NUM} s \((.+)\) in {NUM} s wall", lines[0])
    assert m, lines[0]
    assert m.group(1) == s["case"]
    as_printed(m.group(2), t[-1], "stop time")
    as_printed(m.group(2), s["stop_time"], "stop time")
    as_printed(m.group(3), s["step_size"], "step")
    if step is not None:
        as_printed(m.group(3), step, "step")
    assert m.group(4) == s["algorithm"]
    as_printed(m.group(5), s["wall_time_s"], "wall time")

    m = re.fullmatch(rf"  final X = {NUM} m, Y = {NUM} m, Z = {NUM} mm", lines[1])
    assert m, lines[1]
    for text_value, name, scale in zip(m.groups(), ("platform.x", "platform.y", "platform.z"), (1.0, 1.0, 1e3)):
        as_printed(text_value, column(columns, rows, name)[-1], name, scale)
        as_printed(text_value, s["final"][name], name, scale)

    win = window_rows(t)
    label = "last 100 s" if t[-1] - t[0] >= WINDOW - 1e-9 else "whole run"
    m = re.fullmatch(rf"  {label}: roll mean (.+), amplitude {NUM} deg; yaw mean (.+); pitch mean (.+)", lines[2])
    assert m, (label, lines[2])
    for text_value, name, stat in ((m.group(1), "platform.roll", "mean"), (m.group(2), "platform.roll", "amplitude"),
                                   (m.group(3), "platform.yaw", "mean"), (m.group(4), "platform.pitch", "mean")):
        col = column(columns, rows, name)[win]
        value = np.mean(col) if stat == "mean" else 0.5 * (col.max() - col.min())
        if stat == "mean":
            printed, turns = angle(text_value)
            assert turns == 360.0 * round(value * DEG / 360.0), (name, text_value)
            as_printed(printed, value * DEG - turns, name)
        else:
            as_printed(text_value, value, name, DEG)
    m = re.fullmatch(rf"  top tension mean {NUM} N, amplitude {NUM} N", lines[3])
    assert m, lines[3]
    tension = column(columns, rows, "cable.top_tension")[win]
    as_printed(m.group(1), np.mean(tension), "mean tension")
    as_printed(m.group(2), 0.5 * (tension.max() - tension.min()), "tension amplitude")

    m = re.fullmatch(r"  written to (.+)/ \((.+)\)", lines[-1])
    assert m and Path(m.group(1)) == out, lines[-1]
    assert m.group(2).split(", ") == sorted(p.name for p in out.iterdir() if p.is_file())
    check_design_lines(lines[4:-1], s)
    return lines


def check_design_lines(lines: list[str], summary: dict):
    """Each number of the design lines against the summary.json key DESIGN_NUMBERS names for it
    ("-" for a key that is null), and no number printed there that the table does not cover."""
    assert lines and "design" in summary
    text = " ".join(line.strip() for line in lines if not line.strip().startswith("warning:"))
    rest = text
    for pattern, keys, block in DESIGN_NUMBERS:
        m = re.search(pattern, rest)
        if m is None:
            continue
        rest = rest.replace(m.group(0), " ", 1)
        source = block(summary)
        for printed, key in zip(m.groups(), keys):
            assert key in source, (key, "is printed but not in its block of summary.json")
            value = source[key]
            if printed == "-":
                assert value is None, (key, value)
            else:
                as_printed(printed, value, key)
    assert not re.search(r"\d", rest), f"numbers printed that no row of DESIGN_NUMBERS covers: {rest!r}"


def check_window(out: Path, first: float, span: float):
    """summary.json's means, amplitudes and finals are those of the rows at or after t_end - 100 s
    (recomputed from results.csv), the window begins at the row `first` and spans `span`."""
    s = json.loads((out / "summary.json").read_text())
    columns, rows = read_rows(out / "results.csv")
    t = rows[:, 0]
    win = window_rows(t)
    assert t[win][0] == pytest.approx(first, abs=1e-9)
    assert s["summary_window_s"] == pytest.approx(span, abs=1e-9)
    for name in s["mean_last_100s"]:
        col = column(columns, rows, name)
        assert s["final"][name] == pytest.approx(col[-1], rel=1e-10, abs=1e-13), name
        assert s["mean_last_100s"][name] == pytest.approx(np.mean(col[win]), rel=1e-9, abs=1e-12), name
        assert s["amplitude_last_100s"][name] == pytest.approx(0.5 * (col[win].max() - col[win].min()),
                                                               rel=1e-9, abs=1e-12), name


def check_run_figures(drawn, out):
    """A run's trajectory.png and cable_shape.png, as drawn, against its results.csv; returns
    (columns, rows)."""
    columns, rows = read_rows(out / "results.csv")
    check_trajectory_drawn(drawn.of(out / "trajectory.png"), columns, rows)
    check_cable_drawn(drawn.of(out / "cable_shape.png"), columns, rows)
    return columns, rows


# -- run ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("stop, interval, first, span", [
    ("60", None, 0.0, 60.0),               # shorter than the window: the whole run
    ("100", None, 0.0, 100.0),             # exactly the window: every row, "last 100 s"
    ("150", None, 50.0, 100.0),            # longer: from the row at t_end - 100 s on, not the one before
    ("150", "0.7", 50.4, 99.6),            # rows every 0.7 s: the first at or after 50 s (50.4), and 150
])
def test_run_prints_and_draws_what_its_rows_say(tmp_path, capsys, monkeypatch, stop, interval, first, span):
    drawn = Drawn(monkeypatch)
    out = tmp_path / "r"
    args = ["run", "--stop-time", stop, "--step", "0.1", "--out", str(out)]
    assert main(args + (["--output-interval", interval] if interval else [])) == 0
    check_summary_printed(capsys.readouterr().out, out, step=0.1)
    check_window(out, first, span)
    check_run_figures(drawn, out)


def test_a_run_that_keeps_fewer_rows_than_it_writes(tmp_path, capsys, monkeypatch):
    """A run longer than the rows kept in memory (recording.MAX_KEPT, here made small) draws
    every n-th row of results.csv, from the first; its summary still covers every row of the
    last 100 s, at full resolution."""
    from umpcosim import recording
    monkeypatch.setattr(recording, "MAX_KEPT", 400)
    drawn = Drawn(monkeypatch)
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "150", "--step", "0.1", "--out", str(out)]) == 0
    check_summary_printed(capsys.readouterr().out, out)
    check_window(out, 50.0, 100.0)
    columns, rows = read_rows(out / "results.csv")
    axes = drawn.of(out / "trajectory.png")
    check_trajectory_drawn(axes, columns, rows, every_row=False)
    assert 300 <= len(axes[0]["lines"][0][0]) <= 400


def test_a_resumed_run_prints_and_draws_the_whole_run(tmp_path, capsys, monkeypatch):
    """Resumed after its last checkpoint (t = 140 s, after the window's start at 50 s), a run
    prints the summary of all its rows and draws its trajectory from t = 0, as results.csv
    holds it, not only the rows after the checkpoint."""
    from umpcosim.master import load_checkpoint
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "150", "--step", "0.1", "--checkpoint-every", "70", "--out", str(out),
                 "--no-plots"]) == 0
    uninterrupted = capsys.readouterr().out
    full = (out / "results.csv").read_bytes()
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps(dict(record, status="running")))
    offset = load_checkpoint(out / "checkpoint.ump")["csv_bytes"]
    (out / "results.csv").write_bytes(full[:offset + 100])          # killed after its checkpoint
    drawn = Drawn(monkeypatch)
    assert main(["run", "--resume", str(out)]) == 0
    assert (out / "results.csv").read_bytes() == full
    printed = check_summary_printed(capsys.readouterr().out, out)
    assert printed[1:4] == uninterrupted.splitlines()[1:4]          # final, window and tension lines
    check_window(out, 50.0, 100.0)
    _columns, rows = check_run_figures(drawn, out)
    assert rows[0, 0] == 0.0


def test_reference_prints_and_draws_what_its_rows_say(tmp_path, capsys, monkeypatch):
    drawn = Drawn(monkeypatch)
    out = tmp_path / "ref"
    assert main(["reference", "--stop-time", "10", "--step", "0.1", "--out", str(out)]) == 0
    check_summary_printed(capsys.readouterr().out, out)
    check_window(out, 0.0, 10.0)
    check_run_figures(drawn, out)


def test_design_lines_cover_every_printed_number():
    """The table of printed design numbers against a design block: every key in its place, a
    null one as "-", and a number that no row covers is caught (the check itself can fail)."""
    from umpcosim.design import format_design
    design = {"window_s": [300.0, 600.0], "top_tension_min_N": 10.4, "top_tension_max_N": 1234.6,
              "top_tension_mean_N": 700.25, "top_tension_std_N": 12.34, "snap_events": 3, "snap_load_max_N": 1500.2,
              "safety_factor": 15.891, "uls_cc2_utilisation": 0.0815, "slack_margin_N": 879.4,
              "pitch_forced_amplitude_deg": 0.2241, "pitch_free_amplitude_deg": 0.2039,
              "roll_forced_amplitude_deg": 0.2173, "roll_free_amplitude_deg": 0.0891,
              "roll_max_deg": 0.456, "pitch_max_deg": 0.333, "yaw_max_deg": 1.25, "misalignment_max_deg": 2.75,
              "power_mean_W": None, "energy_J": None, "fatigue": {"del_m3_N": 19.13, "damage_per_year": 1.23e-5}}
    whole = dict(design, top_tension_max_N=1822.6, snap_events=1, snap_load_max_N=1822.6, safety_factor=2.151)
    summary = {"design": design, "design_whole_run": whole}
    lines = format_design(design, 3920.7, whole)
    check_design_lines(lines, summary)
    for key, value in (("top_tension_max_N", 1240.0), ("uls_cc2_utilisation", 0.09), ("roll_free_amplitude_deg", 0.1)):
        with pytest.raises(AssertionError):
            check_design_lines(lines, dict(summary, design=dict(design, **{key: value})))
    with pytest.raises(AssertionError):      # the whole run's numbers are the whole run's
        check_design_lines(lines, dict(summary, design_whole_run=dict(whole, safety_factor=2.2)))
    with pytest.raises(AssertionError):
        check_design_lines(lines, dict(summary, design=dict(design, fatigue={"del_m3_N": 19.2, "damage_per_year": 1.23e-5})))
    with pytest.raises(AssertionError):
        check_design_lines(lines + ["  something new 42"], summary)


# -- sweep ---------------------------------------------------------------------------------------
def test_sweep_prints_and_draws_what_its_cases_rows_say(tmp_path, capsys, monkeypatch):
    """Each case's printed line against sweep.csv and the case's own results.csv; the
    parameter plot's points against sweep.csv; the overlays' lines against each case's rows.
    The cases run 120 s: the means are over their last 100 s."""
    drawn = Drawn(monkeypatch)
    out = tmp_path / "sw"
    assert main(["sweep", "--grid", "platform.net_buoyancy=900,1100", "--workers", "0", "--stop-time", "120",
                 "--step", "0.1", "--output-interval", "0.5", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    with open(out / "sweep.csv", newline="") as fh:
        table = {r["case"]: r for r in csv.DictReader(fh)}
    assert len(lines) == len(table) + 1
    for line in lines[:-1]:
        m = re.fullmatch(rf"(\S+)\s+ok\s+final X\s+{NUM} m, mean roll\s+{NUM} deg, top tension\s+{NUM} N  \((.+)\)",
                         line)
        assert m, line
        case = m.group(1)
        row = table[case]
        columns, rows = read_rows(out / case / "results.csv")
        win = window_rows(rows[:, 0])
        assert rows[win][0, 0] == pytest.approx(20.0)
        as_printed(m.group(2), float(row["final.platform.x"]), "final X")
        as_printed(m.group(2), column(columns, rows, "platform.x")[-1], "final X")
        as_printed(m.group(3), float(row["mean.platform.roll"]), "mean roll", DEG)
        as_printed(m.group(3), np.mean(column(columns, rows, "platform.roll")[win]), "mean roll", DEG)
        as_printed(m.group(4), np.mean(column(columns, rows, "cable.top_tension")[win]), "top tension")
        assert float(row["mean.cable.top_tension"]) == pytest.approx(
            np.mean(column(columns, rows, "cable.top_tension")[win]), rel=1e-9)
    assert re.fullmatch(rf"2 cases, 0 failed; table {re.escape(str(out))}/sweep.csv, plots in {re.escape(str(out))}/",
                        lines[-1])
    # the parameter plot: final X and mean roll against net buoyancy, from sweep.csv
    axes = drawn.of(out / "offset_roll_vs_platform.net_buoyancy.png")
    assert [a["ylabel"] for a in axes] == ["final X offset (m)", "mean roll, last 100 s (deg)"]
    ordered = sorted(table.values(), key=lambda r: float(r["platform.net_buoyancy"]))
    for ax, key, scale in zip(axes, ("final.platform.x", "mean.platform.roll"), (1.0, DEG)):
        (x, y, _), = ax["lines"]
        np.testing.assert_allclose(x, [float(r["platform.net_buoyancy"]) for r in ordered])
        np.testing.assert_allclose(y, [float(r[key]) * scale for r in ordered], rtol=1e-9)
    # the overlays: each case's whole trajectory, and its last cable shape
    for case in table:
        columns, rows = read_rows(out / case / "results.csv")
        label = f"net_buoyancy={float(table[case]['platform.net_buoyancy']):g}"     # the legend's name
        check_trajectory_drawn(drawn.of(out / "trajectories.png"), columns, rows, label=label)
        check_cable_drawn(drawn.of(out / "cable_shapes.png"), columns, rows, label=label)
        check_trajectory_drawn(drawn.of(out / case / "trajectory.png"), columns, rows)


# -- modes ---------------------------------------------------------------------------------------
def test_modes_prints_what_modes_json_holds(tmp_path, capsys):
    """The equilibrium line and every mode's row against modes.json; the periods and damping
    ratios against the mode's eigenvalue relations (a period is 1 / frequency; a natural period
    is the damped one times sqrt(1 - zeta^2))."""
    out = tmp_path / "m"
    assert main(["modes", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    rec = json.loads((out / "modes.json").read_text())
    eq, pose = rec["equilibrium"], rec["equilibrium"]["pose"]
    m = re.fullmatch(rf"equilibrium: X = {NUM} m, Y = {NUM} m, Z = {NUM} mm, roll {NUM} deg, spin \(yaw\) {NUM} deg, "
                     rf"pitch {NUM} deg; top tension {NUM} N", lines[0])
    assert m, lines[0]
    for printed, value, scale in zip(m.groups(), (pose["x"], pose["y"], pose["z"], pose["roll"], pose["yaw"],
                                                  pose["pitch"], eq["top_tension_N"]), (1, 1, 1e3, DEG, DEG, DEG, 1)):
        as_printed(printed, value, "equilibrium", scale)
    m = re.fullmatch(rf"  \(residual {NUM} N on the platform, {NUM} N on a cable node\)", lines[1])
    assert m, lines[1]
    as_printed(m.group(1).split("e")[0], eq["platform_residual"] / 10.0 ** int(m.group(1).split("e")[1]), "residual")
    m = re.fullmatch(rf"  stiffness, the lines static: surge {NUM} N/m, heave {NUM} N/m, sway {NUM} N/m, roll {NUM} "
                     rf"N.m/rad, spin \(yaw\) {NUM} N.m/rad, pitch {NUM} N.m/rad", lines[2])
    assert m, lines[2]
    for printed, key in zip(m.groups(), ("surge_N_m", "heave_N_m", "sway_N_m", "roll_N_m_rad", "yaw_N_m_rad",
                                         "pitch_N_m_rad")):
        assert float(printed) == pytest.approx(eq["stiffness"][key], rel=5e-4, abs=1e-12), key
    modes = rec["platform_modes"] + rec["cable_modes"]
    rows = [line for line in lines if re.match(r"  \S", line)
            and not line.startswith(("  (", "  the cable", "  mode ", "  stiffness"))]
    assert len(rows) == len(modes)
    for line, mode in zip(rows, modes):
        assert line[2:].startswith(mode["label"]), (line, mode["label"])
        cells = line[2 + len(mode["label"]):].split()
        period, frequency, natural, damping = cells[:4]
        if mode["period_s"] is None:
            assert (period, frequency, natural) == ("-", "-", "-"), line
        else:
            as_printed(period, mode["period_s"], "period")
            as_printed(frequency, mode["frequency_Hz"], "frequency")
            assert mode["frequency_Hz"] == pytest.approx(1.0 / mode["period_s"], rel=1e-9)
            as_printed(natural, mode["natural_period_s"], "natural period")
            assert mode["natural_period_s"] == pytest.approx(
                mode["period_s"] * math.sqrt(1.0 - mode["damping_ratio"] ** 2), rel=1e-9)
        as_printed(damping, mode["damping_ratio"], "damping")
    m = re.fullmatch(rf"rotor ripple: {NUM} Hz \(period {NUM} s\)", lines[-2])
    assert m, lines[-2]
    as_printed(m.group(1), rec["ripple_frequency_Hz"], "ripple")
    as_printed(m.group(2), 1.0 / rec["ripple_frequency_Hz"], "ripple period")
    p = rec["parameters"]
    assert rec["ripple_frequency_Hz"] == pytest.approx(
        p["rotor.ripple_frequency"] * p["rotor.current_speed"] / p["rotor.reference_speed"], rel=1e-12)
    assert lines[-1] == f"written to {out}/modes.json"


# -- check-fmu -----------------------------------------------------------------------------------
def test_check_fmu_names_the_model_and_python_the_fmu_holds(capsys):
    from umpcosim.runner import ensure_built
    for fmu in sorted(ensure_built().glob("*.fmu")):
        main(["check-fmu", str(fmu)])
        first = capsys.readouterr().out.splitlines()[0]
        m = re.fullmatch(r"(.+): the (\S+) FMU, built for Python (\S+) by (.+)", first)
        assert m and Path(m.group(1)) == fmu, first
        with zipfile.ZipFile(fmu) as z:
            name = re.search(r'modelName="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)
            environment = next(z.read(n).decode() for n in z.namelist() if n.endswith("/ENVIRONMENT"))
        assert m.group(2) == name == fmu.stem
        assert f"\npython {m.group(3)}\n" in environment


# -- a parameter the master links from another unit's output -----------------------------------
def test_a_set_of_a_linked_parameter_is_honoured(tmp_path):
    """platform.top_node_mass is linked from the cable's top_node_mass output at initialisation
    unless the user sets it (docs/physics.md): without --set the platform carries the cable's
    value (results.csv's cable.top_node_mass), with it the value given, in summary.json, in the
    motion, and alike in the reference."""
    def run(command, name, *sets):
        out = tmp_path / name
        assert main([command, "--stop-time", "4", "--step", "0.1", "--no-plots", "--out", str(out),
                     *[a for s in sets for a in ("--set", s)]]) == 0
        return json.loads((out / "summary.json").read_text()), read_rows(out / "results.csv")

    linked, (columns, rows) = run("run", "linked")
    cable_value = column(columns, rows, "cable.top_node_mass")[0]
    assert linked["parameters"]["platform.top_node_mass"] == pytest.approx(cable_value, rel=1e-11)
    heavy, (columns_h, rows_h) = run("run", "heavy", "platform.top_node_mass=200")
    assert heavy["parameters"]["platform.top_node_mass"] == 200.0
    assert column(columns_h, rows_h, "cable.top_node_mass")[0] == pytest.approx(cable_value, rel=1e-11)
    # released from rest the platform accelerates up at N / (m + l22 + top_node_mass)
    # (docs/VALIDATION.md): 200 kg more to carry, a slower first step
    p = linked["parameters"]
    mass = p["platform.water_density"] * p["platform.displaced_volume"] - p["platform.net_buoyancy"] / p[
        "platform.gravity"] + p["platform.added_mass.l22"]
    first = column(columns_h, rows_h, "platform.velocity.y")[1] / column(columns, rows, "platform.velocity.y")[1]
    assert first == pytest.approx((mass + cable_value) / (mass + 200.0), rel=0.01)
    ref, (columns_r, rows_r) = run("reference", "heavy_ref", "platform.top_node_mass=200")
    assert ref["parameters"]["platform.top_node_mass"] == 200.0
    assert column(columns_r, rows_r, "platform.y")[-1] == pytest.approx(column(columns_h, rows_h, "platform.y")[-1],
                                                                         abs=2e-3)


def test_the_reference_and_modes_link_the_top_node_mass_as_the_master_does(tmp_path):
    """With a line of other segments (a top node of 2 m of line, not 1 m) the platform carries
    the cable's top_node_mass in the run, and so in the reference and in modes, which used to
    take the SSD's binding of the default line's 0.626 kg."""
    sets = ["--set", "cable.segments=10"]
    for command in ("run", "reference"):
        out = tmp_path / command
        assert main([command, "--stop-time", "0.5", "--step", "0.1", "--no-plots", "--out", str(out), *sets]) == 0
        columns, rows = read_rows(out / "results.csv")
        carried = json.loads((out / "summary.json").read_text())["parameters"]["platform.top_node_mass"]
        p = json.loads((out / "summary.json").read_text())["parameters"]
        by_hand = 0.5 * p["cable.length"] / p["cable.segments"] * (
            p["cable.mass_per_length"] + p["cable.water_density"] * math.pi * p["cable.diameter"] ** 2 / 4
            * p["cable.ca_normal"])
        assert carried == pytest.approx(by_hand, rel=1e-12), command
        assert column(columns, rows, "cable.top_node_mass")[0] == pytest.approx(by_hand, rel=1e-11), command
    assert main(["modes", "--out", str(tmp_path / "modes"), *sets]) == 0
    record = json.loads((tmp_path / "modes" / "modes.json").read_text())
    assert record["parameters"]["platform.top_node_mass"] == pytest.approx(by_hand, rel=1e-12)


# -- checkpoint times --------------------------------------------------------------------------
@pytest.mark.parametrize("every, interval, expected", [
    ("2.5", None, [2.5, 5.0, 7.5]),        # every multiple strictly inside the run: none at 0 or at the stop
    ("9.9", None, [9.9]),                  # one step before the stop
    ("10", None, []),                      # the stop itself: the run is done, nothing to resume
    ("20", None, []),                      # beyond the stop
    ("1.5", "0.5", [1.5, 3.0, 4.5, 6.0, 7.5, 9.0]),   # a whole number of output intervals, each on a row
])
def test_checkpoints_are_saved_at_each_multiple_inside_the_run(tmp_path, monkeypatch, every, interval, expected):
    """Each checkpoint is of the time it is due at, holds the rows up to it (results.csv's bytes
    to the row of that time) and the last row's time; none at the start or the stop."""
    from umpcosim import master
    saved = []
    real = master.save_checkpoint

    def spy(path, data):
        saved.append((data["k"], data["last_time"], data["csv_bytes"], data["rows"]))
        return real(path, data)
    monkeypatch.setattr(master, "save_checkpoint", spy)
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "10", "--step", "0.1", "--checkpoint-every", every, "--no-plots", "--out",
                 str(out), *(["--output-interval", interval] if interval else [])]) == 0
    assert [round(k * 0.1, 9) for k, *_ in saved] == pytest.approx(expected, abs=1e-9)
    text = (out / "results.csv").read_bytes()
    lines = text.split(b"\n")[1:-1]
    for k, last_time, csv_bytes, rows in saved:
        assert last_time == pytest.approx(k * 0.1, abs=1e-9)
        upto = text[:csv_bytes].split(b"\n")
        assert upto[-1] == b"" and len(upto) - 2 == rows                 # header + rows, whole lines
        assert float(lines[rows - 1].split(b",")[0]) == pytest.approx(last_time, abs=1e-9)
    assert (out / "checkpoint.ump").exists() == bool(expected)


def test_a_sweep_names_its_window_as_a_run_does(tmp_path, capsys):
    """The parameter plot's axis names the window as summary.json's `summary_window` of its
    cases does, on both sides of 100 s (a run of exactly 100 s: the last 100 s)."""
    from umpcosim.sweeps.plots import _window_text
    for stop, name in ((99.9, "whole run"), (100.0, "last 100 s"), (100.1, "last 100 s")):
        out = tmp_path / f"r{stop:g}"
        assert main(["run", "--stop-time", f"{stop:g}", "--step", "0.1", "--output-interval", "10", "--no-plots",
                     "--out", str(out)]) == 0
        assert json.loads((out / "summary.json").read_text())["summary_window"] == name
        assert _window_text([{"stop_time": stop}]) == name
    assert _window_text([{"stop_time": 50.0}, {"stop_time": 150.0}]) == "last 100 s or whole run"


def test_a_trajectory_of_more_rows_than_a_figure_draws_keeps_every_peak(tmp_path, monkeypatch):
    """More rows than a line is drawn with (plots.envelope's max_points, here made 400 for a run
    of 1001 rows instead of 4000): each panel draws rows of results.csv, in order, from the
    first, and its extremes are the column's (the smallest and largest of each bucket)."""
    from umpcosim import plots
    monkeypatch.setattr(plots.envelope, "__defaults__", (400,))
    drawn = Drawn(monkeypatch)
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "100", "--step", "0.1", "--out", str(out)]) == 0
    columns, rows = read_rows(out / "results.csv")
    axes = drawn.of(out / "trajectory.png")
    check_trajectory_drawn(axes, columns, rows, every_row=False)
    for ax in axes:
        name, scale = PANELS[ax["ylabel"]]
        (x, y, _), = ax["lines"]
        assert len(x) <= 400 + 2 and np.all(np.diff(x) > 0)
        col = column(columns, rows, name) * scale
        assert y.max() == pytest.approx(col.max(), rel=1e-10, abs=1e-12), name
        assert y.min() == pytest.approx(col.min(), rel=1e-10, abs=1e-12), name
