"""Wall time of an 8-case sweep run serially in this process against the same sweep on a local
Dask cluster, measured in one run, and the speed-up.

    python benchmarks/bench_sweep.py [--stop-time 600] [--workers 2]

Both sides do the same work through umpcosim.sweep.run_sweep (each case's results.csv,
summary.json and plots, then sweep.csv and the comparison plots): `workers=0` runs the cases one
after the other here; `workers=K` starts a LocalCluster of K single-threaded worker processes,
runs the cases there and shuts it down. The parallel time includes starting and stopping the
cluster. The two tables must agree (same final pose in every case). Run it on an otherwise idle
machine: the load average is printed, since other processes on the cores skew the ratio.
"""
import argparse
import os
import tempfile
import time
from pathlib import Path

from umpcosim.runner import ensure_built
from umpcosim.sweep import parse_grid, run_sweep

GRID = ["platform.net_buoyancy=1000,1200", "current_speed=0.257,0.386,0.45,0.514"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    grid = parse_grid(GRID)
    ensure_built()
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        serial = run_sweep(grid, out=Path(tmp) / "serial", stop_time=args.stop_time, workers=0, progress=False)
        t_serial = time.perf_counter() - t
        t = time.perf_counter()
        parallel = run_sweep(grid, out=Path(tmp) / "parallel", stop_time=args.stop_time, workers=args.workers,
                             progress=False)
        t_parallel = time.perf_counter() - t
    n = len(serial)
    bad = [r["case"] for r in serial + parallel if r["status"] != "ok"]
    same = all(a["case"] == b["case"] and a["final.platform.x"] == b["final.platform.x"]
               and a["mean.platform.roll"] == b["mean.platform.roll"] for a, b in zip(serial, parallel))
    case_mean = sum(r["wall_time_s"] for r in serial) / n
    print(f"{n} cases ({' x '.join(GRID)}), {args.stop_time:g} s simulated each, {os.cpu_count()} cores")
    print(f"  serial, one process             {t_serial:7.2f} s  ({case_mean:.2f} s per case)")
    print(f"  parallel, {args.workers} Dask workers        {t_parallel:7.2f} s  (cluster start and stop included)")
    print(f"  speed-up                        {t_serial / t_parallel:7.2f}x")
    print(f"  same results serial/parallel    {'yes' if same else 'NO'}" + (f"; failed: {bad}" if bad else ""))
    load = max(load_before, os.getloadavg()[0])
    print(f"  load average (1 min)            {load:7.2f}" + (
        "  <- other processes share the cores: the speed-up is understated" if load > 0.5 + args.workers else ""))


if __name__ == "__main__":   # the Dask workers are spawned processes: keep the guard
    main()
