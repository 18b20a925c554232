"""The claim of a sweep on its output folder: sweep.json records the grid and the settings, a
folder of another sweep (unless overwritten) or of a run is refused, the folder is locked
while the sweep lasts, and what killed writers left is removed."""
from __future__ import annotations

import contextlib
import csv
import json
import shutil
from pathlib import Path

from .. import folders
from ..errors import SimulationError
from .cases import LEGACY_SETTINGS
from .files import (_TMP_FILE, CASE_FILE, OLD_PREFIX, OVERLAY_PLOTS, PARAMETER_PLOTS, SWEEP_FILE, TABLE_FILE, TMP_PREFIX,
                    _cannot_write)
from .signals import SweepStopped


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
    from ..runner import RUN_FILES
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
    from .. import folders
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
        folders.write_whole(out / SWEEP_FILE, json.dumps(mine, indent=2))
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
