"""Do processes that load our FMUs end cleanly? Start many and count their exit statuses.

    python benchmarks/stress_exit.py [--processes 1000] [--workers 2] [--stop-time 1] [--build DIR]

Each process is one of five kinds, in turn: fmpy's simulate_fmu of the Platform, of the Cable,
of the Rotor; the coupled system through plain fmpy (FMU2Slave, Jacobi over the SSD's
connections); libcosim running build/UMPSystem.ssp; the C host (tests/hosts/fmi2host.c) running
the coupled system in an empty environment. None of them uses umpcosim's own exit handling
(umpcosim.fmu.exit_process): they end as such a host ends, by returning from main. A process
that aborts at exit ("corrupted double-linked list", SIGABRT, status 134 or -6) or fails in any
other way is counted and its last words printed. Prints one line per kind and a total; the
exit status is 0 when every process ended with status 0.
"""
from __future__ import annotations

import argparse
import collections
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

FMPY_ONE = textwrap.dedent("""
    import sys
    from fmpy import simulate_fmu
    simulate_fmu(sys.argv[1], stop_time=float(sys.argv[2]), step_size=0.05)
""")

FMPY_COUPLED = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[3])
    from test_hosts import Unit, run_fmpy
    from umpcosim import ssp
    from pathlib import Path
    import tempfile
    build, stop = Path(sys.argv[1]), float(sys.argv[2])
    system = ssp.read_ssd(Path(sys.argv[4]) / "ssp" / "SystemStructure.ssd")
    tmp = Path(tempfile.mkdtemp())
    units = [Unit(n, build / "fmu" / Path(c.source).name, tmp / n, c.parameters) for n, c in system.components.items()]
    run_fmpy(units, [(c.start, c.end) for c in system.connections], stop, 0.05)
""")

LIBCOSIM = textwrap.dedent("""
    import sys
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(sys.argv[1])
    for _ in range(int(round(float(sys.argv[2]) / 0.05))):
        assert execution.step(1)
""")


def c_host_plan(build: Path, stop: float, folder: Path) -> Path:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_hosts import Unit, write_plan
    from umpcosim import ssp
    system = ssp.read_ssd(ROOT / "ssp" / "SystemStructure.ssd")
    units = [Unit(n, build / "fmu" / Path(c.source).name, folder / n, c.parameters) for n, c in system.components.items()]
    write_plan(folder / "plan.txt", units, [(c.start, c.end) for c in system.connections], stop, 0.05)
    return folder / "plan.txt"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--stop-time", type=float, default=1.0)
    ap.add_argument("--build", type=Path, default=None, help="a build folder (default: build one in a temporary folder)")
    args = ap.parse_args()

    work = Path(tempfile.mkdtemp(prefix="stress_exit_"))
    build = args.build
    if build is None:
        from umpcosim.build import build as build_all
        build = work / "build"
        build_all(build, quiet=True, cases=False)
    kinds = {}
    for model in ("Platform", "Cable", "Rotor"):
        kinds[f"fmpy {model}"] = [sys.executable, "-c", FMPY_ONE, str(build / "fmu" / f"{model}.fmu"), str(args.stop_time)]
    kinds["fmpy coupled"] = [sys.executable, "-c", FMPY_COUPLED, str(build), str(args.stop_time), str(ROOT / "tests"),
                             str(ROOT)]
    try:
        import libcosimpy  # noqa: F401
        kinds["libcosim"] = [sys.executable, "-c", LIBCOSIM, str(build / "UMPSystem.ssp"), str(args.stop_time)]
    except ImportError:
        print("libcosimpy does not import: no libcosim processes")
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc:
        import fmpy
        exe = work / "fmi2host"
        subprocess.run([cc, "-O2", "-o", str(exe), str(ROOT / "tests" / "hosts" / "fmi2host.c"),
                        f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-ldl"], check=True)
        plan = c_host_plan(build, args.stop_time, work / "c_host")
        kinds["C host coupled"] = [str(exe), str(plan), str(work / "c_host" / "out.csv")]
    else:
        print("no C compiler: no C host processes")

    names = list(kinds)
    env = dict(os.environ, PYTHONPATH=str(ROOT))

    def one(i: int):
        kind = names[i % len(names)]
        cmd = kinds[kind]
        run_env = {} if kind.startswith("C host") else env
        out = work / f"c_host_{i}.csv" if kind.startswith("C host") else None
        if out is not None:
            cmd = cmd[:-1] + [str(out)]
        r = subprocess.run(cmd, env=run_env, capture_output=True, text=True, timeout=600)
        if out is not None:
            out.unlink(missing_ok=True)
        return kind, r.returncode, r.stderr[-400:]

    counts = collections.defaultdict(collections.Counter)
    with ThreadPoolExecutor(args.workers) as pool:
        for kind, code, err in pool.map(one, range(args.processes)):
            counts[kind][code] += 1
            if code != 0:
                print(f"{kind}: exit status {code}: {err.strip().splitlines()[-1] if err.strip() else ''}", flush=True)
    bad = 0
    for kind in names:
        c = counts[kind]
        failed = sum(n for code, n in c.items() if code != 0)
        bad += failed
        print(f"{kind:16s} {sum(c.values()):5d} processes, {failed} not ending with status 0 {dict(c)}")
    print(f"total {args.processes} processes, {bad} not ending with status 0")
    shutil.rmtree(work, ignore_errors=True)
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
