"""Which Python an FMU runs in: one rule, whatever PATH, PYTHONHOME or the first python3 hold
(docs/hosts.md, "Which Python an FMU runs in"; umpcosim/fmi2guard.c, fmu_src/umpcosim_boot.py).

The C host of tests/hosts/fmi2host.c runs the coupled system in environments a user's machine
has: an empty one, Debian's PATH, a PATH whose first python3 is a fake of another version (with
PYTHONHOME and PYTHONPATH pointing at a fake standard library), a PATH whose first python3 is
another virtual environment's (activated). Every run equals fmpy's run of the same calls to
1e-12. What an FMU cannot find is one line in the FMI log naming it and the fix; the slow test
moves the FMUs to a simulated other machine (the Python that built them gone, a fresh virtual
environment with only the documented requirements).
"""
import json
import os
import shutil
import subprocess
import sys
import textwrap
import venv
from pathlib import Path

import numpy as np
import pytest

from test_hosts import ROOT, Unit, assert_same, c_host, run_fmpy, write_plan  # noqa: F401 (c_host: a fixture)
from test_packaging import site_folders     # the running interpreter's package folders, wherever they are
from umpcosim import ssp

STOP, STEP = 3.0, 0.05
ERROR, WARNING = 3, 1


def _system_units(built, where: Path) -> tuple[list, list]:
    system = ssp.read_ssd(ROOT / "ssp" / "SystemStructure.ssd")
    models = {name: Path(comp.source).stem for name, comp in system.components.items()}
    units = [Unit(name, built[models[name]], where / name, system.components[name].parameters)
             for name in system.components]
    return units, [(c.start, c.end) for c in system.connections]


def _set_record(units, key: str, value: str) -> None:
    """Change one line of each extracted FMU's resources/umpcosim_guard.txt (another machine's FMU)."""
    for u in units:
        record = u.dir / "resources" / "umpcosim_guard.txt"
        lines = [f"{key} {value}\n" if line.startswith(key + " ") else line
                 for line in record.read_text().splitlines(True)]
        record.write_text("".join(lines))


def run_host(exe: Path, plan: Path, out: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([str(exe), str(plan), str(out)], env=env, capture_output=True, text=True, timeout=600)


def error_lines(stderr: str) -> list[str]:
    """The C host prints each log message at warning severity or above as "[status] instance: message"."""
    return [line for line in stderr.splitlines() if line.startswith(f"[{ERROR}]")]


@pytest.fixture(scope="module")
def fakes(tmp_path_factory):
    """A python3 of another version first on PATH, its fake standard library (which ends any
    interpreter that imports it), and another virtual environment (no packages)."""
    root = tmp_path_factory.mktemp("fakes")
    (root / "fake" / "bin").mkdir(parents=True)
    stdlib = root / "fake" / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}"
    stdlib.mkdir(parents=True)
    (stdlib / "os.py").write_text('raise SystemExit("the fake standard library was used")\n')
    (stdlib / "encodings").mkdir()
    (stdlib / "encodings" / "__init__.py").write_text('raise SystemExit("the fake standard library was used")\n')
    fake = root / "fake" / "bin" / "python3"
    fake.write_text("#!/bin/sh\necho 'Python 3.99.0'\n")
    fake.chmod(0o755)
    other = root / "othervenv"
    venv.EnvBuilder(with_pip=False).create(other)
    return {"fake": root / "fake", "venv": other}


@pytest.fixture(scope="module")
def reference(built, tmp_path_factory):
    where = tmp_path_factory.mktemp("fmpy_reference")
    units, connections = _system_units(built, where)
    return run_fmpy(units, connections, STOP, STEP)


def _environments(fakes) -> dict:
    return {
        "empty": {},
        "debian-path": {"PATH": "/usr/bin:/bin"},
        "fake-python3-first": {"PATH": f"{fakes['fake']}/bin:/usr/bin:/bin", "PYTHONHOME": str(fakes["fake"]),
                               "PYTHONPATH": str(fakes["fake"] / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}")},
        "other-venv-first": {"PATH": f"{fakes['venv']}/bin:/usr/bin:/bin", "VIRTUAL_ENV": str(fakes["venv"])},
    }


@pytest.mark.parametrize("environment", ["empty", "debian-path", "fake-python3-first", "other-venv-first"])
def test_c_host_runs_the_system_whatever_the_environment(built, c_host, fakes, reference, tmp_path, environment):
    units, connections = _system_units(built, tmp_path / "c")
    columns = write_plan(tmp_path / "plan.txt", units, connections, STOP, STEP)
    done = run_host(c_host, tmp_path / "plan.txt", tmp_path / "out.csv", _environments(fakes)[environment])
    assert done.returncode == 0, f"{environment}: status {done.returncode}: {done.stderr[-2000:]}"
    assert not error_lines(done.stderr), done.stderr
    c = np.loadtxt(tmp_path / "out.csv", delimiter=",", ndmin=2)
    assert_same(c, reference, columns)


def test_the_python_the_fmu_started_is_logged_with_debug_logging_on(built, c_host, tmp_path):
    units, connections = _system_units(built, tmp_path / "c")
    write_plan(tmp_path / "plan.txt", units, connections, STEP, STEP)
    done = run_host(c_host, tmp_path / "plan.txt", tmp_path / "out.csv", {"PATH": "/usr/bin:/bin", "FMI2HOST_VERBOSE": "1"})
    assert done.returncode == 0, done.stderr[-2000:]
    started = [line for line in done.stderr.splitlines() if "runs in" in line]
    assert started and f"as {os.path.abspath(sys.executable)} (the Python that built the FMU)" in started[0], started


@pytest.mark.parametrize("case", ["not-executable", "venv-without-numpy", "another-version", "record-gone"])
def test_what_the_fmu_cannot_find_is_one_line_naming_it_and_the_fix(built, c_host, fakes, tmp_path, case):
    units, connections = _system_units(built, tmp_path / "c")
    write_plan(tmp_path / "plan.txt", units, connections, STEP, STEP)
    env = {"PATH": "/usr/bin:/bin"}
    if case == "not-executable":
        env["UMPCOSIM_FMU_PYTHON"] = str(tmp_path / "no" / "python")
        expected = ["UMPCOSIM_FMU_PYTHON", str(tmp_path / "no" / "python"), "not an executable"]
    elif case == "venv-without-numpy":
        env["UMPCOSIM_FMU_PYTHON"] = str(fakes["venv"] / "bin" / "python")
        expected = ["numpy>=1.24", str(fakes["venv"] / "bin" / "python"), "-m pip install", "UMPCOSIM_FMU_PYTHON"]
    elif case == "another-version":      # a python3 that has no libpython of this version beside it
        env["UMPCOSIM_FMU_PYTHON"] = str(fakes["fake"] / "bin" / "python3")
        expected = [str(fakes["fake"] / "bin" / "python3"), f"libpython{sys.version_info[0]}.{sys.version_info[1]}.so.1.0",
                    "UMPCOSIM_FMU_PYTHON"]
    else:                                # built on another machine: its Python is not here
        _set_record(units, "executable", str(tmp_path / "gone" / "bin" / "python3"))
        env["LD_LIBRARY_PATH"] = str(tmp_path / "nolib")   # and no libpython where the loader looks first
        system_lib = subprocess.run(["/bin/sh", "-c", f"ldconfig -p | grep -q 'libpython{sys.version_info[0]}.{sys.version_info[1]}.so.1.0 '"]).returncode == 0
        if not system_lib:
            expected = ["finds none", "UMPCOSIM_FMU_PYTHON"]
        else:                            # the system's Python starts: what it lacks is named
            probe = subprocess.run(["/bin/sh", "-c", f"ldconfig -p | grep 'libpython{sys.version_info[0]}.{sys.version_info[1]}.so.1.0 ' | head -1"],
                                   capture_output=True, text=True).stdout
            expected = ["Python", "UMPCOSIM_FMU_PYTHON"]
            if subprocess.run(["/usr/bin/python3", "-c", "import numpy"], capture_output=True).returncode == 0:
                pytest.skip(f"the system's Python ({probe.strip()}) has NumPy: the FMU runs there")
            expected.append("numpy>=1.24")
    done = run_host(c_host, tmp_path / "plan.txt", tmp_path / "out.csv", env)
    assert done.returncode != 0
    errors = error_lines(done.stderr)
    assert len(errors) == 1, done.stderr
    assert all(word in errors[0] for word in expected), (expected, errors[0])


CHECKED = {
    "debian-path": {},
    "venv-without-numpy": {"UMPCOSIM_FMU_PYTHON": "{venv}/bin/python"},
    "not-executable": {"UMPCOSIM_FMU_PYTHON": "{venv}/nothing"},
    "system-python": {"UMPCOSIM_FMU_PYTHON": "/usr/bin/python3"},
    "another-version": {"UMPCOSIM_FMU_PYTHON": "{fake}/bin/python3"},
}


@pytest.mark.parametrize("case", list(CHECKED))
def test_check_fmu_tells_what_the_c_host_then_does(built, c_host, fakes, tmp_path, case):
    """`umpcosim check-fmu` (umpcosim/guard.py, in Python) and the FMU's binary (umpcosim/fmi2guard.c)
    apply the rule separately: the command's verdict for a host that is not Python is what the C
    host then meets."""
    env = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}
    env.update({k: v.format(venv=fakes["venv"], fake=fakes["fake"]) for k, v in CHECKED[case].items()})
    units, connections = _system_units(built, tmp_path / "c")
    write_plan(tmp_path / "plan.txt", units, connections, STEP, STEP)
    ran = run_host(c_host, tmp_path / "plan.txt", tmp_path / "out.csv", env).returncode == 0
    checked = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, sys.argv[1]); "
                              "from umpcosim.cli import entry; entry(sys.argv[2:])", str(ROOT), "check-fmu",
                              *(str(built[m]) for m in ("Platform", "Cable", "Rotor"))],
                             capture_output=True, text=True, timeout=600, env=env)
    assert checked.returncode in (0, 1), checked.stderr
    verdicts = [line for line in checked.stdout.splitlines() if "in a host that is not Python" in line]
    assert len(verdicts) == 3
    assert all(("cannot run" not in v) == ran for v in verdicts), (ran, verdicts)
    assert (checked.returncode == 0) == ran          # this Python runs them all
    if case != "debian-path":
        assert not ran


# -- a Python host ------------------------------------------------------------------------------
PYTHON_HOST = textwrap.dedent("""
    import json, os, sys
    from fmpy import extract, read_model_description     # fmpy needs NumPy itself: loaded first
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \\
        fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free
    refused, path = sys.argv[1], sys.argv[2]
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="x")
    sys.modules[refused] = None              # for the FMU, as if it were not installed
    log = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda c, i, status, cat, msg: log.append([status, msg.decode()]))
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    try:
        fmu.instantiate(callbacks=callbacks, loggingOn=False)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.05)
        fmu.terminate()
        ok = True
    except Exception:
        ok = False
    print(json.dumps({"ok": ok, "log": log}))
    sys.stdout.flush()
    os._exit(0)
""")


@pytest.mark.parametrize("refused", ["numpy", "numba"])
def test_a_python_host_without_a_requirement_gets_one_line(built, tmp_path, refused):
    script = tmp_path / "host.py"
    script.write_text(PYTHON_HOST)
    done = subprocess.run([sys.executable, str(script), refused, str(built["Rotor"])], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    lines = [(s, m) for s, m in report["log"] if s >= WARNING]
    assert len(lines) == 1, report
    status, message = lines[0]
    assert f"{refused}" in message and "-m pip install" in message and sys.executable in message, message
    if refused == "numpy":
        assert status == ERROR and not report["ok"]
    else:                 # numba only makes it slower: a warning with the measured factor, and it runs
        assert status == WARNING and report["ok"] and "times slower" in message


# -- another machine -----------------------------------------------------------------------------
@pytest.mark.slow
def test_fmus_copied_to_another_machine_run_there(c_host, tmp_path):
    """Build the FMUs in a build environment; copy them, move that environment out of reach, and
    make a fresh virtual environment with only the documented requirements (and fmpy, the host):
    fmpy from that venv runs them with no variable set, the C host with UMPCOSIM_FMU_PYTHON alone
    (whatever PATH is), both equal to each other to 1e-12; with neither, one line names what is missing."""
    requirements = ["numpy>=1.24", "numba>=0.59", "scipy>=1.10"]
    build_env = tmp_path / "buildenv"
    venv.EnvBuilder(with_pip=False).create(build_env)
    site = next((build_env / "lib").glob("python*/site-packages"))
    (site / "umpcosim_build_deps.pth").write_text("\n".join(site_folders()) + "\n")   # the test's packages
    out = tmp_path / "build"
    made = subprocess.run([str(build_env / "bin" / "python"), str(ROOT / "build_fmu.py"), "--out", str(out)],
                          capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert made.returncode == 0, made.stderr[-2000:]
    machine = tmp_path / "machine"
    shutil.copytree(out / "fmu", machine / "fmu")
    build_env.rename(tmp_path / "buildenv.out-of-reach")
    fresh = tmp_path / "fresh"
    venv.EnvBuilder(with_pip=True).create(fresh)
    pip = subprocess.run([str(fresh / "bin" / "python"), "-m", "pip", "install", "-q", *requirements, "fmpy"],
                         capture_output=True, text=True, timeout=1500)
    if pip.returncode != 0:
        pytest.skip(f"the requirements could not be installed from the package index: {pip.stderr[-500:]}")
    built = {p.stem: p for p in (machine / "fmu").glob("*.fmu")}
    units, connections = _system_units(built, tmp_path / "c")
    columns = write_plan(tmp_path / "plan.txt", units, connections, STOP, STEP)
    record = (units[0].dir / "resources" / "umpcosim_guard.txt").read_text()
    assert f"executable {build_env}/bin/python" in record        # recorded, and now out of reach
    # fmpy from the fresh venv: the host's Python, no variable; each FMU alone, as in this process
    script = tmp_path / "fmpy_host.py"
    script.write_text(textwrap.dedent("""
        import json, os, sys
        import numpy as np
        from fmpy import simulate_fmu
        log, rows = [], {}
        for path in sys.argv[1:]:
            r = simulate_fmu(path, stop_time=1.0, step_size=0.05, output_interval=0.05,
                             logger=lambda c, i, status, cat, msg: log.append([status, msg.decode()]))
            rows[os.path.basename(path)] = [list(map(float, row)) for row in r.tolist()]
        print(json.dumps({"log": log, "rows": rows}))
        sys.stdout.flush()
        os._exit(0)
    """))
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    paths = [str(p) for p in sorted(built.values())]
    there = subprocess.run([str(fresh / "bin" / "python"), str(script), *paths], capture_output=True, text=True,
                           timeout=900, env=env)
    assert there.returncode == 0, there.stderr[-3000:]
    here = subprocess.run([sys.executable, str(script), *paths], capture_output=True, text=True, timeout=900)
    assert here.returncode == 0, here.stderr[-3000:]
    there, here = json.loads(there.stdout.splitlines()[-1]), json.loads(here.stdout.splitlines()[-1])
    assert not [m for s, m in there["log"] if s >= WARNING], there["log"]
    assert there["rows"] == here["rows"]
    in_fmpy = run_fmpy(_system_units(built, tmp_path / "f")[0], connections, STOP, STEP)
    # the C host with the one variable
    done = run_host(c_host, tmp_path / "plan.txt", tmp_path / "out.csv",
                    dict(env, UMPCOSIM_FMU_PYTHON=str(fresh / "bin" / "python")))
    assert done.returncode == 0, done.stderr[-2000:]
    assert_same(np.loadtxt(tmp_path / "out.csv", delimiter=",", ndmin=2), in_fmpy, columns)
    # and without it: the system's Python, or none; either way one line
    done = run_host(c_host, tmp_path / "plan.txt", tmp_path / "out2.csv", env)
    if done.returncode != 0:
        errors = error_lines(done.stderr)
        assert len(errors) == 1 and "UMPCOSIM_FMU_PYTHON" in errors[0], done.stderr


WITHOUT_SCIPY = textwrap.dedent("""
    import json, os, sys
    from fmpy import simulate_fmu
    class Refuse:
        def find_spec(self, name, path=None, target=None):
            if name == "scipy" or name.startswith("scipy."):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, Refuse())
    for name in [m for m in sys.modules if m == "scipy" or m.startswith("scipy.")]:
        del sys.modules[name]
    log = []
    try:
        simulate_fmu(sys.argv[1], stop_time=0.1, start_values={"static_start": True},
                     logger=lambda c, i, status, cat, msg: log.append([status, msg.decode()]))
        ok = True
    except Exception:
        ok = False
    print(json.dumps({"ok": ok, "log": log}))
    sys.stdout.flush()
    os._exit(0)
""")


def test_static_start_without_scipy_names_it_and_the_fix(built, tmp_path):
    script = tmp_path / "host.py"
    script.write_text(WITHOUT_SCIPY)
    done = subprocess.run([sys.executable, str(script), str(built["Cable"])], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    # (fmpy ends the run at the first refused step; the log says why)
    errors = {m for s, m in report["log"] if s >= ERROR}
    first = next(iter(errors))
    assert all(m.startswith(first.split(" (step at")[0]) for m in errors), errors   # one message (again at the step)
    assert "static_start needs SciPy (scipy>=1.10)" in first and f"{sys.executable} -m pip install 'scipy>=1.10'" in first
    assert "Traceback" not in " ".join(errors)
