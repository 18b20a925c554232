"""One case of a sweep, as a worker runs it: into a temporary folder moved into place whole,
with its case.json (status, table row, error), or read back from an earlier run of the same
settings; a fault of the sweep's storage or of a worker becomes a row, never an exception."""
from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import shutil
import socket
import time
import traceback
from pathlib import Path

from .. import folders, ssp
from ..design import TABLE_KEYS as DESIGN_KEYS, WHOLE_RUN_TABLE_KEYS, table_entries
from ..errors import Interrupted, OutputError, SimulationError
from ..parameters import parse_value
from ..runner import DEFAULT_MOORING, DEFAULT_ROTOR
from ..ump import SUMMARY_COLUMNS
from .files import CASE_FILE, OLD_PREFIX, TMP_PREFIX, _cannot_write
from .signals import WRITE_ERRNOS, _INTERRUPTED
from .table import STATS, UNFINISHED


# -- one case (runs on a worker) ---------------------------------------------------------------
# what identifies a case (case.json's "settings"); a record from before --rotor and --start
# were sweep options has neither and was run with the paper's rotor from the paper's start
SETTINGS = ("case", "sets", "values", "stop_time", "step", "algorithm", "output_interval", "rotor", "start",
            "settle", "mooring")
LEGACY_SETTINGS = {"rotor": DEFAULT_ROTOR, "start": "paper", "settle": None, "mooring": DEFAULT_MOORING}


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

    from ..fmu import end_now
    atexit.register(end_now, 0)
    _WORKER_EXIT_REGISTERED.append(True)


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
    rotor, start, settle and mooring (as `run --rotor/--start/--settle/--mooring`; default paper, paper,
    None, single); sweep_id, started and resume (optional: see _standing_record). The case runs into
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
    from .. import fmu
    from ..runner import run_case, system_folder
    wall = time.perf_counter()
    summary, error = None, ""
    rotor, mooring = spec.get("rotor", DEFAULT_ROTOR), spec.get("mooring", DEFAULT_MOORING)
    try:
        summary = run_case(case=spec["case"], sets=spec["sets"], stop_time=spec["stop_time"], step=spec["step"],
                           algorithm=spec["algorithm"], out=tmp, output_interval=spec["output_interval"],
                           plots=spec["plots"], progress=False, overwrite=True, start=spec.get("start", "paper"),
                           settle=spec.get("settle"), system_path=None if (rotor, mooring) == (DEFAULT_ROTOR, DEFAULT_MOORING)
                           else system_folder(rotor, mooring))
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
            folders.write_whole(final / CASE_FILE, json.dumps(
                {"status": "error", "settings": _settings(spec), "row": row, "error": row["error"],
                 "sweep_id": spec.get("sweep_id"), "finished": time.time()}, indent=2))
    return _result(row, attempt=max(attempts, 1))
