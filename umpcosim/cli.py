"""`umpcosim` command line."""
from __future__ import annotations

import argparse
import math
import sys

from .master import ALGORITHMS, SimulationError
from .ssp import SSPError


def _fmt_summary(s: dict) -> str:
    f, m, a = s["final"], s["mean_last_100s"], s["amplitude_last_100s"]
    deg = 180 / math.pi
    return "\n".join([
        f"case {s['case']}: {s['stop_time']:g} s at {s['step_size']:g} s ({s['algorithm']}) in {s['wall_time_s']:.2f} s wall",
        f"  final X = {f['platform.x']:.3f} m, Y = {f['platform.y']:.3f} m, Z = {f['platform.z'] * 1e3:.2f} mm",
        f"  last 100 s: roll mean {m['platform.roll'] * deg:.3f} deg, amplitude {a['platform.roll'] * deg:.3f} deg; "
        f"yaw mean {m['platform.yaw'] * deg:.3f} deg; pitch mean {m['platform.pitch'] * deg:.3f} deg",
        f"  top tension mean {m['cable.top_tension']:.1f} N, amplitude {a['cable.top_tension']:.1f} N",
        f"  written to {s['out']}/ (results.csv, summary.json, trajectory.png, cable_shape.png)",
    ])


def main(argv=None) -> int:
    from .runner import DEFAULT_CASE, case_names

    ap = argparse.ArgumentParser(prog="umpcosim", description="Co-simulation of an underwater moored platform "
                                 "with a current turbine (three FMUs, one SSP, an fmpy master).")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a case and write results.csv, summary.json and plots")
    run.add_argument("--case", default=DEFAULT_CASE, help=f"named case in ssp/cases (default {DEFAULT_CASE}; "
                     f"one of {', '.join(case_names())})")
    run.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE",
                     help="override a parameter; a bare name (current_speed=0.386) sets it on every FMU that has it")
    run.add_argument("--stop-time", type=float, default=None, help="end time in s (default: the SSD's, 600)")
    run.add_argument("--step", type=float, default=None, help="macro step in s (default: the SSD's, 0.05)")
    run.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel", help="coupling (default gauss-seidel)")
    run.add_argument("--output-interval", type=float, default=None, help="rows in results.csv every S s (default: every step)")
    run.add_argument("--out", default=None, help="output folder (default runs/CASE)")
    run.add_argument("--no-plots", action="store_true", help="skip trajectory.png and cable_shape.png")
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
        from .runner import run_case
        summary = run_case(case=args.case, sets=args.set, stop_time=args.stop_time, step=args.step,
                           algorithm=args.algorithm, out=args.out, output_interval=args.output_interval,
                           plots=not args.no_plots)
        print(_fmt_summary(summary))
        return 0
    except (SimulationError, SSPError) as e:
        print(f"umpcosim: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
