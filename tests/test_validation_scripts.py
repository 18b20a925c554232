"""The validation scripts run (on a short horizon) and write what docs/VALIDATION.md shows."""
import importlib.util
from pathlib import Path

import pytest


ROOT = Path(__file__).resolve().parent.parent


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "validation" / f"{name}.py")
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
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert words in done.stdout


def test_every_mutation_still_applies():
    """benchmarks/mutation.py's bugs are exact text replacements: each text must still be in its
    file exactly once, or the mutation run skips it and its score says less than it seems."""
    spec = importlib.util.spec_from_file_location("mutation", ROOT / "benchmarks" / "mutation.py")
    mutation = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mutation)
    for rel, old, new, what in mutation.MUTATIONS:
        assert (ROOT / rel).read_text().count(old) == 1, f"{rel}: {what}"
        assert old != new
