"""Every declared bound of every parameter, and the value just outside it, on the slave classes
directly (no FMI: the classes of fmu_src/ instantiated in this process, as pythonfmu would).

At a bound that the declaration allows, the FMU must initialise and take a step, or refuse
with a message that is not the adapter's "internal error" (a physics check may still refuse a
value that its range allows: a net buoyancy at its maximum can leave no mass); just outside
it, initialisation must refuse with a message naming the variable and "outside the allowed
range". A declared range wider than what the kernel can take shows up here as an internal
error at the first step (a mutation of the Rotor's reference_speed range to include 0 did).
"""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

from umpcosim.build import SCRIPTS
from umpcosim.physics import interface

FMU_SRC = Path(__file__).resolve().parent.parent / "fmu_src"
_CLASSES: dict = {}


def slave_class(model: str):
    if model not in _CLASSES:
        spec = importlib.util.spec_from_file_location(f"_bounds_{model}", FMU_SRC / SCRIPTS[model])
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        _CLASSES[model] = getattr(module, model)
    return _CLASSES[model]


def _cases():
    for model, variables in interface.COMPONENTS.items():
        for v in variables:
            if v.causality != "parameter" or v.type not in ("Real", "Integer"):
                continue
            for bound, outward in ((v.minimum, -1), (v.maximum, +1)):
                if not math.isfinite(bound):
                    continue
                inside = not (v.positive and outward < 0)
                if v.type == "Integer":
                    outside = int(bound) + outward
                else:
                    outside = math.nextafter(bound, outward * math.inf)
                yield pytest.param(model, v, bound, inside, id=f"{model}.{v.name}={bound:g}")
                yield pytest.param(model, v, outside, False, id=f"{model}.{v.name}={outside!r}")


def _run(model: str, var: interface.Var, value, tmp_path):
    slave = slave_class(model)(instance_name=model.lower(), resources=str(tmp_path))
    vr = next(vr for vr, x in slave.vars.items() if x.name == var.name)
    if var.type == "Integer":
        slave.set_integer([vr], [int(value)])
    else:
        slave.set_real([vr], [float(value)])
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    stepped = slave.do_step(0.0, 0.05)
    return stepped, [(m.status.name, m.msg) for m in slave.log_queue]


@pytest.mark.parametrize("model, var, value, inside", list(_cases()))
def test_each_bound_and_just_beyond_it(model, var, value, inside, tmp_path):
    stepped, messages = _run(model, var, value, tmp_path)
    text = "\n".join(m for _s, m in messages)
    assert "internal error" not in text, text
    errors = [m for s, m in messages if s in ("error", "fatal")]
    if inside:
        # refused at initialisation for a physical reason, or initialised and able to step: a value
        # the range allows that initialises but can never step is a range wider than the kernel
        # (or a step refused because it put the hull below the seabed: at added_mass.l11 = 1e9 kg
        # the platform alone, without its line, moves 1600 m down in its first step, the current's
        # Munk moment on that added mass being unstable at 0.05 s; before the seabed was known to
        # the platform, that step passed)
        seabed = any("below the seabed" in m for s, m in messages if s == "discard")
        assert stepped or errors or seabed, messages
        assert not any("outside the allowed range" in m for m in errors), messages
    else:
        assert not stepped
        assert any(f"parameter {var.name} = " in m and "outside the allowed range" in m for m in errors), messages
