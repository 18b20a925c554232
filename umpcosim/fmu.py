"""One FMI 2.0 co-simulation FMU driven through fmpy: load, instantiate with a capturing
logger, get/set by name, free. Used by the master, the tests and the benchmarks."""
from __future__ import annotations

import atexit
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)

STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]

__all__ = ["FmuInstance", "FMICallException", "RealIO", "STATUS", "warning_kind"]

# a number standing alone (not a digit inside a name such as cable2, x1 or shape[3]): 5, -0.25, 1.5e+05, nan, inf
_NUMBER = re.compile(r"(?<![\w.[])[-+]?(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?|nan|inf)(?![\w])")
MAX_WARNING_KINDS = 100       # kinds kept per instance; further kinds are counted together


def warning_kind(text: str) -> str:
    """The kind of a logged message: its text with every number replaced by "#", so that the
    same warning at other times and values is counted as one ("top tension # N exceeds
    breaking_load = # N at t = # s")."""
    return _NUMBER.sub("#", text)


_EXTRACTED: dict[tuple, str] = {}
_WORKDIR: list[tuple[int, Path]] = []    # (the process that made it, the folder)
_LIVE: set = set()   # instances not freed yet (strong references: their C side lives on anyway)


def exit_process(code: int) -> None:
    """End the process with `code`: Python's exit handlers first (live FMU instances are freed,
    temporary folders removed, files flushed), then os._exit, past two faults of a normal exit.
    pythonfmu's shared library keeps interpreter state in a static shared_ptr, and its library
    destructor (finalizePythonInterpreter) resets it after the C++ exit handlers have already
    destroyed it: a use-after-free that can corrupt the heap ("corrupted double-linked list",
    SIGABRT after all work is done; valgrind shows the invalid read in finalizePythonInterpreter,
    of a block freed in __run_exit_handlers; upstream NTNU-IHB/PythonFMU issue 228). And a normal
    exit (sys.exit) let CPython end `umpcosim modes`, stopped by SIGTERM or SIGHUP, with SIGINT:
    status -2 instead of 143 or 129 in 16 of 80 tries, though the interrupt had been caught and
    said (0 of 70 this way; tests/test_cli.py)."""
    atexit._run_exitfuncs()
    end_now(code)


def end_now(code: int) -> None:
    """Free every live FMU instance, flush stdout and stderr and end the process at once
    (os._exit: no further exit handlers, no C destructors). For exit_process and for an exit
    handler of its own (a Dask worker's, umpcosim.sweeps.cases)."""
    _free_live_instances()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):    # AttributeError: None, a stream closed at the start
            pass
    os._exit(code)


@atexit.register
def _free_live_instances():
    """Free every instance still alive before the interpreter shuts down: a pythonfmu instance
    destroyed after Python's finalisation corrupts the heap ("corrupted double-linked list")."""
    for instance in list(_LIVE):
        instance.free()


def extracted(path: Path) -> str:
    """The folder an FMU is unzipped in, extracted on first use per (process, path, size, mtime)
    and removed when that process exits. Instances of one FMU share it (pythonfmu reads only).

    A forked process gets a folder of its own: it must neither unzip over the libraries its
    parent has loaded nor remove its parent's folder when it exits."""
    if _WORKDIR and _WORKDIR[0][0] != os.getpid():
        _WORKDIR.clear()
        _EXTRACTED.clear()
    st = Path(path).stat()
    key = (str(Path(path).resolve()), st.st_size, st.st_mtime_ns)
    if key not in _EXTRACTED or not Path(_EXTRACTED[key]).is_dir():
        if not _WORKDIR:
            _WORKDIR.append((os.getpid(), Path(tempfile.mkdtemp(prefix="umpcosim_fmus_"))))
            atexit.register(_remove_workdir, *_WORKDIR[0])
        target = _WORKDIR[0][1] / f"{Path(path).stem}_{len(_EXTRACTED)}"
        _EXTRACTED[key] = extract(str(path), unzipdir=str(target))
    return _EXTRACTED[key]


def _remove_workdir(pid: int, folder: Path) -> None:
    """At exit, the unzipped FMUs of the process that unzipped them (not of a forked child)."""
    if os.getpid() == pid:
        shutil.rmtree(folder, True)


class FmuInstance:
    """An FMU and, once instantiated, one instance of it.

    `messages` collects what the FMU logs, as "[status] text" (the last 100 to 200); `problem()`
    is the last one that is not OK. `warnings` counts every message logged at warning status by
    kind (warning_kind): {kind: {"message": the first, "count", "first_time_s"}}, the time being
    `clock[0]` when it was logged, to 12 digits as in results.csv (a one-element list the master shares between its units and
    keeps at the end of the step under way; None: no time is known). Use as a context manager to instantiate into a temporary folder and free
    the instance (and the folder) on exit, errors included.
    """

    def __init__(self, path: str | Path, name: str):
        self.path, self.name = Path(path), name
        self.md = read_model_description(self.path)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.feedthrough = any(u.dependencies for u in self.md.outputs)
        self.fmu: FMU2Slave | None = None
        self.messages: list[str] = []
        self.warnings: dict[str, dict] = {}
        self.clock: list[float] | None = None

    # -- life cycle ------------------------------------------------------------------------
    def instantiate(self):
        """Create one instance; the FMU is extracted once per process and file version."""
        unzip = extracted(self.path)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.name)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        callbacks.allocateMemory = defaultCallbacks.allocateMemory
        callbacks.freeMemory = defaultCallbacks.freeMemory
        # No fmpy.logging.addLoggerProxy: it keeps one global pointer to the last Python logger,
        # so messages of all FMUs reach one callback and a freed callback may be called later.
        # pythonfmu passes each message whole, so no printf formatting is needed.
        self._callbacks = callbacks  # must outlive the instance
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        _LIVE.add(self)
        return self

    def _log(self, env, instance, status, category, message):
        text = message.decode("utf-8", "replace") if message else ""
        self.messages.append(f"[{STATUS[status] if 0 <= status < len(STATUS) else status}] {text}")
        if len(self.messages) > 200:
            del self.messages[:100]
        if status == 1:
            self._count_warning(text)

    def _count_warning(self, text: str):
        if text.startswith(f"{self.name}: "):
            text = text[len(self.name) + 2:]
        kind = warning_kind(text)
        seen = self.warnings.get(kind)
        if seen is None and len(self.warnings) >= MAX_WARNING_KINDS:
            kind = "\0more"          # not a kind any text gives
            seen = self.warnings.get(kind)
            text = f"more than {MAX_WARNING_KINDS} kinds of warning; the further kinds counted together, the first: {text}"
        if seen is None:
            self.warnings[kind] = {"message": text, "count": 1,
                                   "first_time_s": float(f"{self.clock[0]:.12g}") if self.clock else None}
        else:
            seen["count"] += 1

    def initialise(self, parameters: dict | None = None, start_time: float = 0.0, stop_time: float | None = None,
                   inputs: dict | None = None):
        """setupExperiment, parameters, initialisation mode (with inputs), exit."""
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        for k, v in (parameters or {}).items():
            self.set(k, v)
        self.fmu.enterInitializationMode()
        for k, v in (inputs or {}).items():
            self.set(k, v)
        self.fmu.exitInitializationMode()

    def free(self):
        """Terminate and free the instance; never raises. The shared library stays loaded:
        unloading pythonfmu's library while the interpreter that it used lives on is unsafe."""
        if self.fmu is not None:
            for call in (self.fmu.terminate, lambda: self.fmu.fmi2FreeInstance(self.fmu.component)):
                try:
                    call()
                except Exception:
                    pass
            self.fmu = None
        _LIVE.discard(self)

    def __enter__(self):
        if self.fmu is None:
            self.instantiate()
        return self

    def __exit__(self, *exc):
        self.free()

    # -- values ------------------------------------------------------------------------------
    def set(self, name: str, value):
        v = self.variables[name]
        vr = [v.valueReference]
        if v.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger(vr, [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def get(self, name: str):
        v = self.variables[name]
        vr = [v.valueReference]
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Boolean": self.fmu.getBoolean}.get(v.type, self.fmu.getString)
        return getter(vr)[0]

    def get_vector(self, base: str) -> np.ndarray:
        return np.array([self.get(f"{base}.{a}") for a in "xyz"])

    def set_vector(self, base: str, value):
        for a, x in zip("xyz", value):
            self.set(f"{base}.{a}", x)

    def record(self, names, n_steps: int, h: float, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Step n_steps times by h from t0; return the times and the named outputs at t0 and
        after every step ((n_steps + 1,), (n_steps + 1, len(names)))."""
        out = np.empty((n_steps + 1, len(names)))
        out[0] = [self.get(k) for k in names]
        for k in range(n_steps):
            self.fmu.doStep(t0 + k * h, h)
            out[k + 1] = [self.get(x) for x in names]
        return t0 + np.arange(n_steps + 1) * h, out

    def problem(self) -> str | None:
        """The last message that is not OK, as "[status] text", or None."""
        bad = [m for m in self.messages if not m.startswith("[ok]")]
        return bad[-1] if bad else None

    def problem_text(self) -> str | None:
        """problem() without the status tag and the instance-name prefix the FMUs put first."""
        p = self.problem()
        if p is None:
            return None
        text = p.split("] ", 1)[-1]
        return text[len(self.name) + 2:] if text.startswith(f"{self.name}: ") else text

    def real_io(self, names: list[str]) -> "RealIO":
        return RealIO(self, names)


class RealIO:
    """getReal/setReal on a fixed list of Real variables, without per-call allocation, calling the
    FMU's functions directly (fmpy's checked wrappers cost more than the call itself on the hot
    path); a status above warning raises FMICallException as fmpy would."""

    def __init__(self, unit: FmuInstance, names: list[str]):
        self.unit, self.names, self.n = unit, list(names), len(names)
        self.vr = (fmi2ValueReference * self.n)(*[unit.variables[n].valueReference for n in names])
        self.buf = (fmi2Real * self.n)()
        self.np = np.ctypeslib.as_array(self.buf) if self.n else np.zeros(0)
        self._get = unit.fmu._functions["fmi2GetReal"]
        self._set = unit.fmu._functions["fmi2SetReal"]
        self._component = unit.fmu.component

    def get(self) -> np.ndarray:
        if self.n:
            status = self._get(self._component, self.vr, self.n, self.buf)
            if status > 1:
                raise FMICallException(function="fmi2GetReal", status=status)
        return self.np

    def set(self, values):
        if self.n:
            self.np[:] = values
            self.send()

    def send(self):
        """setReal of the values in the buffer (`np`, written by the caller)."""
        if self.n:
            status = self._set(self._component, self.vr, self.n, self.buf)
            if status > 1:
                raise FMICallException(function="fmi2SetReal", status=status)


def do_step(unit: FmuInstance):
    """The FMU's fmi2DoStep as a function (t, h) that raises FMICallException above warning."""
    raw, component = unit.fmu._functions["fmi2DoStep"], unit.fmu.component

    def step(t: float, h: float):
        status = raw(component, t, h, 1)
        if status > 1:
            raise FMICallException(function="fmi2DoStep", status=status)
    return step
