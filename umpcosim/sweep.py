"""Parameter sweeps: the Cartesian grid of values over a base case, run on a Dask cluster.

    rows = run_sweep(parse_grid(["platform.net_buoyancy=1000,1200,1400"]), out="runs/sweep_n")

Each case is one `runner.run_case` (same files as `umpcosim run`) in its own folder
`OUT/<name>/`, where the name is built from the swept values (`net_buoyancy-1200`), plus a
`case.json` with its status, its table row and, on failure, the error. A case is run into a
temporary folder `OUT/.tmp-<name>~<sweep>~<pid>` and moved into place whole when it has
finished, so a case folder is never seen half-written. The sweep writes

* `OUT/sweep.json`: the grid and the run settings (the rotor and the start among them): a
  sweep into a folder that holds another grid or other settings is refused (SimulationError)
  unless `overwrite=True`, which first removes that sweep's files (sweep.csv, sweep.json, the
  comparison plots, the case folders);
* `OUT/sweep.csv`: one row per case, in grid order: `case` (its folder name), `status` (ok,
  error: the case itself failed, or unfinished: the sweep could not run it, see below), one
  column per swept parameter, `final.*`, `mean.*` and `amplitude.*` (final value, mean and half
  peak-to-peak amplitude over the last 100 s) of the platform pose and the top tension (SI units,
  angles in rad, as in summary.json), `design.*` (summary.json's design block over the steady
  window, flattened: design.TABLE_KEYS; the turbine's power_mean_W and energy_J are empty for
  the paper's rotor) and `design_whole_run.*` (design.WHOLE_RUN_TABLE_KEYS), `wall_time_s` (the whole case:
  set-up, run, files, plots), `run_wall_time_s` (the simulation alone), `reused` (taken from an
  earlier run), `error` and `folder`; each row is the `row` of the case's case.json (but
  `reused`);
* `OUT/trajectories.png` and `OUT/cable_shapes.png`: the finished cases overlaid (the paper's
  Figures 6/8 and 7/9);
* `OUT/offset_roll_vs_<parameter>.png`: final X offset and mean roll against each swept parameter.

Where the cases run: `workers=0` in this process, one after the other; `workers=K` (default one
per core) on a LocalCluster of K single-threaded worker processes; `scheduler="tcp://host:8786"`
(or `client=`) on an existing Dask cluster. Dask runs a worker's tasks one after the other in the
same process, and `umpcosim.fmu` extracts each FMU once per process and file version, so a worker
extracts the three FMUs once and only re-instantiates them for each later case.

A case that fails (a SimulationError, any other exception, or one that kills the workers that
run it) becomes a row with status "error" and its message; the others go on. A case whose folder
already holds a successful `case.json` for the same base case, overrides, values and run settings
(the rotor and the start included) is not run again (its row is reused, `reused` = True), so re-running a sweep into the same folder
only runs what is missing or failed.

Faults (the CLI's exit statuses in brackets):

* a worker that dies: Dask runs the case it was running again elsewhere (the sweep notes, in one
  line, the lost worker and the re-run cases); a finished case is never run again: its future is
  released once its row is read, and a case whose folder holds the record this sweep wrote is
  not run but read back;
* a case folder that cannot be written (a full disk, a file-size limit): that case is
  `unfinished` with the folder and the cause, the others go on, then SweepStopped [3];
* the scheduler lost, or sweep.csv or a plot that cannot be written: the finished cases are
  recorded, the others `unfinished`, then SweepStopped [3] (`--scheduler` with no scheduler
  answering within CONNECT_TIMEOUT: SweepStopped at once);
* Ctrl-C: the same, then SweepInterrupted, a KeyboardInterrupt [130]; on a local cluster, a
  Ctrl-C sent to the whole process group (a terminal's) reaches this process only, not its
  workers.

Re-running the same command resumes in every case.

This module runs a sweep (run_sweep); its pieces are in umpcosim.sweeps: `grid` (the grid and its
checks), `files` (the names of its files and temporary folders), `claims` (the output folder),
`cases` (one case, as a worker runs it), `workers` (Dask), `signals` (Ctrl-C, SIGTERM, SIGHUP and
the sweep's exceptions), `table` (sweep.csv) and `plots` (the comparison plots).
"""
from __future__ import annotations

import contextlib
import os
import sys
import time
from pathlib import Path

from . import interrupt
from .errors import SimulationError
from .runner import DEFAULT_CASE, DEFAULT_MOORING, DEFAULT_ROTOR, MOORINGS
from .ump import POSE
from .sweeps.cases import (_read_record, _recorded_settings, _row, _row_of, _run_task, _settings, _standing_record,
                           run_one)
from .sweeps.claims import (_check_folder, _claim, _lock_folder, _remove_comparison_plots, _remove_leftovers,
                            _sweep_record)
from .sweeps.files import TABLE_FILE, _cannot_write
from .sweeps.grid import case_name, expand, parse_grid, validate
from .sweeps.plots import plot_overlays, plot_parameters
from .sweeps.signals import _INTERRUPTED, SweepInterrupted, SweepStopped, _interrupts
from .sweeps.table import DESIGN_COLUMNS, METRIC_COLUMNS, UNFINISHED, read_series, read_table, write_table
from .sweeps.workers import _SchedulerLost, _connect, _quiet_dask_logs, _run_dask


# -- the sweep ---------------------------------------------------------------------------------
def make_specs(grid, out: Path, case: str = DEFAULT_CASE, sets: list[str] | None = None,
               stop_time: float | None = None, step: float | None = None, algorithm: str = "gauss-seidel",
               output_interval: float | None = None, case_plots: bool = True, sweep_id: str | None = None,
               resume: bool = False, rotor: str = DEFAULT_ROTOR, start: str = "paper",
               settle: float | None = None, mooring: str = DEFAULT_MOORING) -> list[dict]:
    started = time.time()
    specs = []
    for values in expand(grid):
        name = case_name(values)
        specs.append({"name": name, "out": str((out / name).resolve()), "case": case,
                      "sets": list(sets or []) + [f"{n}={v}" for n, v in values.items()], "values": values,
                      "stop_time": stop_time, "step": step, "algorithm": algorithm,
                      "output_interval": output_interval, "plots": case_plots, "rotor": rotor, "start": start,
                      "settle": settle, "mooring": mooring, "sweep_id": sweep_id, "started": started,
                      "resume": resume})
    return specs


def _bar(total: int, progress: bool | None):
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="case", desc="sweep")


class _Sweep:
    """The rows as they come in, the progress bar, and what the faults left to say."""

    def __init__(self, grid, specs: list[dict], out: Path, bar, notify):
        self.grid, self.specs, self.out, self.bar, self.notify = grid, specs, out, bar, notify
        self.rows: dict[str, dict] = {}
        self.reruns: list[str] = []             # cases run again after their worker died
        self.faults: list[dict] = []            # rows of cases whose folder could not be written
        self.lost_workers: list[str] = []       # addresses (from the scheduler's events)
        self.failed = 0

    def take(self, spec: dict, result: dict) -> None:
        row = result["row"]
        self.rows[spec["name"]] = row
        if result.get("attempt", 1) > 1:
            self.reruns.append(spec["name"])
        if result.get("fault"):
            self.faults.append(row)
        elif row["status"] != "ok":
            self.failed += 1
        if self.bar is not None:
            self.bar.update(1)
            if self.failed or self.faults:
                self.bar.set_postfix(failed=self.failed + len(self.faults))
            if row["status"] != "ok":
                self.bar.write(f"case {row['case']} {'failed' if row['status'] == 'error' else 'not run'}: "
                               f"{row['error']}")

    def table(self, reason: str = "") -> list[dict]:
        """Every case in grid order. A case without a row yet: the record this sweep wrote in its
        folder (it finished, but its result never came back), else unfinished, with reason."""
        table = []
        for spec in self.specs:
            row = self.rows.get(spec["name"])
            if row is None:
                record = _read_record(spec["out"])
                if (record is not None and record.get("sweep_id") == spec["sweep_id"]
                        and _recorded_settings(record) == _settings(spec)):
                    row = self.rows[spec["name"]] = _row_of(record, spec)
                else:
                    row = _row(spec, UNFINISHED, error=reason)
            table.append(row)
        return table

    def say(self, line: str) -> None:
        if self.notify is not None:
            self.notify(line)
        elif self.bar is not None:
            self.bar.write(f"umpcosim: {line}", file=sys.stderr)
        else:
            print(f"umpcosim: {line}", file=sys.stderr)

    def note_lost_workers(self) -> None:
        if not self.lost_workers and not self.reruns:
            return
        n = len(self.lost_workers)
        who = ("lost a worker" if n == 0 else f"lost worker {self.lost_workers[0]}" if n == 1
               else f"lost {n} workers ({', '.join(self.lost_workers)})")
        rerun = (f"re-ran {', '.join(self.reruns)} from the start" if self.reruns
                 else "no case had to be re-run")
        self.say(f"{who} during the sweep; {rerun}")

    def stopped(self, cls, cause: str, reason: str):
        """The exception to raise when the sweep cannot go on: the table written (the finished
        cases, the others unfinished with reason), the comparison plots removed (they are drawn
        once every case has run)."""
        table = self.table(reason)
        message = f"{cause}; {_count(table)}"
        try:
            write_table(table, self.grid, self.out / TABLE_FILE)
            _remove_comparison_plots(self.out)
        except OSError as e:
            message += f"; {_cannot_write(e, self.out / TABLE_FILE)}"
        return cls(f"{message}; re-run the same command to resume", table)


def _count(table: list[dict]) -> str:
    done = sum(r["status"] in ("ok", "error") for r in table)
    failed = sum(r["status"] == "error" for r in table)
    return f"{done} of {len(table)} cases finished" + (f" ({failed} failed)" if failed else "")


def run_sweep(grid, out: str | Path, case: str = DEFAULT_CASE, sets: list[str] | None = None,
              stop_time: float | None = None, step: float | None = None, algorithm: str = "gauss-seidel",
              output_interval: float | None = None, workers: int | None = None, scheduler: str | None = None,
              client=None, progress: bool | None = None, plots: bool = True, case_plots: bool = True,
              resume: bool = True, overwrite: bool = False, dashboard: str | None = None,
              notify=None, rotor: str = DEFAULT_ROTOR, start: str = "paper", settle: float | None = None,
              mooring: str = DEFAULT_MOORING) -> list[dict]:
    """Run the grid (from parse_grid) over a base case; write the table and the comparison plots.

    Returns the rows of OUT/sweep.csv (dicts, in grid order). See the module docstring for where
    the cases run (workers / scheduler / client), what is written, and the faults: SweepStopped
    and SweepInterrupted carry the table written. overwrite: clear OUT's sweep first (needed for
    another grid or other settings). dashboard: an address for our LocalCluster's dashboard
    (default none). notify(line): where a note goes (a lost worker; default: stderr). rotor:
    the system of every case (runner.ROTORS, as `run --rotor`), mooring its lines (a layout or a
    layout folder, as `run --mooring`); start: "paper" or "equilibrium"
    (each case from its own equilibrium, runner.start_sets; a case without one fails alone);
    settle: the design window's start after t0 (as `run --settle`; None: the default rule).
    """
    held: list = []                     # the lock on OUT, for the whole sweep (_lock_folder)
    try:
        return _run_sweep(held, grid, out, case, sets, stop_time, step, algorithm, output_interval, workers,
                          scheduler, client, progress, plots, case_plots, resume, overwrite, dashboard, notify,
                          rotor, start, settle, mooring)
    finally:
        for lock in held:
            lock.release()


def _run_sweep(held, grid, out, case, sets, stop_time, step, algorithm, output_interval, workers, scheduler,
               client, progress, plots, case_plots, resume, overwrite, dashboard, notify, rotor, start, settle,
               mooring):
    from .parameters import resolve_case
    from .runner import ensure_built
    case = resolve_case(case)                # a case file: its absolute path, for every worker
    validate(grid, case, sets, stop_time, step, output_interval, rotor, start, settle, mooring)
    if mooring not in MOORINGS:
        mooring = str(Path(mooring).resolve())  # a layout folder: its absolute path, for every worker
    out = Path(out)
    with _interrupts():
        try:
            ensure_built()                  # once, here: the workers then find the FMUs up to date
        except SimulationError:
            if _INTERRUPTED.is_set():       # the Ctrl-C reached an FMU (pythonfmu: a fatal status)
                raise SweepInterrupted(f"{interrupt.what()} before any case ran") from None
            raise
        except KeyboardInterrupt:
            raise SweepInterrupted(f"{interrupt.what()} before any case ran") from None
        sweep_id = os.urandom(4).hex()
        specs = make_specs(grid, out, case, sets, stop_time, step, algorithm, output_interval, case_plots,
                           sweep_id=sweep_id, resume=resume, rotor=rotor, start=start, settle=settle,
                           mooring=mooring)
        settings = {"case": case, "sets": list(sets or []), "stop_time": stop_time, "step": step,
                    "algorithm": algorithm, "output_interval": output_interval, "rotor": rotor, "start": start,
                    "settle": settle, "mooring": mooring}
        mine = _sweep_record(grid, settings)
        _check_folder(out, mine, [s["name"] for s in specs], overwrite)
        bar = _bar(len(specs), progress)
        sweep = _Sweep(grid, specs, out, bar, notify)
        todo = []
        for spec in specs:
            record = _standing_record(spec) if resume and not overwrite else None
            if record is not None:
                sweep.rows[spec["name"]] = _row_of(record, spec)
            else:
                todo.append(spec)
        if bar is not None:
            bar.update(len(sweep.rows))
        result = {}

        def conclude(dask_client=None):
            """The table, then the comparison plots (on the cluster's workers when there is one)."""
            table = sweep.table()
            try:
                write_table(table, grid, out / TABLE_FILE)
            except OSError as e:
                raise SweepStopped(f"{_cannot_write(e, out / TABLE_FILE)}; {_count(table)}; "
                                   "re-run the same command to resume", table) from None
            if sweep.faults:
                first = next(r["error"] for r in table if any(r is f for f in sweep.faults))
                more = (f" (and {len(sweep.faults) - 1} more case folder{'s' if len(sweep.faults) > 2 else ''})"
                        if len(sweep.faults) > 1 else "")
                raise SweepStopped(f"{first}{more}; {_count(table)}; re-run the same command to resume", table)
            if plots:
                try:
                    _draw(table, grid, specs, out, dask_client)
                except OSError as e:
                    raise SweepStopped(f"{_cannot_write(e, out)}; {_count(table)} (table in {out / TABLE_FILE}); "
                                       "re-run the same command to draw the plots", table) from None
            result["table"] = table

        local = client is None and scheduler is None        # serial, or on our own LocalCluster
        serial = local and workers == 0
        own = None
        claimed = ended = False
        quiet = _quiet_dask_logs if todo and not serial else contextlib.nullcontext
        try:
            with quiet():
                try:
                    if todo and client is None and scheduler is not None:
                        client = own = _connect(scheduler)
                    held.append(_lock_folder(out, mine, [s["name"] for s in specs], overwrite))
                    _claim(out, mine, overwrite)
                    claimed = True
                    if todo and serial:
                        for spec in todo:
                            sweep.take(spec, _run_task(spec))
                    elif todo:
                        _run_dask(sweep, todo, workers, client, dashboard, conclude)
                    if "table" not in result:
                        conclude()
                    ended = True
                finally:
                    if own is not None:
                        with contextlib.suppress(Exception):
                            own.close(timeout=None if ended else 2)
        except KeyboardInterrupt:
            if not claimed:
                raise SweepInterrupted(f"{interrupt.what()} before any case ran") from None
            if local:                           # no attempt of this sweep runs on: remove what they left
                _remove_leftovers(out, sweep_id)
            raise sweep.stopped(SweepInterrupted, interrupt.what(), "interrupted") from None
        except _SchedulerLost as e:
            raise sweep.stopped(SweepStopped, f"lost the scheduler at {e}", "lost the scheduler") from None
        finally:
            if bar is not None:
                bar.close()
            sweep.note_lost_workers()
        _remove_leftovers(out)              # every case has run: no attempt of any sweep is needed
    return result["table"]


def _draw(table: list[dict], grid, specs: list[dict], out: Path, dask_client=None) -> None:
    """The comparison plots (the old ones removed first): on the cluster, two figure groups at
    once, or here if there is no cluster or it fails for any reason but a write error."""
    _remove_comparison_plots(out)
    parts = [(plot_overlays, table, specs, out), (plot_parameters, table, grid, specs, out)]
    if dask_client is not None:
        try:
            futures = [dask_client.submit(f, *a, pure=False) for f, *a in parts]
            dask_client.gather(futures)
            return
        except OSError:
            raise
        except Exception:  # noqa: BLE001 - a lost scheduler or worker: draw them here
            pass
    for f, *a in parts:
        f(*a)


__all__ = ["parse_grid", "expand", "case_name", "validate", "run_one", "run_sweep", "write_table", "read_table",
           "read_series", "plot_overlays", "plot_parameters", "METRIC_COLUMNS", "DESIGN_COLUMNS", "POSE", "UNFINISHED",
           "SweepStopped", "SweepInterrupted"]
