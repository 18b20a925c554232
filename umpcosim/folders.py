"""An output folder used by one command at a time, and files written whole.

`lock(folder)`: the folder is locked for as long as the run, reference, modes or sweep that
writes it lives, by an OS lock (flock) on `FOLDER/.umpcosim.lock`, which the kernel releases
when the process ends, however it ends (a SIGKILL, a crash). A second command into the same
folder is refused at once (SimulationError, exit status 2), whatever the timing: the lock is
taken before the folder's files are looked at, and held until the last of them is written. The
lock file is removed when the lock is released (a process killed by SIGKILL leaves it behind,
unlocked; the next command takes it over). Taking it over is race-free: after flock, the file
locked must still be the one at that path (another process may have removed it between our
open and our flock), else we open it again. On a file system that has no locks (flock fails
with ENOLCK or EOPNOTSUPP: some network file systems) the command goes on unlocked.

`replacing(path)`: a temporary name beside path to write to, moved onto path in one step when
the block succeeds and removed when it fails (a full disk leaves no half-written file and no
temporary one).
"""
from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import threading
from pathlib import Path

from .errors import SimulationError

LOCK_FILE = ".umpcosim.lock"
# flock's errors on a file system that has no locks (some network file systems): no lock is
# taken there, and the command goes on as it did before folders were locked
UNLOCKABLE = frozenset({errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL})


class FolderLock:
    """A held lock on a folder (release() gives it up; the kernel does when the process ends)."""

    def __init__(self, folder: Path, fd: int):
        self.folder, self.fd = folder, fd

    @property
    def path(self) -> Path:
        return self.folder / LOCK_FILE

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)        # while still locked: a waiting process re-checks the path
        with contextlib.suppress(OSError):
            os.close(self.fd)
        self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def _holder(fd: int) -> str:
    """What the process holding the lock wrote into the lock file ("pid 123, run"), or ""."""
    with contextlib.suppress(OSError, ValueError):
        return os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
    return ""


def lock(folder: str | Path, what: str, option: str = "--out") -> FolderLock:
    """Lock `folder` (which must exist) for this process; `what` (run, reference, modes, sweep)
    is written into the lock file for the message another command gets. SimulationError (one
    line) if another process holds it, or the folder cannot be written."""
    folder = Path(folder)
    path = folder / LOCK_FILE
    for _ in range(100):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as e:
            raise SimulationError(f"{option} {folder}: cannot write there ({e.strerror or e})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno in UNLOCKABLE:       # a file system without locks: go on, unlocked
                return FolderLock(folder, fd)
            holder = _holder(fd)
            os.close(fd)
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise SimulationError(f"{option} {folder} is in use by another umpcosim command"
                                      f"{f' ({holder})' if holder else ''}, which is writing into it; wait "
                                      "for it to end, or choose another folder") from None
            raise SimulationError(f"{option} {folder}: cannot lock it ({e.strerror or e})") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if not same:                    # removed by its holder between our open and our flock
            os.close(fd)
            continue
        with contextlib.suppress(OSError):
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()}, {what}\n".encode(), 0)
        return FolderLock(folder, fd)
    raise SimulationError(f"{option} {folder}: cannot lock it (its lock file keeps being replaced)")


@contextlib.contextmanager
def replacing(path: str | Path):
    """A temporary name beside `path` (same suffix, so that matplotlib keeps the format) to
    write to; moved onto `path` in one step when the block succeeds, removed when it fails: a
    reader never sees a half-written file, and a full disk leaves none behind. An OSError that
    names no file or the temporary one is made to name `path`. The name, .STEM.PID-THREAD.tmpSUFFIX,
    is unique to the process and thread (a sweep writes from several threads; umpcosim.sweep
    recognises its leftovers by it)."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}-{threading.get_ident() % 10**6}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as e:
        if e.filename is None or e.filename == str(tmp):
            e.filename = str(path)
        raise
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def write_whole(path: str | Path, text: str) -> None:
    """`path` holds `text`, or (an OSError) what it held before."""
    with replacing(path) as tmp:
        tmp.write_text(text)
