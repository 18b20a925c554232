"""The validation scripts run (on a short horizon) and write what docs/VALIDATION.md shows."""
import importlib.util
import math
from pathlib import Path

import pytest


ROOT = Path(__file__).resolve().parent.parent


def _load(name, folder="validation"):
    spec = importlib.util.spec_from_file_location(name, ROOT / folder / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_paper_figures_script_on_a_short_horizon(tmp_path):
    runs = _load("paper_figures").main(["--stop-time", "2", "--out", str(tmp_path)])
    assert len(runs) == 6
    for f in ("figure6_trajectories_N.png", "figure7_cable_N.png", "figure8_trajectories_U.png",
              "figure9_cable_U.png"):
        assert (tmp_path / f).stat().st_size > 10_000
    table = (tmp_path / "paper_table.md").read_text().splitlines()
    assert len(table) == 2 + 6 and table[2].startswith("| paper_n1000_u0514 | ")


def test_coupling_error_script_runs_a_layout(tmp_path):
    """--mooring: the layout's SSD in the co-simulation and every line in the reference (the bridle's
    two: a reference of the line `cable` alone would be 8.9 cm off in X and 36 cm in Y within 2 s, not
    the coupling error's tenths of a millimetre)."""
    rows = _load("coupling_error").main(["--mooring", "bridle", "--stop-time", "2", "--steps", "0.1,0.05",
                                         "--out", str(tmp_path)])
    assert [(alg, h) for alg, h, _ in rows] == [("gauss-seidel", 0.1), ("gauss-seidel", 0.05), ("jacobi", 0.1),
                                                ("jacobi", 0.05)]
    for alg, h, errors in rows:
        assert 0 < errors["platform.x"] < 1e-3 and errors["platform.yaw"] < math.radians(0.02), (alg, h, errors)
    assert rows[1][2]["platform.x"] < rows[0][2]["platform.x"]        # smaller with the smaller step
    table = (tmp_path / "coupling_error.md").read_text().splitlines()
    assert "mooring bridle" in table[0] and len(table) == 4 + 4
    assert table[2].split("|")[6:9] == [" roll (deg) ", " pitch (deg) ", " yaw (deg) "]


@pytest.mark.slow
@pytest.mark.parametrize("script, args, words", [
    ("bench_memory.py", ["--stop-time", "30", "--report-every", "0.002"], "VmRSS after the run"),
    ("bench_slaves.py", ["--stop-time", "5", "--repeat", "1"], "total"),
    ("bench_floor.py", ["--stop-time", "5", "--repeat", "1"], "ratio"),
    ("bench_run.py", ["--stop-time", "5"], "in rotor"),
    ("bench_instances.py", ["--cycles", "20", "--warmup", "5", "--only", "Rotor"], "MB per 1000 cycles"),
])
def test_the_benchmarks_still_run(script, args, words, tmp_path):
    """The benchmarks are run by hand, not timed here; on a short horizon they must still run
    against the current master and slaves (they subclass and replay them)."""
    import subprocess
    import sys
    import os
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert words in done.stdout


def test_every_mutation_still_applies():
    """benchmarks/mutation.py's bugs are exact text replacements: each text must still be in its
    file exactly once, or the mutation run skips it and its score says less than it seems."""
    mutation = _load("mutation", "benchmarks")
    for rel, old, new, what in mutation.MUTATIONS:
        assert (ROOT / rel).read_text().count(old) == 1, f"{rel}: {what}"
        assert old != new


def test_the_mutation_run_takes_every_test_file_once_the_cheapest_tiers_first():
    import conftest
    mutation = _load("mutation", "benchmarks")
    order = mutation.tier_order(ROOT, ["tests/test_system.py"])
    assert sorted(order) == sorted(f"tests/{f.name}" for f in (ROOT / "tests").glob("test_*.py"))
    assert order[0] == "tests/test_system.py"
    tier = {f: t for t, files in conftest.TIERS.items() for f in files}
    ranks = [("unit", "fmu", "system").index(tier[f[len("tests/"):]]) for f in order[1:]
             if tier.get(f[len("tests/"):]) in ("unit", "fmu", "system")]
    assert ranks == sorted(ranks) and ranks[0] == 0


@pytest.mark.slow                   # two long runs, 25 s (the slow tier: docs/testing.md)
def test_pitch_coupling_script_shows_the_mass_matrix_terms_drive_the_pitch(tmp_path):
    """docs/VALIDATION.md §4: without the m*S(r_g) blocks of M_RB the forced pitch at the ripple
    falls by two orders of magnitude; the surge-pitch estimate is within 25 % of the model's."""
    script = _load("pitch_coupling")
    rows = script.main(["--stop-time", "120", "--out", str(tmp_path)])
    (_, model, _), (_, without, _) = rows
    assert 0.1 < model < 0.4                      # deg; 0.22 over 400 s
    assert without < 0.03 * model
    estimate = script.two_dof_estimate(_params())
    assert abs(math.degrees(estimate) - model) < 0.25 * model
    assert (tmp_path / "pitch_coupling.md").read_text().count("\n| ") == 3


def _params():
    from umpcosim import ssp
    from umpcosim.runner import DEFAULT_CASE, SSP_DIR, overrides, parameter_values
    system = ssp.read_ssd(SSP_DIR)
    return parameter_values(system, overrides(system, DEFAULT_CASE, []))


def test_paper_figures_gives_ranges_over_perturbed_starts(tmp_path):
    """--perturb K: K more runs a case with the initial yaw moved; a cell is one value where the runs
    agree to its digits and "lo – hi" where they do not, lo and hi being the runs' extremes."""
    import json
    runs = _load("paper_figures").main(["--stop-time", "2", "--set-name", "literal", "--perturb", "2",
                                        "--perturb-yaw", "0.05", "--out", str(tmp_path)])
    assert len(runs) == 5
    final_x = []
    for sub in ("literal_n1000_u0514", "literal_n1000_u0514_yaw+5.0e-02", "literal_n1000_u0514_yaw-5.0e-02"):
        s = json.loads((tmp_path / sub / "summary.json").read_text())
        assert s["stop_time"] == 2.0
        final_x.append(s["final"]["platform.x"])
    row = next(line for line in (tmp_path / "paper_table.md").read_text().splitlines()
               if line.startswith("| literal_n1000_u0514 "))
    cell = row.split(" | ")[1]
    lo, hi = min(final_x), max(final_x)
    assert cell == (f"{lo:.2f}" if f"{lo:.2f}" == f"{hi:.2f}" else f"{lo:.2f} – {hi:.2f}")
    roll_cell = row.split(" | ")[3]
    assert " – " in roll_cell             # a yaw moved by 0.05 rad changes the mean roll in the third decimal


def test_the_survivors_script_runs_only_in_mutmuts_folder(tmp_path):
    """benchmarks/mutmut_survivors.py (docs/testing.md) refuses a folder that is not mutmut's
    mutants/, in one line."""
    import subprocess
    import sys
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "mutmut_survivors.py"), "--module", "cli",
                           "tests/test_cli.py"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.strip().endswith("error: run it in mutmut's mutants/ folder")
