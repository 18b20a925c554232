"""The slaves' fast paths (umpcosim/packed/slave.py) against their plain meaning, on the slave
classes of fmu_src/ without FMI: setReal by plans (all inputs in order, some of them, a mix with
a parameter), getReal by plans, and the optional write_outputs hook against outputs()."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from umpcosim.packed import interface

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = {m: interface.DECLARATIONS[m].script for m in ("Platform", "Cable", "Rotor")}
START = {"Cable": {"fairlead.y": -13.5, "fairlead.x": 0.25}, "Rotor": {"shaft_axis.x": 1.0}, "Platform": {}}


def started(model: str, tmp_path):
    spec = importlib.util.spec_from_file_location(f"_paths_{model}", ROOT / "fmu_src" / SCRIPTS[model])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    slave = getattr(module, model)(instance_name=model.lower(), resources=str(tmp_path))
    vr = {v.name: k for k, v in slave.vars.items()}
    slave.enter_initialization_mode()
    names = list(START[model])
    slave.set_real([vr[n] for n in names], [START[model][n] for n in names])
    slave.exit_initialization_mode()
    return slave, vr


def inputs_of(model):
    return [v.name for v in interface.COMPONENTS[model] if v.causality == "input"]


def outputs_of(model):
    return [v.name for v in interface.COMPONENTS[model] if v.causality == "output" and v.type == "Real"]


@pytest.mark.parametrize("model", list(SCRIPTS))
def test_set_real_by_plans(model, tmp_path):
    slave, vr = started(model, tmp_path)
    names = inputs_of(model)
    rng = np.random.default_rng(1)
    kept = slave._vector_inputs()                       # what a hook was given and may keep
    kept_copy = {k: x.copy() for k, x in kept.items()}
    every = rng.normal(size=len(names)).tolist()
    slave.set_real([vr[n] for n in names], every)       # all, in declaration order
    some = names[::-2]                                  # some, in another order
    values = rng.normal(size=len(some)).tolist()
    slave.set_real([vr[n] for n in some], values)
    expected = dict(zip(names, every)) | dict(zip(some, values))
    param = next(v.name for v in interface.COMPONENTS[model] if v.causality == "parameter" and v.type == "Real")
    slave.set_real([vr[names[0]], vr[param]], [7.5, slave.get_real([vr[param]])[0]])   # a mix with a parameter
    expected[names[0]] = 7.5
    got = slave.get_real([vr[n] for n in names])
    assert got == [expected[n] for n in names]
    now = slave._vector_inputs()
    for base in now:
        assert now[base].tolist() == [expected[f"{base}.{a}"] for a in "xyz"]
    for k, x in kept.items():                           # earlier arrays are never changed in place
        np.testing.assert_array_equal(x, kept_copy[k])


@pytest.mark.parametrize("model", list(SCRIPTS))
def test_get_real_by_plans_and_write_outputs(model, tmp_path):
    slave, vr = started(model, tmp_path)
    assert slave.do_step(0.0, 0.05)
    outs = outputs_of(model)
    every = slave.get_real([vr[n] for n in outs])
    assert every == [slave.get_real([vr[n]])[0] for n in outs]          # one by one
    assert slave.get_real([vr[n] for n in outs[::-1]]) == every[::-1]
    if slave.write_outputs is None:
        return
    for fresh in (False, True):
        args = (slave._model, slave._state, slave._vector_inputs(), fresh)
        by_table = np.full_like(slave._out, np.nan)
        slave._write_outputs(slave.outputs(*args), by_table)
        direct = np.full_like(slave._out, np.nan)
        given = slave.input_values if slave.array_inputs else slave._vector_inputs()   # what the hook takes
        slave.write_outputs(slave._model, slave._state, given, fresh, direct)
        assert np.isfinite(direct).all()
        np.testing.assert_array_equal(direct, by_table)  # bit for bit, every output


# An input that makes each component's step fail (after a good step): a shaft axis that is no
# unit vector, a fairlead far beyond the line's reach, a load that overflows the platform's state
BAD_STEP = {"Rotor": {"shaft_axis.x": 3.0}, "Cable": {"fairlead.x": 500.0},
            "Platform": {"cable_force.x": 1e306, "rotor_force.x": 1e306}}


@pytest.mark.parametrize("model", list(SCRIPTS))
def test_a_failed_step_leaves_state_and_outputs_as_they_were(model, tmp_path):
    """Each hot path (Platform: advance_with_outputs; Cable: write_step_outputs; Rotor: its
    compiled step) refuses the step and keeps the state and every output of the last good step."""
    slave, vr = started(model, tmp_path)
    assert slave.do_step(0.0, 0.05)
    outs = [vr[n] for n in outputs_of(model)]
    before, state = slave.get_real(outs), slave._state
    names = list(BAD_STEP[model])
    slave.set_real([vr[n] for n in names], [BAD_STEP[model][n] for n in names])
    assert not slave.do_step(0.05, 0.05)
    assert slave._state is state
    step_outputs = [vr[n] for n in outputs_of(model) if n in slave._step_names]
    assert slave.get_real(step_outputs) == [before[outs.index(r)] for r in step_outputs]
    if slave.outputs_from_state:                    # every output is the state's
        assert slave.get_real(outs) == before


def test_outputs_from_state_are_written_by_the_step_and_not_recomputed_for_new_inputs(tmp_path, monkeypatch):
    """Platform (no direct feedthrough): a step writes every output, equal to outputs() of the new
    state; setting inputs afterwards recomputes nothing and changes no output."""
    slave, vr = started("Platform", tmp_path)
    assert slave.outputs_from_state and slave.advance_with_outputs is not None
    names = inputs_of("Platform")
    slave.set_real([vr[n] for n in names], np.linspace(-50.0, 80.0, len(names)).tolist())
    assert slave.do_step(0.0, 0.05)
    outs = outputs_of("Platform")
    by_step = slave.get_real([vr[n] for n in outs])
    by_table = np.full_like(slave._out, np.nan)
    slave._write_outputs(slave.outputs(slave._model, slave._state, slave._vector_inputs(), False), by_table)
    assert by_step == [float(by_table[slave._out_pos[n]]) for n in outs]
    calls = []
    monkeypatch.setattr(slave, "write_outputs", lambda *a: calls.append(a))
    slave.set_real([vr[n] for n in names], np.linspace(5.0, 9.0, len(names)).tolist())
    assert slave.get_real([vr[n] for n in outs]) == by_step and calls == []
    # ... and the same step by advance() then write_outputs() (the path without the combined hook)
    other, _ = started("Platform", tmp_path)
    other.set_real([vr[n] for n in names], np.linspace(-50.0, 80.0, len(names)).tolist())
    monkeypatch.setattr(other, "advance_with_outputs", None)
    assert other.do_step(0.0, 0.05)
    assert other.get_real([vr[n] for n in outs]) == by_step        # bit for bit
