"""Wall time of the 600 s baseline run and the share spent in each FMU and in the master, for
one or several mooring layouts.

    python benchmarks/bench_run.py [--stop-time 600] [--case paper_n1000_u0514]
        [--moorings single,bridle,spread] [--repeat 3]

Time "in an FMU" is wall time inside its fmi2DoStep/GetReal/SetReal calls (Python physics and
pythonfmu's C++/Python bridge); "master" is the rest of the step loop (value routing, CSV
formatting and writing). Set-up (FMU extraction, instantiation) is reported separately. With
several layouts the runs are taken in turns (`--repeat` rounds) and the best of each is
reported, with its step loop against the first layout's, per line and in all.
"""
import argparse
import tempfile
import time
from pathlib import Path

from umpcosim import master
from umpcosim.runner import case_parameters, distribute, ensure_built, system_folder
from umpcosim.ump import mooring_lines


def run_once(system, params, stop_time, algorithm):
    with tempfile.TemporaryDirectory() as tmp:
        sim = master.Simulation(system, params)
        t0 = time.perf_counter()
        sim.run(stop_time=stop_time, algorithm=algorithm, results_csv=Path(tmp) / "results.csv", progress=False)
        return time.perf_counter() - t0, sim


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--case", default="paper_n1000_u0514")
    ap.add_argument("--algorithm", default="gauss-seidel")
    ap.add_argument("--moorings", default="single", help="comma-separated layouts (runner.MOORINGS)")
    ap.add_argument("--repeat", type=int, default=1, help="rounds; the best of each layout is reported")
    args = ap.parse_args()
    fmu_dir = ensure_built()
    layouts = args.moorings.split(",")
    systems = {m: master.load_system(system_folder(mooring=m), fmu_dir=fmu_dir) for m in layouts}
    best = {}
    for _ in range(args.repeat):
        for m, system in systems.items():
            total, sim = run_once(system, distribute(system, case_parameters(args.case), args.case),
                                  args.stop_time, args.algorithm)
            if m not in best or sim.loop_time < best[m][1].loop_time:
                best[m] = (total, sim)
    first = layouts[0]
    for m in layouts:
        total, sim = best[m]
        lines = len(mooring_lines(systems[m]))
        inside = sum(sim.timings.values())
        loop = sim.loop_time
        print(f"{args.case}, mooring {m} ({lines} line{'s' if lines > 1 else ''}), {args.stop_time:g} s simulated "
              f"at 0.05 s ({args.algorithm}), best of {args.repeat}")
        print(f"  wall time, whole run          {total:7.2f} s")
        print(f"  set-up (extract, instantiate) {total - loop:7.2f} s")
        print(f"  step loop                     {loop:7.2f} s  ({args.stop_time / loop:.0f}x real time)")
        for name, t in sim.timings.items():
            print(f"    in {name:<10}                {t:7.2f} s  {100 * t / loop:5.1f} %")
        print(f"    master (routing, CSV)       {loop - inside:7.2f} s  {100 * (loop - inside) / loop:5.1f} %")
        if m != first:
            base = best[first][1].loop_time
            base_lines = len(mooring_lines(systems[first]))
            print(f"  step loop against {first}'s: {loop / base:.2f}x in all, "
                  f"{(loop / lines) / (base / base_lines):.2f}x per line")


if __name__ == "__main__":
    main()
