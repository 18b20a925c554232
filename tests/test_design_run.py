"""The design block of real runs: summary.json, the CLI lines, a failed run, the sweep table."""
import json
import math

import numpy as np
import pytest

from umpcosim import design
from umpcosim.cli import main
from umpcosim.master import SimulationError
from umpcosim.packed import interface
from umpcosim.sweep import DESIGN_COLUMNS, parse_grid, read_table, run_sweep

NOT_FLOATS = ("window_s", "window_rule", "snap_events", "snap_load_max_N", "power_mean_W", "energy_J", "fatigue", "line")


def check_types(d):
    assert list(d) == list(design.KEYS)
    for key in design.KEYS:
        if key not in NOT_FLOATS:
            assert type(d[key]) is float and math.isfinite(d[key]), key
    assert type(d["snap_events"]) is int
    assert d["snap_load_max_N"] is None or type(d["snap_load_max_N"]) is float
    assert d["power_mean_W"] is None and d["energy_J"] is None          # the paper's rotor
    assert list(d["fatigue"]) == list(design.FATIGUE_KEYS)
    assert d["fatigue"]["material"] == "nylon"       # the paper's line takes nylon's strength (docs/physics.md 12.3)
    assert d["fatigue"]["damage_per_year"] is None and "no DNV-OS-E301 T-N curve for 'nylon'" in d["fatigue"]["note"]


def columns_of(out):
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    return {n: data[:, i] for i, n in enumerate(header)}


def test_short_run_summary_has_the_design_block(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "20", "--out", str(out), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert "design (10-20 s): top tension" in printed and "misalignment" in printed and "whole run" in printed
    summary = json.loads((out / "summary.json").read_text())
    d, window = summary["design_whole_run"], summary["design"]
    check_types(d)
    check_types(window)
    # against results.csv, every row (the whole run) and the rows from 10 s on (the window:
    # the default rule gives half of a 20-s run)
    col = columns_of(out)
    T = col["cable.top_tension"]
    assert d["top_tension_max_N"] == float(f"{T.max():.12g}") or abs(d["top_tension_max_N"] - T.max()) < 1e-9 * T.max()
    assert abs(d["top_tension_mean_N"] - T.mean()) < 1e-9 * T.mean()
    assert abs(d["top_tension_std_N"] - T.std()) < 1e-8 * T.std()
    assert d["snap_events"] >= 1                          # the straight line at rest snaps taut
    assert d["snap_load_max_N"] > 1000.0
    breaking_load = interface.parameters(interface.CABLE)["breaking_load"]      # the paper's line's
    assert d["safety_factor"] == breaking_load / d["top_tension_max_N"]
    axis = np.column_stack([col[f"platform.shaft_axis.{a}"] for a in "xyz"])
    mis = np.degrees(np.arctan2(np.hypot(axis[:, 1], axis[:, 2]), axis[:, 0])).max()
    assert abs(d["misalignment_max_deg"] - mis) < 1e-6
    assert abs(d["roll_max_deg"] - np.degrees(np.abs(col["platform.roll"]).max())) < 1e-8
    assert d["window_s"] == [0.0, 20.0] and window["window_s"] == [10.0, 20.0]
    assert window["window_rule"] == "min(600 s, 0.5 x run) = 10 s after t0"
    late = col["time"] >= 10.0
    assert abs(window["top_tension_max_N"] - T[late].max()) <= 1e-9 * T[late].max()
    assert abs(window["top_tension_mean_N"] - T[late].mean()) < 1e-9 * T.mean()
    assert window["top_tension_max_N"] < d["top_tension_max_N"] and window["snap_events"] == 0
    assert abs(window["pitch_max_deg"] - np.degrees(np.abs(col["platform.pitch"][late]).max())) < 1e-8
    assert window["ripple_frequency_Hz"] == 0.262                  # U = U0
    # the fit against numpy's least squares over the window's rows of results.csv
    t = col["time"][late]
    basis = np.column_stack([np.ones(t.size), np.sin(2 * np.pi * 0.262 * t), np.cos(2 * np.pi * 0.262 * t)])
    for name, column, factor in (("pitch", "platform.pitch", np.degrees(1.0)), ("surge", "platform.x", 1.0),
                                 ("top_tension", "cable.top_tension", 1.0)):
        x = col[column][late]
        beta, *_ = np.linalg.lstsq(basis, x, rcond=None)
        unit = {"pitch": "deg", "surge": "m", "top_tension": "N"}[name]
        rest = x - basis @ beta
        assert window[f"{name}_forced_amplitude_{unit}"] == pytest.approx(np.hypot(*beta[1:]) * factor, rel=1e-6)
        assert window[f"{name}_free_amplitude_{unit}"] == pytest.approx(np.sqrt(2 * np.mean(rest ** 2)) * factor,
                                                                      rel=1e-6)


def test_settle_sets_the_window_and_is_refused_outside_the_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "10", "--settle", "2.5", "--out", str(out), "--no-plots"]) == 0
    d = json.loads((out / "summary.json").read_text())["design"]
    assert d["window_s"] == [2.5, 10.0] and d["window_rule"] == "--settle 2.5"
    capsys.readouterr()
    for bad, says in (("10", "--settle 10: the settle time must be >= 0 and below the run's length (10 s)"),
                      ("-1", "'-1' must be a finite number of seconds, 0 or more")):
        try:
            status = main(["run", "--stop-time", "10", "--settle", bad, "--out", str(tmp_path / bad), "--no-plots"])
        except SystemExit as e:                         # argparse's refusal of the option's value
            status = e.code
        assert status == 2
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
        assert not (tmp_path / bad).exists()


def test_a_failed_run_has_the_design_of_what_it_computed(tmp_path):
    out = tmp_path / "run"
    # a modulus of 1 MPa is within the declared range, but the line over-stretches at 0.8 s
    assert main(["run", "--stop-time", "5", "--set", "cable.youngs_modulus=1e6", "--out", str(out),
                 "--no-plots"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    d = summary["design_whole_run"]
    assert list(d) == list(design.KEYS) == list(summary["design"])
    # it failed before the window (2.5-5 s) began: the window's block has no rows, all null
    assert summary["design"]["window_s"] is None and summary["design"]["top_tension_max_N"] is None
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    T = data[:, header.index("cable.top_tension")]
    assert data[-1, 0] < 1.0 and abs(d["top_tension_max_N"] - T.max()) <= 1e-9 * T.max()


def test_sweep_table_has_the_design_columns(tmp_path):
    rows = run_sweep(parse_grid(["platform.net_buoyancy=1000,1400"]), out=tmp_path, stop_time=5.0, workers=0,
                     progress=False, case_plots=False)
    header = (tmp_path / "sweep.csv").read_text().splitlines()[0].split(",")
    assert all(c in header for c in DESIGN_COLUMNS)
    table = read_table(tmp_path / "sweep.csv")
    for row, case in zip(table, rows):
        summary = json.loads((tmp_path / case["folder"] / "summary.json").read_text())
        for block, keys in (("design", design.TABLE_KEYS), ("design_whole_run", design.WHOLE_RUN_TABLE_KEYS)):
            for key, want in design.table_entries(summary[block], keys).items():
                got = row[f"{block}.{key}"]
                assert (want is None and math.isnan(got)) or got == want, key
        assert row["design.window_start_s"] == 2.5 and row["design.fatigue.del_m3_N"] > 0
    # --settle reaches every case, and a sweep with another is another sweep
    rows = run_sweep(parse_grid(["platform.net_buoyancy=1000"]), out=tmp_path / "settled", stop_time=5.0, workers=0,
                     progress=False, case_plots=False, settle=1.0)
    assert rows[0]["design.window_start_s"] == 1.0 and rows[0]["design_whole_run.snap_events"] == 1
    with pytest.raises(SimulationError, match="other settle"):
        run_sweep(parse_grid(["platform.net_buoyancy=1000"]), out=tmp_path / "settled", stop_time=5.0, workers=0,
                  progress=False, case_plots=False, settle=2.0)


@pytest.mark.parametrize("command", ["run", "reference"])
def test_a_top_tension_above_the_breaking_load_is_said_in_the_summary(tmp_path, capsys, command):
    """The Cable FMU's warning goes to its host's logger; the command itself says it, in the
    printed summary, from the design block (safety factor below 1), and only then."""
    out = tmp_path / "weak"
    assert main([command, "--stop-time", "5", "--set", "cable.breaking_load=1500", "--no-plots", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    d = json.loads((out / "summary.json").read_text())["design_whole_run"]     # the start-up's snap
    assert d["top_tension_max_N"] > 1500 and d["safety_factor"] < 1
    warnings = [line.strip() for line in printed.splitlines() if "warning" in line]
    assert warnings == [f"warning: the top tension reached {d['top_tension_max_N']:.0f} N, above cable.breaking_load "
                        f"= 1500 N (safety factor {d['safety_factor']:.2f}): the line would break"], printed
    assert main([command, "--stop-time", "5", "--no-plots", "--out", str(tmp_path / "strong")]) == 0
    assert "warning" not in capsys.readouterr().out
