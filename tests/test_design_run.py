"""The design block of real runs: summary.json, the CLI lines, a failed run, the sweep table."""
import json
import math

import numpy as np
import pytest

from umpcosim import design
from umpcosim.cli import main
from umpcosim.physics import interface
from umpcosim.sweep import DESIGN_COLUMNS, parse_grid, read_table, run_sweep

FLOATS = [k for k in design.KEYS if k not in ("snap_events", "snap_load_max_N", "power_mean_W", "energy_J")]


def check_types(d):
    assert list(d) == list(design.KEYS)
    for key in FLOATS:
        assert type(d[key]) is float and math.isfinite(d[key]), key
    assert type(d["snap_events"]) is int
    assert d["snap_load_max_N"] is None or type(d["snap_load_max_N"]) is float
    assert d["power_mean_W"] is None and d["energy_J"] is None          # the paper's rotor


def test_short_run_summary_has_the_design_block(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "20", "--out", str(out), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert "design: top tension" in printed and "misalignment" in printed
    d = json.loads((out / "summary.json").read_text())["design"]
    check_types(d)
    # against results.csv, every row
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    col = {n: data[:, i] for i, n in enumerate(header)}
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


def test_a_failed_run_has_the_design_of_what_it_computed(tmp_path):
    out = tmp_path / "run"
    # a modulus of 1 MPa is within the declared range, but the line over-stretches at 0.8 s
    assert main(["run", "--stop-time", "5", "--set", "cable.youngs_modulus=1e6", "--out", str(out),
                 "--no-plots"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    d = summary["design"]
    assert list(d) == list(design.KEYS)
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
        for key in design.KEYS:
            want = summary["design"][key]
            got = row[f"design.{key}"]
            assert (want is None and math.isnan(got)) or got == want, key


@pytest.mark.parametrize("command", ["run", "reference"])
def test_a_top_tension_above_the_breaking_load_is_said_in_the_summary(tmp_path, capsys, command):
    """The Cable FMU's warning goes to its host's logger; the command itself says it, in the
    printed summary, from the design block (safety factor below 1), and only then."""
    out = tmp_path / "weak"
    assert main([command, "--stop-time", "5", "--set", "cable.breaking_load=1500", "--no-plots", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    d = json.loads((out / "summary.json").read_text())["design"]
    assert d["top_tension_max_N"] > 1500 and d["safety_factor"] < 1
    warnings = [line.strip() for line in printed.splitlines() if "warning" in line]
    assert warnings == [f"warning: the top tension reached {d['top_tension_max_N']:.0f} N, above cable.breaking_load "
                        f"= 1500 N (safety factor {d['safety_factor']:.2f}): the line would break"], printed
    assert main([command, "--stop-time", "5", "--no-plots", "--out", str(tmp_path / "strong")]) == 0
    assert "warning" not in capsys.readouterr().out
