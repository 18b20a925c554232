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
"""
from __future__ import annotations

import contextlib
import csv
import errno
import hashlib
import itertools
import json
import logging
import math
import os
import re
import shutil
import signal
import socket
import sys
import threading
import time
import traceback
from pathlib import Path

import numpy as np

from . import folders, interrupt, ssp
from .errors import Interrupted, OutputError
from .master import SimulationError
from .design import TABLE_KEYS as DESIGN_KEYS, WHOLE_RUN_TABLE_KEYS, table_entries
from .ump import POSE, SUMMARY_COLUMNS
from .runner import DEFAULT_CASE, DEFAULT_ROTOR, parse_value

STATS = (("final", "final"), ("mean", "mean_last_100s"), ("amplitude", "amplitude_last_100s"))
# summary.json's "design" block (the steady window) and some of "design_whole_run" (design.TABLE_KEYS)
DESIGN_COLUMNS = ([f"design.{key}" for key in DESIGN_KEYS]
                  + [f"design_whole_run.{key}" for key in WHOLE_RUN_TABLE_KEYS])
METRIC_COLUMNS = [f"{stat}.{col}" for stat, _ in STATS for col in SUMMARY_COLUMNS] + DESIGN_COLUMNS
FIXED_COLUMNS = ["wall_time_s", "run_wall_time_s", "reused", "error", "folder"]
CASE_FILE = "case.json"
SWEEP_FILE = "sweep.json"
TABLE_FILE = "sweep.csv"
TMP_PREFIX = ".tmp-"        # OUT/.tmp-<case>~<sweep id>~<pid>: a case being run
OLD_PREFIX = ".old-"        # OUT/.old-<case>~...: a case's earlier folder, moved aside to be removed
_TMP_FILE = re.compile(r"\.(.+)\.\d+-\d+\.tmp(\.[^.]*)?")    # .<stem>.<pid>-<n>.tmp<suffix>: _replacing's
OVERLAY_PLOTS = ("trajectories.png", "cable_shapes.png")
PARAMETER_PLOTS = "offset_roll_vs_*.png"
UNFINISHED = "unfinished"
CONNECT_TIMEOUT = 5.0       # s for --scheduler to answer
# an OSError with one of these while a case writes its folder: the sweep's storage, not the case
WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO})


class SweepStopped(Exception):
    """The sweep could not go on or finish: the scheduler was lost, or a case folder, sweep.csv
    or a plot could not be written (see the module docstring). `rows`: the table as written to
    sweep.csv (the finished cases, the others `unfinished`); `code`: the CLI's exit status."""
    code = 3

    def __init__(self, message: str, rows: list[dict] | None = None):
        super().__init__(message)
        self.rows = list(rows or [])


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGTERM, SIGHUP) during a sweep (a KeyboardInterrupt); `rows` as for
    SweepStopped; `code`: 128 + the signal's number (umpcosim.interrupt.exit_status)."""
    code = 130

    def __init__(self, message: str, rows: list[dict] | None = None):
        super().__init__(message)
        self.rows = list(rows or [])
        self.code = interrupt.exit_status()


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
             step: float | None = None, output_interval: float | None = None, rotor: str = DEFAULT_ROTOR,
             start: str = "paper", settle: float | None = None) -> None:
    """Refuse, before anything runs, what `umpcosim run` would refuse in any case of the grid:
    the rotor, the base case, the names and every value of --set and --grid (typed and
    range-checked by the declarations of the rotor's system) and the time options (runner.plan);
    for --start equilibrium, what runner.check_start refuses (an initial pose set or swept, a
    rotor without an equilibrium); a --settle outside the run. SimulationError with one line. Whether each case has an
    equilibrium is found when it runs (a case without one fails alone)."""
    from .runner import check_settle, check_start, plan, rotor_system, same_value, targets
    system, _params, time_grid = plan(case, sets, stop_time, step, output_interval, system_path=rotor_system(rotor))
    check_settle(time_grid, start, settle)
    owner: dict[tuple[str, str], str] = {}          # (instance, variable) -> the --set or --grid that sets it
    for item in sets or []:
        name, _, value = item.partition("=")
        for key in targets(system, name.strip(), value.strip(), "--set"):
            owner.setdefault(key, f"--set {item.strip()}")
    for name, texts in grid:
        item = f"--grid {name}={','.join(texts)}"
        seen: list[tuple[str, dict]] = []
        for text in texts:
            typed = targets(system, name, text, "--grid")
            for earlier, values in seen:           # compare values, not their spelling
                if all(same_value(values[k], typed[k]) for k in typed):
                    raise SimulationError(f"{item}: {earlier} and {text} are the same value; give each value once")
            seen.append((text, typed))
        for key in typed:
            if key in owner:
                raise SimulationError(f"{owner[key]} and {item} both set {key[0]}.{key[1]}: "
                                      "set it in one of them only")
            owner[key] = item
    check_start(start, system, sets)
    check_start(start, system, [f"{name}={texts[0]}" for name, texts in grid], "--grid")


# -- files written whole -----------------------------------------------------------------------
_replacing, _write_whole = folders.replacing, folders.write_whole


def _user_path(path) -> Path:
    """A path with our temporary names replaced by the names they stand for: a case's
    OUT/.tmp-<name>~<sweep>~<pid>/x as OUT/<name>/x, a file's .<stem>.<pid>-<n>.tmp<suffix> as
    <stem><suffix>."""
    parts = []
    for part in Path(path).parts:
        m = re.fullmatch(re.escape(TMP_PREFIX) + r"(.+?)~[^~]*~[^~]*", part)
        m2 = _TMP_FILE.fullmatch(part)
        parts.append(m.group(1) if m else (m2.group(1) + (m2.group(2) or "")) if m2 else part)
    return Path(*parts)


def _cannot_write(e: OSError, where) -> str:
    """'cannot write PATH: cause', PATH the file the error names, else `where`."""
    return f"cannot write {_user_path(e.filename or where)}: {e.strerror or e}"


# -- one case (runs on a worker) ---------------------------------------------------------------
# what identifies a case (case.json's "settings"); a record from before --rotor and --start
# were sweep options has neither and was run with the paper's rotor from the paper's start
SETTINGS = ("case", "sets", "values", "stop_time", "step", "algorithm", "output_interval", "rotor", "start",
            "settle")
LEGACY_SETTINGS = {"rotor": DEFAULT_ROTOR, "start": "paper", "settle": None}


def _settings(spec: dict) -> dict:
    return {k: spec.get(k, LEGACY_SETTINGS.get(k)) for k in SETTINGS}


def _recorded_settings(record: dict):
    """A record's settings, those it predates filled in (LEGACY_SETTINGS)."""
    settings = record.get("settings")
    return {**LEGACY_SETTINGS, **settings} if isinstance(settings, dict) else settings


def _row(spec: dict, status: str, summary: dict | None = None, error: str = "", wall: float = math.nan) -> dict:
    row = {"case": spec["name"], "status": status}
    row.update({n: parse_value(v) for n, v in spec["values"].items()})
    for stat, key in STATS:
        for col in SUMMARY_COLUMNS:
            row[f"{stat}.{col}"] = summary[key][col] if summary else math.nan
    for block, keys in (("design", DESIGN_KEYS), ("design_whole_run", WHOLE_RUN_TABLE_KEYS)):
        for key, value in table_entries((summary or {}).get(block), keys).items():
            row[f"{block}.{key}"] = math.nan if value is None else value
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


def dask_setup(worker):
    """Preload of our LocalCluster's workers (Dask runs it in each worker process as it starts,
    restarts included): ignore SIGINT (and SIGHUP), so that a Ctrl-C the terminal sends to the
    whole process group (or its hang-up) stops the sweep (in the client) without a
    KeyboardInterrupt in every worker."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGHUP, signal.SIG_IGN)
    from . import runner
    runner._CACHE_CHECKED.append(True)      # the sweep said it once, if the cache is read-only


# Set by the first Ctrl-C during run_sweep (see _interrupts). A case that runs in this process
# checks it: pythonfmu turns a KeyboardInterrupt raised inside an FMU's Python code into a fatal
# FMI status, which would otherwise be recorded as the case's own failure.
_INTERRUPTED = threading.Event()


def _read_record(folder) -> dict | None:
    try:
        record = json.loads((Path(folder) / CASE_FILE).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and isinstance(record.get("row"), dict) else None


def _standing_record(spec: dict, folder=None) -> dict | None:
    """The case.json in the case's folder that stands for this very case (same settings), so
    that the case is not run (again): one this sweep wrote (Dask re-runs a finished task whose
    result was lost with its worker), or a successful one with its results, when resuming or
    when it was written after this sweep started (by a later sweep, which this stale run must
    not overwrite). None: run the case."""
    folder = Path(folder or spec["out"])
    record = _read_record(folder)
    if record is None or _recorded_settings(record) != _settings(spec):
        return None
    if spec.get("sweep_id") and record.get("sweep_id") == spec["sweep_id"]:
        return record
    if record.get("status") != "ok" or not all((folder / f).exists() for f in ("summary.json", "results.csv")):
        return None
    if spec.get("resume", False) or record.get("finished", 0.0) > spec.get("started", math.inf):
        return record
    return None


def _row_of(record: dict, spec: dict) -> dict:
    row = dict(record["row"])
    row["reused"] = not spec.get("sweep_id") or record.get("sweep_id") != spec["sweep_id"]
    return row


def _result(row: dict, attempt: int = 1, fault: bool = False) -> dict:
    """What a case task returns: its row; attempt (1: first run, n: after n - 1 attempts that
    died with their worker, 0: not run, its folder's record stands); fault (the case's folder
    could not be written: the sweep's storage failed, not the case)."""
    return {"row": row, "attempt": attempt, "fault": fault}


def run_one(spec: dict) -> dict:
    """Run one case and return its table row; never raises (but KeyboardInterrupt in this
    process). spec (make_specs): name, out (the case folder), case, sets (base overrides and the
    swept values as name=value), values, stop_time, step, algorithm, output_interval, plots,
    rotor, start and settle (as `run --rotor/--start/--settle`; default paper, None); sweep_id, started and resume (optional: see _standing_record). The case runs into
    OUT/.tmp-<name>~<sweep_id>~<pid> and is moved into place whole, with its case.json (and
    error.txt on an unexpected error)."""
    return _run_task(spec)["row"]


def _run_task(spec: dict) -> dict:
    """run_one's work; returns _result(...)."""
    _exit_past_destructors_in_worker()
    final = Path(spec["out"])
    tmp = None
    try:
        record = _standing_record(spec)
        if record is not None:
            return _result(_row_of(record, spec), attempt=0)
        out = final.parent
        if not out.is_dir():
            return _result(_row(spec, UNFINISHED, error=f"no folder {out} on {socket.gethostname()} (every worker "
                                                        "must see --out at the same path)"), fault=True)
        stem = f"{TMP_PREFIX}{spec['name']}~{spec.get('sweep_id') or 'run'}~"
        earlier = [p for p in out.iterdir() if p.name.startswith(stem)]   # attempts whose worker died
        for p in earlier:
            shutil.rmtree(p, ignore_errors=True)
        tmp = out / f"{stem}{os.getpid()}"
        tmp.mkdir()
        row = _run_into(spec, tmp, attempt=len(earlier) + 1)
        standing = _place(spec, tmp, final)
        if standing is not None:                # another run of this case finished it meanwhile
            return _result(_row_of(standing, spec), attempt=0)
        return _result(row, attempt=len(earlier) + 1)
    except OSError as e:
        if e.errno in WRITE_ERRNOS or (tmp is not None and not tmp.is_dir()):
            return _result(_row(spec, UNFINISHED, error=_cannot_write(e, final)), fault=True)
        return _result(_row(spec, "error", error=f"{type(e).__name__}: {e}"))
    except Exception as e:  # noqa: BLE001 - a case must not stop the sweep
        return _result(_row(spec, "error", error=f"{type(e).__name__}: {e}"))
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)      # gone already once moved into place


def _run_into(spec: dict, tmp: Path, attempt: int) -> dict:
    """Run the case into the folder tmp and write its case.json there; returns its row. An
    OSError writing the folder (WRITE_ERRNOS) is raised, not recorded."""
    from . import fmu
    from .runner import rotor_system, run_case
    wall = time.perf_counter()
    summary, error = None, ""
    rotor = spec.get("rotor", DEFAULT_ROTOR)
    try:
        summary = run_case(case=spec["case"], sets=spec["sets"], stop_time=spec["stop_time"], step=spec["step"],
                           algorithm=spec["algorithm"], out=tmp, output_interval=spec["output_interval"],
                           plots=spec["plots"], progress=False, overwrite=True, start=spec.get("start", "paper"),
                           settle=spec.get("settle"), system_path=None if rotor == DEFAULT_ROTOR else rotor_system(rotor))
    except Interrupted:                 # Ctrl-C between two steps of the case (umpcosim.interrupt)
        _INTERRUPTED.set()
        raise KeyboardInterrupt from None
    except OutputError as e:            # the case's folder could not be written: not the case's fault
        if e.errno in WRITE_ERRNOS:
            raise OSError(e.errno, os.strerror(e.errno), e.filename) from None
        error = str(e)
    except (SimulationError, ssp.SSPError) as e:
        error = str(e)
    except OSError as e:
        if e.errno in WRITE_ERRNOS:
            raise
        error = f"{type(e).__name__}: {e}"
    except Exception as e:  # noqa: BLE001 - a case must not stop the sweep
        error = f"{type(e).__name__}: {e}"
        with contextlib.suppress(OSError):
            (tmp / "error.txt").write_text(traceback.format_exc())
    if _INTERRUPTED.is_set():
        raise KeyboardInterrupt
    wall = time.perf_counter() - wall
    row = _row(spec, "error" if error else "ok", summary, error, wall)
    record = {"status": row["status"], "settings": _settings(spec), "row": row, "error": error,
              "sweep_id": spec.get("sweep_id"), "attempt": attempt, "finished": time.time(),
              "host": socket.gethostname(), "worker_pid": os.getpid(),
              "fmu_extractions_in_process": len(fmu._EXTRACTED)}
    (tmp / CASE_FILE).write_text(json.dumps(record, indent=2))
    return row


def _place(spec: dict, tmp: Path, final: Path) -> dict | None:
    """Move the finished folder tmp to final in one rename (an earlier folder there is moved
    aside first, then removed). Returns None, or the record that stands in final instead (another
    run of this case finished it meanwhile; tmp is left for the caller to remove)."""
    for _ in range(3):
        standing = _standing_record(spec, final)
        if standing is not None:
            return standing
        aside = None
        if final.exists():
            aside = final.with_name(f"{OLD_PREFIX}{final.name}~{os.getpid()}~{os.urandom(3).hex()}")
            try:
                os.rename(final, aside)
            except FileNotFoundError:
                aside = None
        try:
            os.rename(tmp, final)
        except OSError as e:
            if aside is not None:
                with contextlib.suppress(OSError):
                    os.rename(aside, final)
            if e.errno in (errno.ENOTEMPTY, errno.EEXIST):
                continue                        # another run put its folder there in between
            raise
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)
        return None
    raise OSError(errno.EEXIST, f"{final} keeps being replaced by other runs of this case")


def done_row(spec: dict) -> dict | None:
    """The row of an earlier successful run of this very case in its folder, or None."""
    record = _standing_record(dict(spec, resume=True, sweep_id=None))
    return _row_of(record, {}) if record is not None and record.get("status") == "ok" else None


def _task_failed(spec: dict, e: BaseException) -> dict:
    """The result of a case whose task raised (its workers died, KilledWorker; or it could not
    run): the record its folder holds from this sweep if it finished after all, else an error,
    recorded in its folder (best effort, never over another case.json)."""
    record = _standing_record(spec)
    if record is not None:
        return _result(_row_of(record, spec), attempt=0)
    final = Path(spec["out"])
    stem = f"{TMP_PREFIX}{spec['name']}~{spec.get('sweep_id') or 'run'}~"
    attempts = 0                                # each left its temporary folder as its worker died
    with contextlib.suppress(OSError):
        for p in final.parent.iterdir():
            if p.name.startswith(stem):
                attempts += 1
                shutil.rmtree(p, ignore_errors=True)
    if type(e).__name__ != "KilledWorker":
        error = f"{type(e).__name__}: {e}"
    elif attempts:
        error = (f"its worker died while running it ({attempts} attempt{'s' if attempts > 1 else ''}; "
                 "a crash in the case, or too little memory)")
    else:
        error = "its worker died before it ran (KilledWorker)"
    row = _row(spec, "error", error=error)
    with contextlib.suppress(OSError):
        if not (final / CASE_FILE).exists():
            final.mkdir(exist_ok=True)
            _write_whole(final / CASE_FILE, json.dumps(
                {"status": "error", "settings": _settings(spec), "row": row, "error": row["error"],
                 "sweep_id": spec.get("sweep_id"), "finished": time.time()}, indent=2))
    return _result(row, attempt=max(attempts, 1))


# -- the sweep folder --------------------------------------------------------------------------
def _sweep_record(grid, settings: dict) -> dict:
    return {"grid": [[n, list(v)] for n, v in grid], "settings": settings}


def _other_sweep(out: Path, mine: dict, names: list[str]) -> list[str] | None:
    """What differs (["grid", "stop_time", ...]) if OUT holds another sweep, else None. A folder
    without sweep.json but with a sweep.csv (an earlier umpcosim's) is this sweep's when its
    cases are this grid's."""
    try:
        theirs = json.loads((out / SWEEP_FILE).read_text())
    except FileNotFoundError:
        try:
            with open(out / TABLE_FILE, newline="") as f:
                cases = [r.get("case") for r in csv.DictReader(f)]
        except FileNotFoundError:
            return None
        except (OSError, ValueError, csv.Error):
            cases = None
        return None if cases == names else ["grid"]
    except (OSError, ValueError):
        return [f"unreadable {SWEEP_FILE}"]
    if not isinstance(theirs, dict):
        return [f"unreadable {SWEEP_FILE}"]
    differs = ["grid"] if theirs.get("grid") != mine["grid"] else []
    other = theirs.get("settings") if isinstance(theirs.get("settings"), dict) else {}
    differs += [k for k, v in mine["settings"].items() if other.get(k, LEGACY_SETTINGS.get(k)) != v]
    return differs or None


def _clear_sweep(out: Path) -> None:
    """Remove a sweep's files from OUT: sweep.json, sweep.csv, the comparison plots, the case
    folders (those holding a case.json) and temporary folders; nothing else."""
    if not out.is_dir():
        return
    for p in out.iterdir():
        if p.is_dir() and not p.is_symlink():
            if p.name.startswith((TMP_PREFIX, OLD_PREFIX)) or (p / CASE_FILE).exists():
                shutil.rmtree(p)
        elif (p.name in (SWEEP_FILE, TABLE_FILE) + OVERLAY_PLOTS or p.match(PARAMETER_PLOTS)
              or _TMP_FILE.fullmatch(p.name)):
            p.unlink()


def _check_folder(out: Path, mine: dict, names: list[str], overwrite: bool) -> None:
    """Refuse (SimulationError) an OUT that holds another sweep, unless overwrite, or the files of
    a run (runner.RUN_FILES), overwrite or not."""
    from .runner import RUN_FILES
    theirs = [f for f in RUN_FILES if (out / f).exists()]
    if theirs:
        raise SimulationError(f"{out} holds the files of a run ({', '.join(theirs)}), not a sweep; "
                              "use another --out")
    differs = _other_sweep(out, mine, names)
    if differs and not overwrite:
        raise SimulationError(f"{out} holds another sweep (other {', '.join(differs)}); "
                              "use --overwrite to replace it, or another --out")


def _lock_folder(out: Path, mine: dict, names: list[str], overwrite: bool):
    """OUT made and locked for this sweep (umpcosim.folders.lock: a run, a reference or another
    sweep into it is refused while it lasts), then checked again (_check_folder), now that no
    other command can change it. Returns the lock."""
    from . import folders
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SweepStopped(_cannot_write(e, out / SWEEP_FILE)) from None
    lock = folders.lock(out, "sweep")
    try:
        _check_folder(out, mine, names, overwrite)
    except BaseException:
        lock.release()
        raise
    return lock


def _claim(out: Path, mine: dict, overwrite: bool) -> None:
    """Clear OUT's sweep if overwrite; record this one in OUT/sweep.json."""
    try:
        if overwrite:
            _clear_sweep(out)
        out.mkdir(parents=True, exist_ok=True)
        _write_whole(out / SWEEP_FILE, json.dumps(mine, indent=2))
    except OSError as e:
        raise SweepStopped(_cannot_write(e, out / SWEEP_FILE)) from None


def _remove_leftovers(out: Path, sweep_id: str | None = None) -> None:
    """Remove what killed writers left: the temporary folders of attempts that died (of this
    sweep only, with sweep_id), earlier case folders moved aside, half-written sweep files."""
    with contextlib.suppress(OSError):
        for p in out.iterdir():
            if p.name.startswith(OLD_PREFIX) or (
                    p.name.startswith(TMP_PREFIX) and (sweep_id is None or f"~{sweep_id}~" in p.name)):
                shutil.rmtree(p, ignore_errors=True)
            elif _TMP_FILE.fullmatch(p.name) and p.is_file():
                with contextlib.suppress(OSError):
                    p.unlink()


def _remove_comparison_plots(out: Path) -> None:
    for p in [out / n for n in OVERLAY_PLOTS] + list(out.glob(PARAMETER_PLOTS)):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()


# -- the sweep ---------------------------------------------------------------------------------
def make_specs(grid, out: Path, case: str = DEFAULT_CASE, sets: list[str] | None = None,
               stop_time: float | None = None, step: float | None = None, algorithm: str = "gauss-seidel",
               output_interval: float | None = None, case_plots: bool = True, sweep_id: str | None = None,
               resume: bool = False, rotor: str = DEFAULT_ROTOR, start: str = "paper",
               settle: float | None = None) -> list[dict]:
    started = time.time()
    specs = []
    for values in expand(grid):
        name = case_name(values)
        specs.append({"name": name, "out": str((out / name).resolve()), "case": case,
                      "sets": list(sets or []) + [f"{n}={v}" for n, v in values.items()], "values": values,
                      "stop_time": stop_time, "step": step, "algorithm": algorithm,
                      "output_interval": output_interval, "plots": case_plots, "rotor": rotor, "start": start,
                      "settle": settle, "sweep_id": sweep_id, "started": started, "resume": resume})
    return specs


def _bar(total: int, progress: bool | None):
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="case", desc="sweep")


# Functions that free FMU instances (file, function): a KeyboardInterrupt is not raised in them.
_FREEING = {("fmu.py", "free"), ("fmu.py", "_free_live_instances"), ("master.py", "_free")}


def _inside_an_fmu(frame) -> bool:
    """Whether the main thread, at frame, is in a call to an FMU (an fmpy frame on the stack)
    or frees FMU instances. A KeyboardInterrupt raised there can reach pythonfmu's C++ code
    (a handler can run from inside a C call, in the frame that made it), which then crashes
    (SIGSEGV in fmi2Instantiate or, later, in fmi2Terminate, after a Ctrl-C in a serial sweep);
    and one raised in the FMU's Python code becomes a fatal FMI status."""
    while frame is not None:
        path = frame.f_code.co_filename
        if f"{os.sep}fmpy{os.sep}" in path or (
                "umpcosim" in path and (os.path.basename(path), frame.f_code.co_name) in _FREEING):
            return True
        frame = frame.f_back
    return False


@contextlib.contextmanager
def _interrupts():
    """During a sweep (in the main thread): the first Ctrl-C sets _INTERRUPTED and raises
    KeyboardInterrupt once the main thread is out of any FMU (_inside_an_fmu; checked again
    every 20 ms on SIGALRM until it is); later ones are ignored while the sweep winds up. Left
    alone if SIGINT is ignored (a background job). SIGTERM and SIGHUP (unless ignored) are
    handled the same way (umpcosim.interrupt: the exit status says which)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.getsignal(signal.SIGINT)
    if old is signal.SIG_IGN:
        yield
        return
    raised = []
    stops = [s for s in interrupt.SIGNALS if s != signal.SIGINT and signal.getsignal(s) is not signal.SIG_IGN]

    def on_signal(signum, frame):
        if signum == signal.SIGINT or signum in stops:
            if not _INTERRUPTED.is_set():
                interrupt.note(signum)
            _INTERRUPTED.set()
        if raised or not _INTERRUPTED.is_set():
            return
        if interrupt.deferring():      # a run's step loop: it stops at its next step (Interrupted)
            interrupt.request()
            return
        if _inside_an_fmu(frame):
            signal.setitimer(signal.ITIMER_REAL, 0.02)
            return
        raised.append(True)
        raise KeyboardInterrupt

    _INTERRUPTED.clear()
    old_alarm = signal.signal(signal.SIGALRM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    old_stops = {s: signal.signal(s, on_signal) for s in stops}
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGINT, old)
        for s, handler in old_stops.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
        signal.signal(signal.SIGALRM, old_alarm)
        _INTERRUPTED.clear()


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the local cluster starts its worker processes, which inherit that
    (workers it restarts later ignore SIGINT through dask_setup). A Ctrl-C in these ≈ 1-2 s is
    lost."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    old_hup = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        signal.signal(signal.SIGHUP, old_hup if old_hup is not None else signal.SIG_DFL)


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
              notify=None, rotor: str = DEFAULT_ROTOR, start: str = "paper", settle: float | None = None) -> list[dict]:
    """Run the grid (from parse_grid) over a base case; write the table and the comparison plots.

    Returns the rows of OUT/sweep.csv (dicts, in grid order). See the module docstring for where
    the cases run (workers / scheduler / client), what is written, and the faults: SweepStopped
    and SweepInterrupted carry the table written. overwrite: clear OUT's sweep first (needed for
    another grid or other settings). dashboard: an address for our LocalCluster's dashboard
    (default none). notify(line): where a note goes (a lost worker; default: stderr). rotor:
    the system of every case (runner.ROTORS, as `run --rotor`); start: "paper" or "equilibrium"
    (each case from its own equilibrium, runner.start_sets; a case without one fails alone);
    settle: the design window's start after t0 (as `run --settle`; None: the default rule).
    """
    held: list = []                     # the lock on OUT, for the whole sweep (_lock_folder)
    try:
        return _run_sweep(held, grid, out, case, sets, stop_time, step, algorithm, output_interval, workers,
                          scheduler, client, progress, plots, case_plots, resume, overwrite, dashboard, notify,
                          rotor, start, settle)
    finally:
        for lock in held:
            lock.release()


def _run_sweep(held, grid, out, case, sets, stop_time, step, algorithm, output_interval, workers, scheduler,
               client, progress, plots, case_plots, resume, overwrite, dashboard, notify, rotor, start, settle):
    from .runner import ensure_built, resolve_case
    case = resolve_case(case)                # a case file: its absolute path, for every worker
    validate(grid, case, sets, stop_time, step, output_interval, rotor, start, settle)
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
                           sweep_id=sweep_id, resume=resume, rotor=rotor, start=start, settle=settle)
        settings = {"case": case, "sets": list(sets or []), "stop_time": stop_time, "step": step,
                    "algorithm": algorithm, "output_interval": output_interval, "rotor": rotor, "start": start,
                    "settle": settle}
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


class _SchedulerLost(Exception):
    """The client lost its scheduler (the message: its address)."""


@contextlib.contextmanager
def _quiet_dask_logs():
    """Dask's own log lines (a lost worker's, the reconnection attempts', the shutdown's) off the
    terminal during the sweep: the sweep says what happened in its own lines. Dask gives several
    of its loggers their own level and handler, so each is raised."""
    import distributed  # noqa: F401 - configures its loggers as it is imported
    del distributed
    manager = logging.Logger.manager
    loggers = [logging.getLogger(n) for n in list(manager.loggerDict)
               if n.split(".")[0] in ("distributed", "tornado")]
    old = {lg: lg.level for lg in loggers + [logging.getLogger("distributed")] if lg.level != logging.NOTSET}
    for lg in old:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in old.items():
            lg.setLevel(level)


def _connect(address: str):
    """A Client of the scheduler at address, or SweepStopped (none answers within
    CONNECT_TIMEOUT, or what answers is no scheduler) / SimulationError (not an address)."""
    from distributed import Client
    client = Client.__new__(Client)     # kept on failure, to close it (else its __del__ waits, then prints)
    try:
        client.__init__(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
        return client
    except Exception as e:  # noqa: BLE001 - a refused or timed-out connection, or not a scheduler
        with contextlib.suppress(Exception):
            client.close(timeout=1)
        if isinstance(e, ValueError):   # an unknown scheme, no port, ...
            raise SimulationError(f"--scheduler {address!r}: {e}") from None
        cause = (f"none answered within {CONNECT_TIMEOUT:g} s" if isinstance(e, OSError)
                 else f"what answered is not a Dask scheduler: {type(e).__name__}: {str(e)[:80]}")
        raise SweepStopped(f"cannot reach a Dask scheduler at {address} ({cause}); check --scheduler") from None


def _lost(client, e: BaseException) -> bool:
    return getattr(e, "reason", None) == "scheduler-connection-lost" or getattr(client, "status", "") != "running"


def _run_dask(sweep: _Sweep, todo: list[dict], workers, client, dashboard, conclude):
    """The cases on Dask: on client's cluster, or (client None) on a LocalCluster of our own."""
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
    except ImportError as e:
        raise SweepStopped(f"{e.name or e} is not installed: pip install -e '.[sweep]', or run the cases here with "
                           "--workers 0") from None
    cluster = None
    pending: dict = {}
    events: list[dict] = []
    done = False
    try:
        if client is None:
            n = min(workers or os.cpu_count() or 1, len(todo))
            with dask.config.set(QUIET_WORKERS), _sigint_ignored():
                try:
                    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=dashboard or ":0",
                                           scheduler_kwargs={"dashboard": dashboard is not None},
                                           silence_logs=logging.CRITICAL + 1, preload=[__name__])
                    client = Client(cluster, set_as_default=False)
                except Exception as e:  # noqa: BLE001 - no processes, no ports, a bad --dashboard ...
                    raise sweep.stopped(SweepStopped, f"cannot start a local Dask cluster ({type(e).__name__}: "
                                        f"{e})", "not run") from None
        with contextlib.suppress(Exception):
            client.subscribe_topic("all", lambda event: events.append(event[1]))
        address = client.scheduler.address
        for spec in todo:
            key = f"umpcosim-case-{spec['name']}-{spec['sweep_id']}"
            pending[client.submit(_run_task, spec, key=key, pure=False)] = spec
        for future in as_completed(list(pending), loop=client.loop):
            spec = pending.pop(future)
            try:
                result = future.result()
            except Exception as e:  # noqa: BLE001 - the workers died, or the task could not run
                if _lost(client, e):
                    raise _SchedulerLost(address) from None
                result = _task_failed(spec, e)
            finally:
                future.release()    # a finished case is never run again, whatever its worker does next
            del future
            sweep.take(spec, result)
        conclude(client)
        done = True
    finally:
        sweep.lost_workers = [e["worker"] for e in events if isinstance(e, dict)
                              and e.get("action") == "remove-worker" and not e.get("expected")]
        with contextlib.suppress(Exception):
            client.unsubscribe_topic("all")
        if pending and client.status == "running":
            with contextlib.suppress(Exception):
                client.cancel(list(pending))    # queued cases do not start; running ones finish whole
        pending.clear()
        if cluster is not None:
            if not done:
                _kill_workers(cluster)
            with contextlib.suppress(Exception):
                client.close(timeout=None if done else 2)
            with contextlib.suppress(Exception):
                cluster.close(timeout=None if done else 2)


def _kill_workers(cluster) -> None:
    """End our LocalCluster's worker processes at once (SIGKILL) when the sweep stops: a case
    runs in a worker thread, which nothing else stops (closing the cluster waits for it, then
    leaves the process running: an exit that hangs ~10 s). Each Nanny is marked as closing first,
    so that it does not start a new worker. What a killed case leaves is its temporary folder."""
    try:
        from distributed.core import Status
        nannies = list(cluster.workers.values())
    except Exception:  # noqa: BLE001 - another Dask: cluster.close's own timeout then
        return
    for nanny in nannies:
        with contextlib.suppress(Exception):
            nanny.status = Status.closing_gracefully
            os.kill(nanny.pid, signal.SIGKILL)


# -- the table and the plots -------------------------------------------------------------------
def write_table(rows: list[dict], grid, path: Path) -> None:
    """sweep.csv, replaced whole (written beside it, then moved onto it)."""
    names = [n for n, _ in grid]
    columns = ["case", "status"] + names + METRIC_COLUMNS + FIXED_COLUMNS
    with _replacing(Path(path)) as tmp, open(tmp, "w", newline="") as f:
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


def plot_overlays(rows: list[dict], specs: list[dict], out: Path) -> list[Path]:
    """trajectories.png and cable_shapes.png: the finished cases overlaid."""
    from .plots import plot_cable_shape, plot_trajectory
    ok = [(s, r) for s, r in zip(specs, rows) if r["status"] == "ok"]
    if not ok:
        return []
    runs, shapes = [], []
    for spec, _row in ok:
        t, data, columns, last = read_series(spec["out"])
        runs.append((label(spec["values"]), t, data, columns))
        shapes.append((label(spec["values"]), last))
    colour_by = _colour_by([r for _s, r in ok], list(ok[0][0]["values"]))
    with _replacing(out / "trajectories.png") as tmp:
        plot_trajectory(runs, tmp, colour_by)
    with _replacing(out / "cable_shapes.png") as tmp:
        plot_cable_shape(shapes, tmp, colour_by)
    return [out / "trajectories.png", out / "cable_shapes.png"]


def _colour_by(rows: list[dict], names: list[str]):
    """What overlaid cases are coloured by when there are too many for a legend (plots.MAX_LEGEND):
    (axis label, value per row) of the numeric swept parameter with the most distinct values,
    or None (the cases' order)."""
    best = None
    for name in names:
        values = [r[name] for r in rows]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            if best is None or len(set(values)) > len(set(best[1])):
                best = (name, values)
    if best is None:
        return None
    rest = " (other swept parameters not shown)" if len(names) > 1 else ""
    return _axis_label(best[0]) + rest, best[1]


def _axis_label(name: str) -> str:
    """`platform.net_buoyancy (N)`: a swept parameter with its declared unit."""
    from .physics import interface
    short = name.split(".", 1)[-1] if name.split(".", 1)[0] in ("platform", "cable", "rotor") else name
    units = {v.unit for vs in interface.COMPONENTS.values() for v in vs if v.name == short}
    unit = units.pop() if len(units) == 1 else ""
    return f"{name} ({unit})" if unit and unit != "1" else name


def _window_text(specs: list[dict]) -> str:
    """What the cases' means are over, named as a run's summary names it (summary.json's
    `summary_window`): `last 100 s` for runs of 100 s or more, `whole run` for shorter ones."""
    from . import ssp
    from .runner import SSP_DIR
    stops = {s["stop_time"] for s in specs}
    if None in stops:
        stops = (stops - {None}) | {ssp.read_ssd(SSP_DIR).stop_time}
    return ("last 100 s" if min(stops) >= 100.0 - 1e-9 else "whole run" if max(stops) < 100.0 - 1e-9
            else "last 100 s or whole run")


def plot_parameters(rows: list[dict], grid, specs: list[dict], out: Path) -> list[Path]:
    """offset_roll_vs_<name>.png: final X offset and mean roll against each swept parameter."""
    from .plots import one_line_warnings
    ok = [(s, r) for s, r in zip(specs, rows) if r["status"] == "ok"]
    written = []
    if not ok:
        return written
    for name in [n for n, _ in grid]:
        path = out / f"offset_roll_vs_{re.sub(r'[^A-Za-z0-9._+-]', '_', name)}.png"
        with one_line_warnings(path):
            _plot_parameter(name, grid, specs, ok, path)
        written.append(path)
    return written


def _plot_parameter(name: str, grid, specs: list[dict], ok: list, path: Path) -> None:
    """offset_roll_vs_<name>.png: one line per combination of the other swept parameters, at
    most MAX_LEGEND of them labelled (the legend says how many there are)."""
    from .plots import MAX_LEGEND, plt        # pyplot with the non-interactive backend plots.py selects
    names = [n for n, _ in grid]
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
    for ax, what in zip(axes, ("final X offset (m)", f"mean roll, {_window_text(specs)} (deg)")):
        ax.set_xlabel(_axis_label(name))
        ax.set_ylabel(what)
        ax.grid(alpha=0.3)
        if ticks is not None:
            ax.set_xticks(range(len(ticks)), ticks)
        if others:
            handles, texts = ax.get_legend_handles_labels()
            more = len(handles) > MAX_LEGEND
            ax.legend(handles[:MAX_LEGEND], texts[:MAX_LEGEND], fontsize=8,
                      title=f"{MAX_LEGEND} of {len(handles)} shown" if more else None, title_fontsize=8)
    fig.suptitle(f"Final offset and mean roll against {name}")
    fig.tight_layout()
    try:
        with _replacing(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)


__all__ = ["parse_grid", "expand", "case_name", "validate", "run_one", "run_sweep", "write_table", "read_table",
           "read_series", "plot_overlays", "plot_parameters", "METRIC_COLUMNS", "POSE"]
