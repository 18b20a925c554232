"""umpcosim.recording alone, against values worked by hand: the time grid, its option checks
and their messages, the recorder's rows in memory and in results.csv (blocks, flushes, a disk
that fills), its checkpoint state, and the check of a results.csv a run resumes into. No FMU
runs here: every test takes milliseconds."""
import errno
import math

import numpy as np
import pytest

from umpcosim import recording
from umpcosim.errors import OutputError, SimulationError
from umpcosim.recording import GridError, Recorder, Result, TimeGrid, positive_seconds, results_problem, whole_steps


def refused(call, *args, **kwargs) -> str:
    with pytest.raises(GridError) as info:
        call(*args, **kwargs)
    return str(info.value)


# -- positive_seconds ------------------------------------------------------------------------
def test_positive_seconds_takes_a_positive_finite_number_and_names_the_option_otherwise():
    assert positive_seconds("step", "0.5") == 0.5
    assert positive_seconds("step", 1e-300) == 1e-300
    assert type(positive_seconds("step", 2)) is float
    assert refused(positive_seconds, "step", "abc") == "step 'abc' is not a number of seconds"
    assert refused(positive_seconds, "step", None) == "step None is not a number of seconds"
    for bad, shown in ((0, "0"), (-1.5, "-1.5"), (math.inf, "inf"), (math.nan, "nan"), ("-inf", "'-inf'")):
        assert refused(positive_seconds, "step", bad) == f"step {shown} must be a positive, finite number of seconds"


# -- whole_steps -----------------------------------------------------------------------------
def test_whole_steps_counts_a_whole_number_of_steps():
    assert whole_steps("stop time", 1.0, 0.25) == 4
    assert type(whole_steps("stop time", 1.0, 0.25)) is int
    assert whole_steps("stop time", 0.3, 0.1) == 3          # 0.3 / 0.1 = 2.9999999999999996
    assert whole_steps("stop time", 0.5, 0.5) == 1
    assert whole_steps("stop time", 1.0 + 5e-10, 0.5) == 2  # within 1e-9 relative
    assert whole_steps("stop time", 2.0 ** 53, 1.0) == 2 ** 53


def test_whole_steps_names_the_nearest_whole_intervals():
    assert refused(whole_steps, "stop time", 1.0 + 2e-9, 0.5) == (
        "stop time 1 s is not a whole number of steps of 0.5 s (the nearest are 1 s and 1.5 s)")
    assert refused(whole_steps, "stop time", 1.0, 0.3) == (
        "stop time 1 s is not a whole number of steps of 0.3 s (the nearest are 0.9 s and 1.2 s)")
    # fewer than one step: the one step is the only whole number near it
    assert refused(whole_steps, "output interval", 0.01, 0.05) == (
        "output interval 0.01 s is not a whole number of steps of 0.05 s (the nearest are 0.05 s)")
    assert refused(whole_steps, "x", 1.75, 0.5, "output intervals") == (
        "x 1.75 s is not a whole number of output intervals of 0.5 s (the nearest are 1.5 s and 2 s)")
    # 1.3 / 0.5 = 2.6 rounds up: the nearest are still the one below and the one above
    assert refused(whole_steps, "x", 1.3, 0.5) == (
        "x 1.3 s is not a whole number of steps of 0.5 s (the nearest are 1 s and 1.5 s)")


def test_whole_steps_refuses_more_steps_than_a_run_can_count():
    too_many = ("stop time 1.80144e+16 s is more steps of 1 s than a run can count "
                "(at most 2^53 = 9.01e+15): choose a shorter time or a longer step")
    assert refused(whole_steps, "stop time", 2.0 ** 54, 1.0) == too_many
    assert refused(whole_steps, "stop time", 2.0 ** 53 + 2, 1.0).startswith("stop time 9.0072e+15 s is more steps")
    assert refused(whole_steps, "t", 1e300, 1e-300).startswith("t 1e+300 s is more steps of 1e-300 s than")  # inf


# -- TimeGrid --------------------------------------------------------------------------------
def test_make_builds_the_grid_of_the_options():
    assert TimeGrid.make(0.0, 1.0, 0.25) == TimeGrid(0.0, 0.25, 4, 1)
    assert TimeGrid.make(0.0, "1", "0.25", "0.5") == TimeGrid(0.0, 0.25, 4, 2)
    assert TimeGrid.make(10.0, 11.0, 0.25, None) == TimeGrid(10.0, 0.25, 4, 1)
    assert TimeGrid.make(0.0, 4e-9, 1e-9) == TimeGrid(0.0, 1e-9, 4, 1)      # the limits are steps a run takes
    assert TimeGrid.make(0.0, 2e6, 1e6) == TimeGrid(0.0, 1e6, 2, 1)
    assert TimeGrid.make(-1.0, 1.0, 0.5) == TimeGrid(-1.0, 0.5, 4, 1)


def test_make_names_the_option_that_is_wrong():
    make = TimeGrid.make
    assert refused(make, 0.0, 1.0, 1e-10) == "step 1e-10 s is shorter than any step a run takes (from 1e-09 s to 1e+06 s)"
    assert refused(make, 0.0, 4e6, 2e6) == "step 2e+06 s is longer than any step a run takes (from 1e-09 s to 1e+06 s)"
    assert refused(make, 0.0, 1.0, "x") == "step 'x' is not a number of seconds"
    assert refused(make, 0.0, "abc", 0.25) == "stop time 'abc' is not a number of seconds"
    assert refused(make, 0.0, None, 0.25) == "stop time None is not a number of seconds"
    assert refused(make, 0.0, math.inf, 0.25) == "stop time inf must be a finite time after the start time 0 s"
    assert refused(make, 0.0, math.nan, 0.25) == "stop time nan must be a finite time after the start time 0 s"
    assert refused(make, 5.0, 5.0, 1.0) == "stop time 5.0 must be a finite time after the start time 5 s"
    assert refused(make, 5.0, 4.0, 1.0) == "stop time 4.0 must be a finite time after the start time 5 s"
    assert refused(make, 0.0, 1.1, 0.25) == (
        "stop time 1.1 s is not a whole number of steps of 0.25 s (the nearest are 1 s and 1.25 s)")
    assert refused(make, 10.0, 11.1, 0.25) == (
        "stop time (after the start 10 s) 1.1 s is not a whole number of steps of 0.25 s "
        "(the nearest are 1 s and 1.25 s)")
    assert refused(make, 0.0, 1.0, 0.25, 0.3) == (
        "output interval 0.3 s is not a whole number of steps of 0.25 s (the nearest are 0.25 s and 0.5 s)")
    assert refused(make, 0.0, 1.0, 0.25, "a") == "output interval 'a' is not a number of seconds"
    assert refused(make, 0.0, 1.0, 0.25, 0) == "output interval 0 must be a positive, finite number of seconds"
    names = ("--stop-time", "--step", "--output-interval")
    assert refused(make, 0.0, 1.0, 0.0, names=names) == "--step 0.0 must be a positive, finite number of seconds"
    assert refused(make, 0.0, 0.0, 0.25, names=names) == "--stop-time 0.0 must be a finite time after the start time 0 s"
    assert refused(make, 0.0, 1.0, 0.25, 0.3, names=names).startswith("--output-interval 0.3 s is not a whole")
    assert refused(make, 0.0, 1.0, 2e-10, names=names).startswith("--step 2e-10 s is shorter than")


def test_the_grid_times_rows_and_checkpoint_intervals():
    grid = TimeGrid(1.0, 0.5, 7, 3)        # t = 1, 1.5, ..., 4.5; rows at k = 0, 3, 6 and the last, 7
    assert grid.stop == 4.5
    assert [grid.time(k) for k in (0, 1, 7)] == [1.0, 1.5, 4.5]
    assert [k for k in range(8) if grid.is_row(k)] == [0, 3, 6, 7]
    assert grid.n_rows == 4
    assert TimeGrid(0.0, 0.5, 6, 3).n_rows == 3
    assert [k for k in range(7) if TimeGrid(0.0, 0.5, 6, 3).is_row(k)] == [0, 3, 6]
    assert TimeGrid(0.0, 0.5, 5, 1).n_rows == 6
    assert TimeGrid(0.0, 0.5, 5, 2).n_rows == 4
    # a checkpoint interval is a whole number of output intervals (here of 1.5 s), in steps
    assert grid.interval_steps("checkpoint interval", 3.0) == 6
    assert grid.interval_steps("checkpoint interval", "1.5") == 3
    assert refused(grid.interval_steps, "--checkpoint-every", 2.0) == (
        "--checkpoint-every 2 s is not a whole number of output intervals of 1.5 s (the nearest are 1.5 s and 3 s)")
    assert refused(grid.interval_steps, "--checkpoint-every", -1) == (
        "--checkpoint-every -1 must be a positive, finite number of seconds")
    two = TimeGrid(0.0, 0.5, 8, 2)         # rows every 2 steps: the unit is still output intervals
    assert refused(two.interval_steps, "c", 1.5) == (
        "c 1.5 s is not a whole number of output intervals of 1 s (the nearest are 1 s and 2 s)")
    one = TimeGrid(0.0, 0.5, 8, 1)
    assert one.interval_steps("c", 2.0) == 4
    assert refused(one.interval_steps, "c", 0.75) == (
        "c 0.75 s is not a whole number of steps of 0.5 s (the nearest are 0.5 s and 1 s)")


# -- Recorder in memory ----------------------------------------------------------------------
def grid_of(n_steps: int, every: int = 1) -> TimeGrid:
    return TimeGrid(0.0, 0.25, n_steps, every)


def row(k: float) -> np.ndarray:
    return np.array([k, 10.0 * k, 100.0 * k])


def test_a_recorder_keeps_every_stride_th_row_the_window_and_the_last_row(monkeypatch):
    """11 rows (t = 0, 0.25, ..., 2.5) of a, b, c = k, 10 k, 100 k; at most 4 rows kept: every
    ceil(11 / 4) = 3rd (k = 0, 3, 6, 9); a window of 1 s: its last 1 / 0.25 + 1 = 5 rows."""
    monkeypatch.setattr(recording, "MAX_KEPT", 4)
    monkeypatch.setattr(recording, "WINDOW", 1.0)
    rec = Recorder(grid_of(10), ["a", "b", "c"], ["c", "zz", "a"])
    assert (rec.stride, rec.n_win, rec.kept.shape, rec.keep) == (3, 5, (4, 2), ["c", "a"])
    for k in range(4):
        rec.add(0.25 * k, row(k))
    part = rec.result()                   # a run that stopped here
    assert part.rows == 4
    assert part.time.tolist() == [0.0, 0.75]
    assert part.data.tolist() == [[0.0, 0.0], [300.0, 3.0]]
    assert part.window_time.tolist() == [0.0, 0.25, 0.5, 0.75]
    assert part.window_data[:, 1].tolist() == [0.0, 1.0, 2.0, 3.0]
    assert part.last == {"a": 3.0, "b": 30.0, "c": 300.0}
    for k in range(4, 11):
        rec.add(0.25 * k, row(k))
    r = rec.result()
    assert isinstance(r, Result)
    assert r.rows == rec.rows == 11 and rec.last_time == 2.5
    assert r.columns == ["c", "a"] and r.all_columns == ["a", "b", "c"]
    assert r.time.tolist() == [0.0, 0.75, 1.5, 2.25]
    assert r.data.tolist() == [[0.0, 0.0], [300.0, 3.0], [600.0, 6.0], [900.0, 9.0]]
    assert r.window_time.tolist() == [1.5, 1.75, 2.0, 2.25, 2.5]
    assert r.window_data.tolist() == [[100.0 * k, float(k)] for k in range(6, 11)]
    assert r.last == {"a": 10.0, "b": 100.0, "c": 1000.0}
    assert r.monitor is None
    assert r["rows"] == 11 and r.get("rows") == 11
    assert r.get("nothing") is None and r.get("nothing", 5) == 5


def test_the_window_counts_output_intervals_and_never_exceeds_the_rows(monkeypatch):
    monkeypatch.setattr(recording, "WINDOW", 1.0)
    # rows every 2 steps of 0.25 s: 1 s is 2 output intervals, 3 rows
    assert Recorder(grid_of(20, 2), ["a"], ["a"]).n_win == 3
    assert Recorder(grid_of(2), ["a"], ["a"]).n_win == 3      # 3 rows in all, fewer than 5
    assert Recorder(grid_of(4), ["a"], ["a"]).n_win == 5
    monkeypatch.setattr(recording, "WINDOW", 1.1)              # ceil(4.4) + 1
    assert Recorder(grid_of(20), ["a"], ["a"]).n_win == 6
    rec = Recorder(grid_of(20), ["a"], ["a"])
    assert (rec.stride, rec.kept.shape) == (1, (21, 1))
    monkeypatch.setattr(recording, "MAX_KEPT", 21)
    assert Recorder(grid_of(20), ["a"], ["a"]).stride == 1
    monkeypatch.setattr(recording, "MAX_KEPT", 20)
    rec = Recorder(grid_of(20), ["a"], ["a"])
    assert (rec.stride, rec.kept.shape) == (2, (11, 1))


def test_a_block_longer_than_the_window_keeps_its_end(monkeypatch):
    """601 rows in blocks of 256: the window of 5 rows is the end of the third block."""
    monkeypatch.setattr(recording, "WINDOW", 1.0)
    rec = Recorder(grid_of(600), ["a", "b", "c"], ["b"])
    for k in range(601):
        rec.add(0.25 * k, row(k))
    r = rec.result()
    assert r.time.tolist() == [0.25 * k for k in range(601)]
    assert r.data[:, 0].tolist() == [10.0 * k for k in range(601)]
    assert r.window_time.tolist() == [149.0, 149.25, 149.5, 149.75, 150.0]
    assert r.window_data[:, 0].tolist() == [10.0 * k for k in range(596, 601)]
    assert r.last == {"a": 600.0, "b": 6000.0, "c": 60000.0}


class Sums:
    """A monitor: the sum of t and of each column, and every row it was given."""

    def __init__(self, columns):
        self.columns, self.t, self.seen = list(columns), 0.0, []

    def add(self, t, row):
        self.t += t
        self.seen.append((t, row.tolist()))

    def totals(self):
        return {"t": self.t, "n": len(self.seen), "columns": self.columns}

    def state(self):
        return np.array([self.t, len(self.seen)])

    def restore(self, saved):
        self.t = float(saved[0])


def test_a_recorder_that_keeps_no_column_still_counts_its_rows_and_a_new_one_has_no_time():
    rec = Recorder(grid_of(3), ["a", "b", "c"], ["zz"])
    assert math.isnan(rec.state()["last_time"]) and rec.state()["rows"] == 0
    for k in range(4):
        rec.add(0.25 * k, row(k))
    r = rec.result()
    assert r.columns == [] and r.data.shape == (4, 0) and r.time.tolist() == [0.0, 0.25, 0.5, 0.75]
    assert r.last == {"a": 3.0, "b": 30.0, "c": 300.0}


def test_the_monitor_gets_every_row_once_in_order():
    rec = Recorder(grid_of(300), ["a", "b", "c"], ["a"], monitor=Sums)
    for k in range(301):
        rec.add(0.25 * k, row(k))
    r = rec.result()
    assert r.monitor == {"t": 0.25 * 300 * 301 / 2, "n": 301, "columns": ["a", "b", "c"]}
    assert rec.monitor.seen[0] == (0.0, [0.0, 0.0, 0.0]) and rec.monitor.seen[-1] == (75.0, [300.0, 3000.0, 30000.0])
    assert rec.state()["monitor"].tolist() == [0.25 * 300 * 301 / 2, 301.0]
    assert Recorder(grid_of(3), ["a"], ["a"]).state()["monitor"].tolist() == []


def test_state_and_restore_continue_the_recording_exactly(monkeypatch, tmp_path):
    monkeypatch.setattr(recording, "MAX_KEPT", 4)
    monkeypatch.setattr(recording, "WINDOW", 1.0)
    whole = Recorder(grid_of(10), ["a", "b", "c"], ["a", "c"], tmp_path / "whole.csv", monitor=Sums)
    whole.open()
    for k in range(11):
        whole.add(0.25 * k, row(k))
    whole.close()
    first = Recorder(grid_of(10), ["a", "b", "c"], ["a", "c"], tmp_path / "results.csv", monitor=Sums)
    first.open()
    for k in range(7):
        first.add(0.25 * k, row(k))
    first.flush()
    saved = first.state()
    first.add(1.75, row(99))               # written after the checkpoint: the resume drops it
    first.close()
    assert saved["rows"] == 7 and saved["last_time"] == 1.5
    assert saved["csv_bytes"] == len("time,a,b,c\n0,0,0,0\n0.25,1,10,100\n0.5,2,20,200\n0.75,3,30,300\n1,4,40,400\n"
                                     "1.25,5,50,500\n1.5,6,60,600\n")
    assert saved["kept_t"].tolist() == [0.0, 0.75, 1.5]
    assert saved["kept"].tolist() == [[0.0, 0.0], [3.0, 300.0], [6.0, 600.0]]
    assert saved["row"].tolist() == [6.0, 60.0, 600.0]
    assert saved["window"][1].tolist() == [1.25, 1.5, 0.5, 0.75, 1.0]     # row k at k % 5
    again = Recorder(grid_of(10), ["a", "b", "c"], ["a", "c"], tmp_path / "results.csv", monitor=Sums)
    again.restore(saved)
    assert again.last_time == 1.5 and again.rows == 7
    again.open(resume_bytes=saved["csv_bytes"])
    assert again.tell() == saved["csv_bytes"]
    for k in range(7, 11):
        again.add(0.25 * k, row(k))
    again.close()
    assert (tmp_path / "results.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    a, b = again.result(), whole.result()
    for name in ("time", "data", "window_time", "window_data"):
        assert getattr(a, name).tolist() == getattr(b, name).tolist(), name
    assert (a.last, a.rows, again.last_time) == (b.last, 11, 2.5)
    assert a.monitor["t"] == b.monitor["t"]


def test_a_restore_discards_rows_waiting_in_the_block():
    rec = Recorder(grid_of(10), ["a", "b", "c"], ["a"])
    for k in range(3):
        rec.add(0.25 * k, row(k))
    saved = rec.state()
    rec.add(0.75, row(50))                 # waits in the block
    rec.restore(saved)
    r = rec.result()
    assert r.rows == 3 and r.time.tolist() == [0.0, 0.25, 0.5] and r.last["a"] == 2.0


# -- Recorder and results.csv ----------------------------------------------------------------
def test_results_csv_is_a_header_then_every_row_as_12_significant_digits(tmp_path):
    path = tmp_path / "results.csv"
    rec = Recorder(grid_of(2), ["x", "y"], ["x"], path)
    rec.open()
    assert path.read_text() == "time,x,y\n"
    assert rec.tell() == len("time,x,y\n")
    rec.add(0.0, np.array([1.0 / 3.0, -2.0]))
    rec.add(0.25, np.array([1e-5, 1.5e12]))
    rec.add(0.5, np.array([123456789.0123456, 0.0]))
    rec.close()
    text = "time,x,y\n0,0.333333333333,-2\n0.25,1e-05,1.5e+12\n0.5,123456789.012,0\n"
    assert path.read_text() == text
    assert rec.tell() == len(text)
    rec.close()                            # a second close does nothing
    assert path.read_text() == text


def test_rows_wait_in_the_block_until_it_is_full_or_more_than_a_second_has_passed(monkeypatch, tmp_path):
    clock = Clock()
    clock.now = 100.0
    monkeypatch.setattr(recording, "time", clock)
    path = tmp_path / "results.csv"
    rec = Recorder(grid_of(2000), ["x"], ["x"], path, monitor=Sums)
    rec.open()
    for k in range(255):
        rec.add(0.25 * k, np.array([1.0]))
    assert rec.monitor.seen == [] and path.read_text() == "time,x\n"
    rec.add(0.25 * 255, np.array([1.0]))   # the block is full: to memory and the monitor, not yet to the file
    assert len(rec.monitor.seen) == 256 and path.read_text() == "time,x\n"
    clock.now = 101.0                      # not more than FLUSH_SECONDS
    rec.add(64.0, np.array([1.0]))
    assert len(rec.monitor.seen) == 256 and path.read_text() == "time,x\n"
    clock.now = 101.25
    rec.add(64.25, np.array([1.0]))
    assert len(rec.monitor.seen) == 258 and path.read_text().count("\n") == 1 + 258
    for k in range(258, 513):
        rec.add(0.25 * k, np.array([1.0]))
    clock.now = 102.25                     # a full block, 1 s after the last flush: not written
    rec.add(0.25 * 513, np.array([1.0]))
    assert len(rec.monitor.seen) == 514 and path.read_text().count("\n") == 1 + 258


def test_a_recorder_without_a_file_writes_nothing(tmp_path):
    rec = Recorder(grid_of(2), ["x"], ["x"])
    rec.open()
    rec.add(0.0, np.array([1.0]))
    rec.flush()
    rec.close()
    assert rec.tell() == 0 and rec.result().rows == 1 and list(tmp_path.iterdir()) == []


class Clock:
    def __init__(self):
        self.now = 0.0

    def perf_counter(self):
        return self.now


def test_rows_reach_the_file_after_a_second_or_a_full_block(monkeypatch, tmp_path):
    clock = Clock()
    monkeypatch.setattr(recording, "time", clock)
    path = tmp_path / "results.csv"
    rec = Recorder(grid_of(2000), ["x"], ["x"], path)
    rec.open()
    rec.add(0.0, np.array([1.0]))
    clock.now = 1.0                        # not more than FLUSH_SECONDS yet
    rec.add(0.25, np.array([2.0]))
    assert path.read_text() == "time,x\n"
    clock.now = 1.5
    rec.add(0.5, np.array([3.0]))
    assert path.read_text() == "time,x\n0,1\n0.25,2\n0.5,3\n"
    for k in range(3, 256):                # the clock stands still: the first block is full at 256 rows
        rec.add(0.25 * k, np.array([1.0]))
    assert rec.result().rows == 256 and path.read_text().count("\n") == 4       # memory reads it; the file waits
    for k in range(256, 3 + 256):
        rec.add(0.25 * k, np.array([1.0]))
    assert path.read_text().count("\n") == 4
    clock.now = 2.75                       # 1.25 s after the last flush
    rec.add(1000.0, np.array([4.0]))
    assert path.read_text().count("\n") == 1 + 260 and path.read_text().endswith("\n1000,4\n")


def test_rows_reach_the_file_when_the_blocks_waiting_hold_more_than_the_flush_bytes(monkeypatch, tmp_path):
    """Blocks of 2 rows "1,1\\n", 8 bytes; at most 8 bytes wait: every second block is written."""
    monkeypatch.setattr(recording, "time", Clock())
    monkeypatch.setattr(recording, "BLOCK", 2)
    monkeypatch.setattr(recording, "FLUSH_BYTES", 8)
    path = tmp_path / "results.csv"
    rec = Recorder(grid_of(20), ["x"], ["x"], path)
    rec.open()
    lines = []
    for _ in range(5):
        for _ in range(2):
            rec.add(1.0, np.array([1.0]))
        lines.append(path.read_text().count("\n") - 1)
    assert lines == [0, 4, 4, 8, 8]
    assert path.read_text() == "time,x\n" + "1,1\n" * 8      # two blocks at a time, joined as they are


class Disk:
    """A file that takes at most `chunk` bytes a write, and fails (a full disk) when full is set."""

    def __init__(self, chunk=3):
        self.data, self.chunk, self.full, self.truncated, self.closed = bytearray(), chunk, False, [], False
        self.fail_truncate = False

    def write(self, view):
        if self.full:
            raise OSError(errno.ENOSPC, "No space left on device")
        part = bytes(view[:self.chunk])
        self.data += part
        return len(part)

    def truncate(self, n):
        if self.fail_truncate:
            raise OSError(errno.EIO, "Input/output error")
        self.truncated.append(n)
        del self.data[n:]

    def seek(self, n):
        pass

    def close(self):
        self.closed = True


def on_disk(monkeypatch, disk):
    opened = []

    def fake_open(path, mode, buffering=-1):
        opened.append((str(path), mode, buffering))
        return disk
    monkeypatch.setattr(recording, "open", fake_open, raising=False)
    return opened


def test_a_short_write_is_continued_and_a_failed_one_undone_to_the_last_whole_block(monkeypatch, tmp_path):
    disk = Disk(chunk=3)
    opened = on_disk(monkeypatch, disk)
    path = tmp_path / "results.csv"
    rec = Recorder(grid_of(10), ["x"], ["x"], path)
    rec.open()
    assert opened == [(str(path), "wb", 0)]
    assert bytes(disk.data) == b"time,x\n"
    rec.add(0.0, np.array([1.0]))
    rec.add(0.25, np.array([2.0]))
    rec.flush()
    assert bytes(disk.data) == b"time,x\n0,1\n0.25,2\n" and rec.tell() == 18
    rec.add(0.5, np.array([3.0]))
    disk.full = True
    with pytest.raises(OutputError) as info:
        rec.flush()
    assert str(info.value) == f"cannot write {path}: No space left on device (it holds the rows up to t = 0.25 s)"
    assert (info.value.errno, info.value.filename) == (errno.ENOSPC, str(path))
    assert disk.truncated == [18] and rec.tell() == 18
    rec.flush()                            # nothing waits: the file still holds the rows up to 0.25 s
    rec.add(0.625, np.array([5.0]))
    with pytest.raises(OutputError) as info:
        rec.flush()
    assert str(info.value).endswith("(it holds the rows up to t = 0.25 s)")
    assert disk.truncated == [18, 18]
    # the rows it could not write are not tried again (the file ends on the last whole block)
    disk.full = False
    rec.add(0.75, np.array([4.0]))
    rec.close()
    assert bytes(disk.data) == b"time,x\n0,1\n0.25,2\n0.75,4\n" and disk.closed


def test_a_resumed_recorder_that_cannot_write_names_the_checkpoints_last_row(monkeypatch, tmp_path):
    rec = Recorder(grid_of(10), ["x"], ["x"])
    for k in range(3):
        rec.add(0.25 * k, np.array([1.0]))
    saved = rec.state()
    disk = Disk()
    opened = on_disk(monkeypatch, disk)
    path = tmp_path / "results.csv"
    again = Recorder(grid_of(10), ["x"], ["x"], path)
    again.restore(saved)
    again.open(resume_bytes=20)
    assert opened == [(str(path), "r+b", 0)] and disk.truncated == [20] and again.tell() == 20
    again.add(0.75, np.array([2.0]))
    disk.full = True
    with pytest.raises(OutputError) as info:
        again.flush()
    assert str(info.value) == f"cannot write {path}: No space left on device (it holds the rows up to t = 0.5 s)"


def test_a_disk_full_before_any_row_says_so_and_a_failed_truncate_is_not_raised(monkeypatch, tmp_path):
    disk = Disk()
    disk.full = disk.fail_truncate = True
    on_disk(monkeypatch, disk)
    path = tmp_path / "results.csv"
    with pytest.raises(OutputError) as info:
        Recorder(grid_of(10), ["x"], ["x"], path).open()
    assert str(info.value) == f"cannot write {path}: No space left on device (it holds no rows)"


def one_row_then_a_full_disk(monkeypatch, tmp_path):
    """A recorder on the fake disk with one row added (not yet flushed), and the disk then full."""
    disk = Disk()
    on_disk(monkeypatch, disk)
    rec = Recorder(grid_of(10), ["x"], ["x"], tmp_path / "results.csv")
    rec.open()
    rec.add(0.0, np.array([1.0]))
    disk.full = True
    return disk, rec


def test_a_failed_close_closes_the_file_once(monkeypatch, tmp_path):
    disk, rec = one_row_then_a_full_disk(monkeypatch, tmp_path)
    with pytest.raises(OutputError):
        rec.close()
    assert disk.closed
    disk.closed = False
    rec.close()                            # already closed: nothing is written or closed again
    assert not disk.closed


def test_open_names_the_file_it_cannot_write(tmp_path):
    path = tmp_path / "no such folder" / "results.csv"
    for resume in (None, 10):
        with pytest.raises(OutputError) as info:
            Recorder(grid_of(2), ["x"], ["x"], path).open(resume)
        assert str(info.value) == f"cannot write {path}: No such file or directory"
        assert (info.value.errno, info.value.filename) == (errno.ENOENT, str(path))


def test_open_to_resume_cuts_the_file_at_the_checkpoint_and_writes_on(tmp_path):
    path = tmp_path / "results.csv"
    path.write_bytes(b"time,x\n0,1\n0.25,2\n0.5,3\n")
    rec = Recorder(grid_of(10), ["x"], ["x"], path)
    rec.open(resume_bytes=len(b"time,x\n0,1\n"))
    assert path.read_bytes() == b"time,x\n0,1\n" and rec.tell() == 11
    rec.add(0.25, np.array([7.0]))
    rec.flush()                            # on disk at once, as a new file's rows are
    assert path.read_bytes() == b"time,x\n0,1\n0.25,7\n" and rec.tell() == 18
    rec.close()
    assert path.read_bytes() == b"time,x\n0,1\n0.25,7\n"
    rec = Recorder(grid_of(10), ["x"], ["x"], path)
    rec.open(resume_bytes=0)               # 0 is an offset, not "no resume": no header is written
    rec.close()
    assert path.read_bytes() == b""


def test_a_session_closes_the_file_and_a_failed_run_carries_what_it_recorded(tmp_path):
    path = tmp_path / "results.csv"
    rec = Recorder(grid_of(10), ["x"], ["x"], path)
    rec.open()
    with rec.session(0.0):
        rec.add(0.0, np.array([1.0]))
    assert path.read_text() == "time,x\n0,1\n" and rec._fh is None
    rec = Recorder(grid_of(10), ["x"], ["x"], path)
    rec.open()
    with pytest.raises(SimulationError) as info:
        with rec.session(0.0):
            rec.add(0.0, np.array([1.0]))
            rec.add(0.25, np.array([2.0]))
            raise SimulationError("the cable failed")
    assert path.read_text() == "time,x\n0,1\n0.25,2\n"
    assert info.value.time == 0.25 and info.value.result.rows == 2 and info.value.result.last == {"x": 2.0}
    rec = Recorder(grid_of(10), ["x"], ["x"], path)
    with pytest.raises(SimulationError) as info:
        with rec.session(3.0):
            raise SimulationError("at once")
    assert info.value.time == 3.0 and info.value.result is None


def test_attach_keeps_the_first_error_when_the_file_cannot_be_closed(monkeypatch, tmp_path):
    disk, rec = one_row_then_a_full_disk(monkeypatch, tmp_path)
    error = SimulationError("the first")
    rec.attach(error, 0.0)
    assert disk.closed and error.time == 0.0 and error.result.rows == 1


# -- results_problem -------------------------------------------------------------------------
ROWS = b"time,a,b\n0,1,2\n0.333333333333,3,4\n"


def checkpoint_of(n: int, last_time: float, columns=("a", "b")) -> dict:
    return {"csv_bytes": n, "last_time": last_time, "settings": {"columns": list(columns)}}


def test_results_problem_takes_a_file_that_holds_the_checkpoints_rows(tmp_path):
    path = tmp_path / "results.csv"
    path.write_bytes(ROWS)
    assert results_problem(path, checkpoint_of(len(ROWS), 1.0 / 3.0)) is None
    path.write_bytes(ROWS + b"0.666666666667,5,6\n0.9,7")     # rows after the checkpoint, the last cut
    assert results_problem(str(path), checkpoint_of(len(ROWS), 1.0 / 3.0)) is None
    assert results_problem(path, checkpoint_of(len(b"time,a,b\n0,1,2\n"), 0.0)) is None
    # a long file: the last row is found within the 64 KiB before the checkpoint's offset
    rows = b"time,a,b\n" + b"".join(b"%d,%d,%d\n" % (k, k, 2 * k) for k in range(20000))
    path.write_bytes(rows)
    assert len(rows) > 3 * (1 << 16)
    assert results_problem(path, checkpoint_of(len(rows), 19999.0)) is None
    cut = rows.index(b"\n12345,") + 1 + len(b"12345,12345,24690\n")
    assert results_problem(path, checkpoint_of(cut, 12345.0)) is None
    assert results_problem(path, checkpoint_of(cut, 12344.0)) is not None


def test_results_problem_names_what_is_wrong(tmp_path):
    path = tmp_path / "results.csv"
    upto = f"the checkpoint continues after its row of t = 0.333333 s, at byte {len(ROWS)}"
    saved = checkpoint_of(len(ROWS), 1.0 / 3.0)
    assert results_problem(path, saved) == f"results.csv is missing ({upto})"
    path.write_bytes(ROWS[:-1])
    assert results_problem(path, saved) == (
        f"results.csv has {len(ROWS) - 1} bytes, fewer than the checkpoint's rows take ({upto}): it was cut short")
    altered = ("results.csv does not hold the checkpoint's last row where it should (the checkpoint continues "
               "after its row of t = 0.333333 s, at byte {}): it was altered").format
    for text in (ROWS.replace(b"0.333333333333,", b"0.333333333334,"), ROWS.replace(b",3,4", b",3,4,5"),
                 ROWS.replace(b",3,4", b",3"), ROWS.replace(b"0.333333333333", b"0.3333333333xx"),
                 ROWS[:-1] + b"x"):
        path.write_bytes(text)
        assert results_problem(path, checkpoint_of(len(text), 1.0 / 3.0)) == altered(len(text)), text
    # an empty line at the offset, or the header alone, is not the checkpoint's row
    for text, last_time in ((b"time,a,b\n0,1,2\n\n", 0.0), (b"time,a,b\n", 0.0)):
        path.write_bytes(text)
        assert results_problem(path, checkpoint_of(len(text), last_time)) == (
            "results.csv does not hold the checkpoint's last row where it should (the checkpoint continues after "
            f"its row of t = 0 s, at byte {len(text)}): it was altered"), text
    path.write_bytes(ROWS)
    assert results_problem(path, checkpoint_of(len(ROWS), 1.0 / 3.0, ("a", "c"))) == (
        "results.csv does not begin with this run's header line")
    assert results_problem(path, checkpoint_of(len(ROWS), 1.0 / 3.0, ("a",))) == (
        "results.csv does not begin with this run's header line")
    assert results_problem(path, {"csv_bytes": len(ROWS), "last_time": 0.0, "settings": {}}) == (
        "results.csv does not begin with this run's header line")
    path.unlink()
    path.mkdir()
    assert results_problem(path, saved) == "cannot read results.csv (Is a directory)"
