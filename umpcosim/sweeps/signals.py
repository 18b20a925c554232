"""Signals and faults of a sweep: its exceptions (SweepStopped, SweepInterrupted), the write
errors that are the storage's and not a case's, and Ctrl-C, SIGTERM and SIGHUP while it runs
(raised only once the main thread is out of any FMU)."""
from __future__ import annotations

import contextlib
import errno
import os
import signal
import threading

from .. import interrupt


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


# Set by the first Ctrl-C during run_sweep (see _interrupts). A case that runs in this process
# checks it: pythonfmu turns a KeyboardInterrupt raised inside an FMU's Python code into a fatal
# FMI status, which would otherwise be recorded as the case's own failure.
_INTERRUPTED = threading.Event()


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
