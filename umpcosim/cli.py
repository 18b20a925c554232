"""`umpcosim` command line."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .master import ALGORITHMS, SimulationError
from .ssp import SSPError


def _fmt_summary(s: dict) -> str:
    f, m, a = s["final"], s["mean_last_100s"], s["amplitude_last_100s"]
    deg = 180 / math.pi
    return "\n".join([
        f"case {s['case']}: {s['stop_time']:g} s at {s['step_size']:g} s ({s['algorithm']}) in {s['wall_time_s']:.2f} s wall",
        f"  final X = {f['platform.x']:.3f} m, Y = {f['platform.y']:.3f} m, Z = {f['platform.z'] * 1e3:.2f} mm",
        f"  {'last 100 s' if s['stop_time'] > 100.0 else 'whole run'}: roll mean {m['platform.roll'] * deg:.3f} deg, "
        f"amplitude {a['platform.roll'] * deg:.3f} deg; "
        f"yaw mean {m['platform.yaw'] * deg:.3f} deg; pitch mean {m['platform.pitch'] * deg:.3f} deg",
        f"  top tension mean {m['cable.top_tension']:.1f} N, amplitude {a['cable.top_tension']:.1f} N",
        f"  written to {s['out']}/ ({', '.join(sorted(p.name for p in Path(s['out']).iterdir() if p.is_file()))})",
    ])


def _sweep(args) -> int:
    """umpcosim sweep. Exit status: 0 every case ok; 1 some cases failed (the case itself: a
    bad value, a diverging cable); 2 a usage error; 3 the sweep could not go on or finish (no or
    a lost scheduler, a case folder, sweep.csv or a plot that could not be written); 130 Ctrl-C.
    Re-running the same command resumes."""
    from .sweep import UNFINISHED, SweepInterrupted, SweepStopped, parse_grid, run_sweep
    if args.workers is not None and args.workers < 0:
        raise SimulationError("--workers must be 0 (serial, in this process) or more")
    code, stop = 0, None
    try:
        rows = run_sweep(parse_grid(args.grid), out=args.out, case=args.case, sets=args.set, stop_time=args.stop_time,
                         step=args.step, algorithm=args.algorithm, output_interval=args.output_interval,
                         workers=args.workers, scheduler=args.scheduler, case_plots=not args.no_case_plots,
                         resume=not args.rerun, overwrite=args.overwrite, dashboard=args.dashboard)
    except (SweepStopped, SweepInterrupted) as e:
        rows, code, stop = e.rows, e.code, str(e)
    except KeyboardInterrupt:
        print("umpcosim: interrupted", file=sys.stderr)
        return 130
    deg = 180 / math.pi
    width = max((len(r["case"]) for r in rows), default=0)
    for r in rows:
        if r["status"] == "ok":
            when = "reused" if r["reused"] else f"{r['wall_time_s']:.1f} s"
            print(f"{r['case']:<{width}}  ok     final X {r['final.platform.x']:7.3f} m, mean roll "
                  f"{r['mean.platform.roll'] * deg:6.3f} deg, top tension {r['mean.cable.top_tension']:7.1f} N"
                  f"  ({when})")
        else:
            print(f"{r['case']:<{width}}  {r['status']:<6} {r['error']}")
    failed = sum(r["status"] == "error" for r in rows)
    unfinished = sum(r["status"] == UNFINISHED for r in rows)
    if rows:
        print(f"{len(rows)} cases, {failed} failed" + (f", {unfinished} unfinished" if unfinished else "")
              + f"; table {args.out}/sweep.csv" + ("" if stop else f", plots in {args.out}/"))
    if stop:
        print(f"umpcosim: {stop}", file=sys.stderr)
        return code
    return 1 if failed else 0


def main(argv=None) -> int:
    from .runner import DEFAULT_CASE, case_names

    ap = argparse.ArgumentParser(prog="umpcosim", description="Co-simulation of an underwater moored platform "
                                 "with a current turbine (three FMUs, one SSP, an fmpy master).")
    sub = ap.add_subparsers(dest="command", required=True)
    def case_options(p, step_help="macro step in s (default: the SSD's, 0.05)"):
        p.add_argument("--case", default=DEFAULT_CASE, help=f"named case in ssp/cases (default {DEFAULT_CASE}; "
                       f"one of {', '.join(case_names())})")
        p.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE",
                       help="override a parameter; a bare name (current_speed=0.386) sets it on every FMU that has it")
        p.add_argument("--stop-time", type=float, default=None, help="end time in s (default: the SSD's, 600)")
        p.add_argument("--step", type=float, default=None, help=step_help)

    run = sub.add_parser("run", help="run a case and write results.csv, summary.json and plots")
    case_options(run)
    run.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel", help="coupling (default gauss-seidel)")
    run.add_argument("--output-interval", type=float, default=None, help="rows in results.csv every S s (default: every step)")
    run.add_argument("--out", default=None, help="output folder (default runs/CASE)")
    run.add_argument("--no-plots", action="store_true", help="skip trajectory.png and cable_shape.png")
    run.add_argument("--checkpoint-every", type=float, default=None, metavar="S",
                     help="save the FMU states and the master's position every S s of simulated time "
                          "(DIR/checkpoint.pkl), so that --resume can continue a killed run")
    run.add_argument("--resume", default=None, metavar="DIR",
                     help="continue the checkpointed run in DIR (its own settings; other options ignored)")
    ref = sub.add_parser("reference", help="the same case as one ODE in one process (no FMI), "
                         "integrated at tight tolerance; same outputs as run")
    case_options(ref, step_help="output interval in s (default 0.05)")
    ref.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance of Radau (default 1e-8)")
    ref.add_argument("--out", default=None, help="output folder (default runs/CASE_reference)")
    ref.add_argument("--no-plots", action="store_true")
    sw = sub.add_parser("sweep", help="run the Cartesian grid of parameter values over a case, on a Dask cluster")
    sw.add_argument("--grid", action="append", default=[], required=True, metavar="INSTANCE.VARIABLE=V1,V2,...",
                    help="swept values of one parameter; repeatable (the grid is their Cartesian product); "
                    "a bare name (current_speed=0.257,0.386) sets it on every FMU that has it")
    sw.add_argument("--case", default=DEFAULT_CASE, help=f"base case in ssp/cases (default {DEFAULT_CASE})")
    sw.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE",
                    help="a fixed override for every case; repeatable")
    sw.add_argument("--stop-time", type=float, default=None, help="end time in s (default: the SSD's, 600)")
    sw.add_argument("--step", type=float, default=None, help="macro step in s (default: the SSD's, 0.05)")
    sw.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel", help="coupling (default gauss-seidel)")
    sw.add_argument("--output-interval", type=float, default=None, help="rows in results.csv every S s")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="worker processes of a local Dask cluster (default: one per core; 0: run here, serially)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    sw.add_argument("--out", required=True, help="sweep folder: sweep.csv, comparison plots, one folder per case")
    sw.add_argument("--no-case-plots", action="store_true", help="skip each case's own trajectory/cable plots")
    sw.add_argument("--rerun", action="store_true", help="run every case, even those already done in --out")
    sw.add_argument("--overwrite", action="store_true",
                    help="first remove the sweep already in --out (sweep.csv, sweep.json, plots, case folders); "
                         "needed when --out holds another grid or other settings")
    sw.add_argument("--dashboard", default=None, metavar="ADDRESS",
                    help="serve the local cluster's Dask dashboard at ADDRESS, e.g. :8787 (default: none)")
    build = sub.add_parser("build", help="build the FMUs and the SSP (same as python build_fmu.py)")
    build.add_argument("--out", default=None)
    args = ap.parse_args(argv)

    try:
        if args.command == "build":
            from .runner import ROOT
            import importlib.util
            spec = importlib.util.spec_from_file_location("umpcosim_build_fmu", ROOT / "build_fmu.py")
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
            mod.build(args.out or ROOT / "build")
            return 0
        if args.command == "reference":
            from .reference import run_reference
            summary = run_reference(args.case, args.set, args.stop_time, args.step, args.out,
                                    plots=not args.no_plots, rtol=args.rtol)
            print(_fmt_summary(summary))
            return 0
        if args.command == "sweep":
            return _sweep(args)
        if args.resume:
            from .runner import resume
            summary = resume(args.resume, plots=not args.no_plots)
            print(_fmt_summary(summary))
            return 0
        from .runner import run_case
        summary = run_case(checkpoint_every=args.checkpoint_every,
                           case=args.case, sets=args.set, stop_time=args.stop_time, step=args.step,
                           algorithm=args.algorithm, out=args.out, output_interval=args.output_interval,
                           plots=not args.no_plots)
        print(_fmt_summary(summary))
        return 0
    except (SimulationError, SSPError) as e:
        print(f"umpcosim: error: {e}", file=sys.stderr)
        return 2


def entry() -> None:
    """The `umpcosim` console script: main(), then exit_process (see umpcosim.fmu.exit_process)."""
    from .fmu import exit_process
    code = main()
    exit_process(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    entry()
