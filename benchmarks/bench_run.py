"""Wall time of the 600 s baseline run and the share spent in each FMU and in the master.

    python benchmarks/bench_run.py [--stop-time 600] [--case paper_n1000_u0514]

Time "in an FMU" is wall time inside its fmi2DoStep/GetReal/SetReal calls (Python physics and
pythonfmu's C++/Python bridge); "master" is the rest of the step loop (value routing, CSV
formatting and writing). Set-up (FMU extraction, instantiation) is reported separately.
"""
import argparse
import tempfile
import time
from pathlib import Path

from umpcosim import master
from umpcosim.runner import SSP_DIR, case_parameters, distribute, ensure_built


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--case", default="paper_n1000_u0514")
    ap.add_argument("--algorithm", default="gauss-seidel")
    args = ap.parse_args()
    fmu_dir = ensure_built()
    system = master.load_system(SSP_DIR, fmu_dir=fmu_dir)
    params = distribute(system, case_parameters(args.case), args.case)
    with tempfile.TemporaryDirectory() as tmp:
        sim = master.Simulation(system, params)
        t0 = time.perf_counter()
        sim.run(stop_time=args.stop_time, algorithm=args.algorithm, results_csv=Path(tmp) / "results.csv",
                progress=False)
        total = time.perf_counter() - t0
    inside = sum(sim.timings.values())
    loop = sim.loop_time
    print(f"{args.case}, {args.stop_time:g} s simulated at 0.05 s ({args.algorithm})")
    print(f"  wall time, whole run          {total:7.2f} s")
    print(f"  set-up (extract, instantiate) {total - loop:7.2f} s")
    print(f"  step loop                     {loop:7.2f} s  ({args.stop_time / loop:.0f}x real time)")
    for name, t in sim.timings.items():
        print(f"    in {name:<10}                {t:7.2f} s  {100 * t / loop:5.1f} %")
    print(f"    master (routing, CSV)       {loop - inside:7.2f} s  {100 * (loop - inside) / loop:5.1f} %")


if __name__ == "__main__":
    main()
