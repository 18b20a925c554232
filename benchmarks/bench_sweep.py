"""Wall time of an 8-case sweep run serially in this process against the same sweep on a local
Dask cluster, measured in one run, and the speed-up.

    python benchmarks/bench_sweep.py [--stop-time 600] [--workers 2] [--repeat 3]

Both sides do the same work through umpcosim.sweep.run_sweep (each case's results.csv,
summary.json and plots, then sweep.csv and the comparison plots): `workers=0` runs the cases one
after the other here; `workers=K` starts a LocalCluster of K single-threaded worker processes,
runs the cases there and shuts it down. The parallel time includes starting and stopping the
cluster. Serial and parallel run as a pair --repeat times and the median ratio is reported:
single pairs on a shared 2-core machine varied from 1.5x to 1.8x. The two tables must agree (same final pose in every case). Run it on an otherwise idle
machine: the load average is printed, since other processes on the cores skew the ratio.
"""
import argparse
import os
import statistics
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
    ap.add_argument("--repeat", type=int, default=3, help="serial/parallel pairs (the median ratio is reported)")
    args = ap.parse_args()
    grid = parse_grid(GRID)
    ensure_built()
    load_before = os.getloadavg()[0]
    pairs, same, bad = [], True, []
    for k in range(args.repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            serial = run_sweep(grid, out=Path(tmp) / "serial", stop_time=args.stop_time, workers=0, progress=False)
            t_serial = time.perf_counter() - t
            t = time.perf_counter()
            parallel = run_sweep(grid, out=Path(tmp) / "parallel", stop_time=args.stop_time,
                                 workers=args.workers, progress=False)
            t_parallel = time.perf_counter() - t
        bad += [r["case"] for r in serial + parallel if r["status"] != "ok"]
        same &= all(a["case"] == b["case"] and a["final.platform.x"] == b["final.platform.x"]
                    and a["mean.platform.roll"] == b["mean.platform.roll"] for a, b in zip(serial, parallel))
        pairs.append((t_serial, t_parallel, sum(r["wall_time_s"] for r in serial) / len(serial)))
        print(f"  pair {k + 1}: serial {t_serial:6.2f} s ({pairs[-1][2]:.2f} s per case), parallel "
              f"{t_parallel:6.2f} s, speed-up {t_serial / t_parallel:.2f}x", flush=True)
    ratios = sorted(a / b for a, b, _ in pairs)
    print(f"{len(serial)} cases ({' x '.join(GRID)}), {args.stop_time:g} s simulated each, {os.cpu_count()} cores, "
          f"{args.workers} Dask workers (cluster start and stop included)")
    print(f"  serial, one process             {statistics.median(a for a, _, _ in pairs):7.2f} s (median of {len(pairs)})")
    print(f"  parallel                        {statistics.median(b for _, b, _ in pairs):7.2f} s (median)")
    print(f"  speed-up                        {statistics.median(ratios):7.2f}x  (median; pairs "
          + ", ".join(f"{r:.2f}" for r in ratios) + ")")
    print(f"  same results serial/parallel    {'yes' if same else 'NO'}" + (f"; failed: {bad}" if bad else ""))
    load = max(load_before, os.getloadavg()[0])
    print(f"  load average (1 min)            {load:7.2f}" + (
        "  <- other processes share the cores: the speed-up is understated" if load > 0.5 + args.workers else ""))


if __name__ == "__main__":   # the Dask workers are spawned processes: keep the guard
    main()
