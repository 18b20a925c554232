"""Parameter sweeps: the Cartesian grid of values over a base case, run on a Dask cluster.

    rows = run_sweep(parse_grid(["platform.net_buoyancy=1000,1200,1400"]), out="runs/sweep_n")

Each case is one `runner.run_case` (same files as `umpcosim run`) in its own folder
`OUT/<name>/`, where the name is built from the swept values (`net_buoyancy-1200`), plus a
`case.json` with its status, its table row and, on failure, the error. The sweep writes

* `OUT/sweep.csv`: one row per case, in grid order: `case` (its folder name), `status` (ok or
  error), one column per swept parameter, `final.*`, `mean.*` and `amplitude.*` (final value,
  mean and half peak-to-peak amplitude over the last 100 s) of the platform pose and the top
  tension (SI units, angles in rad, as in summary.json), `wall_time_s` (the whole case: set-up,
  run, files, plots), `run_wall_time_s` (the simulation alone), `reused` (taken from an earlier
  run), `error` and `folder`;
* `OUT/trajectories.png` and `OUT/cable_shapes.png`: the finished cases overlaid (the paper's
  Figures 6/8 and 7/9);
* `OUT/offset_roll_vs_<parameter>.png`: final X offset and mean roll against each swept parameter.

Where the cases run: `workers=0` in this process, one after the other; `workers=K` (default one
per core) on a LocalCluster of K single-threaded worker processes; `scheduler="tcp://host:8786"`
(or `client=`) on an existing Dask cluster. Dask runs a worker's tasks one after the other in the
same process, and `umpcosim.fmu` extracts each FMU once per process and file version, so a worker
extracts the three FMUs once and only re-instantiates them for each later case.

A case that fails (a SimulationError, any other exception, or a worker that dies) becomes a row
with status "error" and its message; the others go on. A case whose folder already holds a
successful `case.json` for the same base case, overrides, values and run settings is not run
again (its row is reused, `reused` = True), so re-running a sweep into the same folder only runs
what is missing or failed.
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import re
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from . import ssp
from .master import SimulationError
from .ump import POSE, SUMMARY_COLUMNS
from .runner import DEFAULT_CASE, parse_value

STATS = (("final", "final"), ("mean", "mean_last_100s"), ("amplitude", "amplitude_last_100s"))
METRIC_COLUMNS = [f"{stat}.{col}" for stat, _ in STATS for col in SUMMARY_COLUMNS]
FIXED_COLUMNS = ["wall_time_s", "run_wall_time_s", "reused", "error", "folder"]
CASE_FILE = "case.json"


# -- the grid ----------------------------------------------------------------------------------
def parse_grid(items: list[str]) -> list[tuple[str, list[str]]]:
    """["instance.variable=v1,v2,...", ...] -> [(name, [value texts])], in the order given.

    A bare name (current_speed=...) is kept bare: the run sets it on every FMU that has it."""
    grid, seen = [], set()
    for item in items or []:
        name, sep, values = item.partition("=")
        name = name.strip()
        texts = [v.strip() for v in values.split(",")]
        if not sep or not name or not values.strip() or any(not v for v in texts):
            raise SimulationError(f"--grid {item!r}: expected instance.variable=v1,v2,...")
        if name in seen:
            raise SimulationError(f"--grid {item!r}: {name} is already swept")
        if len(set(texts)) != len(texts):
            raise SimulationError(f"--grid {item!r}: a value is repeated")
        seen.add(name)
        grid.append((name, texts))
    if not grid:
        raise SimulationError("a sweep needs at least one --grid instance.variable=v1,v2,...")
    return grid


def expand(grid: list[tuple[str, list[str]]]) -> list[dict[str, str]]:
    """The Cartesian product, the last parameter varying fastest: [{name: value text}]."""
    names = [n for n, _ in grid]
    return [dict(zip(names, combo)) for combo in itertools.product(*[v for _, v in grid])]


def case_name(values: dict[str, str]) -> str:
    """Folder name of one case: `net_buoyancy-1200__current_speed-0.386` (a bare name, or the
    variable name when the sweep has no two parameters with the same one, else instance.variable).
    A short hash of the exact values is appended when characters had to be replaced."""
    short = {n: n.split(".", 1)[-1] for n in values}
    if len(set(short.values())) < len(short):
        short = {n: n for n in values}
    raw = "__".join(f"{short[n]}-{v}" for n, v in values.items())
    safe = re.sub(r"[^A-Za-z0-9._+-]", "_", raw)
    if safe != raw or len(safe) > 120:
        digest = hashlib.sha1(json.dumps(values, sort_keys=True).encode()).hexdigest()[:8]
        safe = f"{safe[:100]}_{digest}"
    return safe


def label(values: dict[str, str]) -> str:
    """Legend text: `net_buoyancy=1200, current_speed=0.386`."""
    return ", ".join(f"{n.split('.', 1)[-1]}={v}" for n, v in values.items())


def validate(grid, case: str = DEFAULT_CASE, sets: list[str] | None = None, stop_time: float | None = None,
             step: float | None = None, output_interval: float | None = None) -> None:
    """Refuse, before anything runs, what `umpcosim run` would refuse in any case of the grid:
    the base case, the names and every value of --set and --grid (typed and range-checked by the
    declarations) and the time options (runner.plan). SimulationError with one line."""
    from .runner import distribute, plan
    system, _params, _grid = plan(case, sets, stop_time, step, output_interval)
    for name, texts in grid:
        for text in texts:
            distribute(system, {name: text}, "--grid")


# -- one case (runs on a worker) ---------------------------------------------------------------
def _settings(spec: dict) -> dict:
    keys = ("case", "sets", "values", "stop_time", "step", "algorithm", "output_interval")
    return {k: spec.get(k) for k in keys}


def _row(spec: dict, status: str, summary: dict | None = None, error: str = "", wall: float = math.nan) -> dict:
    row = {"case": spec["name"], "status": status}
    row.update({n: parse_value(v) for n, v in spec["values"].items()})
    for stat, key in STATS:
        for col in SUMMARY_COLUMNS:
            row[f"{stat}.{col}"] = summary[key][col] if summary else math.nan
    row["wall_time_s"] = wall
    row["run_wall_time_s"] = summary["wall_time_s"] if summary else math.nan
    row["reused"] = False
    row["error"] = error
    row["folder"] = spec["name"]
    return row


_WORKER_EXIT_REGISTERED = []


def _exit_past_destructors_in_worker():
    """In a Dask worker process, end the process (once the worker has shut down and Python runs
    its exit handlers) past pythonfmu's exit-time destructors, which can abort it
    ("corrupted double-linked list"; umpcosim.fmu.exit_process). Registered last, so it runs
    first among the exit handlers; end_now frees any FMU instance still alive itself."""
    if _WORKER_EXIT_REGISTERED:
        return
    try:
        from distributed import get_worker
        get_worker()
    except (ImportError, ValueError):
        return                                  # not in a Dask worker: leave this process alone
    import atexit

    from .fmu import end_now
    atexit.register(end_now, 0)
    _WORKER_EXIT_REGISTERED.append(True)


def run_one(spec: dict) -> dict:
    """Run one case and return its table row; never raises. spec: name, out (the case folder),
    case, sets (base overrides and the swept values as name=value), values, stop_time, step,
    algorithm, output_interval, plots. Writes case.json (and error.txt on an unexpected error)."""
    from . import fmu
    from .runner import run_case
    _exit_past_destructors_in_worker()
    out = Path(spec["out"])
    out.mkdir(parents=True, exist_ok=True)
    (out / CASE_FILE).unlink(missing_ok=True)
    wall = time.perf_counter()
    summary, error = None, ""
    try:
        summary = run_case(case=spec["case"], sets=spec["sets"], stop_time=spec["stop_time"], step=spec["step"],
                           algorithm=spec["algorithm"], out=out, output_interval=spec["output_interval"],
                           plots=spec["plots"], progress=False, overwrite=True)
    except (SimulationError, ssp.SSPError) as e:
        error = str(e)
    except Exception as e:  # noqa: BLE001 - a case must not stop the sweep
        error = f"{type(e).__name__}: {e}"
        (out / "error.txt").write_text(traceback.format_exc())
    wall = time.perf_counter() - wall
    row = _row(spec, "error" if error else "ok", summary, error, wall)
    record = {"status": row["status"], "settings": _settings(spec), "row": row, "error": error,
              "worker_pid": os.getpid(), "fmu_extractions_in_process": len(fmu._EXTRACTED)}
    (out / CASE_FILE).write_text(json.dumps(record, indent=2))
    return row


def done_row(spec: dict) -> dict | None:
    """The row of an earlier successful run of this very case in its folder, or None."""
    out = Path(spec["out"])
    try:
        record = json.loads((out / CASE_FILE).read_text())
    except (OSError, ValueError):
        return None
    if (record.get("status") != "ok" or record.get("settings") != _settings(spec)
            or not (out / "summary.json").exists() or not (out / "results.csv").exists()):
        return None
    row = dict(record["row"])
    row["reused"] = True
    return row


# -- the sweep ---------------------------------------------------------------------------------
def make_specs(grid, out: Path, case: str = DEFAULT_CASE, sets: list[str] | None = None,
               stop_time: float | None = None, step: float | None = None, algorithm: str = "gauss-seidel",
               output_interval: float | None = None, case_plots: bool = True) -> list[dict]:
    specs = []
    for values in expand(grid):
        name = case_name(values)
        specs.append({"name": name, "out": str((out / name).resolve()), "case": case,
                      "sets": list(sets or []) + [f"{n}={v}" for n, v in values.items()], "values": values,
                      "stop_time": stop_time, "step": step, "algorithm": algorithm,
                      "output_interval": output_interval, "plots": case_plots})
    return specs


def _bar(total: int, progress: bool | None):
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="case", desc="sweep")


def run_sweep(grid, out: str | Path, case: str = DEFAULT_CASE, sets: list[str] | None = None,
              stop_time: float | None = None, step: float | None = None, algorithm: str = "gauss-seidel",
              output_interval: float | None = None, workers: int | None = None, scheduler: str | None = None,
              client=None, progress: bool | None = None, plots: bool = True, case_plots: bool = True,
              resume: bool = True) -> list[dict]:
    """Run the grid (from parse_grid) over a base case; write the table and the comparison plots.

    Returns the rows of OUT/sweep.csv (dicts, in grid order). See the module docstring for where
    the cases run (workers / scheduler / client) and what is written.
    """
    from .runner import ensure_built
    validate(grid, case, sets, stop_time, step, output_interval)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ensure_built()                      # once, here: the workers then find the FMUs up to date
    specs = make_specs(grid, out, case, sets, stop_time, step, algorithm, output_interval, case_plots)
    rows: dict[str, dict] = {}
    todo = []
    for spec in specs:
        row = done_row(spec) if resume else None
        if row is not None:
            rows[spec["name"]] = row
        else:
            todo.append(spec)
    bar = _bar(len(specs), progress)
    if bar is not None:
        bar.update(len(rows))
    failed = 0

    def finished(row):
        nonlocal failed
        rows[row["case"]] = row
        failed += row["status"] != "ok"
        if bar is not None:
            bar.update(1)
            if failed:
                bar.set_postfix(failed=failed)
            if row["status"] != "ok":
                bar.write(f"case {row['case']} failed: {row['error']}")

    result = {}

    def conclude(dask_client=None):
        """The table, then the comparison plots (on the cluster's workers when there is one)."""
        table = result["table"] = [rows[s["name"]] for s in specs]
        write_table(table, grid, out / "sweep.csv")
        if plots:
            parts = [(plot_overlays, table, specs, out), (plot_parameters, table, grid, specs, out)]
            if dask_client is None:
                for f, *a in parts:
                    f(*a)
            else:
                dask_client.gather([dask_client.submit(f, *a, pure=False) for f, *a in parts])

    try:
        if todo and client is None and scheduler is None and workers == 0:
            for spec in todo:
                finished(run_one(spec))
        elif todo:
            _run_dask(todo, finished, workers, scheduler, client, conclude)
    finally:
        if bar is not None:
            bar.close()
    if "table" not in result:
        conclude()
    return result["table"]


# Our own LocalCluster's workers wake their event loop less often. A case runs in a worker
# thread and calls the FMUs through ctypes, which hands the GIL over on every call; with Dask's
# defaults (a 20-ms event-loop tick, the system monitor every 0.5 s, the memory monitor every
# 0.1 s, the statistical profiler every 10 ms) a 200-s case took 2.1-2.3 s in a worker against
# 1.74 s in-process; with these settings 1.78 s (no single one of them was enough).
# The memory monitor then checks the worker's memory limit every 10 s: a case needs < 100 MB.
QUIET_WORKERS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "2s",
    "distributed.admin.system-monitor.interval": "10s",
    "distributed.worker.memory.monitor-interval": "10s",
}


def _run_dask(todo: list[dict], finished, workers, scheduler, client, conclude):
    import dask
    from distributed import Client, LocalCluster, as_completed
    cluster = own = None
    try:
        if client is None:
            if scheduler is None:
                n = min(workers or os.cpu_count() or 1, len(todo))
                with dask.config.set(QUIET_WORKERS):
                    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
                own = Client(cluster)
            else:
                own = Client(scheduler)
            client = own
        futures = {client.submit(run_one, spec, key=f"umpcosim-case-{spec['name']}-{os.urandom(4).hex()}",
                                 pure=False): spec for spec in todo}
        for future in as_completed(futures):
            spec = futures[future]
            try:
                row = future.result()
            except Exception as e:  # noqa: BLE001 - the worker died or the task could not run
                row = _row(spec, "error", error=f"{type(e).__name__}: {e}")
                Path(spec["out"]).mkdir(parents=True, exist_ok=True)
                (Path(spec["out"]) / CASE_FILE).write_text(json.dumps(
                    {"status": "error", "settings": _settings(spec), "row": row, "error": row["error"]}, indent=2))
            finished(row)
        conclude(client)
    finally:
        if own is not None:
            own.close()
        if cluster is not None:
            cluster.close()


# -- the table and the plots -------------------------------------------------------------------
def write_table(rows: list[dict], grid, path: Path) -> None:
    names = [n for n, _ in grid]
    columns = ["case", "status"] + names + METRIC_COLUMNS + FIXED_COLUMNS
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) and math.isfinite(v) else
                            "" if isinstance(v, float) else v) for k, v in row.items()})


def read_table(path: str | Path) -> list[dict]:
    """sweep.csv back to rows, numbers as floats (empty cells as NaN)."""
    rows = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            out = {}
            for k, v in row.items():
                if k in ("case", "status", "error", "folder"):
                    out[k] = v
                elif k == "reused":
                    out[k] = v == "True"
                else:
                    out[k] = parse_value(v) if v != "" else math.nan
            rows.append(out)
    return rows


def read_series(folder: str | Path):
    """(time, data (k, 7), columns, last row {column: value}) from a case's results.csv."""
    path = Path(folder) / "results.csv"
    with open(path) as f:
        header = f.readline().strip().split(",")
    columns = [c for c in SUMMARY_COLUMNS if c in header]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[0] + [header.index(c) for c in columns], ndmin=2)
    with open(path, "rb") as f:
        f.seek(0, os.SEEK_END)
        f.seek(max(0, f.tell() - 64 * 1024))
        last_line = f.read().decode().strip().splitlines()[-1]
    last = dict(zip(header, map(float, last_line.split(","))))
    return data[:, 0], data[:, 1:], columns, last


def _axis_values(values: list):
    """Numbers as they are; anything else (booleans, text) as positions with tick labels."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return [float(v) for v in values], None
    uniq = list(dict.fromkeys(values))
    return [float(uniq.index(v)) for v in values], [str(u) for u in uniq]


def plot_sweep(rows: list[dict], grid, specs: list[dict], out: Path) -> list[Path]:
    """trajectories.png, cable_shapes.png and offset_roll_vs_<name>.png from the finished cases."""
    return plot_overlays(rows, specs, out) + plot_parameters(rows, grid, specs, out)


def plot_overlays(rows: list[dict], specs: list[dict], out: Path) -> list[Path]:
    """trajectories.png and cable_shapes.png: the finished cases overlaid."""
    from .plots import plot_cable_shape, plot_trajectory
    ok = [s for s, r in zip(specs, rows) if r["status"] == "ok"]
    if not ok:
        return []
    runs, shapes = [], []
    for spec in ok:
        t, data, columns, last = read_series(spec["out"])
        runs.append((label(spec["values"]), t, data, columns))
        shapes.append((label(spec["values"]), last))
    plot_trajectory(runs, out / "trajectories.png")
    plot_cable_shape(shapes, out / "cable_shapes.png")
    return [out / "trajectories.png", out / "cable_shapes.png"]


def plot_parameters(rows: list[dict], grid, specs: list[dict], out: Path) -> list[Path]:
    """offset_roll_vs_<name>.png: final X offset and mean roll against each swept parameter."""
    from .plots import plt        # pyplot with the non-interactive backend plots.py selects
    ok = [(s, r) for s, r in zip(specs, rows) if r["status"] == "ok"]
    written = []
    if not ok:
        return written
    names = [n for n, _ in grid]
    for name in names:
        others = [n for n in names if n != name]
        groups: dict[tuple, list] = {}
        for spec, row in ok:
            groups.setdefault(tuple(spec["values"][n] for n in others), []).append(row)
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        ticks = None
        for key, group in groups.items():
            xs, ticks_g = _axis_values([r[name] for r in group])
            ticks = ticks or ticks_g
            order = np.argsort(xs)
            text = ", ".join(f"{n.split('.', 1)[-1]}={v}" for n, v in zip(others, key)) or None
            x = np.asarray(xs)[order]
            axes[0].plot(x, np.asarray([r["final.platform.x"] for r in group])[order], "-o", label=text)
            axes[1].plot(x, np.degrees([r["mean.platform.roll"] for r in group])[order], "-o", label=text)
        for ax, what in zip(axes, ("final X offset (m)", "mean roll, last 100 s (deg)")):
            ax.set_xlabel(name)
            ax.set_ylabel(what)
            ax.grid(alpha=0.3)
            if ticks is not None:
                ax.set_xticks(range(len(ticks)), ticks)
            if others:
                ax.legend(fontsize=8)
        fig.suptitle(f"Final offset and mean roll against {name}")
        fig.tight_layout()
        path = out / f"offset_roll_vs_{re.sub(r'[^A-Za-z0-9._+-]', '_', name)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


__all__ = ["parse_grid", "expand", "case_name", "validate", "run_one", "run_sweep", "write_table", "read_table",
           "read_series", "plot_sweep", "plot_overlays", "plot_parameters", "METRIC_COLUMNS", "POSE"]
