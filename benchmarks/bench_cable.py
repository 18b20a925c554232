"""Wall time of our CableModel and of MoorDyn v2 on the same line and the same prescribed motion.

    python benchmarks/bench_cable.py [--t-end 600] [--case taut|slack] [--kind surge|heave]

The line, the motion, MoorDyn's input file and the frame map are those of tests/test_moordyn.py
(loaded from there). Both codes run side by side in this one process, 600 s simulated at the
0.05 s macro step. "Error" is each code's own time-discretisation error: the RMS difference of
the fairlead tension from the same code with a much finer internal step (ours: max_internal_step
0.001 s at 0.0001 N; MoorDyn: RK4 at dtM = 0.0002 s) over the last 2/3 of a 60 s run, in % of the
tension's oscillation amplitude. Ours runs at the Cable FMU's default tolerance, at 1 N and at
the largest tolerance at least as accurate as MoorDyn at its largest stable dtM ("equal
accuracy"); MoorDyn at the tests' setting (RK2, dtM = 0.001 s) and at its largest stable dtM.
The ratio is MoorDyn's wall time / ours (> 1: ours is faster). Then the cost per simulated
second for 10-160 segments (after the first 20 s): ours at the default tolerance, with its internal steps per macro
step, under the MoorDyn-style drive (velocity constant over each step, so it jumps at every
step) and under the Cable FMU's drive in the co-simulation (position, velocity and acceleration
at each step start); MoorDyn: RK2 at its largest stable dtM scaled by 20/n (its CFL number kept).
Not run by pytest.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import numpy as np

from umpcosim.packed import interface

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("umpcosim_test_moordyn", ROOT / "tests" / "test_moordyn.py")
T = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = T
spec.loader.exec_module(T)


DEFAULT = interface.parameters(interface.CABLE)["tolerance"]   # the Cable FMU's default (N)
TOLERANCES = (1.0, 0.5, 0.3, 0.2, 0.1, 0.05, 0.02, 0.01)


def tension(f):
    return np.linalg.norm(f, axis=1)


def error_pct(ts, a, b, amp):
    sel = ts > ts[-1] / 3
    return 100.0 * np.sqrt(np.mean((a[sel] - b[sel]) ** 2)) / amp


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=600.0)
    ap.add_argument("--case", default="taut", choices=sorted(T.FAIRLEAD))
    ap.add_argument("--kind", default="surge", choices=sorted(T.MOTION))
    args = ap.parse_args()
    pos = T.prescribed(args.case, args.kind)

    # --- accuracy of each code's time stepping (60 s runs)
    t_acc = 60.0
    ts, f_ref_o, *_ = T.run_ours(pos, t_acc, max_internal_step=0.001, tolerance=1e-4)
    _, f_ref_m, *_ = T.run_moordyn(pos, t_acc, dtm=0.0002, scheme="RK4")
    amp = 0.5 * np.ptp(tension(f_ref_m)[ts > t_acc / 3])
    our_err = {}
    for tol in TOLERANCES:
        _, f_o, *_ = T.run_ours(pos, t_acc, tolerance=tol)
        our_err[tol] = error_pct(ts, tension(f_o), tension(f_ref_o), amp)
    md_err = {}
    for dtm in (0.001, 0.002, 0.004, 0.008, 0.010):
        try:
            with T.quiet_fd():     # an unstable dtM prints MoorDyn's NaN report
                _, f_m, *_ = T.run_moordyn(pos, t_acc, dtm=dtm)
            e = error_pct(ts, tension(f_m), tension(f_ref_m), amp)
            md_err[dtm] = e if np.isfinite(e) else np.inf
        except Exception:          # MoorDyn reports a NaN/unstable step as an error
            md_err[dtm] = np.inf
    fastest = max(d for d, e in md_err.items() if np.isfinite(e))          # MoorDyn's largest stable dtM
    # our largest tolerance that is at least as accurate as MoorDyn at its largest stable step
    equal = max([tol for tol, e in our_err.items() if e <= md_err[fastest]], default=min(TOLERANCES))
    model_gap = error_pct(ts, tension(f_ref_o), tension(f_ref_m), amp)

    # --- the 600 s runs, side by side
    walls = {tol: T.run_ours(pos, args.t_end, tolerance=tol)[2] for tol in sorted({DEFAULT, 1.0, equal})}
    _, _, wall_md, t_init, _ = T.run_moordyn(pos, args.t_end)
    _, _, wall_md_fast, _, _ = T.run_moordyn(pos, args.t_end, dtm=fastest)
    print(f"Cable alone, {args.case} line, {args.kind} oscillation, {args.t_end:g} s simulated, macro step {T.H} s")
    print(f"  tension amplitude {amp:.2f} N; ours vs MoorDyn (both fine-stepped): RMS {model_gap:.2f} % of it")
    print(f"  {'code':<40} {'wall (s)':>9} {'x real time':>12} {'time-step error':>16} {'MoorDyn/ours':>13}")
    rows = [(f"ours, tolerance {tol:g} N" + (" (default)" if tol == DEFAULT else "")
             + (" (equal acc.)" if tol == equal else ""), walls[tol], our_err[tol]) for tol in sorted(walls)]
    rows += [("MoorDyn RK2 dtM=0.001 (tests)", wall_md, md_err[0.001]),
             (f"MoorDyn RK2 dtM={fastest:g} (largest stable)", wall_md_fast, md_err[fastest])]
    for name, wall, err in rows:
        print(f"  {name:<40} {wall:9.2f} {args.t_end / wall:12.0f} {err:15.3f}% "
              f"{(wall_md_fast / wall) if name.startswith('ours') else wall / walls[equal]:13.2f}")
    print(f"  (MoorDyn/ours: MoorDyn at dtM={fastest:g} over the row for ours; over ours at {equal:g} N for MoorDyn's rows)")
    print(f"  MoorDyn Init (static solve) {t_init:.3f} s; RK2 errors by dtM: "
          + ", ".join(f"{d:g}: {e:.3f}%" for d, e in md_err.items()))
    print("  our errors by tolerance: " + ", ".join(f"{t:g} N: {e:.3f}%" for t, e in our_err.items()))

    # --- cost per simulated second against the segment count
    t_seg = 60.0
    print(f"\n  cost per simulated second (ms; ours after the first 20 s; best of 3), internal steps per"
          f" macro step in brackets; ours at {DEFAULT:g} N")
    print("  segments  ours, MoorDyn-style drive  ours, FMU drive (C1)  MoorDyn (dtM)     mean tension ours / MoorDyn (N)")
    for n in (10, 20, 40, 80, 160):
        # the best of three runs each: single runs on a shared machine vary by +-30 %
        wo, per = min(T.run_counted(args.case, args.kind, t_seg, n, smooth=False, tolerance=DEFAULT) for _ in range(3))
        ws, per_s = min(T.run_counted(args.case, args.kind, t_seg, n, smooth=True, tolerance=DEFAULT) for _ in range(3))
        ts_n, fo, *_ = T.run_ours(pos, t_seg, n=n, tolerance=DEFAULT)
        dtm_n = fastest * 20.0 / n
        md_runs = [T.run_moordyn(pos, t_seg, n=n, dtm=dtm_n) for _ in range(3)]
        fm, wm = md_runs[0][1], min(run[2] for run in md_runs)
        sel = ts_n > t_seg / 3
        print(f"  {n:8d}  {wo:15.2f} ({per:4.1f})  {ws:13.2f} ({per_s:4.1f})  "
              f"{1e3 * wm / t_seg:8.2f} ({dtm_n:.4g})   {tension(fo)[sel].mean():8.2f} / {tension(fm)[sel].mean():8.2f}")


if __name__ == "__main__":
    main()
