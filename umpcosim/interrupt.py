"""Ctrl-C that stops a run between two steps instead of inside an FMU.

pythonfmu runs each FMU's Python code in this process's interpreter, so a KeyboardInterrupt
raised at an arbitrary point lands inside an FMU call (pythonfmu reports it as a fatal error of
that FMU), inside numba's compiled code (a SystemError), or in the middle of a row of
results.csv. While `deferred()` is active (the master's step loop, the reference's chunks), the
first SIGINT only sets a flag, which the loop reads between steps (`requested()`), and the run
ends cleanly with `Interrupted`; a third SIGINT ends the process at once (exit status 130).
Outside it, SIGINT raises KeyboardInterrupt as usual.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

_state = {"defer": 0, "count": 0}


def _handler(signum, frame):
    _state["count"] += 1
    if not _state["defer"]:
        raise KeyboardInterrupt
    if _state["count"] >= 3:
        try:
            sys.stderr.write("umpcosim: interrupted (forced)\n")
            sys.stderr.flush()
        finally:
            os._exit(130)


def requested() -> bool:
    """A SIGINT arrived while deferred."""
    return _state["count"] > 0


def deferring() -> bool:
    """Inside deferred(): an interrupt must be requested, never raised."""
    return _state["defer"] > 0


def request() -> None:
    """Ask the deferred loop to stop at its next check (for another SIGINT handler)."""
    _state["count"] = max(_state["count"], 1)


@contextmanager
def deferred():
    """SIGINT sets requested() instead of raising, in this block (main thread only; elsewhere a
    no-op: signals reach the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    own = previous is _handler
    if not own:
        _state["count"] = 0
        signal.signal(signal.SIGINT, _handler)
    _state["defer"] += 1
    try:
        yield
    finally:
        _state["defer"] -= 1
        if not own:
            signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)


def install():
    """For the command line: SIGINT handled by this module for the whole process."""
    _state["count"] = 0
    signal.signal(signal.SIGINT, _handler)
