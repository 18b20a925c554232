"""Long runs: resident memory over a day of simulated time (does it stay flat?).

    python benchmarks/bench_memory.py [--stop-time 86400] [--step 0.05] [--output-interval 1]
                                      [--report-every 1] [--case paper_n1000_u0514] [--algorithm gauss-seidel]

Runs the default system (ssp/SystemStructure.ssd with the FMUs of umpcosim.runner.ensure_built(),
as `umpcosim run` does) for --stop-time seconds, writing every output to a temporary
results.csv every --output-interval seconds (deleted at the end), and prints the resident
memory (VmRSS from /proc/self/status) every --report-every simulated hours, with the wall time
and the speed. At the end it prints the peak (VmHWM), the growth per simulated hour fitted
over the reports after the first one, what that extrapolates to at 24 h, and the size of the
array that Simulation.run allocates up front for the kept columns (at most master.MAX_KEPT rows).

The 24 h default takes about 20 minutes of wall time at 0.05 s; a 2 h run
(--stop-time 7200 --report-every 0.25) takes about 2 minutes and is enough to see a trend.
Linux only (/proc).
"""
import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from procstatus import status_kb      # benchmarks/procstatus.py, beside this script

from umpcosim import master
from umpcosim.runner import SSP_DIR, case_parameters, distribute, ensure_built


def mb(kb: int) -> float:
    return kb / 1024.0


class MeteredSimulation(master.Simulation):
    """A Simulation that samples VmRSS whenever the simulated time crosses a report time."""

    def __init__(self, *args, report_every: float, t0: float, **kw):
        super().__init__(*args, **kw)
        self.report_every, self.next_report, self.t0 = report_every, t0 + report_every, t0
        self.samples: list[tuple[float, float, float]] = []   # (simulated s, wall s, VmRSS MB)
        self.wall0 = time.perf_counter()

    def sample(self, t: float):
        rss = mb(status_kb("VmRSS"))
        wall = time.perf_counter() - self.wall0
        self.samples.append((t, wall, rss))
        speed = (t - self.t0) / wall if wall > 0 else float("nan")
        print(f"  t = {t / 3600:7.2f} h   wall {wall:8.1f} s   {speed:6.0f}x real time   VmRSS {rss:8.1f} MB",
              flush=True)

    def _check(self, t_end: float):
        if t_end >= self.next_report - 1e-9:
            self.sample(t_end)
            while self.next_report <= t_end + 1e-9:
                self.next_report += self.report_every

    def _step_gauss_seidel(self, t, h, row=False):
        super()._step_gauss_seidel(t, h, row)
        self._check(t + h)

    def _step_jacobi(self, t, h, row=False):
        super()._step_jacobi(t, h, row)
        self._check(t + h)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=86400.0, help="simulated seconds (default 86400 = 24 h)")
    ap.add_argument("--step", type=float, default=None, help="macro step (default: the SSD's, 0.05 s)")
    ap.add_argument("--output-interval", type=float, default=1.0,
                    help="seconds between rows of results.csv and of the kept array (default 1; 0 = every step)")
    ap.add_argument("--report-every", type=float, default=1.0, help="simulated hours between memory reports")
    ap.add_argument("--case", default="paper_n1000_u0514")
    ap.add_argument("--algorithm", default="gauss-seidel", choices=master.ALGORITHMS)
    args = ap.parse_args()

    rss_start = mb(status_kb("VmRSS"))
    fmu_dir = ensure_built()
    system = master.load_system(SSP_DIR, fmu_dir=fmu_dir)
    params = distribute(system, case_parameters(args.case), args.case)
    h = args.step or system.step_size
    interval = None if args.output_interval <= 0 else args.output_interval
    every = 1 if interval is None else max(1, int(round(interval / h)))
    n_rows = int(round((args.stop_time - system.start_time) / h)) // every + 1
    print(f"{args.case}: {args.stop_time:g} s ({args.stop_time / 3600:g} h) at {h:g} s ({args.algorithm}), "
          f"a row every {every * h:g} s ({n_rows} rows)")
    print(f"  VmRSS at start {rss_start:.1f} MB (Python, NumPy, umpcosim imported)")
    with tempfile.TemporaryDirectory(prefix="umpcosim_bench_memory_") as tmp:
        csv = Path(tmp) / "results.csv"
        sim = MeteredSimulation(system, params, report_every=args.report_every * 3600.0, t0=system.start_time)
        sim.sample(system.start_time)
        result = sim.run(stop_time=args.stop_time, step_size=args.step, algorithm=args.algorithm,
                         results_csv=csv, output_interval=interval, progress=False)
        csv_mb = csv.stat().st_size / 2 ** 20
    wall = time.perf_counter() - sim.wall0
    rss_end, hwm = mb(status_kb("VmRSS")), mb(status_kb("VmHWM"))
    kept_mb = result["data"].nbytes / 2 ** 20
    print(f"done in {wall:.1f} s wall ({args.stop_time / sim.loop_time:.0f}x real time in the step loop)")
    print(f"  VmRSS after the run {rss_end:.1f} MB, peak (VmHWM) {hwm:.1f} MB")
    print(f"  results.csv {csv_mb:.1f} MB; kept-columns array {result['data'].shape} = {kept_mb:.1f} MB "
          f"(allocated and filled with NaN before the first step, so it is in VmRSS from t0)")
    s = np.array(sim.samples)
    later = s[1:]              # the first sample is before the FMUs were instantiated
    if len(later) >= 2:
        slope, _ = np.polyfit(later[:, 0] / 3600.0, later[:, 2], 1)
        span = later[-1, 0] - later[0, 0]
        print(f"  growth after the first report: {later[-1, 2] - later[0, 2]:+.1f} MB over {span / 3600:.2f} h "
              f"= {slope:+.2f} MB per simulated hour (least squares)")
        rows_24h = int(round(86400.0 / h)) // every + 1
        from umpcosim.master import MAX_KEPT
        cap = min(rows_24h, MAX_KEPT)        # the in-memory trajectory is capped (every n-th row beyond)
        kept_24h = cap * len(result["columns"]) * 8 / 2 ** 20
        print(f"  the kept array of a 24 h run: {kept_24h:.1f} MB ({rows_24h} rows, capped at {MAX_KEPT})")
        print(f"  extrapolated VmRSS of a 24 h run: "
              f"{later[-1, 2] + slope * (86400.0 - later[-1, 0]) / 3600.0 + kept_24h - kept_mb:.1f} MB"
              " (last sample + fitted growth + the difference in kept array)")

if __name__ == "__main__":
    main()
