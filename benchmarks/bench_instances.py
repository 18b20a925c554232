"""Memory per FMU instance: does an instance leave anything behind when it is freed?

    python benchmarks/bench_instances.py [--cycles 1000] [--warmup 100] [--steps 3] [--fmu-dir DIR]
                                         [--only Rotor Cable ...] [--no-minimal] [--top 5] [--json]

For each FMU (Platform, Cable, Rotor, Turbine: umpcosim.runner.ensure_built(), or those in
--fmu-dir) and for a minimal pythonfmu FMU holding none of our code (built here by
`pythonfmu build` from a slave with one Real output), each in a fresh Python process: fmpy
reads the model description, extracts the FMU and loads its binary once (FMU2Slave); then
--warmup cycles of instantiate, setupExperiment, enterInitializationMode,
exitInitializationMode, --steps doSteps, terminate, freeInstance, with the FMU's default
parameters and inputs; then the measurement:

  * resident memory: VmRSS (/proc/self/status) before and after --cycles more cycles (after a
    gc.collect()), and the least-squares slope of 20 samples in between (VmRSS moves in pages
    and with the allocator's reuse of freed memory: the slope is the steadier number), without
    tracemalloc (it costs memory per traced block itself);
  * Python objects: tracemalloc started, a snapshot, --cycles more cycles, another snapshot;
    what was allocated in between and is still alive, in all and by traceback (--top of them,
    each with its innermost frames; an allocation made by pythonfmu's C++ code has the frame
    of the fmpy call that entered it). Before each snapshot gc.collect() and CPython's
    sys._clear_type_cache(): pythonfmu looks up every method it calls by a name it makes
    afresh from a C string, and CPython's method cache (4096 entries, found by the address of
    the name) keeps each such name until its entry is reused: in the first thousands of
    cycles up to 80 B a cycle, about 0.3 MB at most, that is CPython's cache filling once,
    not the instances' (it is in the VmRSS numbers).

Printed per FMU: MB of VmRSS per 1000 cycles and bytes of Python objects per cycle after the
warm-up. tests/test_instances.py (slow tier) runs this with fewer cycles and checks each
FMU's growth (docs/hosts.md, "What the host needs"). Linux only (/proc).
"""
from __future__ import annotations

import argparse
import gc
import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

from procstatus import status_kb      # benchmarks/procstatus.py, beside this script

ROOT = Path(__file__).resolve().parent.parent
MODELS = ("Platform", "Cable", "Rotor", "Turbine")

MINIMAL = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Minimal(Fmi2Slave):
    """One Real output, the time at the end of the last step."""
    author = "umpcosim benchmark"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.register_variable(Real("time", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.time = current_time + step_size
        return True
'''


def build_minimal(dest: Path) -> Path:
    """Minimal.fmu in dest, built by pythonfmu's own builder from MINIMAL (none of our code)."""
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "minimal.py"
        script.write_text(textwrap.dedent(MINIMAL))
        subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(dest)],
                       check=True, capture_output=True, text=True, cwd=tmp)
    return dest / "Minimal.fmu"


def measure(fmu: Path, cycles: int, warmup: int, steps: int, top: int = 5) -> dict:
    """The growth over `cycles` instantiate/free cycles of `fmu` after `warmup` of them, in this
    process (module docstring)."""
    import tracemalloc

    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="instance")
    h = 0.05

    def cycle():
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for k in range(steps):
            slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        slave.terminate()
        slave.freeInstance()

    for _ in range(warmup):
        cycle()
    gc.collect()
    rss = [(0, status_kb("VmRSS"))]
    every = max(1, cycles // 20)
    for k in range(1, cycles + 1):
        cycle()
        if k % every == 0 or k == cycles:
            if k == cycles:
                gc.collect()
            rss.append((k, status_kb("VmRSS")))
    slope = np.polyfit([k for k, _ in rss], [kb for _, kb in rss], 1)[0]   # kB per cycle

    clear_type_cache = getattr(sys, "_clear_type_cache", lambda: None)
    tracemalloc.start(8)
    clear_type_cache()
    gc.collect()
    before = tracemalloc.take_snapshot()
    for _ in range(cycles):
        cycle()
    clear_type_cache()
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    ignore = [tracemalloc.Filter(False, tracemalloc.__file__)]
    diff = after.filter_traces(ignore).compare_to(before.filter_traces(ignore), "traceback")
    grown = [d for d in diff if d.size_diff > 0]
    net = sum(d.size_diff for d in diff)
    return {"fmu": fmu.stem, "cycles": cycles, "warmup": warmup, "steps": steps,
            "rss_kb": rss[-1][1] - rss[0][1], "rss_mb_per_1000": (rss[-1][1] - rss[0][1]) / 1024.0 * 1000.0 / cycles,
            "rss_fit_mb_per_1000": slope / 1024.0 * 1000.0,
            "python_bytes": net, "python_bytes_per_cycle": net / cycles,
            "top": [{"bytes": d.size_diff, "count": d.count_diff,
                     "frames": [f"{Path(f.filename).name}:{f.lineno}" for f in d.traceback[-4:]]}
                    for d in grown[:top]]}


def run_one(fmu: Path, cycles: int, warmup: int, steps: int, top: int) -> dict:
    """measure() in a fresh Python process (nothing else loaded or allocated in it)."""
    res = subprocess.run([sys.executable, __file__, "--one", str(fmu), "--cycles", str(cycles),
                          "--warmup", str(warmup), "--steps", str(steps), "--top", str(top)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"{fmu.name}: the measurement failed (exit status {res.returncode}):\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cycles", type=int, default=1000, help="measured cycles (default 1000; twice: RSS, then tracemalloc)")
    ap.add_argument("--warmup", type=int, default=100, help="cycles before the measurement (default 100)")
    ap.add_argument("--steps", type=int, default=3, help="doSteps of 0.05 s per cycle (default 3)")
    ap.add_argument("--fmu-dir", type=Path, default=None, help="the FMUs to measure (default: umpcosim's build cache)")
    ap.add_argument("--only", nargs="+", choices=MODELS, default=list(MODELS), help="these of our FMUs")
    ap.add_argument("--no-minimal", action="store_true", help="leave out the minimal pythonfmu FMU")
    ap.add_argument("--top", type=int, default=5, help="tracebacks that grew most, per FMU (default 5)")
    ap.add_argument("--json", action="store_true", help="print one JSON list of the results instead")
    ap.add_argument("--one", type=Path, default=None, help=argparse.SUPPRESS)   # the child: measure this FMU
    args = ap.parse_args(argv)
    if args.one is not None:
        print(json.dumps(measure(args.one, args.cycles, args.warmup, args.steps, args.top)))
        return

    if args.fmu_dir is None:
        sys.path.insert(0, str(ROOT))
        from umpcosim.runner import ensure_built
        args.fmu_dir = ensure_built()
    fmus = [args.fmu_dir / f"{m}.fmu" for m in args.only]
    results = []
    with tempfile.TemporaryDirectory(prefix="umpcosim_bench_instances_") as tmp:
        if not args.no_minimal:
            fmus.append(build_minimal(Path(tmp)))
        if not args.json:
            print(f"{args.cycles} instantiate/free cycles (each with {args.steps} steps) after {args.warmup}, "
                  "a fresh process per FMU")
        for fmu in fmus:
            r = run_one(fmu, args.cycles, args.warmup, args.steps, args.top)
            results.append(r)
            if args.json:
                continue
            print(f"  {r['fmu']:9s} VmRSS {r['rss_mb_per_1000']:+6.2f} MB per 1000 cycles (fitted: "
                  f"{r['rss_fit_mb_per_1000']:+6.2f})   Python objects {r['python_bytes_per_cycle']:+8.1f} B per cycle "
                  f"= {r['python_bytes_per_cycle'] * 1000 / 2 ** 20:+6.2f} MB per 1000", flush=True)
            for t in r["top"]:
                print(f"      {t['bytes'] / args.cycles:+8.1f} B ({t['count']:+d} blocks) per cycle at "
                      f"{' < '.join(reversed(t['frames']))}")
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()
