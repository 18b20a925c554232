"""The console script's own layer, in this process: what `entry` makes of each way main() can
end (a status, --help's SystemExit, Ctrl-C outside a run, no memory, a bug), the internal
error's line and traceback file, closed standard streams reopened on the null device (in a
forked child), and the argparse types' words. The same paths run end to end, in processes of
their own, in tests/test_cli.py (closed streams, signals, nasty command lines)."""
from __future__ import annotations

import json
import math
import os
import signal
import sys
from pathlib import Path

import pytest

from umpcosim import cli


@pytest.fixture
def ended(monkeypatch):
    """entry(argv) with exit_process replaced: returns the status it would end the process with;
    the signal handlers it installs are put back afterwards."""
    from umpcosim import fmu
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    codes = []
    monkeypatch.setattr(fmu, "exit_process", codes.append)

    def run(argv=None, main=None):
        if main is not None:
            monkeypatch.setattr(cli, "main", main)
        cli.entry(argv)
        return codes.pop()

    yield run
    for s, h in saved.items():
        signal.signal(s, h)


def _raises(e):
    """A stand-in for main (or run_sweep) that raises e, whatever it is called with."""
    def raises(*args, **kwargs):
        raise e
    return raises


def test_entry_ends_with_mains_status_or_the_one_its_end_calls_for(ended, capsys, monkeypatch, tmp_path):
    import traceback
    monkeypatch.setenv("UMPCOSIM_CACHE_DIR", str(tmp_path / "user" / "cache"))     # its parent made too
    assert ended(main=lambda argv=None: 7) == 7
    assert ended(main=_raises(SystemExit(None))) == 0
    assert ended(main=_raises(SystemExit(3))) == 3
    assert ended(main=_raises(SystemExit("usage text"))) == 2
    assert capsys.readouterr().err == ""
    assert ended(main=_raises(KeyboardInterrupt())) == 130
    assert capsys.readouterr().err == "umpcosim: interrupted\n"
    assert ended(main=_raises(MemoryError())) == 1
    assert capsys.readouterr().err == "umpcosim: error: out of memory\n"
    bug = RuntimeError("boom")
    assert ended(main=_raises(bug)) == 1
    where = tmp_path / "user" / "cache" / "last_error.txt"
    assert capsys.readouterr().err == (f"umpcosim: internal error: RuntimeError: boom; the traceback is in {where} "
                                       "(please report it)\n")
    assert where.read_text() == "".join(traceback.format_exception(bug))
    assert ended(main=_raises(KeyError("again"))) == 1                  # the folder is there now: the same file
    assert capsys.readouterr().err.endswith(f"the traceback is in {where} (please report it)\n")
    assert where.read_text().endswith("KeyError: 'again'\n")


def test_entry_takes_the_real_command_line(ended, capsys):
    assert ended(["--version"]) == 0
    assert capsys.readouterr().out.startswith("umpcosim ")
    assert ended(["run", "--no-such-option"]) == 2
    assert ended(["run", "--stop-time", "-1"]) == 2
    assert "'-1' must be a positive, finite number of seconds" in capsys.readouterr().err


def test_the_internal_errors_traceback_goes_to_the_temporary_folder_else_nowhere(capsys, monkeypatch, tmp_path):
    import tempfile
    blocked = tmp_path / "file"
    blocked.write_text("")
    monkeypatch.setenv("UMPCOSIM_CACHE_DIR", str(blocked / "cache"))    # under a file: cannot be made
    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    assert cli._internal_error(ValueError("bad")) == 1
    where = tmp_path / "tmp" / "last_error.txt"
    assert capsys.readouterr().err == (f"umpcosim: internal error: ValueError: bad; the traceback is in {where} "
                                       "(please report it)\n")
    assert "ValueError: bad" in where.read_text()
    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(blocked / "tmp"))
    assert cli._internal_error(ValueError("worse")) == 1
    assert capsys.readouterr().err == "umpcosim: internal error: ValueError: worse (please report it)\n"


@pytest.mark.parametrize("closed", [(0, 1, 2), (1, 2), (2,)])
def test_closed_standard_streams_are_reopened_on_the_null_device(closed):
    """In a forked child: descriptors closed and their sys streams None, as Python starts under
    `umpcosim run <&- >&- 2>&-` (or `>&- 2>&-`, `2>&-`); after _open_standard_streams each closed
    one is the null device and its Python stream usable again, and closing that stream does not
    free the descriptor for a file to take; an open one is left as it was."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                                           # the child: report through the pipe, then _exit
        try:
            os.close(r)
            keep = os.dup(w)
            names = ("stdin", "stdout", "stderr")
            before = {fd: (os.fstat(fd).st_dev, os.fstat(fd).st_ino) for fd in (0, 1, 2) if fd not in closed}
            for fd in closed:
                os.close(fd)
                setattr(sys, names[fd], None)
            cli._open_standard_streams()
            null = os.stat(os.devnull)
            got = {"fds": [os.fstat(fd).st_rdev == null.st_rdev and os.fstat(fd).st_ino == null.st_ino
                           for fd in closed],
                   "kept": all((os.fstat(fd).st_dev, os.fstat(fd).st_ino) == v for fd, v in before.items()),
                   "streams": [getattr(sys, names[fd]) is not None and getattr(sys, names[fd]).fileno() == fd
                               for fd in closed],
                   "modes": [getattr(sys, names[fd]).mode for fd in closed]}
            print("goes nowhere", flush=True)
            for fd in closed:                              # closing the stream leaves its descriptor held
                getattr(sys, names[fd]).close()
            got["held"] = [os.path.samestat(os.fstat(fd), null) for fd in closed]
            os.write(keep, json.dumps(got).encode())
        finally:
            os._exit(0)
    os.close(w)
    report = os.fdopen(r).read()
    os.waitpid(pid, 0)
    got = json.loads(report)
    assert got == {"fds": [True] * len(closed), "kept": True, "streams": [True] * len(closed),
                   "modes": ["rw"[fd > 0] for fd in closed], "held": [True] * len(closed)}


def test_a_stream_that_is_open_is_left_as_it_is():
    before = [os.fstat(fd) for fd in (0, 1, 2)]
    streams = (sys.stdin, sys.stdout, sys.stderr)
    cli._open_standard_streams()
    assert [os.fstat(fd) for fd in (0, 1, 2)] == before and (sys.stdin, sys.stdout, sys.stderr) == streams


@pytest.mark.parametrize("text, error", [
    ("abc", "'abc' is not a number of seconds"),
    ("1,5", "'1,5' is not a number of seconds (the decimal separator is a point: 1.5)"),
    ("2 s", "'2 s' is not a number of seconds (write the number alone, in s: 2, not 's')"),
    ("0", "'0' must be a positive"), ("INF", "'INF' must be a positive"),
])
def test_an_argument_type_names_the_text_and_what_it_must_be(text, error):
    import argparse
    seconds = cli._argument(cli.xs_double, "a number of seconds", lambda v: v > 0 and v != float("inf"),
                            "a positive, finite number", "s")
    number = cli._argument(cli.xs_double, "a number", lambda v: True, "anything")      # no unit given
    with pytest.raises(argparse.ArgumentTypeError) as e:
        number("0.5 m")
    assert str(e.value) == "'0.5 m' is not a number (write the number alone, without a unit: 0.5, not 'm')"
    with pytest.raises(argparse.ArgumentTypeError) as e:
        seconds(text)
    assert str(e.value).startswith(error), str(e.value)
    assert seconds("2.5") == 2.5 and seconds("1e3") == 1000.0


_SECONDS = ("'abc' is not a number of seconds", "'0' must be a positive, finite number of seconds", "2.5", 2.5)
_NUMBERS = {   # (command, option): (refusal of 'abc', refusal of the bad number, a good text, its value)
    **{(c, o): _SECONDS for c in ("run", "reference", "sweep") for o in ("--stop-time", "--step")},
    ("run", "--output-interval"): _SECONDS, ("sweep", "--output-interval"): _SECONDS,
    ("run", "--checkpoint-every"): _SECONDS,
    **{(c, "--settle"): ("'abc' is not a number of seconds", "'-1' must be a finite number of seconds, 0 or more",
                         "0", 0.0) for c in ("run", "sweep")},
    ("reference", "--rtol"): ("'abc' is not a number", "'1' must be a number between 0 and 1 (exclusive)", "1e-6", 1e-6),
    ("sweep", "--workers"): ("'abc' is not a whole number", "'-1' must be 0 (serial, in this process) or more", "3", 3),
}


@pytest.mark.parametrize("command, option", sorted(_NUMBERS))
def test_every_numeric_option_is_read_and_refused_by_its_type(command, option, capsys):
    """Each option that takes a number is typed as it is read: a text that is no number, and a
    number outside its range, end the command with status 2 naming the option; a good one reaches
    the command as a number, not as its text."""
    not_a_number, out_of_range, good, value = _NUMBERS[command, option]
    bad = out_of_range.split("'")[1]
    required = ["--grid", "current_speed=0.3", "--out", "x"] if command == "sweep" else []
    for text, said in (("abc", not_a_number), (bad, out_of_range)):
        with pytest.raises(SystemExit) as ended:
            cli.parser().parse_args([command, *required, option, text])
        assert ended.value.code == 2
        assert f"argument {option}: {said}" in capsys.readouterr().err
    got = getattr(cli.parser().parse_args([command, *required, option, good]), option[2:].replace("-", "_"))
    assert got == value and type(got) is type(value)


def test_the_table_of_numeric_options_is_every_typed_option():
    import argparse
    sub = next(a for a in cli.parser()._actions if isinstance(a, argparse._SubParsersAction))
    typed = {(name, a.option_strings[0]) for name, p in sub.choices.items() for a in p._actions if a.type is not None}
    assert typed == set(_NUMBERS)


def test_every_sweep_option_reaches_the_sweep(monkeypatch, tmp_path):
    """`umpcosim sweep` hands each of its options to umpcosim.sweep.run_sweep as given (a stub
    here, which records them and finishes no case)."""
    from umpcosim import sweep
    seen = {}

    def run_sweep(grid, **kwargs):
        seen.update(kwargs, grid=grid)
        return []

    monkeypatch.setattr(sweep, "run_sweep", run_sweep)
    monkeypatch.setattr(cli, "_need_dask", lambda: None)
    out = tmp_path / "s"
    argv = ["sweep", "--grid", "platform.net_buoyancy=1000,1200", "--case", "literal_n1000_u0514", "--set", "cable.segments=10",
            "--stop-time", "3", "--step", "0.1", "--algorithm", "jacobi", "--output-interval", "0.5",
            "--scheduler", "tcp://head:8786", "--no-case-plots", "--rerun", "--overwrite", "--dashboard", ":8788",
            "--rotor", "turbine", "--start", "equilibrium", "--settle", "1.5", "--mooring", "bridle", "--out", str(out)]
    assert cli.main(argv) == 0
    assert seen == {"grid": [("platform.net_buoyancy", ["1000", "1200"])], "out": str(out), "case": "literal_n1000_u0514",
                    "sets": ["cable.segments=10"], "stop_time": 3.0, "step": 0.1, "algorithm": "jacobi",
                    "output_interval": 0.5, "workers": None, "scheduler": "tcp://head:8786", "case_plots": False,
                    "resume": False, "overwrite": True, "dashboard": ":8788", "rotor": "turbine", "start": "equilibrium",
                    "settle": 1.5, "mooring": "bridle"}
    seen.clear()
    assert cli.main(["sweep", "--grid", "platform.net_buoyancy=1000,1200", "--workers", "3", "--out", str(out)]) == 0
    assert (seen["case_plots"], seen["resume"], seen["overwrite"], seen["step"], seen["settle"], seen["workers"],
            seen["scheduler"]) == (True, True, False, None, None, 3, None)


def test_a_sweep_in_this_process_needs_no_dask(monkeypatch, tmp_path):
    """--workers 0 runs the cases here: Dask is not asked for; any other count asks for it."""
    from umpcosim import sweep
    asked = []
    monkeypatch.setattr(sweep, "run_sweep", lambda grid, **kwargs: [])
    monkeypatch.setattr(cli, "_need_dask", lambda: asked.append(True))
    assert cli.main(["sweep", "--grid", "current_speed=0.3,0.4", "--workers", "0", "--out", str(tmp_path / "a")]) == 0
    assert asked == []
    assert cli.main(["sweep", "--grid", "current_speed=0.3,0.4", "--workers", "1", "--out", str(tmp_path / "b")]) == 0
    assert asked == [True]


def _rows():
    nan = float("nan")
    base = {"final.platform.x": 4.6834, "mean.platform.roll": 0.01, "mean.cable.top_tension": 1017.66}
    return [dict(base, case="a", status="ok", reused=True, wall_time_s=3.21),
            dict(base, case="bb", status="ok", reused=False, wall_time_s=3.21, **{"design.power_mean_W": 123.45}),
            dict(base, case="c", status="ok", reused=False, wall_time_s=0.05, **{"design.power_mean_W": nan}),
            {"case": "dddd", "status": "error", "error": "boom", "reused": False},
            {"case": "e", "status": "unfinished", "error": "not run: stopped", "reused": False}]


def test_a_sweeps_lines_say_each_case_and_the_count(monkeypatch, tmp_path, capsys):
    """One line a case (ok: final X, mean roll in degrees, top tension, the turbine's power if
    any, its wall time or "reused"; else its status and error), then the count; exit 1 if one
    failed. A sweep stopped midway: the same lines, no plots named, its reason on stderr, its code."""
    from umpcosim import sweep
    from umpcosim.sweeps.signals import SweepStopped
    monkeypatch.setattr(cli, "_need_dask", lambda: None)
    monkeypatch.setattr(sweep, "run_sweep", lambda grid, **kw: _rows())
    out = tmp_path / "s"
    argv = ["sweep", "--grid", "current_speed=0.3,0.4", "--workers", "0", "--out", str(out)]
    assert cli.main(argv) == 1
    said = capsys.readouterr()
    roll = 0.01 * 180 / math.pi
    assert said.out.splitlines() == [
        f"a     ok     final X   4.683 m, mean roll {roll:6.3f} deg, top tension  1017.7 N  (reused)",
        f"bb    ok     final X   4.683 m, mean roll {roll:6.3f} deg, top tension  1017.7 N, power   123.5 W  (3.2 s)",
        f"c     ok     final X   4.683 m, mean roll {roll:6.3f} deg, top tension  1017.7 N  (0.1 s)",
        "dddd  error  boom",
        "e     unfinished not run: stopped",
        f"5 cases, 1 failed, 1 unfinished; table {out}/sweep.csv, plots in {out}/"]
    assert said.err == ""
    monkeypatch.setattr(sweep, "run_sweep", lambda grid, **kw: _rows()[:3])
    assert cli.main(argv) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"3 cases, 0 failed; table {out}/sweep.csv, plots in {out}/"

    monkeypatch.setattr(sweep, "run_sweep", _raises(SweepStopped(
        "the scheduler was lost; 3 of 5 cases finished; re-run the same command to resume", _rows())))
    assert cli.main(argv) == 3
    said = capsys.readouterr()
    assert said.out.splitlines()[-1] == f"5 cases, 1 failed, 1 unfinished; table {out}/sweep.csv"
    assert said.err == "umpcosim: the scheduler was lost; 3 of 5 cases finished; re-run the same command to resume\n"
    monkeypatch.setattr(sweep, "run_sweep", lambda grid, **kw: [])
    assert cli.main(argv) == 0 and capsys.readouterr().out == ""


def test_ctrl_c_in_a_sweep_outside_its_cases_is_one_line(monkeypatch, tmp_path, capsys):
    from umpcosim import interrupt, sweep
    monkeypatch.setattr(sweep, "run_sweep", _raises(KeyboardInterrupt()))
    monkeypatch.setitem(interrupt._state, "signum", None)
    assert cli.main(["sweep", "--grid", "current_speed=0.3,0.4", "--workers", "0", "--out", str(tmp_path / "s")]) == 130
    said = capsys.readouterr()
    assert said.err == "umpcosim: interrupted\n" and said.out == ""


def test_the_version_is_the_projects_everywhere_it_is_said(capsys):
    """`umpcosim --version`, the installed package's metadata and the FMUs' generation tool
    version all give pyproject.toml's version (the FMUs' when the package is not installed)."""
    import tomllib
    from importlib.metadata import version

    from umpcosim.packed.slave import ComponentSlave
    root = Path(__file__).resolve().parent.parent
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]["version"]
    assert version("umpcosim") == ComponentSlave.version == project
    with pytest.raises(SystemExit) as ended:
        cli.parser().parse_args(["--version"])
    assert ended.value.code == 0 and capsys.readouterr().out == f"umpcosim {project}\n"
