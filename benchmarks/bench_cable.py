"""Wall time of our CableModel and of MoorDyn v2 on the same line and the same prescribed motion.

    python benchmarks/bench_cable.py [--t-end 600] [--case taut|slack] [--kind surge|heave]

The line, the motion, MoorDyn's input file and the frame map are those of tests/test_moordyn.py
(loaded from there). Both codes run side by side in this one process, 600 s simulated at the
0.05 s macro step. "Error" is each code's own time-discretisation error: the RMS difference of
the fairlead tension from the same code with a much finer internal step (ours: max_internal_step
0.002 s; MoorDyn: RK4 at dtM = 0.0002 s) over the last 2/3 of a 60 s run, in % of the tension's
oscillation amplitude. The ratio is MoorDyn's wall time / ours (> 1: ours is faster), once at the
MoorDyn setting of the tests (RK2, dtM = 0.001 s) and once at the largest dtM whose error is no
larger than ours ("equal accuracy"). Then the cost per simulated second for 10/20/40/80 segments
(MoorDyn: RK2 at the dtM of equal accuracy scaled by 20/n, keeping its CFL number). Not run by pytest.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("umpcosim_test_moordyn", ROOT / "tests" / "test_moordyn.py")
T = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = T
spec.loader.exec_module(T)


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
    ts, f_ref_o, *_ = T.run_ours(pos, t_acc, max_internal_step=0.002)
    _, f_ref_m, *_ = T.run_moordyn(pos, t_acc, dtm=0.0002, scheme="RK4")
    amp = 0.5 * np.ptp(tension(f_ref_m)[ts > t_acc / 3])
    _, f_o, *_ = T.run_ours(pos, t_acc)
    err_ours = error_pct(ts, tension(f_o), tension(f_ref_o), amp)
    md_err = {}
    for dtm in (0.001, 0.002, 0.004, 0.008, 0.010):
        try:
            with T.quiet_fd():     # an unstable dtM prints MoorDyn's NaN report
                _, f_m, *_ = T.run_moordyn(pos, t_acc, dtm=dtm)
            e = error_pct(ts, tension(f_m), tension(f_ref_m), amp)
            md_err[dtm] = e if np.isfinite(e) else np.inf
        except Exception:          # MoorDyn reports a NaN/unstable step as an error
            md_err[dtm] = np.inf
    equal = max([d for d, e in md_err.items() if e <= max(err_ours, md_err[0.001])], default=0.001)
    model_gap = error_pct(ts, tension(f_ref_o), tension(f_ref_m), amp)

    # --- the 600 s runs, side by side
    _, f1, wall_ours, *_ = T.run_ours(pos, args.t_end)
    _, f2, wall_md, t_init, _ = T.run_moordyn(pos, args.t_end)
    _, f3, wall_md_eq, t_init_eq, _ = T.run_moordyn(pos, args.t_end, dtm=equal)
    print(f"Cable alone, {args.case} line, {args.kind} oscillation, {args.t_end:g} s simulated, macro step {T.H} s")
    print(f"  tension amplitude {amp:.2f} N; ours vs MoorDyn (both fine-stepped): RMS {model_gap:.2f} % of it")
    print(f"  {'code':<34} {'wall (s)':>9} {'x real time':>12} {'time-step error':>16} {'MoorDyn/ours':>13}")
    print(f"  {'ours (ROS2, 0.05 s macro step)':<34} {wall_ours:9.2f} {args.t_end / wall_ours:12.0f} {err_ours:15.3f}% {'1':>13}")
    print(f"  {'MoorDyn RK2 dtM=0.001 (tests)':<34} {wall_md:9.2f} {args.t_end / wall_md:12.0f} {md_err[0.001]:15.3f}% {wall_md / wall_ours:13.2f}")
    print(f"  {f'MoorDyn RK2 dtM={equal:g} (equal acc.)':<34} {wall_md_eq:9.2f} {args.t_end / wall_md_eq:12.0f} {md_err[equal]:15.3f}% {wall_md_eq / wall_ours:13.2f}")
    print(f"  MoorDyn Init (static solve) {t_init:.3f} s; RK2 errors by dtM: "
          + ", ".join(f"{d:g}: {e:.3f}%" for d, e in md_err.items()))

    # --- cost per simulated second against the segment count
    t_seg = 60.0
    print("\n  segments  ours (ms/sim s)  MoorDyn (ms/sim s, dtM)   mean tension ours / MoorDyn (N)")
    base = None
    for n in (10, 20, 40, 80):
        ts_n, fo, wo, *_ = T.run_ours(pos, t_seg, n=n)
        dtm_n = equal * 20.0 / n
        _, fm, wm, *_ = T.run_moordyn(pos, t_seg, n=n, dtm=dtm_n)
        sel = ts_n > t_seg / 3
        base = base or wo / t_seg
        print(f"  {n:8d}  {1e3 * wo / t_seg:15.2f}  {1e3 * wm / t_seg:12.2f} ({dtm_n:.4g})   "
              f"{tension(fo)[sel].mean():8.2f} / {tension(fm)[sel].mean():8.2f}")


if __name__ == "__main__":
    main()
