"""The parts of a sweep that need no case run: sweep.csv written and read back, a case's row
reused or not, the files a sweep clears from its folder (and those it leaves), and where the
comparison plots are drawn. Fast and in one process (the sweeps themselves: test_sweep.py)."""
from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import pytest

from umpcosim import sweep
from umpcosim.sweeps import cases, claims, table


def test_a_table_reads_back_as_written_text_stays_text(tmp_path):
    """Texts stay texts even when they look like numbers (a case called "1e3", an empty error or
    folder); numbers come back as numbers, empty cells as NaN, reused as a bool; an error message
    holding a line break comes back whole (the csv module's newline="")."""
    grid = [("platform.net_buoyancy", ["1000", "1200"])]
    rows = [{"case": "1e3", "status": "1", "platform.net_buoyancy": 1000, "wall_time_s": 1.5, "reused": True,
             "error": "", "folder": ""},
            {"case": "c2", "status": "failed", "platform.net_buoyancy": 1200.0, "wall_time_s": math.nan,
             "reused": False, "error": "two\r\nlines", "folder": "12"}]
    path = tmp_path / "sweep.csv"
    table.write_table(rows, grid, path)
    back = table.read_table(path)
    assert [(r["case"], r["status"], r["error"], r["folder"], r["reused"]) for r in back] == [
        ("1e3", "1", "", "", True), ("c2", "failed", "two\r\nlines", "12", False)]
    assert back[0]["platform.net_buoyancy"] == 1000 and back[0]["wall_time_s"] == 1.5
    assert back[1]["platform.net_buoyancy"] == 1200.0 and math.isnan(back[1]["wall_time_s"])
    assert math.isnan(back[0]["final.platform.x"])                    # a metric the row did not have


@pytest.mark.parametrize("spec_id, record_id, reused", [
    ("s1", "s1", False), ("s1", "s0", True), ("s1", None, True), (None, "s1", True), ("", "", True)])
def test_a_rows_reused_flag_says_whether_this_sweep_ran_it(spec_id, record_id, reused):
    record = {"row": {"case": "c", "status": "ok"}}
    if record_id is not None:
        record["sweep_id"] = record_id
    spec = {} if spec_id is None else {"sweep_id": spec_id}
    row = cases._row_of(record, spec)
    assert row == {"case": "c", "status": "ok", "reused": reused}
    assert "reused" not in record["row"]                        # the record is not changed


def test_recorded_settings_fill_in_what_older_records_lack():
    assert cases._recorded_settings({"settings": {"rotor": "turbine"}}) == {**cases.LEGACY_SETTINGS, "rotor": "turbine"}
    assert cases._recorded_settings({}) is None
    assert cases._recorded_settings({"settings": ["not", "a", "dict"]}) == ["not", "a", "dict"]


def test_clearing_a_sweep_removes_its_files_and_nothing_else(tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    gone = ["sweep.json", "sweep.csv", "trajectories.png", "cable_shapes.png", "offset_roll_vs_x.png",
            ".sweep.123-4.tmp.csv", ".tmp-c1~id~9", ".old-c1~id", "c1"]
    kept = ["notes.txt", "offset_roll.png", "other_folder", "linked", "sweep.json.bak", "c2_link"]
    for name in gone + kept:
        if name.startswith((".tmp-", ".old-")) or name in ("c1", "other_folder"):
            (out / name).mkdir()
        elif name not in ("linked", "c2_link"):
            (out / name).write_text("x")
    (out / "c1" / "case.json").write_text("{}")
    target = tmp_path / "elsewhere"
    target.mkdir()
    (target / "case.json").write_text("{}")
    os.symlink(target, out / "linked")                         # a link to a case folder: not ours to remove
    os.symlink(out / "notes.txt", out / "c2_link")
    claims._clear_sweep(out)
    assert sorted(p.name for p in out.iterdir()) == sorted(kept)
    assert (target / "case.json").is_file()
    claims._clear_sweep(tmp_path / "missing")                   # no folder: nothing to do


class _Client:
    def __init__(self, fail=None):
        self.fail, self.submitted, self.ran = fail, [], []

    def submit(self, f, *args, pure=True):
        if self.fail:
            raise self.fail
        self.submitted.append((f.__name__, args, pure))
        return (f, args)

    def gather(self, futures):
        self.ran = [f(*a) for f, a in futures]
        return self.ran


def test_the_comparison_plots_are_drawn_on_the_cluster_or_else_here(tmp_path, monkeypatch):
    drawn = []
    def overlays(table, specs, out):
        drawn.append("overlays")
        return "o"

    def parameters(table, grid, specs, out):
        drawn.append("parameters")
        return "p"

    monkeypatch.setattr(sweep, "plot_overlays", overlays)
    monkeypatch.setattr(sweep, "plot_parameters", parameters)
    client = _Client()
    table, grid, specs = [{"case": "t"}], [("g", ["1"])], [{"name": "s"}]
    sweep._draw(table, grid, specs, tmp_path, dask_client=client)
    assert client.submitted == [("overlays", (table, specs, tmp_path), False),
                                ("parameters", (table, grid, specs, tmp_path), False)]
    assert client.ran == ["o", "p"] and drawn == ["overlays", "parameters"]      # on the cluster, once each
    drawn.clear()
    sweep._draw([], [], [], tmp_path)                                       # no cluster: here
    assert drawn == ["overlays", "parameters"]
    drawn.clear()
    sweep._draw([], [], [], tmp_path, dask_client=_Client(RuntimeError("lost")))   # the cluster fails: here
    assert drawn == ["overlays", "parameters"]
    with pytest.raises(OSError):
        sweep._draw([], [], [], tmp_path, dask_client=_Client(OSError(28, "No space left on device")))


def test_overlaid_cases_are_coloured_by_the_numeric_parameter_with_most_values():
    from umpcosim.sweeps.plots import _colour_by
    rows = [{"platform.net_buoyancy": b, "current_speed": u, "rotor.relative_inflow": f, "cable.name": n}
            for b, u, f, n in ((1000, 0.3, True, "a"), (1000, 0.4, False, "b"), (1200, 0.5, True, "c"))]
    names = ["platform.net_buoyancy", "current_speed", "rotor.relative_inflow", "cable.name"]
    assert _colour_by(rows, names) == ("current_speed (m/s) (other swept parameters not shown)", [0.3, 0.4, 0.5])
    # a tie keeps the first; one swept parameter has no "others"; flags and texts are not numbers
    assert _colour_by(rows, ["platform.net_buoyancy"]) == ("platform.net_buoyancy (N)", [1000, 1000, 1200])
    tie = [{"a": 1, "b": 2}, {"a": 2, "b": 1}]
    assert _colour_by(tie, ["a", "b"]) == ("a (other swept parameters not shown)", [1, 2])
    assert _colour_by(rows, ["rotor.relative_inflow", "cable.name"]) is None


def test_the_overlays_of_the_finished_cases_get_their_labels_and_colours(tmp_path, monkeypatch):
    import numpy as np

    from umpcosim import plots
    from umpcosim.sweeps import plots as sweep_plots
    drawn = {}
    monkeypatch.setattr(sweep_plots, "read_series", lambda folder: (np.zeros(2), np.zeros((2, 7)), ["c"], {"f": folder}))

    def draws(key):
        def plot(items, path, colour_by=None):
            drawn[key] = (items, colour_by)
            path.write_bytes(b"png")
        return plot

    monkeypatch.setattr(plots, "plot_trajectory", draws("t"))
    monkeypatch.setattr(plots, "plot_cable_shape", draws("s"))
    specs = [{"out": f"o{k}", "values": {"platform.net_buoyancy": str(v)}} for k, v in enumerate((1000, 1100, 1200))]
    rows = [{"status": "ok", "platform.net_buoyancy": 1000}, {"status": "failed", "platform.net_buoyancy": 1100},
            {"status": "ok", "platform.net_buoyancy": 1200}]
    made = sweep_plots.plot_overlays(rows, specs, tmp_path)
    assert made == [tmp_path / "trajectories.png", tmp_path / "cable_shapes.png"]
    colour = ("platform.net_buoyancy (N)", [1000, 1200])
    assert [r[0] for r in drawn["t"][0]] == ["net_buoyancy=1000", "net_buoyancy=1200"] and drawn["t"][1] == colour
    assert drawn["s"] == ([("net_buoyancy=1000", {"f": "o0"}), ("net_buoyancy=1200", {"f": "o2"})], colour)
    assert sweep_plots.plot_overlays([{"status": "failed"}], specs[:1], tmp_path) == []


def test_a_cases_label_lists_its_values_without_the_instance():
    from umpcosim.sweeps.grid import label
    assert label({"platform.net_buoyancy": "1000", "current_speed": "0.3"}) == "net_buoyancy=1000, current_speed=0.3"
    assert label({"platform.inertia.xx": "9e5"}) == "inertia.xx=9e5"           # the instance only goes


def test_a_cases_series_of_one_row_reads_as_one_row(tmp_path):
    """A case stopped after its first output row: its series is one row (not one flat vector), and
    the last row is read from the file's end."""
    from umpcosim.ump import SUMMARY_COLUMNS
    header = ["time", "other", *SUMMARY_COLUMNS]
    values = [0.0, 9.0, *[float(k) for k in range(len(SUMMARY_COLUMNS))]]
    (tmp_path / "results.csv").write_text(",".join(header) + "\n" + ",".join(map(repr, values)) + "\n")
    t, data, columns, last = table.read_series(tmp_path)
    assert t.tolist() == [0.0] and data.shape == (1, len(SUMMARY_COLUMNS)) and columns == list(SUMMARY_COLUMNS)
    assert data[0].tolist() == values[2:]
    assert last == dict(zip(header, values))


def _spec(tmp_path, name="c1", sweep_id="s1", **more):
    return {**{k: cases.LEGACY_SETTINGS.get(k) for k in cases.SETTINGS}, "name": name, "out": str(tmp_path / name),
            "values": {"platform.net_buoyancy": "1000"}, "sweep_id": sweep_id, **more}


class KilledWorker(Exception):
    """Named as Dask's (the case's workers died): the code tells it by its name."""


@pytest.mark.parametrize("attempts, error", [
    (0, "its worker died before it ran (KilledWorker)"),
    (1, "its worker died while running it (1 attempt; a crash in the case, or too little memory)"),
    (2, "its worker died while running it (2 attempts; a crash in the case, or too little memory)"),
    (3, "its worker died while running it (3 attempts; a crash in the case, or too little memory)")])
def test_a_case_whose_workers_died_is_an_error_with_its_attempts(tmp_path, attempts, error):
    """Each attempt left its temporary folder (removed now); the error goes into the case's
    case.json, the row and the result's attempt count."""
    import time
    before = time.time()
    spec = _spec(tmp_path)
    for k in range(attempts):
        (tmp_path / f".tmp-c1~s1~{100 + k}").mkdir()
    (tmp_path / ".tmp-c2~s1~7").mkdir()                              # another case's: left
    result = cases._task_failed(spec, KilledWorker("x"))
    assert result["attempt"] == max(attempts, 1) and result["fault"] is False
    assert result["row"]["status"] == "error" and result["row"]["error"] == error
    assert sorted(p.name for p in tmp_path.iterdir()) == [".tmp-c2~s1~7", "c1"]
    record = json.loads((tmp_path / "c1" / "case.json").read_text())
    assert sorted(record) == ["error", "finished", "row", "settings", "status", "sweep_id"]
    assert record["status"] == "error" and record["error"] == error and record["sweep_id"] == "s1"
    assert record["row"] == json.loads(json.dumps(result["row"]))
    assert record["settings"] == json.loads(json.dumps(cases._settings(spec)))
    assert cases._standing_record(spec) == record        # this sweep's: a lost result is read back from it
    assert before <= record["finished"] <= time.time()


def test_a_case_that_died_outside_a_sweep_or_in_a_folder_already_there_or_gone(tmp_path):
    """run_one without a sweep id names its attempts "~run~"; a case folder already there (but
    without a case.json) gets the record; a sweep folder gone is an error, not an exception."""
    spec = _spec(tmp_path, sweep_id=None)
    (tmp_path / ".tmp-c1~run~5").mkdir()
    (tmp_path / "c1").mkdir()
    result = cases._task_failed(spec, KilledWorker("x"))
    assert result["row"]["error"].startswith("its worker died while running it (1 attempt;")
    assert json.loads((tmp_path / "c1" / "case.json").read_text())["error"] == result["row"]["error"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c1"]
    gone = _spec(tmp_path / "gone")
    assert cases._task_failed(gone, KilledWorker("x"))["row"]["error"] == "its worker died before it ran (KilledWorker)"
    assert not (tmp_path / "gone").exists()


def test_a_case_whose_task_raised_gives_the_exception_or_its_own_record(tmp_path):
    spec = _spec(tmp_path)
    result = cases._task_failed(spec, OSError("disk gone"))
    assert result["row"]["error"] == "OSError: disk gone" and result["attempt"] == 1
    # a record of this sweep in its folder: the case finished after all, its row stands (attempt 0)
    row = dict(cases._row(spec, "ok"), **{"error": ""})
    (tmp_path / "c1" / "case.json").write_text(json.dumps({"status": "ok", "settings": cases._settings(spec),
                                                            "row": row, "sweep_id": "s1"}))
    again = cases._task_failed(spec, KilledWorker("x"))
    assert again["attempt"] == 0 and again["row"]["status"] == "ok" and again["row"]["reused"] is False
    # a case.json that is not this sweep's is never overwritten
    other = _spec(tmp_path, sweep_id="s2")
    assert cases._task_failed(other, KilledWorker("x"))["row"]["status"] == "error"
    assert json.loads((tmp_path / "c1" / "case.json").read_text())["sweep_id"] == "s1"


def test_a_resumed_case_stands_on_an_ok_record_with_its_results(tmp_path):
    """Resuming: an earlier run's record stands for the case when it is ok and its results are
    beside it; a failed one is run again."""
    spec = _spec(tmp_path, sweep_id="s2", resume=True)
    assert cases._standing_record(spec) is None
    folder = tmp_path / "c1"
    folder.mkdir()
    row = cases._row(spec, "ok")
    record = {"status": "ok", "settings": cases._settings(spec), "row": row, "sweep_id": "s1"}
    (folder / "case.json").write_text(json.dumps(record))
    assert cases._standing_record(spec) is None                      # no results beside it
    (folder / "summary.json").write_text("{}")
    (folder / "results.csv").write_text("time\n0\n")
    assert cases._standing_record(spec) == json.loads(json.dumps(record))
    assert cases._row_of(cases._standing_record(spec), spec)["reused"] is True
    assert cases._standing_record(dict(spec, resume=False, started=1.0)) is None   # not resuming: run again
    (folder / "case.json").write_text(json.dumps(dict(record, status="error")))
    assert cases._standing_record(spec) is None


@pytest.mark.parametrize("statuses, text", [
    (["ok", "ok"], "2 of 2 cases finished"), (["ok", "error", "unfinished"], "2 of 3 cases finished (1 failed)"),
    ([], "0 of 0 cases finished"), (["unfinished"], "0 of 1 cases finished")])
def test_a_stopped_sweep_counts_its_finished_cases(statuses, text):
    assert sweep._count([{"status": s} for s in statuses]) == text


def _a_sweep(tmp_path, notify=None, bar=None, values="1000,1200"):
    """(a _Sweep of this sweep id "s1" over platform.net_buoyancy=values, its specs, its folder)."""
    from umpcosim.sweeps.grid import parse_grid
    grid = parse_grid([f"platform.net_buoyancy={values}"])
    out = tmp_path / "s"
    out.mkdir(parents=True)
    specs = sweep.make_specs(grid, out, sweep_id="s1")
    return sweep._Sweep(grid, specs, out, bar, notify), specs, out


def test_a_stopped_sweep_writes_its_table_and_says_how_far_it_got(tmp_path, monkeypatch):
    from umpcosim.sweeps.signals import SweepStopped
    sw, specs, out = _a_sweep(tmp_path)
    sw.take(specs[0], {"row": dict(cases._row(specs[0], "ok"))})
    (out / "trajectories.png").write_bytes(b"old")
    e = sw.stopped(SweepStopped, "the scheduler was lost", "not run: the scheduler was lost")
    assert isinstance(e, SweepStopped) and str(e) == ("the scheduler was lost; 1 of 2 cases finished; "
                                                       "re-run the same command to resume")
    assert [(r["case"], r["status"], r["error"]) for r in e.rows] == [
        (specs[0]["name"], "ok", ""), (specs[1]["name"], "unfinished", "not run: the scheduler was lost")]
    assert [(r["case"], r["status"]) for r in table.read_table(out / "sweep.csv")] == [(r["case"], r["status"])
                                                                                       for r in e.rows]
    assert not (out / "trajectories.png").exists()              # drawn once every case has run

    def full(rows, grid, path):
        raise OSError(28, "No space left on device")                  # naming no file: the table's is said

    monkeypatch.setattr(sweep, "write_table", full)
    e = sw.stopped(SweepStopped, "a case folder could not be written", "not run")
    assert str(e) == ("a case folder could not be written; 1 of 2 cases finished; cannot write "
                      f"{out / 'sweep.csv'}: No space left on device; re-run the same command to resume")


def test_a_sweeps_line_goes_to_its_listener_its_bar_or_stderr(tmp_path, capsys):
    heard = []
    _a_sweep(tmp_path / "a", notify=heard.append)[0].say("a worker was lost")
    assert heard == ["a worker was lost"] and capsys.readouterr().err == ""

    bar = _Bar()
    _a_sweep(tmp_path / "b", bar=bar)[0].say("a worker was lost")
    assert bar.lines == ["umpcosim: a worker was lost"] and bar.files == [sys.stderr]
    _a_sweep(tmp_path / "c")[0].say("a worker was lost")
    assert capsys.readouterr().err == "umpcosim: a worker was lost\n"


def test_a_temporary_name_in_a_message_is_the_name_it_stands_for(tmp_path):
    from umpcosim.sweeps.files import _cannot_write, _user_path
    assert _user_path(tmp_path / ".tmp-c1~s1~99" / "results.csv") == tmp_path / "c1" / "results.csv"
    assert _user_path(tmp_path / ".sweep.123-4.tmp.csv") == tmp_path / "sweep.csv"
    assert _user_path(tmp_path / ".summary.5-6.tmp") == tmp_path / "summary"
    assert _user_path(tmp_path / "plain.csv") == tmp_path / "plain.csv"
    e = OSError(28, "No space left on device", str(tmp_path / ".tmp-c1~s1~99" / "results.csv"))
    assert _cannot_write(e, tmp_path) == f"cannot write {tmp_path / 'c1' / 'results.csv'}: No space left on device"
    assert _cannot_write(OSError("odd"), tmp_path / "x") == f"cannot write {tmp_path / 'x'}: odd"


class _Bar:
    """A progress bar that records what it is told (tqdm's update, set_postfix and write)."""

    def __init__(self):
        self.updates, self.postfix, self.lines, self.files = [], [], [], []

    def update(self, n):
        self.updates.append(n)

    def set_postfix(self, **kw):
        self.postfix.append(kw)

    def write(self, text, file=None):
        self.lines.append(text)
        self.files.append(file)

    def close(self):
        pass


def test_each_result_a_sweep_takes_counts_and_is_said_on_its_bar(tmp_path):
    """A result: its row kept; a re-run (attempt > 1) and a folder fault noted; a case not ok
    counted as failed and said on the bar, which counts failures and faults together."""
    bar = _Bar()
    sw, specs, _out = _a_sweep(tmp_path, bar=bar, values="1000,1100,1200,1300,1400")
    ok = cases._row(specs[0], "ok")
    sw.take(specs[0], {"row": ok})                                            # no attempt given: the first
    sw.take(specs[1], {"row": cases._row(specs[1], "ok"), "attempt": 1})
    sw.take(specs[2], {"row": cases._row(specs[2], "ok"), "attempt": 2})
    assert (sw.reruns, sw.faults, sw.failed) == ([specs[2]["name"]], [], 0)
    assert bar.updates == [1, 1, 1] and bar.postfix == [] and bar.lines == []
    failed = cases._row(specs[3], "error", error="boom")
    sw.take(specs[3], {"row": failed, "attempt": 1})
    assert sw.failed == 1 and bar.postfix == [{"failed": 1}]
    assert bar.lines == [f"case {specs[3]['name']} failed: boom"]
    sw.take(specs[3], {"row": failed, "attempt": 1})                          # a second failure counts too
    assert sw.failed == 2 and bar.postfix[-1] == {"failed": 2}
    fault = cases._row(specs[4], "unfinished", error="cannot write it")
    sw.take(specs[4], {"row": fault, "fault": True})
    assert sw.faults == [fault] and sw.failed == 2 and bar.postfix[-1] == {"failed": 3}
    assert bar.lines[-1] == f"case {specs[4]['name']} not run: cannot write it"
    assert [r["case"] for r in sw.table()] == [s["name"] for s in specs] and sw.table()[0] is ok


def test_a_case_without_a_result_is_its_record_of_this_sweep_or_unfinished(tmp_path):
    """sweep.csv's row of a case whose result never came back: the record this sweep wrote in its
    folder (same sweep id and settings; then kept), else `unfinished` with the reason given."""
    sw, specs, _out = _a_sweep(tmp_path, values="1000,1100,1200,1300")
    taken = cases._row(specs[0], "ok")
    sw.take(specs[0], {"row": taken})

    def record(spec, **changes):
        Path(spec["out"]).mkdir()
        row = cases._row(spec, "ok")
        (Path(spec["out"]) / "case.json").write_text(json.dumps(
            {"status": "ok", "settings": cases._settings(spec), "row": row, "sweep_id": "s1", **changes}))

    record(specs[1])                                                   # this sweep's: its row
    record(specs[2], sweep_id="s0")                                    # an earlier sweep's
    record(specs[3], settings=dict(cases._settings(specs[3]), stop_time=99.0))   # other settings
    rows = sw.table("not run: stopped")
    assert rows[0] is taken
    assert (rows[1]["status"], rows[1]["reused"], rows[1]["error"]) == ("ok", False, "")
    assert sw.rows[specs[1]["name"]] == rows[1]
    for row, spec in zip(rows[2:], specs[2:]):
        assert (row["case"], row["status"], row["error"]) == (spec["name"], "unfinished", "not run: stopped")
    assert sw.table()[3]["error"] == ""                                # no reason given: none said


@pytest.mark.parametrize("lost, reruns, said", [
    ([], [], None),
    ([], ["c1"], "lost a worker during the sweep; re-ran c1 from the start"),
    (["tcp://w1"], [], "lost worker tcp://w1 during the sweep; no case had to be re-run"),
    (["tcp://w1", "tcp://w2"], ["c1", "c2"], "lost 2 workers (tcp://w1, tcp://w2) during the sweep; re-ran c1, c2 "
                                             "from the start")])
def test_lost_workers_are_said_once_with_the_cases_run_again(tmp_path, lost, reruns, said):
    heard = []
    sw = _a_sweep(tmp_path, notify=heard.append)[0]
    sw.lost_workers, sw.reruns = list(lost), list(reruns)
    sw.note_lost_workers()
    assert heard == ([] if said is None else [said])


def test_the_progress_bar_is_shown_on_a_terminal_or_when_asked(monkeypatch):
    class Terminal:
        def __init__(self, tty):
            self.tty, self.text = tty, []

        def isatty(self):
            return self.tty

        def write(self, text):
            self.text.append(text)

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stderr", Terminal(False))
    assert sweep._bar(5, None) is None and sweep._bar(5, False) is None
    bar = sweep._bar(5, True)
    assert (bar.total, bar.unit, bar.desc) == (5, "case", "sweep")
    bar.close()
    monkeypatch.setattr(sys, "stderr", Terminal(True))
    assert sweep._bar(5, False) is None
    bar = sweep._bar(7, None)
    assert bar is not None and bar.total == 7
    bar.close()


def test_a_sweep_hands_every_setting_on(monkeypatch, tmp_path):
    """run_sweep's settings reach the sweep's body and its checks as given; a layout folder is
    made absolute for the workers; Ctrl-C while the FMUs are built ends it in one line."""
    import inspect

    from umpcosim import runner
    from umpcosim.errors import SimulationError
    from umpcosim.sweeps.signals import _INTERRUPTED, SweepInterrupted
    given = {"case": "literal_n1000_u0514", "sets": ["cable.segments=10"], "stop_time": 3.0, "step": 0.1,
             "algorithm": "jacobi", "output_interval": 0.5, "workers": 3, "scheduler": "tcp://h:1", "client": object(),
             "progress": True, "plots": False, "case_plots": False, "resume": False, "overwrite": True,
             "dashboard": ":1", "notify": print, "rotor": "turbine", "start": "equilibrium", "settle": 1.5,
             "mooring": "bridle"}
    seen = {}
    real = sweep._run_sweep
    monkeypatch.setattr(sweep, "_run_sweep", lambda *args: seen.update(inspect.signature(real).bind(*args).arguments))
    sweep.run_sweep("GRID", tmp_path / "s", **given)
    assert seen.pop("held") == [] and seen == {"grid": "GRID", "out": tmp_path / "s", **given}
    monkeypatch.setattr(sweep, "_run_sweep", real)

    checked = []
    monkeypatch.setattr(sweep, "validate", lambda *args: checked.append(args))

    class Made(Exception):
        pass

    def specs(*args, **kwargs):
        raise Made(kwargs["mooring"])

    monkeypatch.setattr(sweep, "make_specs", specs)
    monkeypatch.setattr(runner, "ensure_built", lambda: None)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(Made) as e:
        sweep.run_sweep("GRID", tmp_path / "s", stop_time=3.0, step=0.1, output_interval=0.5, settle=1.5,
                        mooring="layouts/mine", start="equilibrium", rotor="turbine", sets=["a=1"])
    assert str(e.value) == str(tmp_path / "layouts" / "mine")
    case = checked[0][1]
    assert checked == [("GRID", case, ["a=1"], 3.0, 0.1, 0.5, "turbine", "equilibrium", 1.5, "layouts/mine")]

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "ensure_built", interrupted)
    with pytest.raises(SweepInterrupted) as e:
        sweep.run_sweep("GRID", tmp_path / "s")
    assert str(e.value) == "interrupted before any case ran"

    def failed():
        _INTERRUPTED.set()                     # the Ctrl-C reached an FMU, which reported a failure
        raise SimulationError("an FMU failed")

    monkeypatch.setattr(runner, "ensure_built", failed)
    try:
        with pytest.raises(SweepInterrupted) as e:
            sweep.run_sweep("GRID", tmp_path / "s")
    finally:
        _INTERRUPTED.clear()
    assert str(e.value) == "interrupted before any case ran"


def test_a_specs_defaults_and_its_start_time(tmp_path):
    """make_specs without settings: the command's defaults; each spec carries the sweep's start,
    so that a case finished by a later sweep after it started is not run again over it."""
    import time

    from umpcosim.sweeps.grid import parse_grid
    before = time.time()
    spec = sweep.make_specs(parse_grid(["platform.net_buoyancy=1000,1200"]), tmp_path)[0]
    assert (spec["algorithm"], spec["plots"], spec["resume"], spec["start"], spec["rotor"], spec["mooring"],
            spec["sweep_id"]) == ("gauss-seidel", True, False, "paper", "paper", "single", None)
    assert before <= spec["started"] <= time.time()
    folder = Path(spec["out"])
    folder.mkdir()
    for name in ("summary.json", "results.csv"):
        (folder / name).write_text("x")
    record = {"status": "ok", "settings": cases._settings(spec), "row": cases._row(spec, "ok"), "sweep_id": "other"}
    (folder / "case.json").write_text(json.dumps(dict(record, finished=spec["started"] + 5)))
    assert cases._standing_record(spec) is not None                    # finished after this sweep started
    (folder / "case.json").write_text(json.dumps(dict(record, finished=spec["started"] - 5)))
    assert cases._standing_record(spec) is None                        # before: this sweep runs it again


class _Cases:
    """runner.run_case stood in for: each case writes its two result files (no FMU runs) and is
    recorded with what it was given; a case with a value in `full` finds the disk full."""

    def __init__(self, monkeypatch, full=()):
        from umpcosim import runner
        self.calls, self.full = [], full
        monkeypatch.setattr(runner, "run_case", self)
        monkeypatch.setattr(runner, "ensure_built", lambda: None)

    def __call__(self, **given):
        import errno
        self.calls.append(given)
        if any(s.endswith(f"={v}") for s in given["sets"] for v in self.full):
            raise OSError(errno.ENOSPC, "No space left on device", str(given["out"] / "results.csv"))
        for name in ("summary.json", "results.csv"):
            (given["out"] / name).write_text("x")


def _one_spec(out, value="1000", sweep_id="s1"):
    """The spec of the one case platform.net_buoyancy=value of a sweep into out."""
    return sweep.make_specs([("platform.net_buoyancy", [value])], out, sweep_id=sweep_id)[0]


def _records(out, names):
    return [json.loads((out / n / "case.json").read_text()) for n in names]


def test_a_sweep_runs_its_cases_with_its_settings_records_them_and_resumes(tmp_path, monkeypatch):
    """In this process (workers=0): each case gets the sweep's settings and its value; sweep.json
    records the grid and the settings by their names; one id marks this sweep's records. Run
    again: resumed, every case reused and counted at once on the bar; with overwrite (or
    resume=False) every case runs again, and overwrite's clearing leaves no reused row without
    its folder."""
    from umpcosim.sweeps.grid import parse_grid
    fake = _Cases(monkeypatch)
    bars = []

    def bar(total, progress):
        bars.append((total, progress, _Bar()))
        return bars[-1][2]

    monkeypatch.setattr(sweep, "_bar", bar)
    grid, out = parse_grid(["platform.net_buoyancy=1000,1200"]), tmp_path / "s"
    names = ["net_buoyancy-1000", "net_buoyancy-1200"]
    settings = dict(stop_time=3.0, step=0.1, output_interval=0.5, workers=0, plots=False, case_plots=False)
    rows = sweep.run_sweep(grid, out, sets=["cable.segments=10"], progress=True, **settings)
    assert [c["sets"] for c in fake.calls] == [["cable.segments=10", "platform.net_buoyancy=1000"],
                                               ["cable.segments=10", "platform.net_buoyancy=1200"]]
    for c in fake.calls:
        assert (c["case"], c["stop_time"], c["step"], c["output_interval"], c["plots"], c["algorithm"]) == (
            "paper_n1000_u0514", 3.0, 0.1, 0.5, False, "gauss-seidel")
    assert [r["case"] for r in rows] == names and [r["reused"] for r in rows] == [False, False]
    assert json.loads((out / "sweep.json").read_text()) == {
        "grid": [["platform.net_buoyancy", ["1000", "1200"]]],
        "settings": {"case": "paper_n1000_u0514", "sets": ["cable.segments=10"], "stop_time": 3.0, "step": 0.1,
                     "algorithm": "gauss-seidel", "output_interval": 0.5, "rotor": "paper", "start": "paper",
                     "settle": None, "mooring": "single"}}
    first = {r["sweep_id"] for r in _records(out, names)}
    assert len(first) == 1 and all(isinstance(i, str) and i for i in first)
    assert [(b[0], b[1], b[2].updates) for b in bars] == [(2, True, [0, 1, 1])]

    fake.calls.clear()
    rows = sweep.run_sweep(grid, out, sets=["cable.segments=10"], **settings)        # resumed
    assert fake.calls == [] and [r["reused"] for r in rows] == [True, True]
    assert [(b[0], b[1], b[2].updates) for b in bars[1:]] == [(2, None, [2])]

    rows = sweep.run_sweep(grid, out, sets=["cable.segments=10"], overwrite=True, **settings)
    assert len(fake.calls) == 2 and [r["reused"] for r in rows] == [False, False]
    assert all((out / n / "results.csv").is_file() for n in names)
    second = {r["sweep_id"] for r in _records(out, names)}
    assert len(second) == 1 and second != first
    rows = sweep.run_sweep(grid, out, sets=["cable.segments=10"], resume=False, **settings)
    assert len(fake.calls) == 4 and [r["reused"] for r in rows] == [False, False]


@pytest.mark.parametrize("full, first, more, finished", [
    (["1100"], "1100", "", "3 of 4"), (["1100", "1300"], "1100", " (and 1 more case folder)", "2 of 4"),
    (["1000", "1100", "1300"], "1000", " (and 2 more case folders)", "1 of 4")])
def test_case_folders_that_cannot_be_written_stop_the_sweep_naming_the_first(tmp_path, monkeypatch, full, first,
                                                                             more, finished):
    from umpcosim.sweeps.grid import parse_grid
    from umpcosim.sweeps.signals import SweepStopped
    _Cases(monkeypatch, full=full)
    out = tmp_path / "s"
    with pytest.raises(SweepStopped) as e:
        sweep.run_sweep(parse_grid(["platform.net_buoyancy=1000,1100,1200,1300"]), out, workers=0, plots=False,
                        case_plots=False, progress=False)
    assert str(e.value) == (f"cannot write {out / f'net_buoyancy-{first}' / 'results.csv'}: No space left on "
                            f"device{more}; {finished} cases finished; re-run the same command to resume")
    assert [r["status"] for r in e.value.rows] == [
        "unfinished" if v in full else "ok" for v in ("1000", "1100", "1200", "1300")]
    assert sweep.read_table(out / "sweep.csv")[1]["status"] == "unfinished"


def test_a_sweep_table_that_cannot_be_written_stops_it_with_its_rows(tmp_path, monkeypatch):
    import errno

    from umpcosim.sweeps.grid import parse_grid
    from umpcosim.sweeps.signals import SweepStopped
    _Cases(monkeypatch)
    out = tmp_path / "s"

    def full(table, grid, path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(sweep, "write_table", full)
    with pytest.raises(SweepStopped) as e:
        sweep.run_sweep(parse_grid(["platform.net_buoyancy=1000,1200"]), out, workers=0, plots=False,
                        case_plots=False, progress=False)
    assert str(e.value) == (f"cannot write {out / 'sweep.csv'}: No space left on device; 2 of 2 cases finished; "
                            "re-run the same command to resume")
    assert [(r["case"], r["status"]) for r in e.value.rows] == [("net_buoyancy-1000", "ok"),
                                                               ("net_buoyancy-1200", "ok")]


def test_a_sweeps_notes_go_to_the_listener_it_was_given(tmp_path, monkeypatch):
    """A worker lost on the cluster is said, once the cases are in, to run_sweep's notify; the
    cases draw their own plots unless told not to."""
    from umpcosim.sweeps.grid import parse_grid
    fake = _Cases(monkeypatch)

    def cluster(sw, todo, workers, client, dashboard, conclude):
        for spec in todo:
            sw.take(spec, sweep._run_task(spec))
        sw.lost_workers.append("tcp://10.0.0.2:4000")

    monkeypatch.setattr(sweep, "_run_dask", cluster)
    heard = []
    rows = sweep.run_sweep(parse_grid(["platform.net_buoyancy=1000,1200"]), tmp_path / "s", workers=2,
                           plots=False, progress=False, notify=heard.append)
    assert [r["status"] for r in rows] == ["ok", "ok"] and [c["plots"] for c in fake.calls] == [True, True]
    assert heard == ["lost worker tcp://10.0.0.2:4000 during the sweep; no case had to be re-run"]


def test_an_interrupted_sweep_carries_its_rows_and_the_signals_status(monkeypatch):
    import signal

    from umpcosim import interrupt
    from umpcosim.sweeps.signals import SweepInterrupted
    rows = [{"case": "c1", "status": "ok"}]
    monkeypatch.setitem(interrupt._state, "signum", signal.SIGTERM)
    e = SweepInterrupted("interrupted by SIGTERM", rows)
    assert (str(e), e.rows, e.rows is rows, e.code) == ("interrupted by SIGTERM", rows, False, 143)
    monkeypatch.setitem(interrupt._state, "signum", None)
    assert (SweepInterrupted("interrupted").rows, SweepInterrupted("interrupted").code) == ([], 130)


def _closed_figures(monkeypatch) -> list:
    """The figures pyplot closes from now on (each plot closes its figure once it is saved)."""
    from umpcosim import plots
    figures = []
    real_close = plots.plt.close
    monkeypatch.setattr(plots.plt, "close", lambda fig: (figures.append(fig), real_close(fig)))
    return figures


def test_the_parameter_plots_draw_each_value_with_the_others_named(tmp_path, monkeypatch):
    """offset_roll_vs_<name>.png per swept parameter (its name made a file name), two panels
    side by side: a flag's values as labelled positions in the order met, a number as itself;
    one line per combination of the others, named without their instance."""
    import numpy as np

    from umpcosim.sweeps.plots import plot_parameters
    figures = _closed_figures(monkeypatch)
    grid = [("Line A.taut", ["true", "false"]), ("platform.inertia.xx", ["9e5", "1e6"])]
    specs, rows = [], []
    for flag in ("true", "false"):
        for xx in ("9e5", "1e6"):
            specs.append({"values": {"Line A.taut": flag, "platform.inertia.xx": xx}, "stop_time": 50.0})
            rows.append({"status": "ok", "Line A.taut": flag == "true", "platform.inertia.xx": float(xx),
                         "final.platform.x": float(xx) / 1e5 + (flag == "true"), "mean.platform.roll": math.radians(1)})
    written = plot_parameters(rows, grid, specs, tmp_path)
    assert written == [tmp_path / "offset_roll_vs_Line_A.taut.png", tmp_path / "offset_roll_vs_platform.inertia.xx.png"]
    assert all(p.is_file() for p in written)
    by_flag, by_xx = figures
    for fig in figures:
        left, right = fig.axes
        assert tuple(fig.get_size_inches()) == (10, 4) and left.get_position().x1 < right.get_position().x0
    left = by_flag.axes[0]
    assert [t.get_text() for t in left.get_xticklabels()] == ["True", "False"]
    assert [(line.get_label(), list(line.get_xdata()), list(line.get_ydata())) for line in left.get_lines()] == [
        ("inertia.xx=9e5", [0.0, 1.0], [10.0, 9.0]), ("inertia.xx=1e6", [0.0, 1.0], [11.0, 10.0])]
    left = by_xx.axes[0]
    assert [(line.get_label(), list(line.get_xdata())) for line in left.get_lines()] == [
        ("taut=true", [9e5, 1e6]), ("taut=false", [9e5, 1e6])]
    assert np.allclose(by_xx.axes[1].get_lines()[0].get_ydata(), 1.0)


def test_a_swept_value_is_a_position_unless_every_value_is_a_number():
    from umpcosim.sweeps.plots import _axis_values
    assert _axis_values([1200, 1000.5]) == ([1200.0, 1000.5], None)
    assert _axis_values(["b", "a", "b"]) == ([0.0, 1.0, 0.0], ["b", "a"])
    assert _axis_values([True, False, True]) == ([0.0, 1.0, 0.0], ["True", "False"])
    assert _axis_values([1, "a"]) == ([0.0, 1.0], ["1", "a"])


def _frame_in(path: str, function: str):
    """A frame of a function named `function` whose code says it is in the file `path`, called
    from this test, and the frame it calls (one deeper)."""
    scope = {}
    exec(compile(f"import sys\ndef {function}(inner):\n    return inner()\n", path, "exec"), scope)
    return scope[function](lambda: sys._getframe())


def test_a_ctrl_c_waits_while_an_fmu_is_called_or_instances_are_freed(tmp_path):
    from umpcosim.sweeps.signals import _inside_an_fmu
    here = sys._getframe()
    assert _inside_an_fmu(here) is False and _inside_an_fmu(None) is False
    fmpy = os.path.join(os.sep, "venv", "site-packages", "fmpy", "fmi2.py")
    assert _inside_an_fmu(_frame_in(fmpy, "doStep")) is True                 # a caller's frame in fmpy
    umpcosim = os.path.join(os.sep, "src", "umpcosim", "fmu.py")
    assert _inside_an_fmu(_frame_in(umpcosim, "free")) is True
    assert _inside_an_fmu(_frame_in(os.path.join(os.sep, "src", "umpcosim", "master.py"), "_free")) is True
    assert _inside_an_fmu(_frame_in(umpcosim, "extracted")) is False          # another function of fmu.py
    assert _inside_an_fmu(_frame_in(os.path.join(os.sep, "src", "other", "fmu.py"), "free")) is False
    assert _inside_an_fmu(_frame_in(os.path.join(os.sep, "src", "myfmpy", "x.py"), "doStep")) is False


def test_one_case_run_alone_gives_its_row(tmp_path, monkeypatch):
    """run_one (a case outside a sweep, no sweep id): the row of its run, its folder in place;
    run again, the folder's record stands (reused)."""
    fake = _Cases(monkeypatch)
    spec = _one_spec(tmp_path, "1100", sweep_id=None)
    row = sweep.run_one(spec)
    assert row["case"] == "net_buoyancy-1100" and row["status"] == "ok" and row["reused"] is False
    assert len(fake.calls) == 1 and (tmp_path / "net_buoyancy-1100" / "case.json").is_file()
    again = sweep.run_one(spec)
    assert again == dict(json.loads(json.dumps(row)), reused=True) and len(fake.calls) == 1
    given = fake.calls[0]
    assert (given["progress"], given["overwrite"], given["system_path"], given["start"]) == (False, True, None, "paper")
    older = {k: v for k, v in _one_spec(tmp_path, "1200", sweep_id=None).items()
             if k not in ("rotor", "mooring", "start")}                      # a spec of an earlier umpcosim
    assert sweep.run_one(older)["status"] == "ok"
    assert (fake.calls[-1]["system_path"], fake.calls[-1]["start"]) == (None, "paper")


def _parameter_figures(tmp_path, monkeypatch, grid, value):
    """The figures plot_parameters draws for the grid (every combination ok; final X = value(v))."""
    import itertools

    from umpcosim.sweeps.plots import plot_parameters
    figures = _closed_figures(monkeypatch)
    specs, rows = [], []
    for combo in itertools.product(*(values for _, values in grid)):
        v = dict(zip((n for n, _ in grid), combo))
        specs.append({"values": v, "stop_time": 50.0})
        rows.append({"status": "ok", **{n: float(x) for n, x in v.items()}, "final.platform.x": value(v),
                     "mean.platform.roll": math.radians(1.0)})
    return plot_parameters(rows, grid, specs, tmp_path), figures


def test_a_parameter_plot_is_titled_labelled_marked_and_sized_as_drawn(tmp_path, monkeypatch):
    """Its title and axis labels, lines with markers on a light grid, the other parameters in
    the legend (8 pt) with no count below MAX_LEGEND lines, saved at 110 dpi (10 x 4 in)."""
    import struct

    from umpcosim.plots import MAX_LEGEND
    grid = [("platform.net_buoyancy", ["1000", "1200"]), ("cable.segments", ["10", "20"]),
            ("current_speed", [f"0.{k + 1}" for k in range(MAX_LEGEND // 2)])]
    written, figures = _parameter_figures(tmp_path, monkeypatch, grid, lambda v: float(v["current_speed"]))
    fig = figures[0]                                     # against the net buoyancy: MAX_LEGEND lines exactly
    assert fig._suptitle.get_text() == "Final offset and mean roll against platform.net_buoyancy"
    for ax in fig.axes:
        assert ax.get_xlabel() == "platform.net_buoyancy (N)"
        assert all(line.get_marker() == "o" and line.get_linestyle() == "-" for line in ax.get_lines())
        assert ax.xaxis.get_gridlines()[0].get_alpha() == 0.3
        legend = ax.get_legend()
        assert len(legend.get_texts()) == MAX_LEGEND and legend.get_title().get_text() == ""
        assert {t.get_fontsize() for t in legend.get_texts()} == {8.0} and legend.get_title().get_fontsize() == 8.0
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()][:2] == [
        "segments=10, current_speed=0.1", "segments=10, current_speed=0.2"]
    width, height = struct.unpack(">II", written[0].read_bytes()[16:24])            # the PNG's IHDR
    assert (width, height) == (1100, 440)


def test_a_drawing_warning_names_the_plot_it_came_from(tmp_path, monkeypatch, capfd):
    import warnings

    from umpcosim.sweeps import plots

    def warns(name, grid, specs, ok, path):
        warnings.warn("odd data", UserWarning)

    monkeypatch.setattr(plots, "_plot_parameter", warns)
    plots.plot_parameters([{"status": "ok"}], [("platform.net_buoyancy", ["1"])], [{"values": {}}], tmp_path)
    assert capfd.readouterr().err == (f"umpcosim: warning: drawing {tmp_path / 'offset_roll_vs_platform.net_buoyancy.png'}"
                                      ": odd data\n")


def test_what_killed_writers_left_is_removed_and_only_that(tmp_path):
    """_remove_leftovers: earlier case folders moved aside, the temporary folders of attempts (of
    one sweep, or of all), half-written sweep files; never a case folder or another file."""
    from umpcosim.sweeps import claims
    names = [".old-c1~5~ab", ".tmp-c1~s1~7", ".tmp-c2~s2~8", "c1", "notes.txt", ".sweep.123-4.tmp.csv"]
    for name in names:
        (tmp_path / name).mkdir() if not name.endswith((".txt", ".csv")) else (tmp_path / name).write_text("x")
    claims._remove_leftovers(tmp_path, "s1")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".tmp-c2~s2~8", "c1", "notes.txt"]
    claims._remove_leftovers(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c1", "notes.txt"]
    claims._remove_leftovers(tmp_path / "gone")                                       # no folder: nothing to do


def test_a_row_with_a_column_the_table_no_longer_has_is_written_without_it(tmp_path):
    """A case.json of an earlier umpcosim can hold a column since dropped: sweep.csv leaves it out."""
    grid = [("platform.net_buoyancy", ["1000"])]
    row = dict(cases._row({"name": "c1", "values": {"platform.net_buoyancy": "1000"}}, "ok"), old_column=1.0)
    table.write_table([row], grid, tmp_path / "sweep.csv")
    back = table.read_table(tmp_path / "sweep.csv")
    assert "old_column" not in back[0] and back[0]["case"] == "c1"


def _record(values=("1000", "1200"), **settings):
    from umpcosim.runner import DEFAULT_CASE
    base = {"case": DEFAULT_CASE, "sets": [], "stop_time": None, "step": None, "algorithm": "gauss-seidel",
            "output_interval": None, "rotor": "paper", "start": "paper", "settle": None, "mooring": "single"}
    return claims._sweep_record([("platform.net_buoyancy", list(values))], dict(base, **settings))


def test_a_folder_is_this_sweeps_or_names_what_differs(tmp_path):
    """_other_sweep: None for an empty folder or this sweep's; else what differs, read from
    sweep.json (settings an older one lacks taken as their old defaults) or, without one, from an
    earlier umpcosim's sweep.csv by its cases."""
    names = ["net_buoyancy-1000", "net_buoyancy-1200"]
    mine = _record()
    assert claims._other_sweep(tmp_path, mine, names) is None
    (tmp_path / "sweep.csv").write_text("case,status\nnet_buoyancy-1000,ok\nnet_buoyancy-1200,ok\n")
    assert claims._other_sweep(tmp_path, mine, names) is None
    (tmp_path / "sweep.csv").write_text("case,status\nnet_buoyancy-900,ok\n")
    assert claims._other_sweep(tmp_path, mine, names) == ["grid"]
    (tmp_path / "sweep.csv").unlink()
    (tmp_path / "sweep.csv").mkdir()                                              # unreadable
    assert claims._other_sweep(tmp_path, mine, names) == ["grid"]
    for text in ("{not json", "[1, 2]"):
        (tmp_path / "sweep.json").write_text(text)
        assert claims._other_sweep(tmp_path, mine, names) == ["unreadable sweep.json"]
    for theirs, differs in [(mine, None), (_record(stop_time=50.0), ["stop_time"]),
                            (_record(("900",), stop_time=50.0, rotor="turbine"), ["grid", "stop_time", "rotor"]),
                            ({"grid": mine["grid"], "settings": {k: v for k, v in mine["settings"].items()
                                                                  if k not in ("mooring", "settle")}}, None),
                            ({"grid": mine["grid"], "settings": 5}, ["case", "sets", "algorithm"])]:
        (tmp_path / "sweep.json").write_text(json.dumps(theirs))
        assert claims._other_sweep(tmp_path, mine, names) == differs, theirs


def test_a_sweep_folder_is_refused_for_a_runs_files_or_another_sweep_in_one_line(tmp_path):
    from umpcosim.errors import SimulationError
    names = ["net_buoyancy-1000", "net_buoyancy-1200"]
    for f in ("summary.json", "results.csv"):
        (tmp_path / "r" / f).parent.mkdir(exist_ok=True)
        (tmp_path / "r" / f).write_text("x")
    with pytest.raises(SimulationError) as e:
        claims._check_folder(tmp_path / "r", _record(), names, overwrite=True)
    assert str(e.value) == f"{tmp_path / 'r'} holds the files of a run (results.csv, summary.json), not a sweep; " \
                           "use another --out"
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "sweep.json").write_text(json.dumps(_record(("900",), step=0.1)))
    with pytest.raises(SimulationError) as e:
        claims._check_folder(tmp_path / "s", _record(), names, overwrite=False)
    assert str(e.value) == f"{tmp_path / 's'} holds another sweep (other grid, step); use --overwrite to replace " \
                           "it, or another --out"
    assert claims._check_folder(tmp_path / "s", _record(), names, overwrite=True) is None


def test_a_sweep_folder_is_made_locked_and_recorded_or_the_stop_names_the_file(tmp_path):
    from umpcosim import folders
    from umpcosim.errors import SimulationError
    from umpcosim.sweeps.signals import SweepStopped
    out = tmp_path / "a" / "s"
    lock = claims._lock_folder(out, _record(), [], False)
    try:
        with pytest.raises(SimulationError) as e:
            folders.lock(out, "run")
        assert f"is in use by another umpcosim command (pid {os.getpid()}, sweep)" in str(e.value)
    finally:
        lock.release()
    claims._claim(tmp_path / "b" / "s", _record(), overwrite=False)               # its parents made too
    assert json.loads((tmp_path / "b" / "s" / "sweep.json").read_text()) == json.loads(json.dumps(_record()))
    (tmp_path / "f").write_text("x")
    with pytest.raises(SweepStopped) as e:
        claims._lock_folder(tmp_path / "f" / "s", _record(), [], False)
    assert str(e.value) == f"cannot write {tmp_path / 'f' / 's'}: Not a directory"
    (tmp_path / "c" / "sweep.json").mkdir(parents=True)
    with pytest.raises(SweepStopped) as e:
        claims._claim(tmp_path / "c", _record(), overwrite=False)
    assert str(e.value) == f"cannot write {tmp_path / 'c' / 'sweep.json'}: Is a directory"


def test_a_case_task_counts_its_earlier_attempts_and_leaves_no_temporary_folder(tmp_path, monkeypatch):
    """_run_task: the temporary folders earlier attempts of this case left (their workers died)
    are removed and counted: this run is attempt 3, in its record too."""
    fake = _Cases(monkeypatch)
    spec = _one_spec(tmp_path)
    for pid in (111, 222):
        (tmp_path / f".tmp-net_buoyancy-1000~s1~{pid}").mkdir()
    (tmp_path / ".tmp-net_buoyancy-1000~s2~333").mkdir()                 # another sweep's: left
    alone = dict(spec, sweep_id=None, name="net_buoyancy-1100", out=str(tmp_path / "net_buoyancy-1100"),
                 values={"platform.net_buoyancy": "1100"})
    (tmp_path / ".tmp-net_buoyancy-1100~run~9").mkdir()                  # run_one's attempt, no sweep id
    assert cases._run_task(alone)["attempt"] == 2
    result = cases._run_task(spec)
    assert (result["attempt"], result["fault"], result["row"]["status"]) == (3, False, "ok")
    assert json.loads((tmp_path / "net_buoyancy-1000" / "case.json").read_text())["attempt"] == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == [".tmp-net_buoyancy-1000~s2~333", "net_buoyancy-1000",
                                                          "net_buoyancy-1100"]
    assert len(fake.calls) == 2 and fake.calls[1]["out"].name.startswith(".tmp-net_buoyancy-1000~s1~")


def test_a_case_task_without_its_sweeps_folder_is_a_fault_of_the_sweep(tmp_path, monkeypatch):
    import socket
    fake = _Cases(monkeypatch)
    spec = _one_spec(tmp_path / "gone")
    result = cases._run_task(spec)
    assert (result["fault"], result["row"]["status"], result["row"]["case"]) == (True, "unfinished", "net_buoyancy-1000")
    assert result["row"]["error"] == (f"no folder {tmp_path / 'gone'} on {socket.gethostname()} (every worker must "
                                      "see --out at the same path)")
    assert fake.calls == []


@pytest.mark.parametrize("raised, status, fault, error", [
    (OSError(1, "Operation not permitted"), "error", False, "PermissionError: [Errno 1] Operation not permitted"),
    (OSError(28, "No space left on device", "/x/results.csv"), "unfinished", True,
     "cannot write /x/results.csv: No space left on device"),
    (OSError(28, "No space left on device"), "unfinished", True,
     "cannot write {final}: No space left on device"),                   # no file named: the case's folder
    (ValueError("odd"), "error", False, "ValueError: odd")])
def test_a_case_whose_folder_cannot_be_put_in_place(tmp_path, monkeypatch, raised, status, fault, error):
    """After the run: a write error moving the folder into place is the sweep's fault (unfinished),
    any other error the case's; the temporary folder is removed either way."""
    _Cases(monkeypatch)

    def place(spec, tmp, final):
        raise raised

    monkeypatch.setattr(cases, "_place", place)
    spec = _one_spec(tmp_path)
    result = cases._run_task(spec)
    assert (result["row"]["status"], result["fault"], result["row"]["error"], result["attempt"]) == (
        status, fault, error.format(final=tmp_path / "net_buoyancy-1000"), 1)
    assert list(tmp_path.iterdir()) == []


def test_a_case_json_records_the_run_its_settings_and_where_it_ran(tmp_path, monkeypatch):
    """case.json (indented): the row and its status, the sweep's settings, no error, this
    sweep's id, the attempt, when it finished, and the host, process and FMU extractions of the
    worker; the row's wall time lies within the task's."""
    import socket
    import time

    from umpcosim import fmu
    _Cases(monkeypatch)
    spec = _one_spec(tmp_path)
    before = time.time()
    wall = time.perf_counter()
    result = cases._run_task(spec)
    wall, after = time.perf_counter() - wall, time.time()
    text = (Path(spec["out"]) / "case.json").read_text()
    record = json.loads(text)
    assert text.startswith('{\n  "status": "ok",\n  "settings": {\n    "')
    assert sorted(record) == ["attempt", "error", "finished", "fmu_extractions_in_process", "host", "row",
                              "settings", "status", "sweep_id", "worker_pid"]
    assert (record["status"], record["error"], record["sweep_id"], record["attempt"]) == ("ok", "", "s1", 1)
    assert record["settings"] == cases._settings(spec)
    assert json.dumps(record["row"]) == json.dumps(result["row"])          # NaN for the metrics a fake run lacks
    assert (record["host"], record["worker_pid"]) == (socket.gethostname(), os.getpid())
    assert record["fmu_extractions_in_process"] == len(fmu._EXTRACTED)
    assert before <= record["finished"] <= after and 0 < record["row"]["wall_time_s"] <= wall


@pytest.mark.parametrize("raised, error, traceback", [
    (OSError(13, "Permission denied"), "PermissionError: [Errno 13] Permission denied", False),
    (ValueError("odd"), "ValueError: odd", True)])
def test_a_case_that_raises_is_recorded_as_its_error(tmp_path, monkeypatch, raised, error, traceback):
    """A case whose run raises an OSError that is no write error, or anything unexpected: its row
    and case.json hold the error by its type and text; the unexpected one's traceback is kept in
    error.txt."""
    from umpcosim import runner
    _Cases(monkeypatch)

    def fails(**given):
        raise raised

    monkeypatch.setattr(runner, "run_case", fails)
    spec = _one_spec(tmp_path)
    row = cases._run_task(spec)["row"]
    folder = Path(spec["out"])
    record = json.loads((folder / "case.json").read_text())
    assert (row["status"], row["error"], record["status"], record["error"]) == ("error", error, "error", error)
    assert sorted(p.name for p in folder.iterdir()) == ["case.json"] + ["error.txt"] * traceback
    if traceback:
        text = (folder / "error.txt").read_text()
        assert text.startswith("Traceback (most recent call last):") and text.endswith("ValueError: odd\n")


def test_a_case_whose_folder_cannot_even_be_read_is_an_error_of_the_case(tmp_path, monkeypatch):
    """An OSError before the case's temporary folder exists (its case.json unreadable) is the
    case's error, not a crash of the task."""
    fake = _Cases(monkeypatch)

    def unreadable(spec, folder=None):
        raise OSError(1, "Operation not permitted")

    monkeypatch.setattr(cases, "_standing_record", unreadable)
    spec = _one_spec(tmp_path)
    result = cases._run_task(spec)
    assert (result["row"]["status"], result["row"]["error"], result["fault"]) == (
        "error", "PermissionError: [Errno 1] Operation not permitted", False)
    assert fake.calls == [] and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("code, status, fault, error", [
    (28, "unfinished", True, "cannot write /x/results.csv: No space left on device"),
    (13, "error", False, "results.csv: permission denied")])
def test_a_run_whose_results_cannot_be_written_is_the_sweeps_fault_or_the_cases(tmp_path, monkeypatch, code, status,
                                                                               fault, error):
    """runner's OutputError: a full disk (or another of the sweep's storage faults) is the sweep's
    fault, named as the file; any other write error is the case's, in its own words."""
    from umpcosim.errors import OutputError
    fake = _Cases(monkeypatch)

    def fails(**given):
        fake.calls.append(given)
        e = OutputError("results.csv: permission denied" if code == 13 else "disk full")
        e.errno, e.filename = code, "/x/results.csv"
        raise e

    from umpcosim import runner
    monkeypatch.setattr(runner, "run_case", fails)
    spec = _one_spec(tmp_path)
    result = cases._run_task(spec)
    assert (result["row"]["status"], result["fault"], result["row"]["error"]) == (status, fault, error)


def test_a_case_another_run_finished_meanwhile_takes_that_runs_row(tmp_path, monkeypatch):
    fake = _Cases(monkeypatch)
    spec = _one_spec(tmp_path)
    theirs = dict(cases._row(spec, "ok"), wall_time_s=9.0)
    monkeypatch.setattr(cases, "_place", lambda spec, tmp, final: {"row": theirs, "sweep_id": "s0"})
    result = cases._run_task(spec)
    assert result["attempt"] == 0 and result["row"] == dict(theirs, reused=True) and len(fake.calls) == 1
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(cases, "_standing_record", lambda spec, folder=None: {"row": theirs, "sweep_id": "s1"})
    result = cases._run_task(spec)                                      # its folder's record stands: not run
    assert result["attempt"] == 0 and result["row"] == theirs and len(fake.calls) == 1


def _folder(path, text):
    path.mkdir()
    (path / "results.csv").write_text(text)
    return path


def _contents(out):
    return {p.name: (p / "results.csv").read_text() if (p / "results.csv").exists() else None
            for p in out.iterdir()}


def test_a_finished_case_folder_replaces_the_earlier_one_whole(tmp_path):
    """_place: the earlier folder is moved aside, the new one renamed into place, the old one
    removed; nothing else is left in the sweep's folder."""
    spec = _one_spec(tmp_path)
    final = Path(spec["out"])
    tmp = _folder(tmp_path / ".tmp-x", "new")
    assert cases._place(spec, tmp, final) is None
    assert _contents(tmp_path) == {final.name: "new"}
    _folder(tmp, "newer")
    assert cases._place(spec, tmp, final) is None
    assert _contents(tmp_path) == {final.name: "newer"}


def test_a_case_folder_that_cannot_be_put_in_place_leaves_the_earlier_one_there(tmp_path, monkeypatch):
    """The rename into place refused (not by another run's folder): the earlier folder is moved
    back, and the error raised."""
    import errno
    spec = _one_spec(tmp_path)
    final = _folder(Path(spec["out"]), "old")
    tmp = _folder(tmp_path / ".tmp-x", "new")
    rename = os.rename

    def refused(src, dst):
        if Path(src) == tmp:
            raise OSError(errno.EACCES, "Permission denied", str(dst))
        rename(src, dst)

    monkeypatch.setattr(cases.os, "rename", refused)
    with pytest.raises(PermissionError) as raised:
        cases._place(spec, tmp, final)
    assert raised.value.filename == str(final)
    assert _contents(tmp_path) == {final.name: "old", tmp.name: "new"}


def test_a_case_folder_whose_earlier_one_cannot_be_moved_back_raises_the_first_error(tmp_path, monkeypatch):
    """The rename into place refused, and the earlier folder's rename back too: the first error
    is raised (the one that says why the case's folder is not in place)."""
    import errno
    spec = _one_spec(tmp_path)
    final = _folder(Path(spec["out"]), "old")
    tmp = _folder(tmp_path / ".tmp-x", "new")
    rename = os.rename

    def refused(src, dst):
        if Path(src) == tmp or Path(dst) == final:
            raise OSError(errno.EACCES if Path(src) == tmp else errno.EIO, "refused", str(src))
        rename(src, dst)

    monkeypatch.setattr(cases.os, "rename", refused)
    with pytest.raises(PermissionError) as raised:
        cases._place(spec, tmp, final)
    assert raised.value.filename == str(tmp)
    left = _contents(tmp_path)
    assert left.pop(tmp.name) == "new" and list(left.values()) == ["old"]
    assert next(iter(left)).startswith(f".old-{final.name}~{os.getpid()}~")


def test_a_case_folder_that_other_runs_keep_replacing_is_tried_three_times(tmp_path, monkeypatch):
    """Each rename into place finds another run's folder there (EEXIST): three tries, then an
    OSError that says so; the folder standing there stays."""
    import errno
    spec = _one_spec(tmp_path)
    final = _folder(Path(spec["out"]), "theirs")
    tmp = _folder(tmp_path / ".tmp-x", "new")
    rename, tries = os.rename, []

    def raced(src, dst):
        if Path(src) == tmp:
            tries.append(dst)
            raise OSError(errno.EEXIST, "File exists", str(dst))
        rename(src, dst)

    monkeypatch.setattr(cases.os, "rename", raced)
    with pytest.raises(OSError) as raised:
        cases._place(spec, tmp, final)
    assert raised.value.errno == errno.EEXIST and str(raised.value) == (
        f"[Errno 17] {final} keeps being replaced by other runs of this case")
    assert len(tries) == 3 and _contents(tmp_path) == {final.name: "theirs", tmp.name: "new"}


def test_a_case_folder_finished_meanwhile_by_another_run_of_the_sweep_stands(tmp_path, monkeypatch):
    """Another run of this case (Dask ran the task twice) puts its finished folder in place
    between two tries: its record is returned, its folder kept, tmp left for the caller."""
    import errno
    spec = _one_spec(tmp_path)
    final = Path(spec["out"])
    tmp = _folder(tmp_path / ".tmp-x", "new")
    theirs = {"status": "ok", "settings": cases._settings(spec), "sweep_id": spec["sweep_id"],
              "row": {"case": spec["name"], "status": "ok"}}
    rename = os.rename

    def raced(src, dst):
        if Path(src) == tmp:
            _folder(final, "theirs")
            (final / "case.json").write_text(json.dumps(theirs))
            raise OSError(errno.ENOTEMPTY, "Directory not empty", str(dst))
        rename(src, dst)

    monkeypatch.setattr(cases.os, "rename", raced)
    assert cases._place(spec, tmp, final) == theirs
    assert _contents(tmp_path) == {final.name: "theirs", tmp.name: "new"}


def test_a_sweep_record_that_a_full_disk_stops_names_sweep_json(tmp_path, monkeypatch):
    import errno

    from umpcosim import folders
    from umpcosim.sweeps.signals import SweepStopped

    def full(path, text):
        raise OSError(errno.ENOSPC, "No space left on device")            # a write(): no file named

    monkeypatch.setattr(folders, "write_whole", full)
    with pytest.raises(SweepStopped) as e:
        claims._claim(tmp_path, _record(), overwrite=False)
    assert str(e.value) == f"cannot write {tmp_path / 'sweep.json'}: No space left on device"


def test_a_number_that_is_not_finite_is_an_empty_cell_of_sweep_csv(tmp_path):
    grid = [("platform.net_buoyancy", ["1000"])]
    row = dict(cases._row({"name": "c1", "values": {"platform.net_buoyancy": "1000"}}, "ok"),
               wall_time_s=math.inf, run_wall_time_s=1.5)
    table.write_table([row], grid, tmp_path / "sweep.csv")
    header, cells = [line.split(",") for line in (tmp_path / "sweep.csv").read_text().splitlines()]
    values = dict(zip(header, cells))
    assert values["wall_time_s"] == "" and values["final.platform.x"] == "" and values["run_wall_time_s"] == "1.5"


# -- the grid: its items, the case names and the checks before anything runs --------------------
def test_a_grid_item_is_split_at_its_first_equals_sign_and_its_commas():
    from umpcosim.sweeps.grid import parse_grid
    assert parse_grid([" platform.net_buoyancy = 1000 , 1200", "current_speed=0.3", "x.y=1=2"]) == [
        ("platform.net_buoyancy", ["1000", "1200"]), ("current_speed", ["0.3"]), ("x.y", ["1=2"])]


@pytest.mark.parametrize("items, message", [
    (["platform.net_buoyancy"], "--grid 'platform.net_buoyancy': expected instance.variable=v1,v2,..."),
    (["=1000,1200"], "--grid '=1000,1200': expected instance.variable=v1,v2,..."),
    (["platform.net_buoyancy= "], "--grid 'platform.net_buoyancy= ': expected instance.variable=v1,v2,..."),
    (["platform.net_buoyancy=1000,,1200"], "--grid 'platform.net_buoyancy=1000,,1200': expected instance.variable=v1,v2,..."),
    (["a.b=1", "a.b=2"], "--grid 'a.b=2': a.b is already swept"),
    (["a.b=1,2,1"], "--grid 'a.b=1,2,1': a value is repeated"),
    ([], "a sweep needs at least one --grid instance.variable=v1,v2,..."),
    (None, "a sweep needs at least one --grid instance.variable=v1,v2,...")])
def test_a_grid_item_that_is_not_name_equals_values_is_refused_by_its_text(items, message):
    from umpcosim.errors import SimulationError
    from umpcosim.sweeps.grid import parse_grid
    with pytest.raises(SimulationError) as refused:
        parse_grid(items)
    assert str(refused.value) == message


def test_a_case_folder_name_is_its_values_by_their_short_names():
    """The part after the first dot names a parameter (bare names stay bare), unless two would be
    the same; then the whole names. Letters of both cases, digits and ._+- are kept."""
    from umpcosim.sweeps.grid import case_name
    assert case_name({"platform.net_buoyancy": "1200", "current_speed": "0.386", "rotor.blade.pitch": "A+3e-1"}) == (
        "net_buoyancy-1200__current_speed-0.386__blade.pitch-A+3e-1")
    assert case_name({"cable.nominal_diameter": "0.1", "cable2.nominal_diameter": "0.2"}) == (
        "cable.nominal_diameter-0.1__cable2.nominal_diameter-0.2")


def test_a_case_folder_name_with_other_characters_or_too_long_ends_in_a_hash_of_its_values():
    """Any other character becomes _, and then (or beyond 120 characters) the first 100 are kept
    and the first 8 hex digits of the SHA-1 of the values as sorted JSON appended."""
    import hashlib
    from umpcosim.sweeps.grid import case_name

    def digest(values):
        return hashlib.sha1(json.dumps(dict(sorted(values.items()))).encode()).hexdigest()[:8]

    odd = {"rotor.table_file": "/data/cfd run.csv", "a.b": "1"}
    assert case_name(odd) == f"table_file-_data_cfd_run.csv__b-1_{digest(odd)}"
    at_limit = {"a.b": "x" * 118}                                       # "b-" and 118: 120 characters
    assert case_name(at_limit) == "b-" + "x" * 118
    beyond = {"a.b": "x" * 119}
    assert case_name(beyond) == "b-" + "x" * 98 + f"_{digest(beyond)}"


def _refusal(**given):
    from umpcosim.errors import SimulationError
    from umpcosim.sweeps.grid import parse_grid, validate
    grid = parse_grid(given.pop("grid", ["platform.net_buoyancy=1000,1200"]))
    try:
        validate(grid, **given)
    except SimulationError as e:
        return str(e)
    return None


@pytest.mark.parametrize("given, message", [
    ({}, None),
    ({"grid": ["platform.net_buoyancy=1000,1e3"]},
     "--grid platform.net_buoyancy=1000,1e3: 1000 and 1e3 are the same value; give each value once"),
    ({"sets": ["platform.net_buoyancy=900"]}, "--set platform.net_buoyancy=900 and --grid "
     "platform.net_buoyancy=1000,1200 both set platform.net_buoyancy: set it in one of them only"),
    ({"sets": [" net_buoyancy = 900 "]}, "--set net_buoyancy = 900 and --grid "
     "platform.net_buoyancy=1000,1200 both set platform.net_buoyancy: set it in one of them only"),
    ({"grid": ["current_speed=0.3,0.4", "rotor.current_speed=0.5,0.6"]}, "--grid current_speed=0.3,0.4 and --grid "
     "rotor.current_speed=0.5,0.6 both set rotor.current_speed: set it in one of them only"),
    ({"sets": ["platform.net_buoyancy=abc"]}, "--set platform.net_buoyancy: 'abc' is not a number"),
    ({"sets": ["cable.line_type=chain", "cable.diameter=0.1"]}, "cable.diameter = 0.1 m contradicts line_type = "
     "'chain', which sets it (0.0144 m at nominal_diameter = 0.008 m): leave diameter at its default 0.008 m or "
     "use line_type = 'paper'"),
    ({"sets": ["cable.line_type=chain", "cable.cd_normal=1.2"]}, "cable.cd_normal is given (1.2) with "
     "cable.line_type = 'chain', which sets it from MoorPy's line property database (1.333 at nominal_diameter = "
     "0.008 m): give one of them"),
    ({"sets": ["platform.net_buoyancy=9=9"]}, "--set platform.net_buoyancy: '9=9' is not a number (write the number alone, in N: 9, "
     "not '=9')"),
    ({"grid": ["platform.net_buoyancy=1000,abc"]}, "--grid platform.net_buoyancy: 'abc' is not a number"),
    ({"stop_time": -1.0}, "--stop-time -1.0 must be a finite time after the start time 0 s"),
    ({"step": 0.0}, "--step 0.0 must be a positive, finite number of seconds"),
    ({"output_interval": 0.01}, "--output-interval 0.01 s is not a whole number of steps of 0.05 s (the nearest are 0.05 s)"),
    ({"step": 0.1, "output_interval": 0.05}, "--output-interval 0.05 s is not a whole number of steps of 0.1 s (the nearest are 0.1 s)"),
    ({"stop_time": 10.0, "settle": 20.0}, "--settle 20: the settle time must be >= 0 and below the run's length (10 s)"),
    ({"stop_time": 10.0, "settle": 5.0, "start": "equilibrium"}, None),
    ({"start": "equilibrium", "sets": ["platform.initial.x=1"]},
     "--set platform.initial.x: --start equilibrium sets the platform's initial pose itself"),
    ({"start": "equilibrium", "grid": ["platform.initial.x=1"]},
     "--grid platform.initial.x: --start equilibrium sets the platform's initial pose itself"),
    ({"start": "equilibrium", "sets": ["cable.static_start=true"]},
     "--set cable.static_start: --start equilibrium sets every line's static_start=true itself"),
    ({"start": "equilibrium", "grid": ["cable.static_start=true,false"]},
     "--grid cable.static_start: --start equilibrium sets every line's static_start=true itself"),
    ({"start": "equilibrium", "rotor": "turbine"}, "--start equilibrium needs the paper's rotor (Rotor.fmu); this "
     "system's rotor is Turbine.fmu (use --start paper)"),
    ({"grid": ["cable2.nominal_diameter=0.1,0.2"], "mooring": "spread"}, None),
    ({"grid": ["cable2.nominal_diameter=0.1,0.2"], "rotor": "turbine", "mooring": "spread"}, None),
    ({"grid": ["cable2.nominal_diameter=0.1,0.2"]}, "--grid: unknown parameter 'cable2.nominal_diameter'; did you "
     "mean cable.nominal_diameter or cable.diameter or cable.internal_damping?"),
    ({"start": "nope"}, "unknown start 'nope'"), ({"rotor": "nope"}, "--rotor 'nope': not one of paper, turbine")])
def test_a_sweep_is_checked_whole_before_it_runs(given, message):
    """grid.validate refuses what a run of any of its cases would, in the words of the option that
    gave it; the defaults (the paper's start, the single line) pass."""
    assert _refusal(**given) == message


def _ssd_stop_time():
    """The system's default stop time, read from its SSD with ElementTree."""
    import xml.etree.ElementTree as ET
    root = ET.parse(Path(__file__).parents[1] / "ssp" / "SystemStructure.ssd").getroot()
    return float(next(e for e in root.iter() if e.tag.endswith("DefaultExperiment")).get("stopTime"))


@pytest.mark.parametrize("stops, text", [
    ([100.0], "last 100 s"), ([100.0 - 1e-9], "last 100 s"), ([100.0 - 0.5e-9, 600.0], "last 100 s"),
    ([100.5], "last 100 s"), ([99.5], "whole run"), ([50.0, 100.0 - 2e-9], "whole run"),
    ([50.0, 100.0 - 1e-9], "last 100 s or whole run"), ([50.0, 100.0], "last 100 s or whole run"),
    ([50.0, 99.5], "whole run"), ([50.0, 100.5], "last 100 s or whole run"),
    ([None], "last 100 s"), ([None, 50.0], "last 100 s or whole run")])
def test_the_window_of_a_sweeps_means_is_named_as_each_run_names_its_own(stops, text):
    """The summary window of each case: the last 100 s of a run of 100 s or more (1e-9 s short
    still counts), else the whole run; None is the system's default stop time (600 s)."""
    from umpcosim.sweeps import plots
    assert _ssd_stop_time() == 600.0
    assert plots._window_text([{"stop_time": s} for s in stops]) == text


def test_a_case_row_holds_its_runs_numbers_under_the_tables_columns():
    """_row of a finished run: its values, final/mean/amplitude of each summary column, the design
    block's entries (the window's ends, fatigue's by their dotted keys, None as NaN), only the
    whole-run block's nine, and the run's own wall time; without a summary every number is NaN."""
    spec = _one_spec(Path("out"), value="1.2e3")
    columns = ["platform.x", "platform.y", "platform.z", "platform.roll", "platform.yaw", "platform.pitch",
               "cable.top_tension"]
    summary = {"final": dict.fromkeys(columns, 1.0), "mean_last_100s": dict.fromkeys(columns, 2.0),
               "amplitude_last_100s": dict.fromkeys(columns, 3.0), "wall_time_s": 4.5,
               "design": {"window_s": [500.0, 600.0], "top_tension_max_N": 7.0, "snap_events": None,
                          "fatigue": {"del_m3_N": 8.0}},
               "design_whole_run": {"top_tension_max_N": 9.0, "window_s": [0.0, 600.0], "power_mean_W": 5.0}}
    row = cases._row(spec, "ok", summary, "", 6.5)
    whole = ["top_tension_max_N", "top_tension_min_N", "snap_events", "snap_load_max_N", "safety_factor",
             "uls_cc1_utilisation", "uls_cc2_utilisation", "pitch_max_deg", "roll_max_deg"]
    assert sorted(k for k in row if k.startswith("design_whole_run.")) == sorted(f"design_whole_run.{k}" for k in whole)
    assert row["design_whole_run.top_tension_max_N"] == 9.0 and math.isnan(row["design_whole_run.roll_max_deg"])
    assert (row["design.window_start_s"], row["design.window_end_s"], row["design.top_tension_max_N"],
            row["design.fatigue.del_m3_N"]) == (500.0, 600.0, 7.0, 8.0)
    assert math.isnan(row["design.snap_events"]) and math.isnan(row["design.fatigue.damage_per_year"])
    assert (row["final.platform.x"], row["mean.cable.top_tension"], row["amplitude.platform.pitch"]) == (1.0, 2.0, 3.0)
    assert (row["case"], row["status"], row["platform.net_buoyancy"], row["wall_time_s"], row["run_wall_time_s"],
            row["reused"], row["error"], row["folder"]) == (
        "net_buoyancy-1.2e3", "ok", 1200.0, 6.5, 4.5, False, "", "net_buoyancy-1.2e3")
    bare = cases._row(spec, "error", error="odd")
    assert math.isnan(bare["run_wall_time_s"]) and math.isnan(bare["wall_time_s"]) and bare["error"] == "odd"
    assert sorted(bare) == sorted(row)


@pytest.mark.parametrize("text", ['[1, 2]', '{"status": "ok"}', '{"row": [1]}', '{"row": "x"}', "not json"])
def test_a_case_json_that_is_not_a_record_with_a_row_is_no_record(tmp_path, text):
    (tmp_path / "case.json").write_text(text)
    assert cases._read_record(tmp_path) is None
    (tmp_path / "case.json").write_text('{"row": {}}')
    assert cases._read_record(tmp_path) == {"row": {}}


def test_the_settings_a_record_is_compared_by_take_the_old_defaults_for_what_a_spec_lacks():
    """A spec (or record) from before --rotor, --start, --settle and --mooring: paper, paper,
    no settle time, the single line; the other settings are the spec's own."""
    spec = {"case": "c", "sets": ["a.b=1"], "values": {"a.b": "1"}, "stop_time": 5.0, "step": 0.05,
            "algorithm": "jacobi", "output_interval": 0.5}
    assert cases._settings(spec) == dict(spec, rotor="paper", start="paper", settle=None, mooring="single")
    assert cases._settings(dict(spec, rotor="turbine", extra=1))["rotor"] == "turbine"


@pytest.mark.parametrize("spec_extra, finished, stands", [
    ({}, None, False), ({}, 5.0, False),                       # no resume, no start time: never over
    ({"started": 5.0}, None, False), ({"started": 0.5}, None, False), ({"started": 5.0}, 5.0, False),
    ({"started": 5.0}, 5.5, True), ({"resume": True}, None, True), ({"resume": False, "started": 9.0}, 5.0, False)])
def test_a_finished_record_of_another_sweep_stands_when_resuming_or_when_written_after_this_one_began(
        tmp_path, spec_extra, finished, stands):
    """A successful case.json of another sweep with its results: it stands (the case is not run)
    only on --resume or if it finished after this sweep started; a record without a finishing
    time finished at 0."""
    spec = _one_spec(tmp_path, sweep_id="s1")
    for key in ("started", "resume"):
        del spec[key]
    spec.update(spec_extra)
    folder = Path(spec["out"])
    folder.mkdir()
    record = {"status": "ok", "settings": cases._settings(spec), "sweep_id": "s0", "row": {"case": spec["name"]}}
    if finished is not None:
        record["finished"] = finished
    (folder / "case.json").write_text(json.dumps(record))
    for name in ("summary.json", "results.csv"):
        (folder / name).write_text("x")
    assert (cases._standing_record(spec) == record) is stands


def test_a_case_whose_traceback_cannot_be_kept_is_still_recorded(tmp_path, monkeypatch):
    """error.txt cannot be written (a folder stands there): the case's error is recorded all the
    same, in its row and its case.json."""
    from umpcosim import runner
    _Cases(monkeypatch)

    def fails(**given):
        (given["out"] / "error.txt").mkdir()
        raise ValueError("odd")

    monkeypatch.setattr(runner, "run_case", fails)
    spec = _one_spec(tmp_path)
    row = cases._run_task(spec)["row"]
    assert (row["status"], row["error"]) == ("error", "ValueError: odd")
    assert json.loads((Path(spec["out"]) / "case.json").read_text())["error"] == "ValueError: odd"


@pytest.mark.parametrize("text, value", [
    ("true", True), (" TRUE ", True), ("False", False), ("3", 3), (" 3 ", 3), ("3.5", 3.5), ("1e3", 1000.0),
    ("nan", None), ("abc", "abc"), ("", ""), ("truely", "truely")])
def test_a_table_cell_is_read_as_a_bool_an_int_a_float_or_its_text(text, value):
    from umpcosim.parameters import parse_value
    got = parse_value(text)
    if value is None:
        assert isinstance(got, float) and math.isnan(got)
    else:
        assert got == value and type(got) is type(value)


@pytest.mark.parametrize("named", [True, False])
def test_a_sweep_whose_plots_cannot_be_written_stops_with_its_table_written(tmp_path, monkeypatch, named):
    """The comparison plots are drawn from the table, the grid and every case's spec, here (no
    cluster); a full disk there stops the sweep (SweepStopped) with the table it wrote, naming the
    file (or, if the error names none, the sweep's folder)."""
    import errno

    from umpcosim.sweeps.grid import parse_grid
    from umpcosim.sweeps.signals import SweepStopped
    _Cases(monkeypatch)
    drawn = []

    def draw(rows, grid, specs, out, dask_client=None):
        drawn.append((rows, grid, [s["name"] for s in specs], out, dask_client))
        raise OSError(errno.ENOSPC, "No space left on device", *[str(out / "trajectories.png")] * named)

    monkeypatch.setattr(sweep, "_draw", draw)
    grid = parse_grid(["platform.net_buoyancy=1000,1200"])
    out = tmp_path / "s"
    with pytest.raises(SweepStopped) as stopped:
        sweep.run_sweep(grid, out, stop_time=5.0, workers=0, progress=False)
    assert str(stopped.value) == (f"cannot write {out / 'trajectories.png' if named else out}: No space left on device; 2 of 2 cases "
                                  f"finished (table in {out / 'sweep.csv'}); re-run the same command to draw the plots")
    [(rows, drawn_grid, names, drawn_out, client)] = drawn
    assert (drawn_grid, names, drawn_out, client) == (grid, ["net_buoyancy-1000", "net_buoyancy-1200"], out, None)
    assert [r["case"] for r in stopped.value.rows] == names and stopped.value.rows == rows
    assert [r["case"] for r in table.read_table(out / "sweep.csv")] == names


def test_a_sweep_stopped_by_ctrl_c_between_cases_keeps_what_finished(tmp_path, monkeypatch):
    """Ctrl-C during the second of three cases (in this process): SweepInterrupted with the table
    written, the finished case ok and the others unfinished; the interrupted case's temporary
    folder removed, an earlier sweep's kept (only a finished sweep removes every sweep's)."""
    from umpcosim import runner
    from umpcosim.sweeps.grid import parse_grid
    from umpcosim.sweeps.signals import SweepInterrupted
    fake = _Cases(monkeypatch)

    def interrupted(**given):
        fake(**given)
        if len(fake.calls) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_case", interrupted)
    out = tmp_path / "s"
    theirs = out / ".tmp-net_buoyancy-1000~0e0e0e0e~99"                # an earlier sweep's attempt
    theirs.mkdir(parents=True)
    with pytest.raises(SweepInterrupted) as stopped:
        sweep.run_sweep(parse_grid(["platform.net_buoyancy=1000,1200,1400"]), out, stop_time=5.0, workers=0,
                        progress=False, plots=False)
    assert str(stopped.value) == "interrupted; 1 of 3 cases finished; re-run the same command to resume"
    rows = [(r["case"], r["status"], r["error"]) for r in stopped.value.rows]
    assert rows == [("net_buoyancy-1000", "ok", ""), ("net_buoyancy-1200", "unfinished", "interrupted"),
                    ("net_buoyancy-1400", "unfinished", "interrupted")]
    assert [(r["case"], r["status"]) for r in table.read_table(out / "sweep.csv")] == [(c, s) for c, s, _ in rows]
    assert sorted(p.name for p in out.iterdir()) == [theirs.name, "net_buoyancy-1000", "sweep.csv", "sweep.json"]


def test_a_sweep_stopped_by_ctrl_c_before_it_holds_its_folder_ran_nothing(tmp_path, monkeypatch):
    from umpcosim.sweeps.grid import parse_grid
    from umpcosim.sweeps.signals import SweepInterrupted
    fake = _Cases(monkeypatch)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "_lock_folder", interrupted)
    with pytest.raises(SweepInterrupted) as stopped:
        sweep.run_sweep(parse_grid(["platform.net_buoyancy=1000,1200"]), tmp_path / "s", stop_time=5.0, workers=0,
                        progress=False)
    assert (str(stopped.value), stopped.value.rows, fake.calls) == ("interrupted before any case ran", [], [])


def test_a_sweep_in_this_process_leaves_dasks_loggers_as_they_are(tmp_path, monkeypatch):
    """Dask's log levels are raised only while cases run on a cluster, not for a sweep run here."""
    import logging

    pytest.importorskip("distributed")                                  # configures its loggers
    from umpcosim import runner
    from umpcosim.sweeps.grid import parse_grid
    fake = _Cases(monkeypatch)
    levels = []

    def case(**given):
        levels.append(logging.getLogger("distributed").level)
        fake(**given)

    monkeypatch.setattr(runner, "run_case", case)
    before = logging.getLogger("distributed").level
    sweep.run_sweep(parse_grid(["platform.net_buoyancy=1000"]), tmp_path / "s", stop_time=5.0, workers=0,
                    progress=False, plots=False)
    assert before != logging.NOTSET and levels == [before]
