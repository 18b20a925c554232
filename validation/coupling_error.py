"""Co-simulation error against the single-process reference, for several macro steps and both
coupling algorithms.

    python validation/coupling_error.py [--case NAME] [--set I.V=X ...] [--stop-time 600]
        [--steps 0.2,0.1,0.05,0.025] [--algorithms gauss-seidel,jacobi] [--mooring single]
        [--out runs/coupling_error]

--mooring: a layout (single, bridle, spread) or a layout folder, as `umpcosim run --mooring`.
The reference (umpcosim.reference: the same kernels as one ODE, Radau at rtol 1e-8, every line
of the layout) is computed once and cached in OUT/reference.npz. Prints, and writes to
OUT/coupling_error.md, the largest difference over the whole run in X, Y, Z and roll, pitch,
yaw, and the observed order between steps.
"""
import argparse
import json
from pathlib import Path

import numpy as np

from umpcosim import ssp
from umpcosim.recording import TimeGrid
from umpcosim.reference import CoupledSystem, integrate
from umpcosim.runner import DEFAULT_MOORING, overrides, parameter_values, run_case, system_folder
from umpcosim.ump import mooring_lines

COLUMNS = ["platform.x", "platform.y", "platform.z", "platform.roll", "platform.pitch", "platform.yaw"]


def reference(case, sets, stop, out: Path, mooring: str = DEFAULT_MOORING):
    cache = out / "reference.npz"
    key = json.dumps({"case": case, "sets": sets, "stop": stop, "mooring": str(mooring), "columns": COLUMNS})
    if cache.exists():
        data = np.load(cache, allow_pickle=False)
        if str(data["key"]) == key:
            return data["time"], {c: data[c.replace(".", "_")] for c in COLUMNS}
    system = ssp.read_ssd(system_folder(mooring=mooring))
    params = parameter_values(system, overrides(system, case, sets))
    r = integrate(CoupledSystem(params, lines=mooring_lines(system)), TimeGrid.make(0.0, stop, 0.05), rtol=1e-8,
                  atol=1e-9, keep=COLUMNS)
    cols = {c: r["data"][:, j] for j, c in enumerate(r["columns"])}
    np.savez(cache, key=key, time=r["time"], **{c.replace(".", "_"): v for c, v in cols.items()})
    return r["time"], cols


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default="paper_n1000_u0514")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--steps", default="0.2,0.1,0.05,0.025")
    ap.add_argument("--algorithms", default="gauss-seidel,jacobi")
    ap.add_argument("--mooring", default=DEFAULT_MOORING)
    ap.add_argument("--out", type=Path, default=Path("runs/coupling_error"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t_ref, ref = reference(args.case, args.set, args.stop_time, args.out, args.mooring)
    system_path = None if args.mooring == DEFAULT_MOORING else system_folder(mooring=args.mooring)
    steps = [float(s) for s in args.steps.split(",")]
    rows = []
    for alg in args.algorithms.split(","):
        errors = {}
        for h in steps:
            folder = args.out / f"{alg}_{h:g}"
            run_case(args.case, args.set, args.stop_time, h, alg, folder, plots=False, progress=False, overwrite=True,
                     system_path=system_path)
            header = (folder / "results.csv").read_text().splitlines()[0].split(",")
            data = np.loadtxt(folder / "results.csv", delimiter=",", skiprows=1)
            idx = np.clip(np.searchsorted(t_ref, data[:, 0] - 1e-9), 0, len(t_ref) - 1)
            on_grid = np.isclose(t_ref[idx], data[:, 0], rtol=0, atol=1e-9)   # rows at the reference's times
            errors[h] = {c: float(np.abs(data[on_grid, header.index(c)] - ref[c][idx[on_grid]]).max())
                         for c in COLUMNS}
            rows.append((alg, h, errors[h]))
        for h0, h1 in zip(steps, steps[1:]):
            e0, e1 = errors[h0]["platform.x"], errors[h1]["platform.x"]
            errors[h1]["order_x"] = float(np.log(e0 / e1) / np.log(h0 / h1)) if e1 > 0 else float("nan")
    lines = [f"case {args.case} {' '.join(args.set)}, mooring {args.mooring}, {args.stop_time:g} s; "
             "largest |co-simulation - reference|", "",
             "| algorithm | step (s) | X (cm) | Y (cm) | Z (cm) | roll (deg) | pitch (deg) | yaw (deg) | order in X |",
             "|---|---|---|---|---|---|---|---|---|"]
    for alg, h, e in rows:
        order = e.get("order_x")
        lines.append(f"| {alg} | {h:g} | {100 * e['platform.x']:.3f} | {100 * e['platform.y']:.3f} | "
                     f"{100 * e['platform.z']:.3f} | {np.degrees(e['platform.roll']):.4f} | "
                     f"{np.degrees(e['platform.pitch']):.4f} | {np.degrees(e['platform.yaw']):.4f} | "
                     f"{'' if order is None else f'{order:.2f}'} |")
    text = "\n".join(lines)
    (args.out / "coupling_error.md").write_text(text + "\n")
    print(text)
    return rows


if __name__ == "__main__":
    main()
