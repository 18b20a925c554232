"""Fuzzing the three FMUs through fmpy: random parameters and random FMI call sequences.

Hypothesis draws, for each FMU, parameter values (defaults, 0, -0, negative, huge, NaN, +-inf,
the declared bounds and the doubles just outside them, values inside the range; for the string
and boolean parameters files that exist, are broken, are directories, do not exist), initial
inputs (NaN and inf included) and then a sequence of the calls an FMI 2.0 co-simulation master
may make: set an input, doStep with a step size from 0, negative, tiny, normal, huge, inf and
NaN, get every output, get / set / serialise + deserialise / free an FMU state, terminate.

What must hold for every example:

* every call returns a valid FMI status; OK, warning, discard and error are accepted (fmpy
  raises FMICallException with .status for anything but OK/warning); fatal (4) is a failure.
  pythonfmu returns fatal when a Python exception escapes the slave, so this is what catches
  an uncaught exception;
* the slave's own catch-all ("internal error while ..." in the log) never fires: it marks a
  bug in the adapter or a kernel that was turned into an error status instead of a crash;
* a doStep that returns OK with finite inputs and a finite positive step size leaves finite
  outputs (a step the physics cannot take must be refused with discard, docs/errors.md, "FMI statuses");
* no call hangs (each must return within CALL_TIMEOUT seconds) and the process never crashes.

The sequences stay within FMI 2.0: parameters are set before exitInitializationMode only;
after a discard the example goes on stepping (or terminates); after an error it only restores
a state saved earlier or stops; after terminate it only reads outputs. Every example frees its
FMU states and its instance (FmuInstance.free()).

Each FMU is fuzzed in a child process (all three at once), so that a hang or a crash is seen
as such instead of taking pytest down: a call that does not return within CALL_TIMEOUT makes
faulthandler dump where it is stuck and end the child, and the calls of the example that was
running are in a trace file that the failing test prints. The child is this file run as a
script (it can be run by hand to reproduce):

    python tests/test_fuzz.py Cable build/fmu/Cable.fmu [--examples 400] [--shrink]

Deterministic: derandomize=True and no example database, so CI runs the same examples each
time (for the pinned hypothesis version: another version draws other examples).
UMPCOSIM_FUZZ_EXAMPLES overrides the number of examples per FMU; `--seed N` (by hand) draws
other examples than CI does, to look for new failures:

    python tests/test_fuzz.py Rotor build/fmu/Rotor.fmu --examples 3000 --seed 7 --shrink
"""
from __future__ import annotations

import argparse
import faulthandler
import math
import os
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

pytestmark = pytest.mark.slow

MODELS = ("Platform", "Cable", "Rotor", "Turbine")      # every FMU umpcosim/build.py builds (SCRIPTS)
# examples per FMU (the cable's steps cost more); UMPCOSIM_FUZZ_EXAMPLES overrides them all
EXAMPLES = {"Platform": 400, "Cable": 300, "Rotor": 400, "Turbine": 400}
if os.environ.get("UMPCOSIM_FUZZ_EXAMPLES"):
    EXAMPLES = dict.fromkeys(MODELS, int(os.environ["UMPCOSIM_FUZZ_EXAMPLES"]))
CALL_TIMEOUT = 10.0       # s: one FMI call that takes longer is a hang
CHILD_TIMEOUT = 100.0     # s: the whole child (only reached if something other than one call hangs)
ACCEPTED = (0, 1, 2, 3)   # ok, warning, discard, error
NAN, INF = math.nan, math.inf


# ---------------------------------------------------------------------------------------------
# the child: hypothesis against one FMU
# ---------------------------------------------------------------------------------------------
class Bug(AssertionError):
    """A property of the fuzzing failed; the message carries the calls of the example."""


def _real_values(v, st):
    """Values for a Real parameter: the default, the extremes, the bounds and just outside."""
    special = [v.start, 0.0, -0.0, -1.0, 1.0, 5e-324, -5e-324, 1e-300, 1e300, -1e300, NAN, INF, -INF]
    for bound in (v.minimum, v.maximum):
        if math.isfinite(bound):
            special += [bound, math.nextafter(bound, -INF), math.nextafter(bound, INF), bound - 1.0, bound + 1.0]
    lo = v.minimum if math.isfinite(v.minimum) else -1e6
    hi = v.maximum if math.isfinite(v.maximum) else 1e6
    inside = st.floats(lo, hi, allow_nan=False, allow_infinity=False,
                       exclude_min=bool(v.positive))
    return st.one_of(st.just(v.start), st.just(v.start), st.sampled_from(special), inside)  # half valid


def _integer_values(v, st):
    lo, hi = int(v.minimum), int(v.maximum)
    special = [int(v.start), lo, hi, lo - 1, hi + 1, 0, -1, 2 ** 31 - 1, -2 ** 31]
    return st.one_of(st.sampled_from(special), st.integers(lo, min(hi, 200)))


def _table_files(folder: Path) -> list[str]:
    """Force tables for the rotor: good, broken in each way read_force_table knows, not files."""
    files = {
        "good.csv": "time,thrust,torque\n0,180,150\n1,200,140\n2,170,155\n3.8,180,150\n",
        "garbage.csv": "time,thrust,torque\n0,1,2\nabc,def,ghi\n",
        "one_row.csv": "0,180,150\n",
        "not_increasing.csv": "0,180,150\n0,190,150\n",
        "nan.csv": "0,180,150\n1,nan,150\n",
        "empty.csv": "",
        "two_columns.csv": "0,180\n1,190\n",
        "huge.csv": "0,1e308,1e308\n1e-300,-1e308,1e308\n",
    }
    out = []
    for name, text in files.items():
        (folder / name).write_text(text)
        out.append(str(folder / name))
    return out + ["", "/no/such/table.csv", str(folder), "relative_table.csv", "\u2603 snow.csv", "x" * 5000]


def _input_values(v, st):
    special = [v.start, 0.0, NAN, INF, -INF, 1e300, -1e300, 5e-324, 1e6, -1e6]
    near = st.floats(-1.0, 1.0).map(lambda d, s=v.start: s + d)
    return st.one_of(st.just(v.start), near, st.sampled_from(special))


STEP_SIZES = [0.05, 0.05, 0.01, 0.1, 0.0, -0.0, -0.05, -1.0, 5e-324, 1e-9, 1.0, 10.0, 1e3, 1e9, 1e300, INF, -INF, NAN]


def strategies(model: str, path: str, folder: Path):
    """The hypothesis strategy of one example: (start time, parameters, init inputs, actions).
    Variables are those of the built FMU's model description, with the declared ranges."""
    from fmpy import read_model_description
    from hypothesis import strategies as st

    from umpcosim.packed.interface import COMPONENTS
    declared = {v.name: v for v in COMPONENTS[model]}
    in_fmu = {v.name for v in read_model_description(path).modelVariables}
    variables = [declared[n] for n in declared if n in in_fmu]
    params, inputs = {}, {}
    tables = _table_files(folder)
    for v in variables:
        if v.causality == "parameter":
            params[v.name] = {"Real": lambda v=v: _real_values(v, st),
                              "Integer": lambda v=v: _integer_values(v, st),
                              "Boolean": lambda v=v: st.booleans(),
                              "String": lambda v=v: st.sampled_from(tables)}[v.type]()
        elif v.causality == "input":
            inputs[v.name] = _input_values(v, st)
    outputs = [v.name for v in variables if v.causality == "output"]

    def some(strats, max_size):
        names = sorted(strats)
        return (st.lists(st.sampled_from(names), max_size=max_size, unique=True)
                .flatmap(lambda ks: st.fixed_dictionaries({k: strats[k] for k in ks})))

    step = st.one_of(st.sampled_from(STEP_SIZES), st.floats(1e-4, 0.5)).map(lambda h: ("step", h))
    action = st.one_of(
        step, step,
        st.one_of([st.tuples(st.just("set_input"), st.just(n), inputs[n]) for n in sorted(inputs)]),
        st.just(("get_outputs",)),
        st.tuples(st.just("get_one"), st.sampled_from(outputs + sorted(params))),
        st.just(("get_state",)),
        st.tuples(st.just("set_state"), st.integers(0, 3)),
        st.tuples(st.just("serialize"), st.integers(0, 3)),
        st.tuples(st.just("free_state"), st.integers(0, 3)),
        st.just(("terminate",)),
    )
    return st.fixed_dictionaries({
        "start_time": st.sampled_from([0.0, 0.0, 0.0, -5.0, 1e6, 1e300]),
        "params": some(params, 3),             # set before enterInitializationMode
        "init_params": some(params, 1),        # set in initialisation mode
        "init_inputs": some(inputs, 4),
        "init_reads": st.booleans(),           # read outputs (and take a state) in initialisation mode
        "actions": st.lists(action, max_size=14),
    })


class Runner:
    """Drives one FmuInstance through one example, checking every status."""

    def __init__(self, path: str, model: str, trace_path: Path):
        self.path, self.model, self.trace_path = path, model, trace_path
        self.counts: dict[tuple[str, int], int] = {}   # (call, status) -> how many, for the summary

    def log(self, text: str):
        self.calls.append(text)
        self.trace.write(text + "\n")
        self.trace.flush()

    def call(self, label: str, fn, *args):
        """Run one FMI call; return (status, result). A fatal or invalid status is a Bug."""
        self.log(label)
        faulthandler.dump_traceback_later(CALL_TIMEOUT, exit=True)
        t = time.perf_counter()
        try:
            result, status = fn(*args), 0
        except self.FMICallException as e:
            result, status = None, e.status
        finally:
            faulthandler.cancel_dump_traceback_later()
        self.wall = max(self.wall, time.perf_counter() - t)
        if status:
            self.log(f"    -> status {status}")
        key = (label.split("(")[0].split(" =")[0], status)
        self.counts[key] = self.counts.get(key, 0) + 1
        if status not in ACCEPTED:
            self.fail(f"{label} returned status {status} ({'fatal' if status == 4 else 'invalid'})")
        return status, result

    def fail(self, what: str):
        messages = "\n".join(m[:2000] for m in self.f.messages[-6:]) if self.f else ""
        raise Bug(f"{self.model}: {what}\ncalls:\n  " + "\n  ".join(self.calls) + f"\nFMU log (last):\n{messages}")

    def check_log(self):
        for m in self.f.messages:
            if m.startswith("[fatal]") or "internal error" in m:
                self.fail(f"the FMU logged {m[:3000]!r}")

    def check_finite_outputs(self, why: str):
        io = self.f.real_io(self.f.outputs)
        _, values = self.call("getReal(all outputs)", lambda: list(io.get()))
        if values is not None:
            bad = [n for n, x in zip(self.f.outputs, values) if not math.isfinite(x)]
            if bad:
                self.fail(f"{why}, but output {bad[0]} = {values[self.f.outputs.index(bad[0])]!r} "
                          f"({len(bad)} non-finite outputs)")

    def run(self, ex: dict):
        from umpcosim.fmu import FMICallException, FmuInstance
        self.FMICallException = FMICallException
        self.calls, self.wall, self.f = [], 0.0, None
        self.trace = open(self.trace_path, "w")
        f = self.f = FmuInstance(self.path, self.model.lower())
        states: list = []
        try:
            self.log("instantiate")
            f.instantiate()
            self.example(ex, states)
            self.check_log()
        finally:
            for s in states:                                   # legal in every state but fatal
                try:
                    f.fmu.freeFMUstate(s)
                except Exception:
                    pass
            self.log("free")
            f.free()
            self.trace.close()

    def example(self, ex: dict, states: list):
        f, call = self.f, self.call
        t = ex["start_time"]
        call(f"setupExperiment(startTime={t!r})", f.fmu.setupExperiment, None, t)
        for k, v in ex["params"].items():
            call(f"set {k} = {v!r}", f.set, k, v)
        call("enterInitializationMode", f.fmu.enterInitializationMode)
        for k, v in ex["init_params"].items():
            call(f"set {k} = {v!r}  (initialisation mode)", f.set, k, v)
        for k, v in ex["init_inputs"].items():
            call(f"set {k} = {v!r}  (initialisation mode)", f.set, k, v)
        if ex["init_reads"]:
            call("getReal(all outputs)  (initialisation mode)", lambda: list(f.real_io(f.outputs).get()))
            status, s = call("getFMUstate  (initialisation mode)", f.fmu.getFMUstate)
            if status == 0:
                states.append(s)
        status, _ = call("exitInitializationMode", f.fmu.exitInitializationMode)
        if status == 3:
            return
        param_error = any(m.startswith("[error]") for m in f.messages)
        inputs = {v.name: f.get(v.name) for v in f.md.modelVariables if v.causality == "input"}
        self.log(f"    (inputs now {inputs})" if any(not math.isfinite(x) for x in inputs.values()) else "    (inputs ok)")
        terminated = False
        for action in ex["actions"]:
            kind = action[0]
            if terminated and kind not in ("get_outputs", "get_one"):
                continue
            if kind == "step":
                h = action[1]
                status, _ = call(f"doStep({t!r}, {h!r})", f.fmu.doStep, t, h)
                if status == 0 and math.isfinite(h):
                    t += h
                if status == 3:                              # error: restore a saved state or stop
                    if not states:
                        return
                    call("setFMUstate(last saved)  (after error)", f.fmu.setFMUstate, states[-1])
                if (status == 0 and not param_error and math.isfinite(h) and h > 0
                        and all(math.isfinite(x) for x in inputs.values())):
                    self.check_finite_outputs(f"doStep({h!r}) returned OK with finite inputs")
            elif kind == "set_input":
                _, name, value = action
                status, _ = call(f"set {name} = {value!r}", f.set, name, value)
                if status == 0:
                    inputs[name] = value
            elif kind == "get_outputs":
                call("getReal(all outputs)", lambda: list(f.real_io(f.outputs).get()))
            elif kind == "get_one":
                call(f"get {action[1]}", f.get, action[1])
            elif kind == "get_state":
                status, s = call("getFMUstate", f.fmu.getFMUstate)
                if status == 0:
                    states.append(s)
            elif kind == "set_state" and states:
                call(f"setFMUstate(state {action[1] % len(states)})", f.fmu.setFMUstate, states[action[1] % len(states)])
                param_error = param_error or any(m.startswith("[error]") for m in f.messages)
            elif kind == "serialize" and states:
                i = action[1] % len(states)
                status, blob = call(f"serializeFMUstate(state {i})", f.fmu.serializeFMUstate, states[i])
                if status == 0:
                    status, s = call(f"deSerializeFMUstate({len(blob)} bytes)", f.fmu.deSerializeFMUstate, blob)
                    if status == 0:
                        states.append(s)
                        call("setFMUstate(deserialised)", f.fmu.setFMUstate, s)
            elif kind == "free_state" and states:
                s = states.pop(action[1] % len(states))
                call("freeFMUstate", f.fmu.freeFMUstate, s)
            elif kind == "terminate":
                call("terminate", f.fmu.terminate)
                terminated = True
            self.check_log()


def _warm_up(path: str, model: str) -> None:
    """One untimed instance and step before the timed calls: the Cable FMU compiles its loop with
    numba on first use when its cache is cold (about 10 s, which CALL_TIMEOUT would call a hang)."""
    from umpcosim.fmu import FmuInstance
    with FmuInstance(path, model.lower()) as f:
        f.initialise()
        f.fmu.doStep(0.0, 0.05)


def fuzz(model: str, path: str, examples: int, shrink: bool = False, seed: int | None = None) -> dict:
    """Run hypothesis on one FMU; raises on the first failing example."""
    import warnings

    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hypothesis_seed
    warnings.simplefilter("ignore")           # overflow warnings of the kernels under extreme values
    faulthandler.enable()
    folder = Path(tempfile.mkdtemp(prefix=f"umpcosim_fuzz_{model}_"))
    trace = Path(os.environ.get("UMPCOSIM_FUZZ_TRACE", folder / "trace.txt"))
    runner = Runner(path, model, trace)
    phases = [Phase.explicit, Phase.generate] + ([Phase.shrink] if shrink else [])
    _warm_up(path, model)

    @settings(max_examples=examples, deadline=None, derandomize=seed is None, database=None, phases=phases,
              suppress_health_check=list(HealthCheck), report_multiple_bugs=False, print_blob=False)
    @given(strategies(model, path, folder))
    def check(ex):
        runner.run(ex)

    if seed is not None:
        check = hypothesis_seed(seed)(check)

    check()
    return runner.counts


def _child_main(argv=None):
    ap = argparse.ArgumentParser(description="fuzz one FMU (the child of tests/test_fuzz.py)")
    ap.add_argument("model", choices=MODELS)
    ap.add_argument("fmu")
    ap.add_argument("--examples", type=int, default=None, help=f"default {EXAMPLES}")
    ap.add_argument("--shrink", action="store_true", help="shrink a failing example (slower)")
    ap.add_argument("--seed", type=int, default=None, help="draw other examples than the deterministic CI run")
    args = ap.parse_args(argv)
    from umpcosim.fmu import exit_process
    t = time.perf_counter()
    try:
        counts = fuzz(args.model, args.fmu, args.examples or EXAMPLES[args.model], args.shrink, args.seed)
    except Exception:
        traceback.print_exc()
        print(f"FAILED after {time.perf_counter() - t:.1f} s", file=sys.stderr)
        exit_process(1)
    print(f"{args.model}: {args.examples or EXAMPLES[args.model]} examples passed in {time.perf_counter() - t:.1f} s")
    steps = {st: n for (c, st), n in counts.items() if c == "doStep"}
    print(f"  doStep statuses: {dict(sorted(steps.items()))}; calls: {sum(counts.values())}")
    # past pythonfmu's library destructor, which reads memory freed by the C++ exit handlers
    # (umpcosim.fmu.exit_process); a crash while fuzzing is still a crash
    exit_process(0)


# ---------------------------------------------------------------------------------------------
# the tests: one child per FMU, all started at once
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def children(built, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
               PYTHONUNBUFFERED="1")
    procs = {}
    for model in MODELS:
        trace = folder / f"{model}_trace.txt"
        procs[model] = (subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), model, str(built[model]), "--examples", str(EXAMPLES[model])],
            cwd=str(folder), env=dict(env, UMPCOSIM_FUZZ_TRACE=str(trace)),
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), trace, time.monotonic())
    yield procs
    for proc, _, _ in procs.values():
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.parametrize("model", MODELS)
def test_fuzz_fmu_never_fatal_never_hangs_never_crashes(children, model):
    proc, trace, started = children[model]
    try:
        out, err = proc.communicate(timeout=max(1.0, CHILD_TIMEOUT - (time.monotonic() - started)))
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        err = f"the fuzzing did not finish within {CHILD_TIMEOUT:g} s\n" + err
    calls = trace.read_text() if trace.exists() else "(no trace)"
    err_tail = "\n".join(err.strip().splitlines()[-60:])
    if proc.returncode < 0:
        pytest.fail(f"{model}: the process crashed (signal {-proc.returncode}) during:\n{calls}\n{err_tail}")
    if "Timeout (" in err:
        pytest.fail(f"{model}: an FMI call did not return within {CALL_TIMEOUT:g} s (a hang); "
                    f"calls of the example:\n{calls}\nwhere it was:\n{err_tail}")
    assert proc.returncode == 0, f"{model}: fuzzing failed\n{err_tail}\n{out[-2000:]}"
    print(out)


if __name__ == "__main__":
    _child_main()
