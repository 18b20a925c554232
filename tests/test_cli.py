"""The command line at its edges: typed values, the time grid, output folders, exit statuses.

What must hold for every command and every input: exit status 0, or one line on stderr and
status 2 (usage: nothing was run), 1 (the run could not finish; results so far kept) or 130
(Ctrl-C); never a traceback, never a death by signal.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from umpcosim.cli import main, parser
from umpcosim.runner import SSP_DIR, distribute, typed_value
from umpcosim.errors import SimulationError

ROOT = Path(__file__).resolve().parent.parent


# -- values parsed by their declared type ----------------------------------------------------
@pytest.mark.parametrize("text, value", [
    ("true", True), ("TRUE", True), ("Yes", True), ("on", True), ("1", True),
    ("false", False), ("No", False), ("OFF", False), ("0", False), (" no ", False)])
def test_boolean_words(text, value):
    assert typed_value("Boolean", text, "x") is value


@pytest.mark.parametrize("kind, text", [
    ("Boolean", "maybe"), ("Boolean", ""), ("Boolean", "2"), ("Boolean", "yess"),
    ("Integer", "2.5"), ("Integer", "abc"), ("Integer", ""), ("Integer", "inf"), ("Integer", "nan"),
    ("Real", "abc"), ("Real", ""), ("Real", "nan"), ("Real", "inf"), ("Real", "-inf"), ("Real", "1e400"),
    ("Real", "1,5")])
def test_values_that_are_not_of_the_declared_type_are_refused(kind, text):
    with pytest.raises(SimulationError, match="x: "):
        typed_value(kind, text, "x")


def test_integers_and_reals():
    assert typed_value("Integer", "20", "x") == 20 and type(typed_value("Integer", "20", "x")) is int
    assert typed_value("Integer", "+20", "x") == 20
    assert typed_value("Real", "-0", "x") == 0.0 and math.copysign(1, typed_value("Real", "-0", "x")) < 0
    assert typed_value("Real", "1e-300", "x") == 1e-300
    assert typed_value("String", "a,b", "x") == "a,b"


# what the SSP's text forms (xs:double, xs:int) refuse, whatever Python's float() and int() accept
NOT_XS = [("Real", "1_200"), ("Real", "\u0661\u0662\u0660\u0660"), ("Real", "\u0967.5"), ("Real", "infinity"),
          ("Real", "0x10"), ("Real", "1.5\u00a0"), ("Integer", "1_200"), ("Integer", "\u0661\u0662"),
          ("Integer", "2e1"), ("Integer", "2.0"), ("Integer", "99999999999")]


@pytest.mark.parametrize("kind, text", NOT_XS)
def test_only_the_ssp_text_form_of_a_number_is_one(kind, text):
    with pytest.raises(SimulationError, match="^x: "):
        typed_value(kind, text, "x")


@pytest.mark.parametrize("kind, text", NOT_XS[:3] + [("Integer", "2e1")])
def test_the_ssv_reader_reads_numbers_as_the_command_line(tmp_path, kind, text):
    from umpcosim import ssp
    f = tmp_path / "p.ssv"
    f.write_text('<?xml version="1.0" encoding="UTF-8"?><ssv:ParameterSet version="1.0" name="p" '
                 'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"><ssv:Parameters>'
                 f'<ssv:Parameter name="x"><ssv:{kind} value="{text}"/></ssv:Parameter></ssv:Parameters>'
                 '</ssv:ParameterSet>', encoding="utf-8")
    with pytest.raises(ssp.SSPError, match=f"is not a {kind}"):
        ssp.read_ssv(f)


@pytest.mark.parametrize("command", [["run"], ["reference"], ["modes"], ["sweep", "--workers", "0"]])
@pytest.mark.parametrize("where, text", [("--set", "platform.net_buoyancy=1_200"),
                                         ("--set", "cable.segments=\u0661\u0660"),
                                         ("--grid", "platform.net_buoyancy=1000,\u0661\u0662\u0660\u0660"),
                                         ("--stop-time", "1_0"), ("--step", "\u0660.\u0660\u0665")])
def test_numbers_are_read_alike_by_every_command(tmp_path, capsys, command, where, text):
    if where == "--grid" and command[0] != "sweep":
        pytest.skip("only a sweep has --grid")
    if where in ("--stop-time", "--step") and command[0] == "modes":
        pytest.skip("modes has no time options")
    argv = [*command, where, text, "--out", str(tmp_path / "o")]
    if command[0] == "sweep" and where != "--grid":
        argv += ["--grid", "platform.net_buoyancy=1000,1100"]
    code = _exit_status(lambda: main(argv))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "not a" in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("text, hint", [("0.5m/s", "write the number alone, in m/s: 0.5"),
                                        ("0.5 m/s", "write the number alone, in m/s: 0.5"),
                                        ("0,5", "the decimal separator is a point: 0.5"),
                                        ("1_200", "without digit separators: 1200"),
                                        ("\u0661\u0662\u0660\u0660", "digits 0-9: 1200")])
def test_a_value_that_is_almost_a_number_says_what_to_write(capsys, text, hint):
    code = _exit_status(lambda: main(["run", "--set", f"platform.current_speed={text}", "--no-plots"]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and hint in err, err
    code = _exit_status(lambda: main(["run", "--stop-time", text.replace("m/s", "s"), "--no-plots"]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and hint.replace("m/s", "s") in err, err


@pytest.mark.parametrize("name, nearest", [("platform.net_bouyancy", "did you mean platform.net_buoyancy?"),
                                           ("net_bouyancy", "did you mean net_buoyancy?"),
                                           ("platfrom.net_buoyancy", "did you mean platform.net_buoyancy"),
                                           ("cable.lenght", "did you mean cable.length?")])
def test_a_misspelt_name_gets_the_nearest_names_not_all(capsys, name, nearest):
    code = _exit_status(lambda: main(["run", "--set", f"{name}=1200", "--no-plots"]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and nearest in err and len(err) < 200, err


def test_distribute_types_and_checks_by_the_declarations():
    from umpcosim import ssp
    system = ssp.read_ssd(SSP_DIR)
    got = distribute(system, {"rotor.relative_inflow": "no", "cable.segments": "10", "current_speed": "0.3"}, "--set")
    assert got["rotor"]["relative_inflow"] is False and type(got["cable"]["segments"]) is int
    assert all(got[i]["current_speed"] == 0.3 for i in ("platform", "cable", "rotor"))
    with pytest.raises(SimulationError, match=r"segments = 1 is outside the allowed range \[2, 1000\]$"):
        distribute(system, {"cable.segments": "1"}, "--set")
    with pytest.raises(SimulationError, match="cable has no parameter 'fairlead.x'"):
        distribute(system, {"cable.fairlead.x": "1"}, "--set")      # an input, not a parameter


def test_summary_records_the_typed_values_the_fmus_received(tmp_path):
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "0.5", "--no-plots", "--out", str(out), "--set", "rotor.relative_inflow=no",
                 "--set", "cable.segments=10", "--set", "platform.net_buoyancy=1000"]) == 0
    p = json.loads((out / "summary.json").read_text())["parameters"]
    assert p["rotor.relative_inflow"] is False and p["cable.segments"] == 10 and type(p["cable.segments"]) is int
    assert p["platform.net_buoyancy"] == 1000.0


def test_set_overrides_a_value_the_case_sets(tmp_path):
    """--set wins over the named case's own value of the same parameter."""
    out = tmp_path / "r"
    assert main(["run", "--case", "paper_n1200_u0514", "--set", "platform.net_buoyancy=1300", "--stop-time", "0.1",
                 "--no-plots", "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["parameters"]["platform.net_buoyancy"] == 1300.0


# -- the time grid ---------------------------------------------------------------------------
def _times(out):
    return [float(line.split(",", 1)[0]) for line in (out / "results.csv").read_text().splitlines()[1:]]


@pytest.mark.parametrize("stop, interval, expected", [
    ("30", "7", [0, 7, 14, 21, 28, 30]),
    ("5", "100", [0, 5]),
    ("1", "0.25", [0, 0.25, 0.5, 0.75, 1]),
])
def test_the_last_row_is_the_stop_time(tmp_path, stop, interval, expected):
    out = tmp_path / "r"
    assert main(["run", "--stop-time", stop, "--output-interval", interval, "--no-plots", "--out", str(out)]) == 0
    assert _times(out) == pytest.approx(expected, abs=1e-9)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_time"] == float(stop)
    last = (out / "results.csv").read_text().splitlines()[-1].split(",")
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert math.isclose(summary["final"]["platform.x"], float(last[header.index("platform.x")]), rel_tol=1e-11)


@pytest.mark.parametrize("args, words", [
    (["--output-interval", "0.07", "--stop-time", "1"], ["--output-interval 0.07 s", "0.05 s and 0.1 s"]),
    (["--step", "0.07", "--stop-time", "1"], ["--stop-time 1 s", "0.07 s", "0.98 s and 1.05 s"]),
    (["--checkpoint-every", "0.3", "--output-interval", "0.2", "--stop-time", "1"], ["--checkpoint-every 0.3 s"]),
    (["--checkpoint-every", "1.5", "--output-interval", "1", "--stop-time", "3"],
     ["--checkpoint-every 1.5 s is not a whole number of output intervals of 1 s", "1 s and 2 s"]),
    (["--step", "0"], ["--step", "'0'", "positive"]),
    (["--step", "-0"], ["--step", "'-0'"]),
    (["--stop-time", "nan"], ["--stop-time", "'nan'"]),
    (["--stop-time", "inf"], ["--stop-time", "'inf'"]),
    (["--stop-time", "1e400"], ["--stop-time", "'1e400'"]),
    (["--output-interval", "0"], ["--output-interval", "'0'"]),
    (["--output-interval", "-1"], ["--output-interval", "'-1'"]),
    (["--checkpoint-every", "-1"], ["--checkpoint-every", "'-1'"]),
    (["--stop-time", "abc"], ["--stop-time", "'abc'"]),
    (["--step", "5e-324", "--stop-time", "1e-323"], ["--step 4.94066e-324 s is shorter", "1e-09 s"]),
    (["--stop-time", "1e308", "--output-interval", "1e307"], ["--stop-time 1e+308 s", "more steps", "than a run can"]),
    (["--step", "1e307", "--stop-time", "1e308"], ["--step 1e+307 s is longer", "1e+06 s"]),
])
def test_time_options_refused_in_one_line(tmp_path, capsys, args, words):
    out = tmp_path / "r"
    code = _exit_status(lambda: main(["run", *args, "--no-plots", "--out", str(out)]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and all(w in err for w in words), err
    assert not out.exists() or not any(out.iterdir())


def _exit_status(call):
    try:
        return call()
    except SystemExit as e:
        return e.code


@pytest.mark.parametrize("args, words", [
    (["--set", "cable.length=-3"], ["cable.length", "-3.0", "(0, 100000] m"]),
    (["--set", "rotor.force_table=/nope.csv", "--stop-time", "1"], ["force_table", "/nope.csv"]),
    (["--set", "rotor.force_table=/dev/zero", "--stop-time", "1"], ["force_table /dev/zero", "not a regular file"]),
    (["--rtol", "-1"], ["--rtol", "'-1'"]),
    (["--rtol", "nan"], ["--rtol", "'nan'"]),
    (["--stop-time", "0"], ["--stop-time", "'0'"]),
    (["--step", "0.07", "--stop-time", "1"], ["0.98 s and 1.05 s"]),
])
def test_reference_checks_like_run(tmp_path, capsys, args, words):
    out = tmp_path / "ref"
    t = time.perf_counter()
    code = _exit_status(lambda: main(["reference", *args, "--no-plots", "--out", str(out)]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and all(w in err for w in words), err
    assert time.perf_counter() - t < 10.0        # refused before it integrates (it used to run 6 s first)


@pytest.mark.parametrize("rotor, name", [("paper", "force_table"), ("turbine", "coefficient_table")])
def test_a_table_that_is_not_a_small_regular_file_is_refused_before_the_run(tmp_path, capsys, rotor, name):
    """`--set rotor.force_table=/dev/zero` (or a file with a secret line): one line naming the
    file and the row, exit 2, never a line of the file."""
    secret = tmp_path / "secret.csv"
    secret.write_text("0,1,2\n1,2,3\nroot:x:0:0:SECRET-LINE:/root:/bin/bash\n")
    for path, problem in (("/dev/zero", "not a regular file"), (str(secret), "row 3 is not three numbers")):
        out = tmp_path / f"r{len(path)}"
        code = main(["run", "--rotor", rotor, "--set", f"rotor.{name}={path}", "--stop-time", "1", "--no-plots",
                     "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and len(err.splitlines()) == 1 and f"{name} {path}: " in err and problem in err, err
        assert "SECRET" not in err and not (out / "results.csv").exists()


@pytest.mark.parametrize("command", [["modes"], ["run", "--start", "equilibrium", "--stop-time", "1", "--no-plots"]])
def test_a_buoyancy_too_small_for_the_line_is_said_so(tmp_path, capsys, command):
    """`modes --set platform.net_buoyancy=0.5`: the platform holds up 4 cm of a 225 N line and
    would sink onto the seabed; said so, and what works (not 'input fairlead.y ... at initialisation')."""
    from umpcosim.packed.physics.cable import CableModel
    from umpcosim.packed.interface import COMPONENTS, parameters
    cable = CableModel.from_parameters(parameters(COMPONENTS["Cable"]))
    held, weight = 0.5 / cable.wet_weight, cable.wet_weight * cable.n * cable.l0
    code = main([*command, "--set", "platform.net_buoyancy=0.5", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "no equilibrium clear of the seabed" in err and f"holds up only {held:.2g} m of the " in err, err
    assert f"a net buoyancy nearer the line's wet weight ({weight:.3g} N) or more" in err and "fairlead.y" not in err, err


def test_a_rotor_too_stiff_for_the_step_is_said_so_with_a_step_that_works(tmp_path, capsys):
    """`--rotor turbine --set rotor.rotor_diameter=30` at 0.05 s: the cable fails ("singular
    implicit-step matrix") because the thrust follows the hub's motion too steeply for the step;
    the line says so and suggests a step, and that step runs."""
    import re
    base = ["run", "--rotor", "turbine", "--set", "rotor.rotor_diameter=30", "--stop-time", "2", "--no-plots"]
    assert main([*base, "--out", str(tmp_path / "a")]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    # before it fails the line passes its breaking load (3.92 kN), which is said too
    warnings = [line for line in lines if line.startswith("umpcosim: warning: ")]
    assert all("exceeds breaking_load" in line for line in warnings), lines
    err = "\n".join(line for line in lines if line not in warnings)
    assert len(err.splitlines()) == 1 and "the likely cause: the rotor's thrust" in err and "relative_inflow" in err, err
    step = re.search(r"try --step ([0-9.e+-]+) or less", err).group(1)
    assert float(step) < 0.05
    assert main([*base, "--step", step, "--out", str(tmp_path / "b")]) == 0
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["status"] == "ok"
    # a failure of the paper's rotor, whose loads barely follow the hub, gets no such hint
    assert main(["run", "--stop-time", "2", "--set", "cable.youngs_modulus=1e6", "--no-plots",
                 "--out", str(tmp_path / "c")]) == 1
    assert "likely cause" not in capsys.readouterr().err


# -- how large, how long ---------------------------------------------------------------------
@pytest.mark.parametrize("rotor, mooring", [("paper", "single"), ("turbine", "single"), ("paper", "spread")])
def test_the_estimate_of_results_csv_is_that_of_the_real_writer(tmp_path, rotor, mooring):
    from umpcosim.runner import estimate, plan, system_folder
    out = tmp_path / "r"
    assert main(["run", "--rotor", rotor, "--mooring", mooring, "--stop-time", "30", "--no-plots", "--out", str(out)]) == 0
    system, params, grid = plan(stop_time=30.0, system_path=system_folder(rotor, mooring))
    est = estimate(system, params, grid)
    assert est.rows == len(_times(out)) and est.columns == len(_whole_rows(out / "results.csv")[0])
    assert est.bytes == pytest.approx((out / "results.csv").stat().st_size, rel=0.03)
    from umpcosim.estimate import BYTES_PER_VALUE
    with open(out / "results.csv", "rb") as f:
        header = len(f.readline())                     # the header line, its newline included, exactly
    assert est.bytes - est.rows * est.columns * BYTES_PER_VALUE == pytest.approx(header, abs=1e-3)


def test_a_run_that_cannot_fit_its_folder_is_refused(tmp_path, capsys):
    """--stop-time 1e9 at 0.05 s: 2e10 rows, tens of TB; refused before anything is written."""
    out = tmp_path / "big"
    assert main(["run", "--stop-time", "1e9", "--no-plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "TB to results.csv" in err and "--no-space-check" in err, err
    assert "--output-interval" in err and not out.exists()


def test_the_reference_estimates_and_checks_alike(tmp_path, capsys):
    from umpcosim.reference import CoupledSystem, reference_estimate
    from umpcosim.runner import parameter_values, plan
    out = tmp_path / "ref"
    assert main(["reference", "--stop-time", "5", "--no-plots", "--out", str(out)]) == 0
    system, params, grid = plan(stop_time=5.0)
    est = reference_estimate(CoupledSystem(parameter_values(system, params)), grid)
    assert est.rows == len(_times(out)) and est.columns == len(_whole_rows(out / "results.csv")[0])
    assert est.bytes == pytest.approx((out / "results.csv").stat().st_size, rel=0.03)
    capsys.readouterr()
    assert main(["reference", "--stop-time", "1e9", "--no-plots", "--out", str(tmp_path / "big")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "TB to results.csv" in err and "--no-space-check" in err, err
    assert not (tmp_path / "big").exists()


def test_no_space_check_runs_what_the_estimate_refuses(tmp_path, capsys, monkeypatch):
    import shutil
    from collections import namedtuple
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**6, 10**6 - 5000, 5000))   # 5 kB free
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "1", "--no-plots", "--out", str(out)]) == 2
    assert "more than the 5 kB free there" in capsys.readouterr().err
    assert main(["run", "--stop-time", "1", "--no-plots", "--out", str(out), "--no-space-check"]) == 0
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"
    assert json.loads((out / "run.json").read_text())["status"] == "ok"


@pytest.mark.parametrize("command", ["run", "reference"])
def test_an_overwrite_counts_the_results_it_replaces_as_free_space(tmp_path, capsys, monkeypatch, command):
    """With --overwrite the old results.csv, which the run removes first, counts as free: half of
    it free on the disk is refused for a new folder and enough to run over the old one (the
    estimate is within 3 % of the file: test_the_reference_estimates_and_checks_alike)."""
    import shutil
    from collections import namedtuple
    usage = namedtuple("usage", "total used free")
    first, other = tmp_path / "r", tmp_path / "s"
    assert main([command, "--stop-time", "1", "--no-plots", "--out", str(first)]) == 0
    size = (first / "results.csv").stat().st_size
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**9, 10**9 - size // 2, size // 2))
    capsys.readouterr()
    assert main([command, "--stop-time", "1", "--no-plots", "--out", str(other)]) == 2
    assert "more than the" in capsys.readouterr().err and not other.exists()
    assert main([command, "--stop-time", "1", "--no-plots", "--out", str(first), "--overwrite"]) == 0
    assert json.loads((first / "summary.json").read_text())["status"] == "ok"


def test_a_large_run_is_announced_with_its_estimate(tmp_path, capsys, monkeypatch):
    from umpcosim import estimate, runner
    system, params, grid = runner.plan(stop_time=1e6, output_interval=1.0)
    est = runner.estimate(system, params, grid)
    assert est.large and est.rows == 1_000_001 and est.bytes > 1e9
    assert est.text("runs/x").startswith("this run writes about ") and " GB to runs/x/results.csv (1,000,001 rows of " \
        "133 values) and takes about " in est.text("runs/x")
    system, params, grid = runner.plan(stop_time=600.0)
    assert not runner.estimate(system, params, grid).large          # the baseline says nothing
    monkeypatch.setattr(estimate, "LARGE_SECONDS", 0.0)                # every run is large: the line is said
    assert main(["run", "--stop-time", "0.5", "--no-plots", "--out", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("umpcosim: this run writes about ") and "11 rows of 133" in err[0], err


# -- output folders --------------------------------------------------------------------------
def test_default_output_is_under_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--stop-time", "0.1", "--no-plots"]) == 0
    assert (tmp_path / "runs" / "paper_n1000_u0514" / "results.csv").is_file()
    assert not (ROOT / "runs" / "paper_n1000_u0514" / "run.json").exists() or \
        (ROOT / "runs" / "paper_n1000_u0514" / "run.json").stat().st_mtime < time.time() - 5


def test_the_default_folder_tells_the_variants_apart(tmp_path, monkeypatch):
    """`umpcosim run`, then the documented `run --rotor turbine` and `run --start equilibrium`
    (and `reference --rotor turbine`) with no --out: each into its own folder, none refused."""
    monkeypatch.chdir(tmp_path)
    for argv, folder in ((["run"], "paper_n1000_u0514"), (["run", "--rotor", "turbine"], "paper_n1000_u0514-turbine"),
                         (["run", "--start", "equilibrium"], "paper_n1000_u0514-equilibrium"),
                         (["reference", "--rotor", "turbine"], "paper_n1000_u0514-turbine_reference")):
        assert main([*argv, "--stop-time", "0.1", "--no-plots"]) == 0, argv
        assert json.loads((tmp_path / "runs" / folder / "summary.json").read_text())["status"] == "ok"
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [
        "paper_n1000_u0514", "paper_n1000_u0514-equilibrium", "paper_n1000_u0514-turbine",
        "paper_n1000_u0514-turbine_reference"]
    assert "rotor.rotor_speed" in (tmp_path / "runs" / "paper_n1000_u0514-turbine" / "results.csv").read_text()
    record = json.loads((tmp_path / "runs" / "paper_n1000_u0514-turbine" / "run.json").read_text())
    assert record["settings"]["system_path"].endswith("turbine")


def test_a_folder_holds_one_run(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "2", "--out", str(out)]) == 0
    assert (out / "trajectory.png").exists()
    capsys.readouterr()
    # another run into the same folder is refused, and nothing of the first is lost
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["run", "--stop-time", "1", "--set", "cable.youngs_modulus=1e6", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--overwrite" in err and "results.csv" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # with --overwrite the old run's files go first: a failed run leaves no plots of the old one
    (out / "notes.txt").write_text("mine")
    assert main(["run", "--stop-time", "2", "--set", "cable.youngs_modulus=1e6", "--no-plots", "--out", str(out),
                 "--overwrite"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "results.csv", "run.json", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["stopped_at"] == pytest.approx(0.8)
    assert _times(out)[-1] == pytest.approx(0.8) and (out / "notes.txt").read_text() == "mine"


def test_a_run_refused_at_initialisation_leaves_the_folder_as_it_was(tmp_path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    # within the declared ranges, refused by the FMU at initialisation (the mass would be <= 0)
    assert main(["run", "--set", "platform.net_buoyancy=20000", "--stop-time", "1", "--out", str(out)]) == 2
    assert "net_buoyancy" in capsys.readouterr().err
    assert list(out.iterdir()) == []


def test_out_that_is_a_file_or_cannot_be_written(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["run", "--stop-time", "1", "--out", str(f)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert main(["run", "--stop-time", "1", "--out", str(f / "sub")]) == 2
    assert "cannot create" in capsys.readouterr().err
    ro = _read_only_folder(tmp_path)
    assert main(["run", "--stop-time", "1", "--out", str(ro)]) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot" in err and str(ro) in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("command", [["run"], ["reference"], ["modes"],
                                     ["sweep", "--grid", "platform.net_buoyancy=1000,1100", "--workers", "0"]])
def test_a_folder_name_too_long_for_any_file_system(tmp_path, capsys, command):
    out = tmp_path / ("a" * 300) / "r"
    code = _exit_status(lambda: main([*command, "--out", str(out)] + (["--stop-time", "1"] if command[0] != "modes" else [])))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "300 bytes" in err and "255" in err, err


def test_a_sweep_without_dask_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)      # as if it were not installed
    code = _exit_status(lambda: main(["sweep", "--grid", "platform.net_buoyancy=1000,1100", "--stop-time", "1",
                                      "--out", str(tmp_path / "s")]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "pip install 'umpcosim[sweep]'" in err, err
    assert "--workers 0" in err and not (tmp_path / "s").exists()


def _read_only_folder(tmp_path) -> Path:
    """A folder this process cannot write into: a chmod 555 one, or (as root, whom permission
    bits do not stop) a folder of the kernel's sysfs."""
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        return ro
    return Path("/sys/kernel")


# -- the whole surface, drawn by hypothesis ---------------------------------------------------
def test_every_option_has_a_description():
    ap = parser()
    sub = next(a for a in ap._actions if a.dest == "command")
    for name, p in sub.choices.items():
        for action in p._actions:
            if action.option_strings and action.dest != "help":
                assert action.help, f"umpcosim {name} {action.option_strings[0]} has no help text"


def test_version(capsys):
    assert _exit_status(lambda: main(["--version"])) == 0
    assert capsys.readouterr().out.startswith("umpcosim ")


NASTY = ["", " ", "nan", "NaN", "inf", "-inf", "-0", "0", "-1", "1e400", "1e-400", "abc", "ü", "💥", "1,2", "=",
         "0x10", "1_000", "\t", "--", "-", "None", "true", "0.05", "0.1", "1", "\u0661\u0662", "0,5", "0.5m/s", "5e-324",
         "1e308", "/dev/zero"]


def test_nasty_command_lines_give_a_status_and_at_most_one_line(tmp_path_factory, monkeypatch):
    """Argument lists built from nasty values (empty, NaN, inf, -0, 1e400, unicode, paths that are
    files, read-only folders): every call ends with a known status, no exception escapes main(),
    and an error is one line. (In this process: a death by signal is the subprocess tests' part.)"""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    base = tmp_path_factory.mktemp("nasty")
    monkeypatch.chdir(base)              # relative --out values land here, not in the checkout
    a_file = base / "a_file"
    a_file.write_text("x")
    outs = st.sampled_from([str(a_file), str(a_file / "below"), str(_read_only_folder(base)), "", "ü/💥"])
    value = st.sampled_from(NASTY)
    names = st.sampled_from(["platform.net_buoyancy", "cable.segments", "rotor.relative_inflow", "current_speed",
                             "rotor.force_table", "cable.anchor.y", "nope", "platform.", ".x", "cable.fairlead.x"])
    sets = st.lists(st.tuples(names, value).map(lambda nv: f"{nv[0]}={nv[1]}") | value, max_size=2)
    timed = st.sampled_from(["--stop-time", "--step", "--output-interval", "--checkpoint-every", "--rtol"])
    options = st.lists(st.tuples(timed, value), max_size=2)
    command = st.sampled_from(["run", "reference", "sweep", "build"])

    @settings(max_examples=60, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    @given(command, sets, options, outs, st.booleans())
    def check(cmd, set_items, opts, out, grid_bad):
        argv = [cmd]
        if cmd == "sweep":
            argv += ["--grid", "platform.net_buoyancy=1000,abc" if grid_bad else "nope=1,2", "--workers", "0"]
        if cmd != "build":
            for item in set_items:
                argv += ["--set", item]
            for opt, v in opts:
                argv += [opt, v]
        if cmd == "build" and out == "ü/💥":
            out = str(a_file)              # a build into a good folder takes seconds: not this test's part
        argv += ["--out", out]
        import contextlib
        import io
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = _exit_status(lambda: main(argv))
        text = err.getvalue().strip()
        assert code in (0, 1, 2), (argv, code, text)
        assert "Traceback" not in text, (argv, text)
        if code:
            assert len(text.splitlines()) == 1, (argv, text)

    check()


# -- what only a separate process shows --------------------------------------------------------
def _cli(*args, **kw):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-m", "umpcosim.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, **kw)


def _wait_for_rows(csv: Path, rows: int, proc, timeout=120.0):
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        if csv.exists() and csv.stat().st_size > rows * 200:
            return
        time.sleep(0.05)


def _whole_rows(csv: Path) -> list[list[str]]:
    text = csv.read_text()
    assert text.endswith("\n"), "results.csv does not end on a whole row"
    lines = text.splitlines()
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines[1:])
    return [line.split(",") for line in lines[1:]]


@pytest.mark.parametrize("whole_group", [False, True])
def test_ctrl_c_stops_cleanly_between_steps(tmp_path, whole_group):
    """SIGINT (to the process, or to its whole group as a terminal sends it) during a run:
    exit 130, one line naming the time and the folder, results.csv whole up to that row, and a
    summary that says it was interrupted."""
    from umpcosim.runner import ensure_built
    ensure_built()
    out = tmp_path / "r"
    proc = _cli("run", "--stop-time", "600", "--no-plots", "--out", str(out), start_new_session=True)
    _wait_for_rows(out / "results.csv", 200, proc)
    if whole_group:
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("umpcosim: interrupted at t = ") and str(out) in lines[0], err
    t_stop = float(lines[0].split("t = ")[1].split(" s")[0])
    rows = _whole_rows(out / "results.csv")
    assert float(rows[-1][0]) == pytest.approx(t_stop) and t_stop < 600
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stopped_at"] == pytest.approx(t_stop)


def _hang_up_as_from_a_terminal():
    """In the child: SIGHUP at its default, as a command started from a terminal has it, whatever
    the tests inherited (under nohup they ignore it, and so would the child)."""
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


def _wait_for_handler(proc, signum, timeout=60.0):
    """Until the process catches signum (its SigCgt mask in /proc: the command line's handlers
    are installed), so that the signal meets them and not the interpreter's start-up."""
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        try:
            mask = next(int(line.split()[1], 16) for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines()
                        if line.startswith("SigCgt:"))
        except (OSError, StopIteration):
            mask = 0
        if mask >> (signum - 1) & 1:
            return
        time.sleep(0.01)


@pytest.mark.parametrize("signum, status, name", [(signal.SIGTERM, 143, "SIGTERM"), (signal.SIGHUP, 129, "SIGHUP")])
@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_sigterm_and_sighup_stop_a_run_as_ctrl_c_does(tmp_path, signum, status, name):
    """`kill PID` or a closed terminal during a run: the run stops between two steps as for
    Ctrl-C, with the signal's conventional status (128 + its number) and one line naming it;
    results.csv whole, summary.json and run.json say interrupted, and --resume continues it."""
    from umpcosim.runner import ensure_built
    ensure_built()
    out = tmp_path / "r"
    proc = _cli("run", "--stop-time", "600", "--no-plots", "--checkpoint-every", "10", "--out", str(out),
                preexec_fn=_hang_up_as_from_a_terminal)
    _wait_for_rows(out / "results.csv", 400, proc)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"umpcosim: interrupted by {name} at t = ") \
        and str(out) in lines[0], err
    t_stop = float(lines[0].split("t = ")[1].split(" s")[0])
    rows = _whole_rows(out / "results.csv")
    assert float(rows[-1][0]) == pytest.approx(t_stop) and t_stop < 600
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stopped_at"] == pytest.approx(t_stop)
    assert name in summary["error"]
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
    assert not (out / ".umpcosim.lock").exists()


@pytest.mark.parametrize("signum, status", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_sigterm_and_sighup_stop_modes_in_one_line(tmp_path, signum, status):
    """`umpcosim modes` (no step loop: the signal stops it where it is) ends with the signal's
    status and one line, no traceback, and leaves no modes.json and no lock behind. Ten times:
    a normal interpreter exit ended it by SIGINT instead (status -2) in about one try in five."""
    for k in range(10):
        out = tmp_path / f"m{k}"
        proc = _cli("modes", "--out", str(out), preexec_fn=_hang_up_as_from_a_terminal)
        _wait_for_handler(proc, signum)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == status, (k, err)
        assert err.strip() == f"umpcosim: interrupted by {signal.Signals(signum).name}", err
        assert not out.exists() or not any(out.iterdir())


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_an_ignored_sighup_stays_ignored(tmp_path):
    """Under nohup (SIGHUP ignored when the process starts) a hang-up does not stop the run."""
    from umpcosim.runner import ensure_built
    ensure_built()
    out = tmp_path / "r"
    proc = _cli("run", "--stop-time", "20", "--no-plots", "--out", str(out),
                preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    _wait_for_rows(out / "results.csv", 20, proc)
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"


IN_USE = "is in use by another umpcosim command"


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_two_runs_started_together_into_one_folder(tmp_path):
    """Two runs started at the same instant into one folder: one runs, the other is refused in
    one line (by the folder's lock, or, once the first has finished, by its files); the folder
    holds one run, whole."""
    from umpcosim.runner import ensure_built
    ensure_built()
    out = tmp_path / "same"
    a = _cli("run", "--stop-time", "300", "--no-plots", "--out", str(out))
    b = _cli("run", "--stop-time", "120", "--set", "platform.net_buoyancy=1400", "--no-plots", "--out", str(out))
    (_, err_a), (_, err_b) = a.communicate(timeout=300), b.communicate(timeout=300)
    assert sorted([a.returncode, b.returncode]) == [0, 2], (err_a, err_b)
    won, err = (300.0, err_b) if a.returncode == 0 else (120.0, err_a)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and (IN_USE in lines[0] or "holds the files of another run" in lines[0]), err
    rows = _whole_rows(out / "results.csv")
    assert float(rows[-1][0]) == pytest.approx(won)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_time"] == won and summary["status"] == "ok"
    assert json.loads((out / "run.json").read_text())["settings"]["stop_time"] == won
    assert not (out / ".umpcosim.lock").exists()


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_folder_being_written_is_refused_by_every_command(tmp_path, capsys):
    """While a run writes its folder (here: until it is interrupted) every other command into it
    is refused in one line, --overwrite and --resume too, and nothing of the run is touched; the
    lock goes with the run."""
    from umpcosim.runner import ensure_built
    ensure_built()
    out = tmp_path / "busy"
    proc = _cli("run", "--stop-time", "20000", "--output-interval", "1", "--no-plots", "--checkpoint-every", "50",
                "--out", str(out))
    _wait_for_rows(out / "results.csv", 200, proc)
    try:
        for argv in (["run", "--stop-time", "1", "--no-plots"], ["run", "--stop-time", "1", "--no-plots", "--overwrite"],
                     ["reference", "--stop-time", "1", "--no-plots", "--overwrite"], ["modes", "--overwrite"]):
            assert main([*argv, "--out", str(out)]) == 2, argv
            err = capsys.readouterr().err.strip()
            assert len(err.splitlines()) == 1 and f"--out {out} {IN_USE} (pid {proc.pid}, run)" in err, (argv, err)
        assert main(["run", "--resume", str(out), "--no-plots"]) == 2
        assert IN_USE in capsys.readouterr().err
        assert proc.poll() is None                  # the run goes on
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    width = {len(r) for r in _whole_rows(out / "results.csv")}
    assert len(width) == 1
    assert not (out / ".umpcosim.lock").exists()


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_run_and_a_sweep_do_not_share_a_folder(tmp_path, capsys):
    """A sweep into a folder a run is writing, or a run into a folder a sweep is writing, is
    refused by the lock; once they have ended, by what the folder holds (a run's files, a
    sweep's), --overwrite or not."""
    from umpcosim.runner import ensure_built
    ensure_built()
    sweep_dir = tmp_path / "sweep"
    proc = _cli("sweep", "--grid", "platform.net_buoyancy=1000,1200", "--stop-time", "20000", "--output-interval", "1",
                "--workers", "0", "--no-case-plots", "--out", str(sweep_dir))
    try:
        deadline = time.time() + 120
        while not list(sweep_dir.glob(".tmp-*/results.csv")) and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert main(["run", "--stop-time", "1", "--no-plots", "--out", str(sweep_dir)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"{IN_USE} (pid {proc.pid}, sweep)" in err, err
        other = ["sweep", "--grid", "platform.net_buoyancy=1400", "--stop-time", "1", "--workers", "0",
                 "--no-case-plots", "--overwrite", "--out", str(sweep_dir)]
        assert main(other) == 2
        assert IN_USE in capsys.readouterr().err
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
    assert proc.returncode == 130
    for flags in ([], ["--overwrite"]):
        assert main(["run", "--stop-time", "1", "--no-plots", "--out", str(sweep_dir), *flags]) == 2
        err = capsys.readouterr().err.strip()
        assert err == f"umpcosim: error: --out {sweep_dir} holds a sweep (sweep.json, sweep.csv), not a run; " \
                      "choose another folder", err
    run_dir = tmp_path / "run"
    assert main(["run", "--stop-time", "1", "--no-plots", "--out", str(run_dir)]) == 0
    capsys.readouterr()
    before = sorted(p.name for p in run_dir.iterdir())
    for flags in ([], ["--overwrite"]):
        assert main(["sweep", "--grid", "platform.net_buoyancy=1000", "--stop-time", "1", "--workers", "0",
                     "--out", str(run_dir), *flags]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"umpcosim: error: {run_dir} holds the files of a run (results.csv") and \
            err.endswith("not a sweep; use another --out"), err
    assert sorted(p.name for p in run_dir.iterdir()) == before


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_closed_pipe_is_not_an_error(tmp_path):
    """`umpcosim run | head -1`: the summary has nowhere to go; no BrokenPipeError, the run's
    files are complete."""
    out = tmp_path / "r"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    cmd = f"{sys.executable} -m umpcosim.cli run --stop-time 1 --no-plots --out {out} | head -c 10 >/dev/null"
    res = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True, env=env, timeout=120)
    assert "Traceback" not in res.stderr and "BrokenPipe" not in res.stderr, res.stderr
    assert res.returncode == 0, res.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"


@pytest.mark.parametrize("closed", [">&-", "2>&-"])
@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_closed_stdout_or_stderr_is_not_an_error(tmp_path, closed):
    """`umpcosim run >&-` and `2>&-`: what would be said there goes nowhere (no traceback, no
    line in a result file that took the descriptor), and the run is whole."""
    out = tmp_path / "r"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    cmd = f"{sys.executable} -m umpcosim.cli run --stop-time 1 --out {out} {closed}"
    res = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 0 and "Traceback" not in res.stderr + res.stdout, res.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"
    rows = _whole_rows(out / "results.csv")
    assert float(rows[-1][0]) == pytest.approx(1.0) and (out / "trajectory.png").is_file()
    if closed == "2>&-":
        assert "final X" in res.stdout


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_full_disk_ends_in_one_line_and_whole_rows(tmp_path):
    """results.csv cannot grow past a file-size limit (as on a full disk: the write fails): exit
    1, one line naming the file and the cause, and the file ends on a whole row."""
    import resource
    from umpcosim.runner import ensure_built
    ensure_built()
    out = tmp_path / "r"

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)          # a failed write, not a killed process
        # the FMU binaries fit, and the first blocks of rows (at most FLUSH_BYTES each), not 200 s of rows
        resource.setrlimit(resource.RLIMIT_FSIZE, (3_000_000, 3_000_000))

    proc = _cli("run", "--stop-time", "200", "--no-plots", "--out", str(out), preexec_fn=limit)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "results.csv" in lines[0] and "File too large" in lines[0], err
    rows = _whole_rows(out / "results.csv")
    assert 0 < len(rows) and float(rows[-1][0]) < 200
    assert f"rows up to t = {float(rows[-1][0]):g} s" in lines[0]


def _file_size_limit(limit):
    def limit_it():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)          # a failed write, not a killed process
        import resource
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return limit_it


def _no_temporary_files(out: Path):
    left = [p.name for p in out.iterdir() if p.name.startswith(".") or ".tmp" in p.name]
    assert not left, left


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_full_disk_while_the_checkpoint_is_written(tmp_path):
    """A checkpoint that cannot be written (a file-size limit under which results.csv and the
    FMUs fit, but not the checkpoint: the 100-s window at 0.01 s is in it): exit 1, one line
    naming checkpoint.ump, the cause and how far the results go; no checkpoint.ump.tmp left,
    results.csv whole, the summary and run.json say failed (it used to be an internal error)."""
    from umpcosim.runner import ensure_built
    ensure_built()
    out = tmp_path / "r"
    proc = _cli("run", "--step", "0.01", "--stop-time", "100", "--checkpoint-every", "0.5", "--no-plots",
                "--out", str(out), preexec_fn=_file_size_limit(512 * 1024))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert err.strip() == f"umpcosim: error: cannot write {out}/checkpoint.ump: File too large (results.csv holds " \
                          "the rows up to t = 0.5 s; no checkpoint was written)", err
    assert float(_whole_rows(out / "results.csv")[-1][0]) == pytest.approx(0.5)
    _no_temporary_files(out)
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "run.json", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "checkpoint.ump" in summary["error"]
    assert json.loads((out / "run.json").read_text())["status"] == "failed"


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_full_disk_while_the_plots_are_written(tmp_path):
    """The figures cannot be written (a 50-KB file-size limit: results.csv and summary.json fit,
    trajectory.png does not): one line naming the figure, exit 1, no half-written figure."""
    out = tmp_path / "ref"
    proc = _cli("reference", "--stop-time", "0.05", "--out", str(out), preexec_fn=_file_size_limit(50_000))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert err.strip() == f"umpcosim: error: cannot write {out}/trajectory.png: File too large (results.csv is " \
                          "complete)", err
    _no_temporary_files(out)
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "summary.json"]
    assert len(_whole_rows(out / "results.csv")) == 2


@pytest.fixture
def tmpfs(mount_tmpfs):
    return mount_tmpfs("tmpfs", "8k")


@pytest.mark.slow                   # a process of its own, abused (the slow tier: docs/testing.md)
def test_a_full_disk_while_the_summary_is_written(tmpfs):
    """On a small tmpfs, grown page by page until results.csv fits and summary.json does not:
    the documented line names summary.json, exit 1, and no summary.json (whole or half) nor a
    temporary file is left."""
    out = tmpfs / "ref"
    for kib in range(8, 64, 4):
        subprocess.run(["mount", "-o", f"remount,size={kib}k", str(tmpfs)], check=True)
        proc = _cli("reference", "--stop-time", "0.05", "--no-plots", "--overwrite", "--out", str(out))
        _, err = proc.communicate(timeout=120)
        if "summary.json" in err:
            break
    else:
        pytest.fail("no tmpfs size between 8 and 64 KiB held results.csv but not summary.json")
    assert proc.returncode == 1
    assert err.strip() == f"umpcosim: error: cannot write {out}/summary.json: No space left on device " \
                          "(results.csv is complete)", err
    _no_temporary_files(out)
    assert sorted(p.name for p in out.iterdir()) == ["results.csv"]
    assert len(_whole_rows(out / "results.csv")) == 2


@pytest.mark.slow
def test_a_read_only_cache_is_said_in_one_line(tmp_path, mount_tmpfs):
    """A pre-built cache made read-only (the FMUs in it, up to date): the run works, and one line
    says that numba cannot keep its compiled code there and how to point the cache elsewhere
    (it used to recompile for 13-14 s in every run without a word)."""
    import shutil
    from umpcosim.build import cached_build_dir
    from umpcosim.runner import ensure_built
    ensure_built()
    mnt = mount_tmpfs("cache", "64m")
    shutil.copytree(cached_build_dir(), mnt / "fmu" / cached_build_dir().name)
    subprocess.run(["mount", "-o", "remount,ro", str(mnt)], check=True)
    env = dict(os.environ, UMPCOSIM_CACHE_DIR=str(mnt),
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    out = tmp_path / "r"
    res = subprocess.run([sys.executable, "-m", "umpcosim.cli", "run", "--stop-time", "0.1", "--no-plots",
                          "--out", str(out)], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stderr.strip() == (
        f"umpcosim: warning: the cache of compiled code {mnt}/numba cannot be written (Read-only file system), "
        "so numba compiles the kernels again in every run (10 s or more); set UMPCOSIM_CACHE_DIR to a writable "
        "folder to keep them"), res.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"


@pytest.mark.slow
@pytest.mark.parametrize("signum, status, said", [(signal.SIGINT, 130, "interrupted"),
                                                  (signal.SIGTERM, 143, "interrupted by SIGTERM")])
def test_ctrl_c_stops_the_reference_between_chunks(tmp_path, signum, status, said):
    """`umpcosim reference` under SIGINT (or SIGTERM): exit 130 (143), one line, results.csv
    whole up to a chunk's end, a summary that says it was interrupted."""
    out = tmp_path / "ref"
    proc = _cli("reference", "--stop-time", "600", "--no-plots", "--out", str(out), start_new_session=True)
    _wait_for_rows(out / "results.csv", 250, proc)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"umpcosim: {said} at t = ") and str(out) in lines[0], err
    rows = _whole_rows(out / "results.csv")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stopped_at"] == pytest.approx(float(rows[-1][0]))


# -- settings that contradict each other ---------------------------------------------------------
CONTRADICTIONS = [
    (["--set", "current_speed=0.3", "--set", "platform.current_speed=0.5"],
     ["--set current_speed=0.3", "--set platform.current_speed=0.5", "platform.current_speed"]),
    (["--set", "platform.current_speed=0.5", "--set", "current_speed=0.3"],
     ["--set platform.current_speed=0.5", "--set current_speed=0.3", "platform.current_speed"]),
    (["--set", "platform.net_buoyancy=1000", "--set", "platform.net_buoyancy=1100"],
     ["--set platform.net_buoyancy=1000", "--set platform.net_buoyancy=1100"]),
    (["--set", "current_speed=0.3", "--set", "current_speed=0.5"],
     ["--set current_speed=0.3", "--set current_speed=0.5", "cable.current_speed", "rotor.current_speed"]),
]


@pytest.mark.parametrize("command", ["run", "reference", "modes"])
@pytest.mark.parametrize("sets, words", CONTRADICTIONS)
def test_two_settings_of_one_parameter_are_refused_naming_both(tmp_path, capsys, command, sets, words):
    """The same parameter of the same FMU set twice to different values (the same name twice, or
    a bare name and an instance's name): no value wins unseen, the command refuses in one line
    naming both settings, exit status 2, nothing written."""
    out = tmp_path / "r"
    extra = [] if command == "modes" else ["--stop-time", "0.1", "--no-plots"]
    code = _exit_status(lambda: main([command, *sets, *extra, "--out", str(out)]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("umpcosim: error: "), err
    assert all(w in err for w in words), err
    assert not out.exists() or not any(out.iterdir())


def test_the_same_value_given_twice_is_not_a_contradiction():
    from umpcosim import ssp
    from umpcosim.runner import checked_sets
    system = ssp.read_ssd(SSP_DIR)
    got = checked_sets(system, ["current_speed=0.5", "platform.current_speed=0.50", "rotor.relative_inflow=yes",
                                "relative_inflow=true"])
    assert all(got[i]["current_speed"] == 0.5 for i in ("platform", "cable", "rotor"))
    assert got["rotor"]["relative_inflow"] is True
    with pytest.raises(SimulationError, match="both set platform.current_speed"):
        checked_sets(system, ["current_speed=0.5", "platform.current_speed=0.25", "cable.current_speed=0.5"])


def test_equilibrium_start_refuses_a_static_start_of_the_users(tmp_path, capsys):
    """--start equilibrium sets cable.static_start=true itself: a --set of it is refused, not
    silently overridden."""
    out = tmp_path / "r"
    for item in ("cable.static_start=false", "static_start=no"):
        assert main(["run", "--start", "equilibrium", "--set", item, "--stop-time", "0.1", "--no-plots",
                     "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "static_start" in err and "--start equilibrium" in err, err


# -- a case file given by path ---------------------------------------------------------------------
def _case_file(folder: Path, name: str = "stiff") -> Path:
    """A case file of the user's: the paper's N = 1200 N case under another name."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.ssv"
    path.write_text((SSP_DIR / "cases" / "paper_n1200_u0514.ssv").read_text())
    return path


@pytest.mark.parametrize("command, folder", [("run", "stiff"), ("reference", "stiff_reference"),
                                             ("modes", "stiff_modes")])
@pytest.mark.parametrize("absolute", [False, True])
def test_a_case_file_given_by_path_writes_under_runs(tmp_path, monkeypatch, capsys, command, folder, absolute):
    """--case PATH/NAME.ssv reads that parameter file; with no --out the results go to
    ./runs/NAME (not beside the file, wherever it is), and what is recorded names the file by its
    absolute path (so that --resume and a sweep's workers read it from any folder)."""
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    path = _case_file(tmp_path / "studies")
    given = str(path) if absolute else os.path.relpath(path, work)
    extra = [] if command == "modes" else ["--stop-time", "0.1", "--no-plots"]
    assert main([command, "--case", given, *extra]) == 0, capsys.readouterr().err
    out = work / "runs" / folder
    assert sorted(p.name for p in (tmp_path / "studies").iterdir()) == ["stiff.ssv"]
    if command == "modes":
        record = json.loads((out / "modes.json").read_text())
        assert record["case"] == str(path.resolve())
    else:
        summary = json.loads((out / "summary.json").read_text())
        assert summary["case"] == str(path.resolve()) and summary["parameters"]["platform.net_buoyancy"] == 1200.0
    if command == "run":
        assert json.loads((out / "run.json").read_text())["settings"]["case"] == str(path.resolve())


@pytest.mark.parametrize("make, words", [
    (lambda d: _case_file(d).with_suffix(""), ["ending in .ssv"]),        # --case /any/folder/x, x.ssv there
    (lambda d: d / "missing.ssv", ["No such file"]),
    (lambda d: (d / "folder.ssv").mkdir() or d / "folder.ssv", ["not a regular file"]),
    (lambda d: os.mkfifo(d / "pipe.ssv") or d / "pipe.ssv", ["not a regular file"]),
    (lambda d: ((d / "big.ssv").write_bytes(b" " * 1_000_001), d / "big.ssv")[1], ["1000001 bytes"]),
])
@pytest.mark.parametrize("command", ["run", "reference", "modes"])
def test_a_case_path_that_is_no_parameter_file_is_refused(tmp_path, monkeypatch, capsys, make, words, command):
    """Refused in one line (exit 2) before anything is read or written: a path without .ssv (the
    old reading of `--case /any/folder/x` as /any/folder/x.ssv, results in /any/folder/x/), a
    missing file, a folder, a FIFO (never opened), a file too large for a parameter file."""
    studies = tmp_path / "studies"
    studies.mkdir()
    given = make(studies)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in studies.iterdir())
    extra = [] if command == "modes" else ["--stop-time", "0.1", "--no-plots"]
    code = _exit_status(lambda: main([command, "--case", str(given), *extra]))
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and f"--case {given}" in err, err
    assert all(w in err for w in words), err
    assert sorted(p.name for p in studies.iterdir()) == before and not (tmp_path / "runs").exists()


def test_a_case_file_that_contradicts_itself_is_refused(tmp_path, capsys):
    """A case file of the user's that sets one FMU's parameter twice (a bare name and an
    instance's) to different values: refused like two such --sets, naming the file and both."""
    text = (SSP_DIR / "cases" / "paper_n1200_u0514.ssv").read_text()
    assert text.count("</ssv:Parameters>") == 1
    extra = ('<ssv:Parameter name="current_speed"><ssv:Real value="0.3"/></ssv:Parameter>'
             '<ssv:Parameter name="rotor.current_speed"><ssv:Real value="0.5"/></ssv:Parameter>')
    path = tmp_path / "odd.ssv"
    path.write_text(text.replace("</ssv:Parameters>", extra + "</ssv:Parameters>"))
    out = tmp_path / "r"
    assert main(["run", "--case", str(path), "--stop-time", "0.1", "--no-plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "current_speed=0.3" in err, err
    assert "rotor.current_speed=0.5" in err and "both set rotor.current_speed" in err, err
    assert not out.exists() or not any(out.iterdir())


def _crossings(out, breaking_load):
    """The times and tensions at which the step-mean top tension (|cable.fairlead_force_mean|, the
    one the Cable FMU checks, recorded every step) rises above breaking_load, from results.csv."""
    import numpy as np
    lines = (out / "results.csv").read_text().splitlines()
    head = lines[0].split(",")
    data = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    i = head.index("cable.fairlead_force_mean.x")
    tension = np.linalg.norm(data[:, i:i + 3], axis=1)
    over = tension > breaking_load
    up = np.flatnonzero(over[1:] & ~over[:-1]) + 1
    return data[up, 0], tension[up]


def test_fmu_warnings_reach_stderr_and_the_summary(tmp_path, capsys):
    """A line weaker than the default run's tension (cable.breaking_load = 1000 N, about 1018 N at
    the equilibrium): the Cable FMU logs a warning at every crossing; the run says it in one
    stderr line with the count and the first time, and summary.json lists it. Count, time and the
    tension in the message are checked against the crossings of the step-mean tension in
    results.csv."""
    out = tmp_path / "weak"
    assert main(["run", "--stop-time", "10", "--set", "cable.breaking_load=1000", "--no-plots", "--out", str(out)]) == 0
    times, tensions = _crossings(out, 1000.0)
    assert len(times) >= 2                          # the test provokes more than one crossing
    warnings = json.loads((out / "summary.json").read_text())["warnings"]
    assert len(warnings) == 1, warnings
    w = warnings[0]
    assert w["instance"] == "cable" and w["count"] == len(times), (w, times)
    assert math.isclose(w["first_time_s"], times[0], rel_tol=1e-12)
    assert w["message"] == (f"top tension {tensions[0]:.6g} N exceeds breaking_load = 1000 N at t = {times[0]:g} s")
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"umpcosim: warning: cable: {w['message']} (logged {len(times)} times, first at t = {times[0]:g} s)"]


def test_fmu_warnings_come_before_the_error_of_a_failed_run(tmp_path, capsys):
    """A run that fails (a thrust the line cannot hold) after the line has passed its breaking
    load: the warning lines first, the error last; the failed run's summary lists them."""
    out = tmp_path / "div"
    assert main(["run", "--set", "rotor.mean_thrust=30000", "--set", "cable.breaking_load=5000", "--stop-time", "100",
                 "--no-plots", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and len(summary["warnings"]) == 1
    w = summary["warnings"][0]
    times, _ = _crossings(out, 5000.0)
    assert w["count"] == len(times) >= 1 and math.isclose(w["first_time_s"], times[0], rel_tol=1e-12)
    assert len(err) == 2 and err[0].startswith("umpcosim: warning: cable: top tension ") and "exceeds breaking_load" in err[0]
    assert err[1].startswith("umpcosim: error: cable at t = ") and "strain" in err[1], err


@pytest.mark.parametrize("interrupted", [False, True])
def test_a_run_stopped_midway_keeps_what_it_recorded(tmp_path, monkeypatch, interrupted):
    """run.json says "running" while the steps go; an error of the run after 1.5 s (a plain
    SimulationError, as an FMU's failure is, or the Interrupted of a Ctrl-C): results.csv keeps
    the rows to 1.5 s, run.json and summary.json say failed (interrupted), with the error and
    where it stopped, the case, the wall time until then; the plots are drawn."""
    import time as clock

    from umpcosim import interrupt, master, runner
    seen = []
    error = interrupt.stopped(1.5) if interrupted else SimulationError("platform: the FMU failed")

    class Bar:
        def update(self, n):
            seen.append(json.loads((tmp_path / "f" / "run.json").read_text())["status"])
            if len(seen) == 30:
                raise error

        def close(self):
            pass

    monkeypatch.setattr(master, "_progress", lambda total, enabled: Bar())
    wall = clock.perf_counter()
    with pytest.raises(SimulationError) as failed:
        runner.run_case(stop_time=3.0, out=tmp_path / "f", progress=False)
    wall = clock.perf_counter() - wall
    status, said = ("interrupted", "interrupted at t = 1.5 s") if interrupted else ("failed", "platform: the FMU failed")
    assert failed.value is error and str(error) == said and set(seen) == {"running"}
    assert _times(tmp_path / "f")[-1] == pytest.approx(1.5)
    record = json.loads((tmp_path / "f" / "run.json").read_text())
    assert (record["status"], record["error"], record["stopped_at"]) == (status, said, pytest.approx(1.5))
    summary = json.loads((tmp_path / "f" / "summary.json").read_text())
    assert (summary["status"], summary["case"], summary["error"]) == (status, "paper_n1000_u0514", said)
    assert summary["units"]["platform.x"] == "m" and summary["units"]["cable.top_tension"] == "N"   # as a whole run's
    assert 0 < summary["wall_time_s"] < wall
    assert (tmp_path / "f" / "trajectory.png").is_file() and (tmp_path / "f" / "cable_shape.png").is_file()


def test_a_folder_a_run_holds_names_the_run_to_another_command(tmp_path, monkeypatch):
    """While run_case writes into its folder, another command's lock on it is refused naming the
    holder: this process, a run."""
    from umpcosim import folders, runner
    out, seen = tmp_path / "o", []

    def inside(*args, **kwargs):
        with pytest.raises(SimulationError) as e:
            folders.lock(out, "modes", "--out")
        seen.append(str(e.value))
        return {}

    monkeypatch.setattr(runner, "_run", inside)
    runner.run_case(stop_time=0.5, out=out, plots=False, progress=False)
    assert seen == [f"--out {out} is in use by another umpcosim command (pid {os.getpid()}, run), which is "
                    "writing into it; wait for it to end, or choose another folder"]


@pytest.mark.parametrize("progress", [True, False, None])
def test_a_runs_progress_bar_is_the_one_asked_for(tmp_path, monkeypatch, progress):
    """run_case's progress (True: a bar even off a terminal, False: none, None: on a terminal only)
    reaches the master's bar as given, once, over every step."""
    from umpcosim import master, runner
    asked = []
    monkeypatch.setattr(master, "_progress", lambda total, enabled: asked.append((total, enabled)))
    runner.run_case(stop_time=0.5, out=tmp_path / "p", plots=False, progress=progress)
    assert asked == [(10, progress)]


def test_a_run_of_two_rows_is_drawn_and_names_its_catalogue_line(tmp_path):
    """The plots need two rows (t = 0 and the stop); summary.json's `line` holds the catalogue
    line's properties (docs/mooring.md)."""
    from umpcosim import runner
    summary = runner.run_case(stop_time=0.5, output_interval=0.5, sets=["cable.line_type=polyester"],
                              out=tmp_path / "p", progress=False)
    assert _times(tmp_path / "p") == [0.0, 0.5]
    assert (tmp_path / "p" / "trajectory.png").is_file() and (tmp_path / "p" / "cable_shape.png").is_file()
    assert (summary["line"]["line_type"], summary["line"]["nominal_diameter_m"]) == ("polyester", 0.008)


def test_export_moordyn_writes_the_layout_and_rotor_asked(tmp_path, capsys):
    """`umpcosim export-moordyn` in this process: --mooring bridle's two lines; --rotor turbine
    is a system of its own, whose lines are the paper's."""
    (tmp_path / "b").mkdir()
    (tmp_path / "t").mkdir()
    assert main(["export-moordyn", "--mooring", "bridle", "--out", str(tmp_path / "b" / "m.dat")]) == 0
    assert main(["export-moordyn", "--rotor", "turbine", "--out", str(tmp_path / "t" / "m.dat")]) == 0
    assert capsys.readouterr().out.splitlines() == [
        f"wrote {tmp_path / 'b' / 'm.dat'}", f"wrote {tmp_path / 'b' / 'current_profile.txt'}",
        f"wrote {tmp_path / 't' / 'm.dat'}", f"wrote {tmp_path / 't' / 'current_profile.txt'}"]

    def line_names(path):                       # the LineType column of the LINES table
        table = path.read_text().split("LINES")[1].split("\n---")[0].splitlines()[3:]
        return [line.split()[1] for line in table if line.strip()]

    assert line_names(tmp_path / "b" / "m.dat") == ["cable", "cable2"]
    assert line_names(tmp_path / "t" / "m.dat") == ["cable"]


def test_export_and_import_moordyn_in_this_process_say_what_they_did(tmp_path, capsys):
    """export-moordyn's file read back by import-moordyn: a layout folder, said on stdout, and its
    note (what the import could not take over) on stderr; --overwrite replaces a reference's files."""
    assert main(["export-moordyn", "--out", str(tmp_path / "m.dat")]) == 0
    capsys.readouterr()
    assert main(["import-moordyn", str(tmp_path / "m.dat"), "--out", str(tmp_path / "layout")]) == 0
    out, err = capsys.readouterr()
    assert str(tmp_path / "layout") in out and err.startswith("umpcosim: note: ") and len(err.splitlines()) == 1
    again = ["import-moordyn", str(tmp_path / "m.dat"), "--out", str(tmp_path / "layout")]
    assert main(again) == 2 and "exists (--overwrite replaces it)" in capsys.readouterr().err
    assert main([*again, "--overwrite"]) == 0
    assert main(["export-moordyn", "--out", str(tmp_path / "m.dat")]) == 2
    assert main(["export-moordyn", "--out", str(tmp_path / "m.dat"), "--overwrite"]) == 0
    assert main(["export-moordyn", "--set", "current_speed=0", "--set", "cable.segments=30",
                 "--out", str(tmp_path / "still" / "m.dat")]) == 0           # every --set, each one's effect
    from umpcosim import moordyn_file
    still = moordyn_file.read_file(tmp_path / "still" / "m.dat")
    assert still["sea"]["current_speed"] == 0.0 and still["lines"][0]["cable"]["segments"] == 30
    assert not (tmp_path / "still" / "current_profile.txt").exists()
    ref = ["reference", "--stop-time", "0.5", "--no-plots", "--out", str(tmp_path / "r")]
    assert main(ref) == 0 and main(ref) == 2 and main([*ref, "--overwrite"]) == 0
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == ["results.csv", "summary.json"]   # no plots


def test_a_clean_run_has_no_warnings(tmp_path, capsys):
    out = tmp_path / "ok"
    assert main(["run", "--stop-time", "2", "--no-plots", "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""
    assert json.loads((out / "summary.json").read_text())["warnings"] == []


def test_warning_kinds_leave_the_numbers_out_but_not_the_names():
    from umpcosim.fmu import warning_kind
    a = warning_kind("top tension 1013.91 N exceeds breaking_load = 1000 N at t = 1.9 s")
    b = warning_kind("top tension 3.18751e+05 N exceeds breaking_load = 19604 N at t = 10 s")
    assert a == b == "top tension # N exceeds breaking_load = # N at t = # s"
    assert warning_kind("input fairlead.x = nan at t = -0.5 s") == "input fairlead.x = # at t = # s"
    assert warning_kind("cable2: shape[3].x inf") == "cable2: shape[3].x #"


def test_a_step_too_long_for_the_platform_modes_is_warned_of_before_the_run(tmp_path, capsys):
    """--step 5 against the pitch mode's 4.44 s: one warning line before the run, with the
    shortest natural period of the platform modes that `umpcosim modes` reports for the same
    case; the run goes on (exit 0). A step below a tenth of it (0.25 s) is not warned of."""
    import re
    assert main(["modes", "--out", str(tmp_path / "modes")]) == 0
    modes = json.loads((tmp_path / "modes" / "modes.json").read_text())["platform_modes"]
    shortest = min(m["natural_period_s"] for m in modes if m["natural_period_s"])
    capsys.readouterr()
    assert main(["run", "--step", "5", "--stop-time", "5", "--no-plots", "--out", str(tmp_path / "long")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("umpcosim: warning: --step 5 s is more than a tenth of the shortest "
                                               "natural period of the platform's modes"), err
    quoted = float(re.search(r"modes, ([0-9.]+) s \(", err[0]).group(1))
    assert math.isclose(quoted, shortest, rel_tol=1e-3) and 5 > shortest / 10, (quoted, shortest)
    advised = float(re.search(r"use --step ([0-9.e+-]+) or less", err[0]).group(1))
    assert math.isclose(advised, shortest / 10, rel_tol=0.05)
    assert main(["run", "--step", "0.25", "--stop-time", "1", "--no-plots", "--out", str(tmp_path / "short")]) == 0
    assert 0.25 < shortest / 10 and capsys.readouterr().err == ""


@pytest.mark.slow                   # two builds, 9 s (the slow tier: docs/testing.md)
def test_build_names_each_file_it_writes_and_refuses_a_bad_folder_in_one_line(tmp_path, capsys, monkeypatch):
    """`umpcosim build --out DIR` prints "built PATH" for every file it writes, and each path is
    there; --cross-check DIR adds "wrote PATH" for each file of fmpy's layout. An empty or a file
    --out or --cross-check is refused in one line, exit 2, with nothing built."""
    from umpcosim import build as build_module
    out = tmp_path / "b"
    assert main(["build", "--out", str(out)]) == 0
    said = capsys.readouterr().out.splitlines()
    made = build_module.build(tmp_path / "again", quiet=True)
    assert said == [f"built {out / p.relative_to(tmp_path / 'again')}" for p in made.values()]
    assert all(Path(line.removeprefix("built ")).is_file() for line in said)
    assert main(["build", "--out", str(out), "--cross-check", str(tmp_path / "x")]) == 0
    wrote = [line for line in capsys.readouterr().out.splitlines() if line.startswith("wrote ")]
    folders = [Path(line.removeprefix("wrote ")) for line in wrote]          # a folder of results per FMU
    assert [f.name for f in folders] == list(build_module.SCRIPTS)
    assert all(f.is_relative_to(tmp_path / "x") and any(f.iterdir()) for f in folders)
    a_file = tmp_path / "f"
    a_file.write_text("")
    for argv, message in ((["--out", " "], "--out ' ': an empty folder name"),
                          (["--out", str(a_file)], f"--out {a_file}: is a file, not a folder"),
                          (["--out", str(tmp_path / "c"), "--cross-check", ""], "--cross-check '': an empty folder name"),
                          (["--out", str(tmp_path / "c"), "--cross-check", str(a_file)],
                           f"--cross-check {a_file}: is a file, not a folder")):
        assert main(["build", *argv]) == 2, argv
        assert capsys.readouterr().err.strip() == f"umpcosim: error: {message}", argv
    assert not (tmp_path / "c").exists()
    def refused(out, quiet=False, cases=True):
        raise build_module.BuildError(f"cannot build the FMUs into {out}: Read-only file system")

    monkeypatch.setattr(build_module, "build", refused)               # a BuildError: its line, exit 2
    assert main(["build", "--out", str(tmp_path / "ro")]) == 2
    assert capsys.readouterr().err.strip() == (f"umpcosim: error: cannot build the FMUs into {tmp_path / 'ro'}: "
                                               "Read-only file system")
    def denied(out, quiet=False, cases=True):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(build_module, "build", denied)                # any other OSError: the folder named
    assert main(["build", "--out", str(tmp_path / "ro")]) == 2
    assert capsys.readouterr().err.strip() == f"umpcosim: error: --out {tmp_path / 'ro'}: cannot build there (Permission denied)"
    monkeypatch.setenv("UMPCOSIM_CACHE_DIR", str(tmp_path / "cache0"))
    assert main(["build"]) == 2
    assert capsys.readouterr().err.strip() == (f"umpcosim: error: --out {build_module.cached_build_dir()}: cannot build "
                                               "there (Permission denied)")
    monkeypatch.undo()
    # --ssp-only names each source it writes again (here not written: the checkout is not touched)
    monkeypatch.setattr(build_module, "regenerate_sources", lambda: [tmp_path / "s1.ssd", tmp_path / "s2.ssv"])
    assert main(["build", "--ssp-only"]) == 0
    assert capsys.readouterr().out.splitlines() == [f"wrote {tmp_path / 's1.ssd'}", f"wrote {tmp_path / 's2.ssv'}"]
    monkeypatch.setenv("UMPCOSIM_CACHE_DIR", str(tmp_path / "cache"))
    assert main(["build"]) == 0                       # no --out: the user's FMU cache
    said = capsys.readouterr().out.splitlines()
    assert said and all(Path(line.removeprefix("built ")).is_relative_to(tmp_path / "cache") for line in said)


@pytest.mark.slow                   # three reference runs, 9 s (the slow tier: docs/testing.md)
def test_the_reference_commands_tolerances_give_the_converged_answer(tmp_path):
    """`umpcosim reference` at its default tolerances ends within 1 µm and 1e-6 rad of Radau at
    rtol 1e-10, atol 1e-11 after 10 s (they differ by 3e-11 m at 30 s, docs/VALIDATION.md §3), and
    where the co-simulation does, within 1 mm and 0.01° (its coupling error over 600 s: 0.02 cm)."""
    from umpcosim import runner
    assert main(["reference", "--stop-time", "10", "--no-plots", "--out", str(tmp_path / "ref")]) == 0
    ref = json.loads((tmp_path / "ref" / "summary.json").read_text())["final"]
    tight = runner.run_reference("paper_n1000_u0514", stop_time=10, plots=False, out=tmp_path / "tight", rtol=1e-10,
                                 atol=1e-11, progress=False)["final"]
    assert main(["run", "--stop-time", "10", "--no-plots", "--out", str(tmp_path / "r")]) == 0
    run = json.loads((tmp_path / "r" / "summary.json").read_text())["final"]
    for name in ("platform.x", "platform.y", "platform.z", "platform.roll", "platform.pitch", "platform.yaw"):
        assert abs(ref[name] - tight[name]) < 1e-6, (name, ref[name], tight[name])      # m or rad
        bar = 1e-3 if name in ("platform.x", "platform.y", "platform.z") else math.radians(0.01)
        assert abs(run[name] - ref[name]) < bar, (name, run[name], ref[name])


SWEEP_ARGV = ["sweep", "--grid", "a=1,2", "--out", "s"]


@pytest.mark.parametrize("module, function, argv, options", [
    ("runner", "run_case", ["run"], {"plots": "no_plots", "overwrite": "overwrite", "start": "start",
                                     "space_check": "no_space_check", "algorithm": "algorithm", "case": "case",
                                     "settle": "settle"}),
    ("runner", "run_reference", ["reference"], {"plots": "no_plots", "overwrite": "overwrite", "start": "start",
                                                "rotor": "rotor", "space_check": "no_space_check", "mooring": "mooring",
                                                "rtol": "rtol"}),
    ("runner", "run_modes", ["modes"], {"overwrite": "overwrite", "mooring": "mooring"}),
    ("runner", "resume", ["run", "--resume", "x"], {"plots": "no_plots"}),
    ("sweep", "run_sweep", SWEEP_ARGV, {"algorithm": "algorithm", "case_plots": "no_case_plots", "start": "start",
                                        "rotor": "rotor", "mooring": "mooring", "case": "case", "resume": "rerun"}),
    ("sweep", "make_specs", SWEEP_ARGV, {"algorithm": "algorithm", "case_plots": "no_case_plots", "start": "start",
                                         "rotor": "rotor", "mooring": "mooring", "case": "case"}),
])
def test_the_python_functions_defaults_are_the_commands(module, function, argv, options):
    """runner's and sweep's functions (the Python API) default as their commands do: the False of
    a --no-X flag (or of sweep's --rerun) is the function's X=True (resume=True). (make_specs'
    resume=False is a spec's, not the command's: tests/test_sweep_parts.py checks it.)"""
    import importlib
    import inspect
    defaults = vars(parser().parse_args(argv))
    signature = inspect.signature(getattr(importlib.import_module(f"umpcosim.{module}"), function)).parameters
    for name, option in options.items():
        want = not defaults[option] if option.startswith("no_") or option == "rerun" else defaults[option]
        assert signature[name].default == want, (function, name, signature[name].default, want)


def test_the_reference_function_by_its_defaults_runs_as_the_command_does(tmp_path, monkeypatch):
    """runner.run_reference given a case, a stop time and a layout only: into
    runs/CASE-LAYOUT_reference under the current folder, locked as a reference's; Radau at rtol
    1e-8 and atol 1e-9 into its results.csv, with the design window (the paper rotor's ripple at
    f_p U/U0); the plots drawn and the system's units; then refused there without overwrite."""
    from umpcosim import folders, reference, runner
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "runs" / "paper_n1000_u0514-bridle_reference"
    real, calls = reference.integrate, []

    def integrate(coupled, grid, **given):
        calls.append(dict(given, lock=(out / folders.LOCK_FILE).read_text()))
        return real(coupled, grid, **given)

    monkeypatch.setattr(reference, "integrate", integrate)
    summary = runner.run_reference("paper_n1000_u0514", stop_time=1.0, progress=False, mooring="bridle")
    [given] = calls
    assert (given["rtol"], given["atol"], given["progress"], given["lock"]) == (1e-8, 1e-9, False,
                                                                               f"pid {os.getpid()}, reference\n")
    assert Path(given["results_csv"]).resolve() == out / "results.csv" and given["monitor"] is not None
    assert summary["algorithm"] == "reference (Radau, rtol 1e-08)"
    assert (summary["units"]["platform.x"], summary["units"]["cable2.top_tension"]) == ("m", "N")
    assert (out / "trajectory.png").is_file() and (out / "cable_shape.png").is_file()
    rotor = runner.parameter_values(*runner.plan("paper_n1000_u0514")[:2])["rotor"]
    assert summary["design"]["ripple_frequency_Hz"] == pytest.approx(
        rotor["ripple_frequency"] * rotor["current_speed"] / rotor["reference_speed"], rel=1e-12)
    with pytest.raises(SimulationError) as refused:
        runner.run_reference("paper_n1000_u0514", stop_time=1.0, progress=False, mooring="bridle")
    assert "--overwrite" in str(refused.value) and len(calls) == 1
    runner.run_reference("paper_n1000_u0514", stop_time=0.5, progress=False, mooring="bridle", overwrite=True)
    assert len(calls) == 2 and _times(out)[-1] == pytest.approx(0.5)                        # written again


def test_the_reference_from_the_equilibrium_starts_its_window_after_the_ripples_ramp(tmp_path):
    """--start equilibrium grows the ripple in over rotor.ripple_ramp (60 s): the reference's
    design window starts after it, capped at half the run (from the paper's start: 600 s after t0,
    capped the same way)."""
    from umpcosim import runner
    design = runner.run_reference("paper_n1000_u0514", stop_time=2.0, start="equilibrium", plots=False,
                                  out=tmp_path / "e", progress=False)["design"]
    assert design["window_s"] == [1.0, 2.0]
    assert design["window_rule"] == "the ripple's ramp, min(rotor.ripple_ramp = 60 s, 0.5 x run) = 1 s after t0"


def test_the_reference_function_checks_the_disk_and_announces_a_large_run(tmp_path, monkeypatch, capsys):
    """By default the space check refuses a reference the disk cannot hold, before anything is
    written; a large one (its estimate) is announced to notify when there is one, in the
    estimate's words for its folder, and runs without one all the same; the command says it on
    stderr."""
    import shutil
    from collections import namedtuple

    from umpcosim import reference, runner
    from umpcosim.estimate import Estimate
    usage = namedtuple("usage", "total used free")
    disk_usage = shutil.disk_usage
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**6, 10**6 - 5000, 5000))   # 5 kB free
    with pytest.raises(SimulationError) as refused:
        runner.run_reference("paper_n1000_u0514", stop_time=1.0, progress=False, out=tmp_path / "small")
    assert "more than the 5 kB free there" in str(refused.value) and not (tmp_path / "small").exists()
    monkeypatch.setattr(shutil, "disk_usage", disk_usage)
    big = Estimate(rows=10, columns=3, bytes=2e9, seconds=1.0)
    monkeypatch.setattr(reference, "reference_estimate", lambda coupled, grid: big)
    said = []
    runner.run_reference("paper_n1000_u0514", stop_time=0.5, progress=False, plots=False, out=tmp_path / "n",
                         space_check=False, notify=said.append)
    assert said == [f"this run writes about 2 GB to {tmp_path / 'n' / 'results.csv'} (10 rows of 3 values) and "
                    "takes about 1 s (--output-interval writes fewer rows)"]
    summary = runner.run_reference("paper_n1000_u0514", stop_time=0.5, progress=False, plots=False,
                                   out=tmp_path / "quiet", space_check=False)
    assert summary["status"] == "ok"
    capsys.readouterr()
    assert main(["reference", "--stop-time", "0.5", "--no-plots", "--no-space-check", "--out", str(tmp_path / "c")]) == 0
    assert capsys.readouterr().err == (f"umpcosim: this run writes about 2 GB to {tmp_path / 'c' / 'results.csv'} "
                                       "(10 rows of 3 values) and takes about 1 s (--output-interval writes fewer rows)\n")


def test_the_reference_function_refuses_a_tolerance_outside_0_1_and_runs_the_layout_asked(tmp_path):
    """runner.run_reference (the Python API; the command line's --rtol is checked as it is read)
    refuses rtol 0, 1, NaN or a text in one line; with a mooring it integrates that layout's lines."""
    from umpcosim import runner
    from umpcosim.errors import SimulationError
    for bad in (0.0, 1.0, float("nan"), float("inf"), "1e-8", -1e-8):
        with pytest.raises(SimulationError) as e:
            runner.run_reference("paper_n1000_u0514", stop_time=1, rtol=bad, out=tmp_path / "x")
        assert str(e.value) == f"--rtol {bad!r} must be a number between 0 and 1 (exclusive)"
    assert not (tmp_path / "x").exists()
    summary = runner.run_reference("paper_n1000_u0514", stop_time=1, rtol=0.999, plots=False, out=tmp_path / "b",
                                   mooring="bridle", progress=False)
    assert list(summary["design_lines"]) == ["cable", "cable2"] == list(summary["lines"])
    header = (tmp_path / "b" / "results.csv").read_text().splitlines()[0].split(",")
    assert "cable2.top_tension" in header
