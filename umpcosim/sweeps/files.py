"""The names of a sweep's files (case.json, sweep.json, sweep.csv, the comparison plots) and of
the temporary folders and files it writes under, and the user's names they stand for."""
from __future__ import annotations

import re
from pathlib import Path

CASE_FILE = "case.json"
SWEEP_FILE = "sweep.json"
TABLE_FILE = "sweep.csv"
TMP_PREFIX = ".tmp-"        # OUT/.tmp-<case>~<sweep id>~<pid>: a case being run
OLD_PREFIX = ".old-"        # OUT/.old-<case>~...: a case's earlier folder, moved aside to be removed
_TMP_FILE = re.compile(r"\.(.+)\.\d+-\d+\.tmp(\.[^.]*)?")    # .<stem>.<pid>-<n>.tmp<suffix>: _replacing's
OVERLAY_PLOTS = ("trajectories.png", "cable_shapes.png")
PARAMETER_PLOTS = "offset_roll_vs_*.png"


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
