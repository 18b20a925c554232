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
from umpcosim.packed import interface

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


# -- the declaration's own check, message and helpers, by hand (mutmut's survivors; docs/testing.md) --
def test_a_declared_range_is_checked_with_its_open_or_closed_lower_bound_and_named_with_its_unit():
    d = interface.P("d", "m", "", 1.0, minimum=0.0, maximum=10.0, positive=True)
    k = interface.P("k", "1", "", 1.0, minimum=0.0, maximum=10.0)
    n = interface.P("n", "", "", 1.0, minimum=-2.5, maximum=1e6)
    free = interface.P("f", "N", "", 0.0)
    assert [d.range_text(), k.range_text(), n.range_text()] == ["(0, 10]", "[0, 10]", "[-2.5, 1e+06]"]
    assert [d.check(x) for x in (1e-300, 5, 10)] == [None] * 3
    assert d.check(0.0) == "parameter d = 0.0 is outside the allowed range (0, 10] m"
    assert d.check(10.5) == "parameter d = 10.5 is outside the allowed range (0, 10] m"
    assert [k.check(x) for x in (0, 10.0)] == [None, None]
    assert k.check(-1) == "parameter k = -1 is outside the allowed range [0, 10]"
    assert n.check(1000001) == "parameter n = 1000001 is outside the allowed range [-2.5, 1e+06]"
    assert [free.check(x) for x in (-1e308, 0.0, 1e308)] == [None] * 3
    for x in (math.inf, -math.inf, math.nan):
        assert free.check(x) == f"parameter f = {x!r} is outside the allowed range [-inf, inf] N"
    s = interface.Var("s", "parameter", "", "", "", type="String")
    b = interface.Var("b", "parameter", "", "", True, type="Boolean")
    assert s.check("not a number") is None and b.check("not a number") is None


def test_flat_names_default_parameters_and_a_parameter_declaration_by_hand():
    import numpy as np
    assert interface.flat_names("t", 1.0) == ["t"] and interface.flat_names("t", np.float64(1.0)) == ["t"]
    assert interface.flat_names("v", np.zeros(3)) == ["v.x", "v.y", "v.z"]
    assert interface.flat_names("s", np.zeros((2, 3))) == ["s[0].x", "s[0].y", "s[0].z", "s[1].x", "s[1].y", "s[1].z"]
    variables = [interface.P("a", "m", "", 2.0), interface.Var("o", "output", "m", ""),
                 interface.Var("c", "parameter", "", "", "x", type="String")]
    assert interface.parameters(variables) == {"a": 2.0, "c": "x"}
    assert interface.by_name(variables) == {"a": variables[0], "o": variables[1], "c": variables[2]}
    assert interface.P("a", "m", "an a", 2.0, maximum=3.0) == interface.Var("a", "parameter", "m", "an a", 2.0,
                                                                         maximum=3.0)


def test_a_vector_declaration_and_the_turbines_retold_descriptions_by_hand():
    """vec3 and _retold run while the declarations are built; called here, so that mutmut can test them."""
    assert interface.vec3("v", "output", "m/s", "a speed", start=(1.0, 2.0, 3.0), maximum=9.0) == [
        interface.Var("v.x", "output", "m/s", "a speed (x component)", 1.0, maximum=9.0),
        interface.Var("v.y", "output", "m/s", "a speed (y component)", 2.0, maximum=9.0),
        interface.Var("v.z", "output", "m/s", "a speed (z component)", 3.0, maximum=9.0)]
    assert [v.start for v in interface.vec3("w", "input", "N", "")] == [0.0, 0.0, 0.0]
    force = "Rotor force on the platform at the hub, inertial: the thrust along the shaft axis"
    told = [interface._retold(interface.Var(n, "output", "N", "old")) for n in ("force.y", "force", "force.w", "other.x")]
    assert [v.description for v in told] == [f"{force} (y component)", force, "old", "old"]
    assert [v.name for v in told] == ["force.y", "force", "force.w", "other.x"]
    assert all(v.unit == "N" and v.causality == "output" for v in told)
    assert interface._vec("hub") == ("hub.x", "hub.y", "hub.z")
