"""The paper's five cases (Figures 6-9) and the physical-drag case: runs, figures and table.

    python validation/paper_figures.py [--stop-time 600] [--set-name paper|calibrated|literal] [--out runs/paper]
        [--perturb K] [--perturb-yaw RAD]

Runs each case with `umpcosim run`'s machinery (skipping a case whose results are already in
OUT for the same stop time), then writes OUT/figure6_trajectories_N.png,
figure7_cable_N.png, figure8_trajectories_U.png, figure9_cable_U.png and OUT/paper_table.md:
final X beside the paper's -X, mean roll and roll amplitude over the last 100 s beside the
paper's, mean pitch and pitch amplitude over the last 100 s (the paper: zero mean, 0.0075 deg),
the largest |Z| (the paper: at most 3 mm) and |yaw| over the whole run, and the convergence
time (after which X stays within 2 % of its last-100-s mean).

--perturb K runs each case K more times with the initial yaw (`platform.initial.yaw`) moved by
+-1, +-2, ... times --perturb-yaw (default 1e-4 rad, 0.006 deg) and gives each cell of the table as the range over the K + 1 runs. A
motion that is chaotic (the literal attachment spins) gives different numbers for such a
change, or for another machine's rounding; its table is reproducible only as such ranges.
"""
import argparse
import json
from pathlib import Path

import numpy as np

from umpcosim.plots import plot_cable_shape, plot_trajectory
from umpcosim.ump import POSE
from umpcosim.runner import run_case

# Tian et al. 2018: final X (printed negative; we drift along +X), mean roll, roll amplitude (deg)
PAPER = {
    "n1000_u0514": (4.68, 0.46, 2.0),
    "n1200_u0514": (4.12, None, 1.6),
    "n1400_u0514": (3.79, None, 1.5),
    "n1000_u0257": (2.14, 0.11, None),
    "n1000_u0386": (3.22, 0.26, None),
}
N_SERIES = ["n1000_u0514", "n1200_u0514", "n1400_u0514"]
U_SERIES = ["n1000_u0257", "n1000_u0386", "n1000_u0514"]


def load(folder: Path):
    header = (folder / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(folder / "results.csv", delimiter=",", skiprows=1, ndmin=2)
    return header, data


def convergence_time(t, x, window=100.0, band=0.02):
    mean = x[t >= t[-1] - window].mean()
    outside = np.nonzero(np.abs(x - mean) > band * abs(mean))[0]
    return float(t[outside[-1]]) if len(outside) else 0.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--out", type=Path, default=Path("runs/paper"))
    ap.add_argument("--set-name", default="paper", choices=("paper", "calibrated", "literal"),
                    help="the estimates of docs/physics.md (paper_*, plus physical_drag), the calibrated cases, or the paper cases with Table 1's attachment read literally (literal_*)")
    ap.add_argument("--perturb", type=int, default=0, metavar="K",
                    help="also run each case K times with the initial yaw moved by a few microradians; "
                         "the table gives ranges")
    ap.add_argument("--perturb-yaw", type=float, default=1e-4, metavar="RAD",
                    help="the unit of those moves of the initial yaw (default 1e-4 rad)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    prefix = args.set_name + "_"
    cases = {prefix + k: v for k, v in PAPER.items()}
    if args.set_name == "paper":
        cases["physical_drag"] = (None, None, None)
    n_series, u_series = [prefix + c for c in N_SERIES], [prefix + c for c in U_SERIES]
    runs, perturbed = {}, {}
    for case in cases:
        folder = args.out / case
        summary = folder / "summary.json"
        if not (summary.exists() and json.loads(summary.read_text())["stop_time"] == args.stop_time):
            run_case(case, stop_time=args.stop_time, out=folder, plots=False, progress=False, overwrite=True)
        header, data = load(folder)
        runs[case] = (header, data, json.loads(summary.read_text()))
        for j in range(1, args.perturb + 1):
            yaw = (args.perturb_yaw * ((j + 1) // 2)) * (1 if j % 2 else -1)
            folder = args.out / f"{case}_yaw{yaw:+.1e}"
            summary = folder / "summary.json"
            if not (summary.exists() and json.loads(summary.read_text())["stop_time"] == args.stop_time):
                run_case(case, sets=[f"platform.initial.yaw={yaw!r}"], stop_time=args.stop_time, out=folder,
                         plots=False, progress=False, overwrite=True)
            perturbed.setdefault(case, []).append((*load(folder), json.loads(summary.read_text())))

    def traj(cases):
        return [(c, runs[c][1][:, 0], runs[c][1][:, [runs[c][0].index(n) for n in POSE]], POSE) for c in cases]

    def last(cases):
        return [(c, dict(zip(runs[c][0], runs[c][1][-1]))) for c in cases]

    plot_trajectory(traj(n_series), args.out / "figure6_trajectories_N.png")
    plot_cable_shape(last(n_series), args.out / "figure7_cable_N.png")
    plot_trajectory(traj(u_series), args.out / "figure8_trajectories_U.png")
    plot_cable_shape(last(u_series), args.out / "figure9_cable_U.png")

    deg = 180 / np.pi
    lines = ["| case | final X (m) | paper -X (m) | mean roll (deg) | paper | roll amplitude (deg) | paper | "
             "mean pitch (deg) | pitch amplitude (deg) | max \\|Z\\| (mm) | max \\|yaw\\| (deg) | convergence time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    def values(header, data, s):
        t, x = data[:, 0], data[:, header.index("platform.x")]
        z, yaw = data[:, header.index("platform.z")], data[:, header.index("platform.yaw")]
        return (s["final"]["platform.x"], s["mean_last_100s"]["platform.roll"] * deg,
                s["amplitude_last_100s"]["platform.roll"] * deg, s["mean_last_100s"]["platform.pitch"] * deg,
                s["amplitude_last_100s"]["platform.pitch"] * deg, np.abs(z).max() * 1e3, np.abs(yaw).max() * deg,
                convergence_time(t, x))

    def cell(fmt, xs):
        lo, hi = min(xs), max(xs)
        return fmt % lo if fmt % lo == fmt % hi else f"{fmt % lo} – {fmt % hi}"

    for case, (px, proll, pamp) in cases.items():
        v = [values(*runs[case])] + [values(*r) for r in perturbed.get(case, [])]
        col = lambda i, fmt: cell(fmt, [row[i] for row in v])     # noqa: E731
        cells = [case, col(0, "%.2f"), f"{px:.2f}" if px else "-", col(1, "%.3f"), f"{proll:.2f}" if proll else "-",
                 col(2, "%.2f"), f"{pamp:.1f}" if pamp else "-", col(3, "%.3f"), col(4, "%.3f"), col(5, "%.1f"),
                 col(6, "%.1f"), col(7, "%.0f")]
        lines.append("| " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    (args.out / "paper_table.md").write_text(table + "\n")
    print(table)
    return runs


if __name__ == "__main__":
    main()
