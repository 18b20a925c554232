"""Wall times of the yardsticks side by side, in one run, as ratios: the co-simulation of the
baseline (three FMUs, Gauss-Seidel, 0.05 s), the single-process reference of the same system
(scipy Radau, rtol 1e-8), and the cable alone under a prescribed fairlead motion (ours at the
FMU defaults and at 0.3 N, the tolerance as accurate as MoorDyn at its largest stable step in
benchmarks/bench_cable.py, against MoorDyn, as in tests/test_moordyn.py), each over the same
simulated time.

    python benchmarks/bench_yardsticks.py [--stop-time 600]

The reference takes minutes: this is run by hand, not by pytest.
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import tempfile
import time
from pathlib import Path

from umpcosim import ssp
from umpcosim.recording import TimeGrid
from umpcosim.reference import CoupledSystem, integrate
from umpcosim.runner import SSP_DIR, run_case

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("umpcosim_test_moordyn", ROOT / "tests" / "test_moordyn.py")
T = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = T
spec.loader.exec_module(T)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stop-time", type=float, default=600.0)
    args = ap.parse_args()
    stop = args.stop_time
    with tempfile.TemporaryDirectory() as tmp:
        run_case(stop_time=5.0, out=Path(tmp) / "warm", plots=False, progress=False)   # build + compile once
        t = time.perf_counter()
        run_case(stop_time=stop, out=Path(tmp) / "cosim", plots=False, progress=False)
        t_cosim = time.perf_counter() - t
    system = ssp.read_ssd(SSP_DIR)
    t = time.perf_counter()
    integrate(CoupledSystem({n: dict(c.parameters) for n, c in system.components.items()}), TimeGrid.make(0.0, stop, 0.05),
              rtol=1e-8, atol=1e-9)
    t_ref = time.perf_counter() - t
    pos = T.prescribed("taut", "surge")
    tol = T.cable_parameters()["tolerance"]
    _, _, t_ours, *_ = T.run_ours(pos, stop)
    _, _, t_equal, *_ = T.run_ours(pos, stop, tolerance=0.3)
    _, _, t_md, *_ = T.run_moordyn(pos, stop)
    _, _, t_md_fast, *_ = T.run_moordyn(pos, stop, dtm=0.008)
    print(f"{stop:g} s simulated each, {os.cpu_count()} cores")
    print(f"  co-simulation, baseline (3 FMUs, Gauss-Seidel, 0.05 s)   {t_cosim:8.2f} s   1")
    print(f"  single-process reference (Radau, rtol 1e-8)              {t_ref:8.2f} s   {t_ref / t_cosim:.1f}x the co-simulation")
    print(f"  cable alone, ours (FMU defaults: {tol:g} N)                 {t_ours:8.2f} s   {t_ours / t_cosim:.2f}x the co-simulation")
    print(f"  cable alone, ours at 0.3 N (MoorDyn's accuracy at 0.008) {t_equal:8.2f} s   {t_equal / t_ours:.2f}x ours")
    print(f"  cable alone, MoorDyn RK2 dtM 0.001 s (the tests)         {t_md:8.2f} s   {t_md / t_ours:.2f}x ours")
    print(f"  cable alone, MoorDyn RK2 dtM 0.008 s (largest stable)    {t_md_fast:8.2f} s   {t_md_fast / t_ours:.2f}x ours,"
          f" {t_md_fast / t_equal:.2f}x ours at 0.3 N")


if __name__ == "__main__":
    main()
