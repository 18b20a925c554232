"""Memory per FMU instance: instantiate/free cycles in one process leave (almost) nothing behind.

benchmarks/bench_instances.py measures each FMU in a fresh process: fmpy loads its binary
once, 100 cycles of instantiate, setupExperiment, enter/exitInitializationMode, 3 doSteps,
terminate and freeInstance warm it up, then it counts what more cycles leave: the resident
memory (VmRSS) over 300 of them, and the Python objects still allocated (tracemalloc) that 300
more allocated. The budget is 0.5 MB (2**20 B) per 1000 cycles, 524 B a cycle.

The Python objects are counted to the byte, so they are what is checked against the budget.
What is left after the bootstrap's care (fmu_src/umpcosim_boot.py, _Found) is pythonfmu's:
200 B a cycle that its binary never frees (the resources folder's path it puts on sys.path,
75 B with fmpy's folders, the list it makes of the found class's __mro__, 72 B, and a bytes
copy of one repr, 53 B); measured 200-202 B a cycle for each FMU. (The benchmark empties
CPython's method cache before each snapshot: its 4096 entries keep, until they are reused, the
method names pythonfmu makes afresh for every call, up to about 0.3 MB once.) The budget leaves room for a longer resources path, not for
an instance kept alive (a slave with its arrays and tables: kilobytes a cycle), nor for
pythonfmu's findClass reading a real class's __mro__ and name, as it did before _Found: 583 B.

VmRSS moves in pages and as the allocator reuses memory freed during the warm-up: 1000 cycles
of the same FMU measured 0.0 to 0.9 MB in different runs after 100 of warm-up. So it is
checked only against what no leak of Python objects explains: the budget for 300 cycles plus
1 MiB, which fails for memory that tracemalloc does not see (C or C++ allocations) of about
4 KB a cycle.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.skipif(not Path("/proc/self/status").exists(),
                                                   reason="reads the resident memory from /proc")]
ROOT = Path(__file__).resolve().parent.parent
MODELS = ("Platform", "Cable", "Rotor", "Turbine")
CYCLES, WARMUP = 300, 100
BUDGET = 0.5 * 2 ** 20 / 1000          # bytes per cycle: 0.5 MB per 1000 cycles


@pytest.fixture(scope="module")
def measured(built):
    folder = Path(built["Rotor"]).parent
    res = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_instances.py"), "--fmu-dir", str(folder),
                          "--cycles", str(CYCLES), "--warmup", str(WARMUP), "--no-minimal", "--json"],
                         capture_output=True, text=True, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    return {r["fmu"]: r for r in json.loads(res.stdout.strip().splitlines()[-1])}


@pytest.mark.parametrize("model", MODELS)
def test_an_instance_leaves_at_most_half_a_megabyte_per_thousand(measured, model):
    r = measured[model]
    assert r["cycles"] == CYCLES and r["warmup"] == WARMUP
    per_cycle = r["python_bytes_per_cycle"]
    assert per_cycle <= BUDGET, (f"{model}: {per_cycle:.0f} B of Python objects per instantiate/free cycle "
                                 f"({per_cycle * 1000 / 2 ** 20:.2f} MB per 1000), most at {r['top'][:3]}")
    assert r["rss_kb"] * 1024 <= BUDGET * CYCLES + 2 ** 20, (
        f"{model}: VmRSS grew by {r['rss_kb']} kB over {CYCLES} cycles")
