"""Ctrl-C (and SIGTERM, SIGHUP) that stops a run between two steps instead of inside an FMU.

pythonfmu runs each FMU's Python code in this process's interpreter, so a KeyboardInterrupt
raised at an arbitrary point lands inside an FMU call (pythonfmu reports it as a fatal error of
that FMU), inside numba's compiled code (a SystemError), or in the middle of a row of
results.csv. While `deferred()` is active (the master's step loop, the reference's chunks), the
first SIGINT only sets a flag, which the loop reads between steps (`requested()`), and the run
ends cleanly with `Interrupted`; a third SIGINT ends the process at once (exit status 130).
Outside it, SIGINT raises KeyboardInterrupt as usual.

SIGTERM (`kill PID`, a batch system ending a job) and SIGHUP (the terminal closed) are handled
the same way (a signal that was ignored when the process started, as under nohup, stays
ignored); the command then ends with the conventional status 128 + the signal's number
(`exit_status()`: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP), and says which signal
(`what()`: "interrupted", "interrupted by SIGTERM", "interrupted by SIGHUP").
"""
from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))
_state = {"defer": 0, "count": 0, "signum": None}


def _handler(signum, frame):
    if not _state["count"]:
        _state["signum"] = signum       # the first signal of this stop says what stopped it
    _state["count"] += 1
    if not _state["defer"]:
        raise KeyboardInterrupt
    if _state["count"] >= 3:
        try:
            sys.stderr.write(f"umpcosim: {what()} (forced)\n")
            sys.stderr.flush()
        finally:
            os._exit(exit_status())


def note(signum: int) -> None:
    """Record the signal that stops the command, for another handler (which calls it for the
    first signal only)."""
    _state["signum"] = signum


def exit_status() -> int:
    """128 + the number of the signal that stopped the command (130 if none was noted)."""
    return 128 + int(_state["signum"] or signal.SIGINT)


def what() -> str:
    """"interrupted" (SIGINT, or none noted), else "interrupted by SIGTERM" and so on."""
    signum = _state["signum"]
    if signum is None or signum == signal.SIGINT:
        return "interrupted"
    return f"interrupted by {signal.Signals(signum).name}"


def stopped(t: float):
    """The Interrupted error of a run stopped by a signal at time t (its exit status the
    signal's, exit_status())."""
    from .errors import Interrupted
    error = Interrupted(f"{what()} at t = {t:g} s")
    error.exit_status = exit_status()
    return error


def requested() -> bool:
    """A SIGINT arrived while deferred."""
    return _state["count"] > 0


def deferring() -> bool:
    """Inside deferred(): an interrupt must be requested, never raised."""
    return _state["defer"] > 0


def request() -> None:
    """Ask the deferred loop to stop at its next check (for another SIGINT handler)."""
    _state["count"] = max(_state["count"], 1)


def _ours(signum) -> bool:
    """Whether this module handles `signum` now or may take it over (not an ignored signal)."""
    return signal.getsignal(signum) is not signal.SIG_IGN


@contextmanager
def deferred():
    """SIGINT (SIGTERM, SIGHUP) sets requested() instead of raising, in this block (main thread
    only; elsewhere a no-op: signals reach the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    own = previous[signal.SIGINT] is _handler
    if not own:
        _state["count"] = 0             # (the signal another handler noted stays: a sweep's)
    taken = [s for s in SIGNALS if previous[s] is not _handler and (s == signal.SIGINT or _ours(s))]
    for s in taken:
        signal.signal(s, _handler)
    _state["defer"] += 1
    try:
        yield
    finally:
        _state["defer"] -= 1
        for s in taken:
            old = previous[s]
            signal.signal(s, old if old is not None else
                          signal.default_int_handler if s == signal.SIGINT else signal.SIG_DFL)


def install():
    """For the command line: SIGINT, and SIGTERM and SIGHUP unless ignored, handled by this
    module for the whole process."""
    _state["count"] = 0
    _state["signum"] = None
    for s in SIGNALS:
        if s == signal.SIGINT or _ours(s):
            signal.signal(s, _handler)
