"""The time grid of a run and the recorder of its rows (results.csv and what is kept in memory).

A run steps on the integer grid t_k = t0 + k*h, k = 0..n_steps, and records a row every
`every` steps and always the last one, so the final state is in every result whatever the
output interval. The recorder writes results.csv in blocks of whole rows: a write that fails
(a full disk) is undone by truncating the file to the end of the last whole block, so the file
always ends on a whole row, and the error names the file, the cause and the last time in it.
"""
from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import OutputError, SimulationError

MAX_KEPT = 200_000    # rows of the in-memory trajectory (a longer run keeps every n-th row)
WINDOW = 100.0        # s kept at full resolution at the end, for the summary
FLUSH_SECONDS = 1.0   # results.csv is written at least this often (wall time)
FLUSH_BYTES = 1 << 20
BLOCK = 256           # rows formatted and written together


class GridError(SimulationError):
    """A time option that cannot make a grid; the message names the option and the value."""


def positive_seconds(name: str, value) -> float:
    """value as a positive finite number of seconds, or GridError naming `name`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise GridError(f"{name} {value!r} is not a number of seconds") from None
    if not (math.isfinite(v) and v > 0):
        raise GridError(f"{name} {value!r} must be a positive, finite number of seconds")
    return v


# the macro steps a run takes: below MIN_STEP the grid's times run out of digits (and the rows of
# 100 s out of an integer); MAX_STEP (11.6 days) is far above any step the FMUs take (the cable
# refuses a step of more than 20000 internal steps) and far below where counting them overflows
MIN_STEP, MAX_STEP = 1e-9, 1e6
MAX_STEPS = 2 ** 53   # the steps a grid can count exactly (t_k = t0 + k h, k a float's integer)


def whole_steps(name: str, interval: float, h: float, unit: str = "steps") -> int:
    """interval / h when it is a whole number (to 1e-9 relative), else GridError; `unit` names
    what h is in the message ("steps", "output intervals"). A ratio beyond MAX_STEPS (or one that
    overflows) is a GridError too."""
    ratio = interval / h
    if not ratio <= MAX_STEPS:
        raise GridError(f"{name} {interval:g} s is more {unit} of {h:g} s than a run can count "
                        f"(at most 2^53 = {MAX_STEPS:.3g}): choose a shorter time or a longer step")
    m = round(ratio)
    if m < 1 or not math.isclose(m * h, interval, rel_tol=1e-9, abs_tol=0.0):
        below, above = max(1, math.floor(ratio)), max(1, math.ceil(ratio))
        options = sorted({below * h, above * h})
        raise GridError(f"{name} {interval:g} s is not a whole number of {unit} of {h:g} s "
                        f"(the nearest are {' and '.join(f'{o:g} s' for o in options)})")
    return int(m)


@dataclass(frozen=True)
class TimeGrid:
    """t_k = t0 + k*h for k = 0..n_steps; rows at every `every`-th step and at the last."""

    t0: float
    h: float
    n_steps: int
    every: int = 1

    @classmethod
    def make(cls, t0: float, stop: float, h: float, output_interval: float | None = None,
             names: tuple[str, str, str] = ("stop time", "step", "output interval")) -> "TimeGrid":
        """Check the options and build the grid; GridError names the option that is wrong."""
        stop_name, step_name, interval_name = names
        h = positive_seconds(step_name, h)
        if not MIN_STEP <= h <= MAX_STEP:
            raise GridError(f"{step_name} {h:g} s is {'shorter' if h < MIN_STEP else 'longer'} than any step a run "
                            f"takes (from {MIN_STEP:g} s to {MAX_STEP:g} s)")
        try:
            stop = float(stop)
        except (TypeError, ValueError):
            raise GridError(f"{stop_name} {stop!r} is not a number of seconds") from None
        if not math.isfinite(stop) or stop <= t0:
            raise GridError(f"{stop_name} {stop!r} must be a finite time after the start time {t0:g} s")
        n_steps = whole_steps(stop_name + f" (after the start {t0:g} s)" if t0 else stop_name, stop - t0, h)
        every = 1
        if output_interval is not None:
            every = whole_steps(interval_name, positive_seconds(interval_name, output_interval), h)
        return cls(t0, h, n_steps, every)

    @property
    def stop(self) -> float:
        return self.time(self.n_steps)

    def time(self, k: int) -> float:
        return self.t0 + k * self.h

    def is_row(self, k: int) -> bool:
        return k % self.every == 0 or k == self.n_steps

    @property
    def n_rows(self) -> int:
        return self.n_steps // self.every + 1 + (self.n_steps % self.every != 0)

    def interval_steps(self, name: str, interval) -> int:
        """Steps in `interval` (s), which must be a whole number of output intervals (GridError
        naming `name` otherwise): where a run can be checkpointed."""
        unit = "output intervals" if self.every > 1 else "steps"
        return self.every * whole_steps(name, positive_seconds(name, interval), self.h * self.every, unit)


def _output_error(message: str, cause: OSError, path) -> OutputError:
    error = OutputError(message)
    error.errno, error.filename = cause.errno, str(path)
    return error


def results_problem(path: str | Path, saved: dict) -> str | None:
    """What keeps a run from resuming into results.csv at `path` from the checkpoint `saved`
    (umpcosim.master.load_checkpoint), or None. The resumed run writes on from the checkpoint's
    byte offset, so the file must still hold the run's header and every row up to it, the last
    of them whole and of the checkpoint's time: a file cut short (a partial copy, a hand edit)
    is refused instead of being padded with NUL bytes up to that offset."""
    path = Path(path)
    n, last_time = saved["csv_bytes"], saved["last_time"]
    columns = saved["settings"].get("columns") or []
    upto = f"the checkpoint continues after its row of t = {last_time:g} s, at byte {n}"
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            header = f.readline(1 << 20)
            f.seek(max(0, n - (1 << 16)))
            tail = f.read(min(n, 1 << 16))
    except FileNotFoundError:
        return f"{path.name} is missing ({upto})"
    except OSError as e:
        return f"cannot read {path.name} ({e.strerror or e})"
    if size < n:
        return f"{path.name} has {size} bytes, fewer than the checkpoint's rows take ({upto}): it was cut short"
    if header != ("time," + ",".join(columns) + "\n").encode():
        return f"{path.name} does not begin with this run's header line"
    fields = tail[:-1].rsplit(b"\n", 1)[-1].split(b",") if tail.endswith(b"\n") else []
    try:
        same = len(fields) == len(columns) + 1 and float(fields[0]) == float(f"{last_time:.12g}")
    except ValueError:
        same = False
    if not same:
        return f"{path.name} does not hold the checkpoint's last row where it should ({upto}): it was altered"
    return None


@dataclass(frozen=True)
class Result:
    """What a run (or the part of it before a failure) recorded.

    time (k,), data (k, len(columns)): the kept columns, at most MAX_KEPT rows (every n-th);
    window_time, window_data: the last WINDOW s of them at full resolution; last: the last row,
    every column; all_columns: every column of results.csv; rows: rows recorded; monitor: the
    totals of the recorder's monitor over every row (e.g. umpcosim.design), or None.
    Also readable as a mapping (result["time"]), as the runs' dictionaries were."""

    time: np.ndarray
    columns: list
    data: np.ndarray
    window_time: np.ndarray
    window_data: np.ndarray
    last: dict
    all_columns: list
    rows: int
    monitor: dict | None = None

    def __getitem__(self, key: str):
        return getattr(self, key)

    def get(self, key: str, default=None):
        return getattr(self, key, default)


class Recorder:
    """Rows of a run: every column to results.csv (blocks of whole rows), and in memory the kept
    columns (at most MAX_KEPT rows: every stride-th row), the last WINDOW s of them at full
    resolution and the last row whole; and every row to a monitor, if one is given (a factory
    taking the columns, whose instances have add(t, row), totals(), state() -> float64 array and
    restore(array): running statistics of the whole run, in constant memory).

    state()/restore() give and take what a checkpoint needs to continue exactly."""

    def __init__(self, grid: TimeGrid, columns: list[str], keep: list[str], csv_path: str | Path | None = None,
                 monitor=None):
        self.grid, self.columns = grid, list(columns)
        self.monitor = monitor(self.columns) if monitor is not None else None
        self.keep = [c for c in keep if c in self.columns]
        self.keep_idx = np.array([self.columns.index(c) for c in self.keep], dtype=np.intp)
        self.stride = max(1, -(-grid.n_rows // MAX_KEPT))
        self.kept = np.full((-(-grid.n_rows // self.stride), len(self.keep)), np.nan)
        self.kept_t = np.full(self.kept.shape[0], np.nan)
        self.n_win = min(grid.n_rows, math.ceil(WINDOW / (grid.every * grid.h)) + 1)
        self.win = np.full((self.n_win, len(self.keep)), np.nan)
        self.win_t = np.full(self.n_win, np.nan)
        self.row = np.full(len(self.columns), np.nan)
        self.rows = 0
        self.last_time = math.nan      # time of the last row recorded
        self.csv_path = Path(csv_path) if csv_path is not None else None
        self._fh = None
        self._pending: list[str] = []
        self._pending_bytes = 0
        self._good_bytes = 0           # length of results.csv up to its last whole written block
        self._good_time = math.nan     # time of the last row in it
        self._last_flush = time.perf_counter()
        self._fmt = ",".join(["%.12g"] * (len(self.columns) + 1)) + "\n"
        # rows wait in a block (time first) until it is full, a second has passed or anything
        # reads the recorder; then the block goes to memory, the monitor and the CSV at once
        self._block = np.empty((BLOCK, len(self.columns) + 1))
        self._in_block = 0
        self._fmt_block = {BLOCK: self._fmt * BLOCK}

    # -- the file ------------------------------------------------------------------------------
    def open(self, resume_bytes: int | None = None):
        if self.csv_path is None:
            return
        try:
            if resume_bytes is None:
                self._fh = open(self.csv_path, "wb", buffering=0)
                self._write(("time," + ",".join(self.columns) + "\n").encode())
            else:
                self._fh = open(self.csv_path, "r+b", buffering=0)
                self._fh.truncate(resume_bytes)
                self._fh.seek(resume_bytes)
                self._good_bytes = resume_bytes
        except OSError as e:
            raise _output_error(f"cannot write {self.csv_path}: {e.strerror or e}", e, self.csv_path) from None

    def _write(self, data: bytes):
        try:
            view = memoryview(data)
            while view:
                n = self._fh.write(view)
                view = view[n:]
        except OSError as e:
            try:
                self._fh.truncate(self._good_bytes)
            except OSError:
                pass
            upto = (f"it holds the rows up to t = {self._good_time:g} s" if math.isfinite(self._good_time)
                    else "it holds no rows")
            raise _output_error(f"cannot write {self.csv_path}: {e.strerror or e} ({upto})", e, self.csv_path) from None
        self._good_bytes += len(data)

    def flush(self):
        self._drain()
        if self._fh is not None and self._pending:
            data = "".join(self._pending).encode()
            self._pending.clear()
            self._pending_bytes = 0
            self._write(data)
            self._good_time = self.last_time
        self._last_flush = time.perf_counter()

    def tell(self) -> int:
        """Bytes of results.csv once everything recorded so far is written (after flush())."""
        return self._good_bytes

    def close(self):
        if self._fh is not None:
            try:
                self.flush()
            finally:
                self._fh.close()
                self._fh = None

    # -- rows ----------------------------------------------------------------------------------
    def add(self, t: float, row: np.ndarray):
        """Record one row (all columns, in order) at time t."""
        i = self._in_block
        block = self._block[i]
        block[0] = t
        block[1:] = row
        self._in_block = i + 1
        self.rows += 1
        self.last_time = t
        if i + 1 == BLOCK or time.perf_counter() - self._last_flush > FLUSH_SECONDS:
            self._drain()
            if self._pending_bytes > FLUSH_BYTES or time.perf_counter() - self._last_flush > FLUSH_SECONDS:
                self.flush()

    def _drain(self):
        """The rows waiting in the block to the kept rows, the window, the last row, the monitor
        and (formatted, all at once) the CSV lines waiting to be written."""
        n = self._in_block
        if not n:
            return
        self._in_block = 0
        block = self._block[:n]
        first = self.rows - n                       # index of the block's first row in the run
        numbers = np.arange(first, self.rows)
        keep = block[:, 1:][:, self.keep_idx]
        strided = numbers % self.stride == 0
        self.kept[numbers[strided] // self.stride] = keep[strided]
        self.kept_t[numbers[strided] // self.stride] = block[strided, 0]
        last = slice(max(0, n - self.n_win), n)     # (a block longer than the window: its end)
        self.win[numbers[last] % self.n_win], self.win_t[numbers[last] % self.n_win] = keep[last], block[last, 0]
        self.row[:] = block[-1, 1:]
        if self.monitor is not None:
            for t, row in zip(block[:, 0].tolist(), block[:, 1:]):
                self.monitor.add(t, row)
        if self._fh is not None:
            fmt = self._fmt_block.get(n) or self._fmt * n
            text = fmt % tuple(block.ravel().tolist())     # Python floats format faster than NumPy's
            self._pending.append(text)
            self._pending_bytes += len(text)

    @contextmanager
    def session(self, t0: float):
        """The block that records a run: results.csv is closed (whole rows) when it ends; a run
        that ends with a SimulationError carries what was recorded (attach)."""
        try:
            yield self
            self.close()
        except SimulationError as e:
            self.attach(e, t0)
            raise

    def attach(self, error: SimulationError, t0: float) -> None:
        """For a run that ends with `error`: close results.csv (whole rows; a second failure to
        write is not raised again) and give the error what was recorded and the time it got to."""
        try:
            self.close()
        except SimulationError:
            pass
        error.result = self.result() if self.rows else None
        error.time = self.last_time if self.rows else t0

    def result(self) -> Result:
        """The rows recorded so far (a failed run's result ends where it failed)."""
        self._drain()
        n_kept = -(-self.rows // self.stride)
        n = min(self.rows, self.n_win)
        order = np.argsort(self.win_t[:n])
        return Result(time=self.kept_t[:n_kept].copy(), columns=list(self.keep), data=self.kept[:n_kept].copy(),
                      window_time=self.win_t[order], window_data=self.win[order],
                      last=dict(zip(self.columns, self.row.tolist())), all_columns=list(self.columns),
                      rows=self.rows, monitor=self.monitor.totals() if self.monitor is not None else None)

    def state(self) -> dict:
        self._drain()
        return {"rows": self.rows, "kept": self.kept[:-(-self.rows // self.stride)].copy(),
                "kept_t": self.kept_t[:-(-self.rows // self.stride)].copy(),
                "window": (self.win.copy(), self.win_t.copy()), "row": self.row.copy(),
                "last_time": self.last_time, "csv_bytes": self.tell(),
                "monitor": self.monitor.state() if self.monitor is not None else np.zeros(0)}

    def restore(self, saved: dict):
        self._in_block = 0
        self.rows = saved["rows"]
        self.kept[:len(saved["kept"])] = saved["kept"]
        self.kept_t[:len(saved["kept_t"])] = saved["kept_t"]
        self.win[:], self.win_t[:] = saved["window"]
        self.row[:] = saved["row"]
        if self.monitor is not None:
            self.monitor.restore(saved["monitor"])
        self.last_time = self._good_time = saved["last_time"]
