"""umpcosim sweep under the faults a cluster user meets (issue 13), each provoked for real in a
`python -m umpcosim.cli sweep` child: a worker killed mid-sweep, the scheduler killed, a wrong
--scheduler, a file-size limit (and a full tmpfs where one can be mounted), Ctrl-C to the
process group; and a folder that holds another sweep (issue 10). Each checks what the user
sees (one line on stderr, the exit status, no traceback), that every case the sweep reports as
finished has a whole folder that does not change after the command returned, and that running
the same command again resumes."""
import json
import os
import re
import resource
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from umpcosim.cli import main
from umpcosim.master import SimulationError
from umpcosim.sweep import parse_grid, read_series, read_table, run_sweep

pytest.importorskip("distributed")
pytestmark = pytest.mark.slow      # Dask clusters and faults provoked for real (about a minute)

ROOT = Path(__file__).resolve().parent.parent
ENV = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
STOP = 60.0
LONG = ["--stop-time", "60", "--output-interval", "1", "--no-case-plots"]   # ~0.6-1 s a case


@pytest.fixture(scope="module", autouse=True)
def fmus_built():
    from umpcosim.runner import ensure_built
    ensure_built()          # here, not in a child under a file-size limit


def sweep_cmd(out, grid, *extra):
    return [sys.executable, "-m", "umpcosim.cli", "sweep", "--grid", grid, *extra, "--out", str(out)]


def run(cmd, **kw):
    return subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=120, **kw)


def one_line(stderr: str, pattern: str) -> str:
    """stderr is exactly one line, 'umpcosim: ...' matching pattern."""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert re.fullmatch("umpcosim: " + pattern, lines[0]), lines[0]
    return lines[0]


def snapshot(out: Path, names) -> dict:
    """{case: {file: (size, mtime_ns)}} of the named case folders."""
    return {n: {p.name: (p.stat().st_size, p.stat().st_mtime_ns) for p in sorted((out / n).iterdir())}
            for n in names}


def check_table(out: Path, stop: float, running_on: bool = False) -> list[dict]:
    """sweep.csv against the case folders: a finished case's folder is whole and its case.json
    row is the table's; nothing empty is left anywhere, nor anything temporary (but the folders
    of cases still running_on the workers of an external cluster)."""
    table = read_table(out / "sweep.csv")
    for r in table:
        assert r["status"] in ("ok", "error", "unfinished"), r
        if r["status"] == "ok":
            folder = out / r["folder"]
            record = json.loads((folder / "case.json").read_text())
            assert record["status"] == "ok"
            for k, v in record["row"].items():
                if k != "reused":
                    assert r[k] == v or (v != v and r[k] != r[k]), (r["case"], k, r[k], v)
            t, *_ = read_series(folder)
            assert t[-1] == pytest.approx(stop)
            assert json.loads((folder / "summary.json").read_text())["stop_time"] == pytest.approx(stop)
    leftovers = [p.name for p in out.iterdir() if p.name.startswith(".")
                 and not (running_on and p.name.startswith(".tmp-"))]
    assert not leftovers, leftovers
    empty = [str(p) for p in out.rglob("*") if p.is_file() and p.stat().st_size == 0
             and not (running_on and p.parent.name.startswith(".tmp-"))]
    assert not empty, empty
    return table


def wait_for(predicate, timeout=60.0, proc=None):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the sweep ended first: {proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError("timed out")


def records(out: Path) -> dict:
    found = {}
    for p in out.glob("*/case.json"):
        if p.parent.name.startswith("."):
            continue                            # a case being moved into place
        try:
            found[p.parent.name] = json.loads(p.read_text())
        except (OSError, ValueError):
            pass
    return found


def running(out: Path) -> dict:
    """{case: worker pid} of the cases being run (their temporary folders)."""
    found = {}
    for p in out.glob(".tmp-*"):
        m = re.fullmatch(r"\.tmp-(.+)~[0-9a-f]+~(\d+)", p.name)
        if m:
            found[m.group(1)] = int(m.group(2))
    return found


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (OSError, IndexError):
        return False


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def port_8787_in_use():
    """Dask's dashboard port taken (by us, unless another cluster already has it)."""
    with socket.socket() as s:
        try:
            s.bind(("", 8787))
            s.listen()
        except OSError:
            pass
        yield


# -- 1. a worker dies ----------------------------------------------------------------------------
def test_a_dead_worker_reruns_its_case_only(tmp_path, port_8787_in_use):
    """Kill (SIGKILL) a worker of the local cluster while it runs its second case, after it
    finished its first: the first is not run again (Dask would recompute it, since the result
    lived on that worker), the second is, and the sweep says so in one line (and nothing about
    port 8787 being in use: the local cluster serves no dashboard)."""
    out = tmp_path / "s"
    cmd = sweep_cmd(out, "platform.net_buoyancy=1000,1200,1400", *LONG, "--workers", "2")
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def second_case_of_a_worker_that_finished_one():
        done = records(out)
        pids = {r["worker_pid"]: n for n, r in done.items()}
        return next(((n, pid) for n, pid in running(out).items() if pid in pids and n not in done), None)

    victim, pid = wait_for(second_case_of_a_worker_that_finished_one, proc=proc)
    finished_before = snapshot(out, list(records(out)))
    os.kill(pid, signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, (stdout, stderr)
    one_line(stderr, rf"lost worker tcp://\S+ during the sweep; re-ran {re.escape(victim)} from the start")
    assert "3 cases, 0 failed" in stdout
    table = check_table(out, STOP)
    assert [r["status"] for r in table] == ["ok"] * 3
    assert json.loads((out / victim / "case.json").read_text())["attempt"] == 2
    assert snapshot(out, finished_before) == finished_before        # not run again
    after = snapshot(out, [r["case"] for r in table])
    time.sleep(0.5)
    assert snapshot(out, after) == after                            # nothing still writes
    again = run(cmd)                                                # the same command: all reused
    assert again.returncode == 0 and again.stderr == "" and again.stdout.count("(reused)") == 3
    assert snapshot(out, after) == after


# -- 2. the scheduler is lost, or never there ----------------------------------------------------
def start_cluster(port: int):
    """`dask scheduler` and `dask worker` of the interpreter running the tests (`python -m dask`:
    a `dask` found on PATH may be another environment's, e.g. the base one beside a venv)."""
    dask = [sys.executable, "-m", "dask"]
    scheduler = subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                                 env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    def listening():
        with socket.socket() as s:
            return s.connect_ex(("127.0.0.1", port)) == 0
    wait_for(listening, timeout=30)
    workers = subprocess.Popen([*dask, "worker", f"tcp://127.0.0.1:{port}", "--nworkers", "2", "--nthreads", "1",
                                "--no-dashboard"], env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)
    return scheduler, workers


def stop(*procs):
    for p in procs:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait(timeout=30)


def test_a_lost_scheduler_stops_with_what_finished(tmp_path):
    """An external cluster (dask scheduler + dask worker --nworkers 2) whose scheduler is killed
    once a case has finished: one line within seconds, exit 3, the finished cases recorded as
    finished, the others unfinished; the same command on a new cluster resumes."""
    port = free_port()
    scheduler, workers = start_cluster(port)
    out = tmp_path / "s"
    cmd = sweep_cmd(out, "platform.net_buoyancy=1000,1200,1400", *LONG, "--scheduler", f"tcp://127.0.0.1:{port}")
    try:
        proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_for(lambda: records(out), proc=proc)
        os.killpg(scheduler.pid, signal.SIGKILL)
        killed = time.monotonic()
        stdout, stderr = proc.communicate(timeout=60)
        assert time.monotonic() - killed < 10
        assert proc.returncode == 3, (stdout, stderr)
        line = one_line(stderr, rf"lost the scheduler at tcp://127.0.0.1:{port}; (\d) of 3 cases finished; "
                                "re-run the same command to resume")
        table = check_table(out, STOP, running_on=True)
        ok = [r["case"] for r in table if r["status"] == "ok"]
        assert int(re.search(r"(\d) of 3", line).group(1)) == len(ok) >= 1
        assert all(r["status"] == "unfinished" and r["error"] == "lost the scheduler" for r in table
                   if r["case"] not in ok)
        reported = snapshot(out, ok)
        stop(workers, scheduler)        # the old workers may have finished more cases meanwhile, whole
        scheduler, workers = start_cluster(port)
        again = run(cmd)
        assert again.returncode == 0 and again.stderr == "", (again.stdout, again.stderr)
        assert again.stdout.count("(reused)") >= len(ok) and "3 cases, 0 failed" in again.stdout
        assert snapshot(out, ok) == reported
        assert [r["status"] for r in check_table(out, STOP)] == ["ok"] * 3
    finally:
        stop(workers, scheduler)


def test_a_wrong_scheduler_address_is_refused_in_one_line(tmp_path):
    out = tmp_path / "s"
    start = time.monotonic()
    res = run(sweep_cmd(out, "platform.net_buoyancy=1000", "--scheduler", f"tcp://127.0.0.1:{free_port()}"))
    assert time.monotonic() - start < 10
    assert res.returncode == 3 and res.stdout == ""
    one_line(res.stderr, r"cannot reach a Dask scheduler at tcp://127.0.0.1:\d+ \(none answered within 5 s\); "
                         "check --scheduler")
    assert not out.exists()
    res = run(sweep_cmd(out, "platform.net_buoyancy=1000", "--scheduler", "127.0.0.1"))
    assert res.returncode == 2
    one_line(res.stderr, r"error: --scheduler '127.0.0.1': missing port number .*")


# -- 3. the disk is full -------------------------------------------------------------------------
def file_size_limit(limit):
    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)        # a write past the limit fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return pre


def test_case_folders_that_cannot_be_written(tmp_path):
    """A file-size limit of 512 KiB (the FMUs' largest file is 0.35 MB) under which a 20-s case's
    results.csv (0.8 MB) cannot be written, on the local cluster: those cases are unfinished,
    naming their folder and the cause; a case that fails on its own is still an error; exit 3;
    no partial folder or file. Without the limit the same command resumes."""
    out = tmp_path / "s"
    cmd = sweep_cmd(out, "cable.youngs_modulus=1e6,3.9e8,5e8", "--stop-time", "20", "--workers", "2")
    res = run(cmd, preexec_fn=file_size_limit(512 * 1024))
    assert res.returncode == 3, (res.stdout, res.stderr)
    one_line(res.stderr, rf"cannot write {re.escape(str(out))}/youngs_modulus-3.9e8/results.csv: File too large "
                         r"\(and 1 more case folder\); 1 of 3 cases finished \(1 failed\); "
                         "re-run the same command to resume")
    assert re.search(r"youngs_modulus-5e8 +unfinished cannot write", res.stdout), res.stdout
    table = check_table(out, 20.0)
    assert [r["status"] for r in table] == ["error", "unfinished", "unfinished"]
    assert "strain" in table[0]["error"]            # the 1 MPa line over-stretches at 0.8 s
    assert sorted(p.name for p in out.iterdir()) == ["sweep.csv", "sweep.json", "youngs_modulus-1e6"]
    again = run(cmd)
    assert again.returncode == 1, (again.stdout, again.stderr)     # the bad value still fails, alone
    assert [r["status"] for r in check_table(out, 20.0)] == ["error", "ok", "ok"]


@pytest.fixture
def small_tmpfs(mount_tmpfs):
    return mount_tmpfs("tmpfs", "1m")


def test_a_full_tmpfs(small_tmpfs):
    """--out on a 1 MiB tmpfs (in this process: the local cluster meets the same disk in
    test_case_folders_that_cannot_be_written): what fits is whole, what does not (a case, the
    plots) is unfinished or named in the one line; after the tmpfs grows, the same command
    resumes."""
    out = small_tmpfs / "s"
    cmd = sweep_cmd(out, "platform.net_buoyancy=1000,1200", "--stop-time", "20", "--no-case-plots", "--workers", "0")
    res = run(cmd)
    assert res.returncode == 3, (res.stdout, res.stderr)
    one_line(res.stderr, rf"cannot write {re.escape(str(out))}\S*: No space left on device.*; re-run the same command "
                         r"to (resume|draw the plots)")
    if (out / "sweep.csv").exists():
        check_table(out, 20.0)
    subprocess.run(["mount", "-o", "remount,size=16m", str(small_tmpfs)], check=True)
    again = run(cmd)
    assert again.returncode == 0, (again.stdout, again.stderr)
    assert [r["status"] for r in check_table(out, 20.0)] == ["ok"] * 2
    assert (out / "trajectories.png").stat().st_size > 10_000


def test_a_full_disk_on_a_case_summary(small_tmpfs):
    """A tmpfs grown page by page until a case's results.csv fits and its summary.json does not:
    the case is unfinished (the sweep's storage, not the case; it used to be recorded as the
    case's own failure), one line names the file, exit 3, nothing half-written or temporary is
    left; with space, the same command finishes it."""
    out = small_tmpfs / "s"
    cmd = sweep_cmd(out, "platform.net_buoyancy=1000", "--stop-time", "1", "--no-case-plots", "--workers", "0")
    for kib in range(16, 160, 4):
        subprocess.run(["mount", "-o", f"remount,size={kib}k", str(small_tmpfs)], check=True)
        res = run(cmd)
        if "summary.json" in res.stderr:
            break
    else:
        pytest.fail("no tmpfs size held a case's results.csv but not its summary.json")
    assert res.returncode == 3, (res.stdout, res.stderr)
    one_line(res.stderr, rf"cannot write {re.escape(str(out))}/net_buoyancy-1000/summary.json: No space left on "
                         r"device; 0 of 1 cases finished; re-run the same command to resume")
    assert [r["status"] for r in check_table(out, 1.0)] == ["unfinished"]
    subprocess.run(["mount", "-o", "remount,size=16m", str(small_tmpfs)], check=True)
    again = run(cmd)
    assert again.returncode == 0, (again.stdout, again.stderr)
    assert [r["status"] for r in check_table(out, 1.0)] == ["ok"]


# -- 4. Ctrl-C -----------------------------------------------------------------------------------
@pytest.mark.parametrize("workers", ["2", "0"])
def test_ctrl_c_to_the_process_group(tmp_path, workers):
    """SIGINT to the whole process group (as a terminal sends it) once a case has finished: one
    line, the table of what finished, exit 130, no worker left; the same command resumes. With
    --workers 0 the case running in this process is not recorded as failed (pythonfmu turns the
    KeyboardInterrupt inside an FMU into a fatal FMI status)."""
    out = tmp_path / "s"
    cmd = sweep_cmd(out, "platform.net_buoyancy=1000,1200,1400", *LONG, "--workers", workers)
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    wait_for(lambda: records(out) and running(out), proc=proc)
    pids = set(running(out).values()) | {r["worker_pid"] for r in records(out).values()}
    os.killpg(proc.pid, signal.SIGINT)
    sent = time.monotonic()
    stdout, stderr = proc.communicate(timeout=60)
    assert time.monotonic() - sent < 5
    assert proc.returncode == 130, (stdout, stderr)
    line = one_line(stderr, r"interrupted; (\d) of 3 cases finished; re-run the same command to resume")
    assert not [pid for pid in pids if alive(pid)]      # no worker outlives the command
    table = check_table(out, STOP)
    ok = [r["case"] for r in table if r["status"] == "ok"]
    assert int(re.search(r"(\d) of 3", line).group(1)) == len(ok) >= 1
    assert all(r["status"] == "unfinished" and r["error"] == "interrupted" for r in table if r["case"] not in ok)
    assert sorted(p.name for p in out.iterdir()) == sorted(ok + ["sweep.csv", "sweep.json"])
    reported = snapshot(out, ok)
    again = run(cmd)
    assert again.returncode == 0 and again.stdout.count("(reused)") == len(ok), (again.stdout, again.stderr)
    assert snapshot(out, ok) == reported
    assert [r["status"] for r in check_table(out, STOP)] == ["ok"] * 3


@pytest.mark.parametrize("workers", ["2", "0"])
def test_sigterm_stops_a_sweep_as_ctrl_c_does(tmp_path, workers):
    """SIGTERM to the sweep's process (`kill PID`) once a case has finished: as for Ctrl-C, one
    line naming the signal, sweep.csv of what finished, no worker left, and nothing else on
    stderr (no "leaked semaphore" warning of a process killed with its cluster); exit 143, and
    the same command resumes."""
    out = tmp_path / "s"
    cmd = sweep_cmd(out, "platform.net_buoyancy=1000,1200,1400", *LONG, "--workers", workers)
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: records(out) and running(out), proc=proc)
    pids = set(running(out).values()) | {r["worker_pid"] for r in records(out).values()}
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 143, (stdout, stderr)
    line = one_line(stderr, r"interrupted by SIGTERM; (\d) of 3 cases finished; re-run the same command to resume")
    assert not [pid for pid in pids if alive(pid) and pid != proc.pid]
    table = check_table(out, STOP)
    ok = [r["case"] for r in table if r["status"] == "ok"]
    assert int(re.search(r"(\d) of 3", line).group(1)) == len(ok) >= 1
    assert all(r["status"] == "unfinished" and r["error"] == "interrupted" for r in table if r["case"] not in ok)
    again = run(cmd)
    assert again.returncode == 0 and again.stdout.count("(reused)") == len(ok), (again.stdout, again.stderr)


# -- 5. a folder that holds another sweep (issue 10) ---------------------------------------------
def test_a_folder_of_another_sweep_is_refused_unless_overwritten(tmp_path, capsys):
    grid = parse_grid(["platform.net_buoyancy=1000,1200"])
    run_sweep(grid, out=tmp_path, stop_time=1.0, workers=0, progress=False, case_plots=False)
    recorded = json.loads((tmp_path / "sweep.json").read_text())
    assert recorded["grid"] == [["platform.net_buoyancy", ["1000", "1200"]]]
    assert recorded["settings"]["stop_time"] == 1.0
    (tmp_path / "notes.txt").write_text("mine")
    other = ["sweep", "--grid", "platform.net_buoyancy=1400", "--stop-time", "2", "--workers", "0",
             "--no-case-plots", "--out", str(tmp_path)]
    assert main(other) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"umpcosim: error: {tmp_path} holds another sweep (other grid, stop_time); " \
                  "use --overwrite to replace it, or another --out"
    with pytest.raises(SimulationError, match="other stop_time"):
        run_sweep(grid, out=tmp_path, stop_time=2.0, workers=0, progress=False)
    assert main(other + ["--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "cable_shapes.png", "net_buoyancy-1400", "notes.txt", "offset_roll_vs_platform.net_buoyancy.png",
        "sweep.csv", "sweep.json", "trajectories.png"]
    assert [r["case"] for r in read_table(tmp_path / "sweep.csv")] == ["net_buoyancy-1400"]
