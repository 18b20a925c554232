"""A host's mistakes, each in its own process, on all four FMUs (docs/hosts.md, "A host's mistakes").

Each is refused by the FMU's binary (umpcosim/fmi2guard.c) with fmi2Error and one log line at
error severity that names the call and the variable, even with debug logging off; the instance
then goes on as if the call had not been made (the values it had, its next calls answered), and
the process ends with status 0. Before the guard, getInteger on a Real returned fmi2Fatal and
the next call on the instance crashed the host (SIGSEGV), freeInstance twice aborted it, and the
others returned fmi2OK.
"""
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from umpcosim.build import SCRIPTS

MODELS = list(SCRIPTS)
ROOT = Path(__file__).resolve().parent.parent

DRIVER = textwrap.dedent(r"""
    import json, math, os, sys
    from ctypes import byref, c_char_p, c_double, c_int, c_uint, POINTER
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
        fmi2CallbackFreeMemoryTYPE, calloc, free, fmi2Real, fmi2Integer, fmi2Boolean, fmi2String, fmi2ValueReference

    misuse, paths = sys.argv[1], sys.argv[2:]
    report = {}
    for path in paths:
        md = read_model_description(path)
        model = md.coSimulation.modelIdentifier
        variables = {v.name: v for v in md.modelVariables}
        log = []

        def logger(env, name, status, category, message):
            log.append([status, message.decode()])

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=model, instanceName="x")
        fmu.instantiate(callbacks=callbacks, loggingOn=False)
        c = fmu.component
        raw = fmu.dll      # the library's functions, with their status, not fmpy's checks
        fixed = next(v for v in md.modelVariables if v.causality == "parameter" and v.variability == "fixed"
                     and v.type == "Real")
        real_out = next(v for v in md.modelVariables if v.causality == "output" and v.type == "Real")
        vr = lambda *refs: (fmi2ValueReference * len(refs))(*refs)

        def call(name, *args):
            f = getattr(raw, name)
            f.restype = c_int
            return f(c, *args)

        def init():
            assert call("fmi2SetupExperiment", 0, c_double(0.0), c_double(0.0), 0, c_double(0.0)) == 0
            assert call("fmi2EnterInitializationMode") == 0
            assert call("fmi2ExitInitializationMode") == 0

        def get_real(ref):
            out = (fmi2Real * 1)()
            status = call("fmi2GetReal", vr(ref), 1, out)
            return status, out[0]

        before = len(log)
        status, after = None, []
        if misuse in ("getInteger", "getBoolean", "getString"):
            init()
            kind = {"getInteger": fmi2Integer, "getBoolean": fmi2Boolean, "getString": fmi2String}[misuse]
            status = call("fmi2" + misuse[0].upper() + misuse[1:], vr(real_out.valueReference), 1, (kind * 1)())
            after = [call("fmi2DoStep", c_double(0.0), c_double(0.05), 1), get_real(real_out.valueReference)[0],
                     call("fmi2Terminate")]
        elif misuse == "set_fixed_after_init":
            init()
            old = get_real(fixed.valueReference)[1]
            status = call("fmi2SetReal", vr(fixed.valueReference), 1, (fmi2Real * 1)(old * 2 + 1))
            got = get_real(fixed.valueReference)
            after = [got[0], got[1] == old, call("fmi2DoStep", c_double(0.0), c_double(0.05), 1)]
        elif misuse == "set_output":
            init()
            status = call("fmi2SetReal", vr(real_out.valueReference), 1, (fmi2Real * 1)(1.0))
            after = [call("fmi2DoStep", c_double(0.0), c_double(0.05), 1)]
        elif misuse in ("getReal_unknown", "setReal_unknown"):
            init()
            if misuse == "getReal_unknown":
                status = call("fmi2GetReal", vr(987654), 1, (fmi2Real * 1)())
            else:
                status = call("fmi2SetReal", vr(987654), 1, (fmi2Real * 1)(1.0))
            after = [call("fmi2DoStep", c_double(0.0), c_double(0.05), 1)]
        elif misuse == "doStep_after_terminate":
            init()
            assert call("fmi2DoStep", c_double(0.0), c_double(0.05), 1) == 0
            assert call("fmi2Terminate") == 0
            status = call("fmi2DoStep", c_double(0.05), c_double(0.05), 1)
            after = [get_real(real_out.valueReference)[0]]
        elif misuse in ("doStep_h0", "doStep_negative", "doStep_nan"):
            init()
            h = {"doStep_h0": 0.0, "doStep_negative": -0.05, "doStep_nan": math.nan}[misuse]
            status = call("fmi2DoStep", c_double(0.0), c_double(h), 1)
            after = [call("fmi2DoStep", c_double(0.0), c_double(0.05), 1)]
        elif misuse == "doStep_before_init":
            status = call("fmi2DoStep", c_double(0.0), c_double(0.05), 1)
            init()
            after = [call("fmi2DoStep", c_double(0.0), c_double(0.05), 1)]
        elif misuse == "terminate_twice":
            init()
            assert call("fmi2Terminate") == 0
            status = call("fmi2Terminate")
        elif misuse == "freeInstance_twice":
            init()
            raw.fmi2FreeInstance.restype = None
            raw.fmi2FreeInstance(c)
            raw.fmi2FreeInstance(c)
            status = call("fmi2DoStep", c_double(0.0), c_double(0.05), 1)     # and a call after both
        else:
            raise SystemExit(f"unknown misuse {misuse}")
        if misuse != "freeInstance_twice":
            raw.fmi2FreeInstance.restype = None
            raw.fmi2FreeInstance(c)
        report[model] = {"status": status, "after": after, "log": log[before:]}
    print(json.dumps(report))
    sys.stdout.flush()
    os._exit(0)
""")

ERROR = 3
# misuse -> (words each log line holds, besides the call's name)
MISUSES = {
    "getInteger": ("fmi2GetInteger", "a Real variable"),
    "getBoolean": ("fmi2GetBoolean", "a Real variable"),
    "getString": ("fmi2GetString", "a Real variable"),
    "set_fixed_after_init": ("fmi2SetReal", "fixed parameter"),
    "set_output": ("fmi2SetReal", "only parameters and inputs"),
    "getReal_unknown": ("fmi2GetReal", "987654"),
    "setReal_unknown": ("fmi2SetReal", "987654"),
    "doStep_after_terminate": ("fmi2DoStep", "terminated"),
    "doStep_h0": ("fmi2DoStep", "communicationStepSize = 0"),
    "doStep_negative": ("fmi2DoStep", "communicationStepSize = -0.05"),
    "doStep_nan": ("fmi2DoStep", "communicationStepSize = nan"),
    "doStep_before_init": ("fmi2DoStep", "instantiated"),
    "terminate_twice": ("fmi2Terminate", "terminated"),
    "freeInstance_twice": ("fmi2FreeInstance", "was freed"),
}


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    path = tmp_path_factory.mktemp("misuse") / "driver.py"
    path.write_text(DRIVER)
    return path


@pytest.mark.parametrize("misuse", list(MISUSES))
def test_a_hosts_mistake_is_refused_and_named(built, driver, misuse):
    done = subprocess.run([sys.executable, str(driver), misuse, *(str(built[m]) for m in MODELS)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"the host ended with status {done.returncode}: {done.stderr[-2000:]}"
    report = json.loads(done.stdout.strip().splitlines()[-1])
    call, words = MISUSES[misuse]
    for model in MODELS:
        r = report[model]
        assert r["status"] == ERROR, (model, r)
        errors = [m for s, m in r["log"] if s >= ERROR]
        assert all(s == ERROR for s, _ in r["log"] if s >= ERROR), (model, r["log"])     # never fatal
        if misuse == "freeInstance_twice":     # the second free, then a call after it: both named
            assert len(errors) == 2 and "fmi2DoStep" in errors[1] and words in errors[1], (model, r["log"])
        else:
            assert len(errors) == 1, (model, r["log"])
        assert call in errors[0] and words in errors[0], (model, errors[0])
        # the instance goes on as if the call had not been made
        if misuse == "set_fixed_after_init":
            assert r["after"] == [0, True, 0], (model, r)
        elif r["after"]:
            assert all(s == 0 for s in r["after"]), (model, r)


FORKS = textwrap.dedent(r"""
    import json, os, sys
    from pathlib import Path
    from umpcosim import fmu
    path = Path(sys.argv[1])
    parent = fmu.extracted(path)
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                    # the child unzips, then exits through atexit as a process does
        os.close(r)
        child = fmu.extracted(path)
        os.write(w, json.dumps({"child": str(child), "again": str(fmu.extracted(path))}).encode())
        os.close(w)
        sys.exit(0)
    os.close(w)
    seen = json.loads(os.fdopen(r).read())
    _, status = os.waitpid(pid, 0)
    print(json.dumps({"parent": str(parent), "status": status, **seen,
                      "parent_kept": Path(parent, "binaries").is_dir(), "child_removed": not Path(seen["child"]).exists(),
                      "again_in_parent": str(fmu.extracted(path))}))
""")


def test_a_forked_process_unzips_its_own_fmus_and_leaves_its_parents(built, tmp_path):
    """A host that forks after loading an FMU (mutmut, multiprocessing's fork): the child must not
    unzip over the libraries its parent has mapped (two children doing so died of SIGBUS), nor
    remove the parent's folder when it exits (umpcosim.fmu.extracted)."""
    script = tmp_path / "forks.py"
    script.write_text(FORKS)
    out = subprocess.run([sys.executable, str(script), str(built["Cable"])], capture_output=True, text=True,
                         timeout=120, cwd=str(tmp_path), env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["status"] == 0
    assert Path(r["child"]).parent != Path(r["parent"]).parent        # another folder, not the parent's
    assert r["again"] == r["child"]                                    # unzipped once per process
    assert r["parent_kept"] and r["child_removed"]
    assert r["again_in_parent"] == r["parent"]


AGAIN = textwrap.dedent(r"""
    import json, sys
    import fmpy
    cable = sys.argv[1]
    straight = fmpy.simulate_fmu(cable, stop_time=0.1, step_size=0.05)     # unzipped, run, its folder removed
    static = fmpy.simulate_fmu(cable, stop_time=0.1, step_size=0.05, start_values={"static_start": True})
    print(json.dumps([float(straight["top_tension"][-1]), float(static["top_tension"][-1])]))
""")


def test_an_fmu_run_again_after_its_first_folder_is_gone_imports_what_it_needs(built, tmp_path):
    """A host that unzips an FMU for each run and removes the folder after it (fmpy's
    simulate_fmu): the second run, in the same process, imports what the first did not (the
    Cable's static shape, physics.statics) from its own folder (umpcosim_boot's _repoint).
    Before, it looked in the removed folder: "No module named ...physics.statics"."""
    script = tmp_path / "again.py"
    script.write_text(AGAIN)
    out = subprocess.run([sys.executable, str(script), str(built["Cable"])], capture_output=True, text=True,
                         timeout=120, cwd=str(tmp_path), env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 0 and "Error" not in out.stderr, out.stderr[-2000:]
    straight, static = json.loads(out.stdout.strip().splitlines()[-1])
    assert straight > 0 and abs(static - straight) > 0.1 * straight     # the catenary's tension, not the
                                                                        # straight line's (nor 0, refused)
