"""Checkpoint and resume: a resumed run ends with results identical to an uninterrupted one."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from umpcosim.cli import main



@pytest.mark.parametrize("rotor, mooring", [("paper", "single"), ("turbine", "single"), ("paper", "bridle")])
def test_resume_from_the_last_checkpoint_repeats_the_run_exactly(tmp_path, rotor, mooring):
    """The paper's rotor and the turbine (whose speed and energy are in its FMU state, and whose
    system, the SSD variant, is in the run's settings), and a bridle (two Cable instances' states,
    each line's design totals)."""
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "30", "--checkpoint-every", "7", "--out", str(out), "--no-plots",
                 "--rotor", rotor, "--mooring", mooring]) == 0
    full = (out / "results.csv").read_bytes()
    summary = json.loads((out / "summary.json").read_text())
    # pretend the run died after its last checkpoint (t = 28 s): resume rewinds and redoes the rest
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps(dict(record, status="running")))
    assert main(["run", "--resume", str(out), "--no-plots"]) == 0
    assert (out / "results.csv").read_bytes() == full
    resumed = json.loads((out / "summary.json").read_text())
    assert resumed["final"] == summary["final"]
    # the totals of the rows before the checkpoint too (the window, 15-30 s, and the whole run)
    assert resumed["design"] == summary["design"] and resumed["design"]["window_s"] == [15.0, 30.0]
    assert resumed["design_whole_run"] == summary["design_whole_run"]
    assert resumed.get("design_lines") == summary.get("design_lines") and \
        (mooring == "single") == ("design_lines" not in summary)



def test_a_resume_before_the_window_begins_gives_the_same_design(tmp_path):
    """The last checkpoint (28 s) before the window's start (--settle 29): the window's totals
    start after the resume, the whole run's continue from the checkpoint; --settle is one of the
    run's settings (run.json), which resume keeps."""
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "30", "--checkpoint-every", "7", "--settle", "29", "--out", str(out),
                 "--no-plots"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    record = json.loads((out / "run.json").read_text())
    assert record["settings"]["settle"] == 29.0
    (out / "run.json").write_text(json.dumps(dict(record, status="running")))
    assert main(["run", "--resume", str(out), "--no-plots"]) == 0
    resumed = json.loads((out / "summary.json").read_text())
    assert resumed["design"] == summary["design"] and resumed["design"]["window_s"] == [29.0, 30.0]
    assert resumed["design_whole_run"] == summary["design_whole_run"]


@pytest.mark.slow
def test_a_killed_run_resumes_to_the_same_results(tmp_path):
    ref = tmp_path / "ref"
    assert main(["run", "--stop-time", "200", "--out", str(ref), "--no-plots"]) == 0
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "umpcosim.cli", "run", "--stop-time", "200", "--checkpoint-every", "20",
           "--out", str(out), "--no-plots"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not (out / "checkpoint.ump").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.3)
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / "checkpoint.ump").exists()
    assert main(["run", "--resume", str(out), "--no-plots"]) == 0
    assert (out / "results.csv").read_bytes() == (ref / "results.csv").read_bytes()


def test_resume_refuses_a_folder_without_checkpoint(tmp_path, capsys):
    assert main(["run", "--resume", str(tmp_path), "--no-plots"]) == 2
    assert "run.json" in capsys.readouterr().err


def test_resume_refuses_a_finished_run_and_a_run_without_checkpoints(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "1", "--out", str(out), "--no-plots"]) == 0
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-plots"]) == 2
    assert "has finished" in capsys.readouterr().err
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps(dict(record, status="running")))
    assert main(["run", "--resume", str(out), "--no-plots"]) == 2
    assert capsys.readouterr().err.strip() == (f"umpcosim: error: --resume {out}: no checkpoint.ump to resume from (the "
                                               "run was started without --checkpoint-every, or ended before its first "
                                               "checkpoint)")


def test_a_new_run_in_a_checkpointed_folder_cannot_resume_the_old_checkpoint(tmp_path, capsys):
    """The old run's checkpoint goes with its other files (--overwrite), so --resume cannot
    swap the old run back in under the new run's name."""
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "10", "--checkpoint-every", "2", "--out", str(out), "--no-plots"]) == 0
    assert main(["run", "--stop-time", "3", "--out", str(out), "--no-plots"]) == 2      # refused: another run's files
    assert "--overwrite" in capsys.readouterr().err
    assert main(["run", "--stop-time", "3", "--out", str(out), "--no-plots", "--overwrite"]) == 0
    assert not (out / "checkpoint.ump").exists()
    assert main(["run", "--resume", str(out), "--no-plots"]) == 2


def test_resume_refuses_a_results_csv_cut_short_or_altered(tmp_path, capsys):
    """results.csv shortened after the run (a partial copy, a hand edit) or overwritten with the
    same length: --resume refuses in one line and leaves the folder as it was (it used to pad
    the file with NUL bytes up to the checkpoint's offset and say ok); with the file restored it
    resumes to the uninterrupted run's results."""
    from umpcosim.master import load_checkpoint
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "30", "--checkpoint-every", "7", "--out", str(out), "--no-plots"]) == 0
    full = (out / "results.csv").read_bytes()
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps(dict(record, status="running")))
    offset = load_checkpoint(out / "checkpoint.ump")["csv_bytes"]
    capsys.readouterr()
    zeroed = full[:offset // 2] + bytes(len(full) - offset // 2)         # a partial copy: the rest NUL
    for text, words in ((full[:offset // 2], "cut short"), (full[:offset - 1], "cut short"),
                        (zeroed, "altered"), (b"time,x\n" + full[full.index(b"\n") + 1:], "header")):
        (out / "results.csv").write_bytes(text)
        before = {p.name: p.read_bytes() for p in out.iterdir()}
        assert main(["run", "--resume", str(out), "--no-plots"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"--resume {out}: results.csv" in err and words in err, err
        assert err.endswith("; resume continues the file as the run left it (restore it, or start the run again "
                            "with --overwrite)"), err
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    (out / "results.csv").write_bytes(full[:offset + 100])         # as a run killed after its checkpoint
    assert main(["run", "--resume", str(out), "--no-plots"]) == 0
    assert (out / "results.csv").read_bytes() == full


@pytest.mark.parametrize("status", ["interrupted", "failed"])
def test_an_interrupted_or_failed_run_resumes_and_a_finished_one_is_named(tmp_path, capsys, status):
    """run.json's status after Ctrl-C ("interrupted") or a failure ("failed") can be resumed as a
    killed run's ("running"); a finished one is refused with its status; runner.resume draws the
    plots unless told not to; a missing folder is named."""
    from umpcosim import runner
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "2", "--checkpoint-every", "1", "--out", str(out), "--no-plots"]) == 0
    full = (out / "results.csv").read_bytes()
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps(dict(record, status="ok")))
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-plots"]) == 2
    assert capsys.readouterr().err.strip() == (f"umpcosim: error: --resume {out}: that run has finished "
                                               "(status 'ok'); nothing to resume")
    (out / "run.json").write_text(json.dumps(dict(record, status=status)))
    runner.resume(out, progress=False)
    assert (out / "results.csv").read_bytes() == full
    assert (out / "trajectory.png").is_file()                     # plots by default
    assert main(["run", "--resume", str(tmp_path / "none"), "--no-plots"]) == 2
    assert capsys.readouterr().err.strip() == (f"umpcosim: error: --resume {tmp_path / 'none'}: not a checkpointed "
                                               "run folder (no such folder)")


def test_a_resume_holds_the_folder_and_says_so_to_another_command(tmp_path, monkeypatch):
    """While a resume runs, another command into its folder is told it is `run --resume`'s; a
    resume into a folder another command holds is refused naming --resume."""
    from umpcosim import folders, runner
    from umpcosim.errors import SimulationError
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "2", "--checkpoint-every", "1", "--out", str(out), "--no-plots"]) == 0
    record = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps(dict(record, status="running")))
    seen = []

    def inside(out, *args, **kwargs):
        with pytest.raises(SimulationError) as e:
            folders.lock(out, "run", "--out")
        seen.append(str(e.value))
        return {}

    monkeypatch.setattr(runner, "_run", inside)
    runner.resume(out, plots=False)
    given = []
    monkeypatch.setattr(runner, "_run", lambda *args, **kwargs: given.append(args[3:5]) or {})
    runner.resume(out, plots=False, progress=True)                 # plots and progress passed on
    assert given == [(False, True)]
    assert seen and seen[0].startswith(f"--out {out} is in use by another umpcosim command (pid ") and \
        "run --resume)" in seen[0], seen
    with folders.lock(out, "sweep", "--out"):
        with pytest.raises(SimulationError) as e:
            runner.resume(out, plots=False)
    assert str(e.value).startswith(f"--resume {out} is in use by another umpcosim command")
