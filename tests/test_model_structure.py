"""ModelStructure dependencies are exact: each input moves, between steps, exactly the outputs
declared to depend on it (umpcosim/packed/interface.py, DEPENDENCIES), nothing else.

Each FMU steps a few times with generic, changing inputs (no component of a vector at zero, so no
structural zero hides a dependency); then, between two steps, every input in turn is nudged and
every output is read. Dependencies are structural, so they must hold for every parameter value:
each configuration may move only declared outputs, and the configurations together (the fewest
cable segments, the rotor's relative inflow, the turbine's current alone) move all of them.
"""
import numpy as np
import pytest
from fmpy import read_model_description

from umpcosim.fmu import FmuInstance
from umpcosim.packed import interface

pytestmark = pytest.mark.fmu

H = 0.05


def _inputs(model: str, k: int) -> dict:
    """Generic input values at step k."""
    s = 1.0 + 0.01 * k
    if model == "Platform":
        return {"cable_force.x": -120.0 * s, "cable_force.y": -990.0, "cable_force.z": 35.0 * s,
                "rotor_force.x": 181.0 * s, "rotor_force.y": 3.0, "rotor_force.z": -4.0,
                "rotor_moment.x": 148.0, "rotor_moment.y": 6.0 * s, "rotor_moment.z": -5.0,
                **{f"cable_force{g}.{a}": (40.0 + 7.0 * g) * (1.0 + i) * (-1.0) ** i * s
                   for g in range(2, interface.ATTACHMENTS + 1) for i, a in enumerate("xyz")}}
    if model == "Cable":
        return {"fairlead.x": 0.6 + 0.01 * k, "fairlead.y": -13.2, "fairlead.z": 0.15 * s,
                "fairlead_velocity.x": 0.05, "fairlead_velocity.y": 0.02 * s, "fairlead_velocity.z": -0.03,
                "fairlead_acceleration.x": 0.01, "fairlead_acceleration.y": -0.02, "fairlead_acceleration.z": 0.015}
    axis = np.array([0.95, 0.2 * s, -0.1])
    axis /= np.linalg.norm(axis)           # a unit vector, as the rotor requires
    return {"shaft_axis.x": axis[0], "shaft_axis.y": axis[1], "shaft_axis.z": axis[2],
            "hub_velocity.x": 0.03 * s, "hub_velocity.y": -0.02, "hub_velocity.z": 0.01,
            "angular_velocity.x": 0.01, "angular_velocity.y": -0.02 * s, "angular_velocity.z": 0.03}


CONFIGS = {
    "Platform": [{}, {"fairlead_location3.x": 0.3, "top_node_mass2": 0.5}],
    "Cable": [{}, {"segments": 2}],
    "Rotor": [{}, {"relative_inflow": True}],
    "Turbine": [{"initial_rotor_speed": 3.0}, {"relative_inflow": False}],
}


def moved_outputs(path, model: str, params: dict) -> dict[str, set[str]]:
    """input -> the outputs that change when it alone is nudged between steps."""
    moved: dict[str, set[str]] = {}
    with FmuInstance(path, model.lower()) as f:
        f.initialise(params, inputs=_inputs(model, 0))
        inputs = [v.name for v in interface.COMPONENTS[model] if v.causality == "input"]
        for k in range(1, 13):
            f.fmu.doStep((k - 1) * H, H)
            assert f.problem() is None, f.problem()
            if k % 6:
                continue
            values = _inputs(model, k)
            for name, value in values.items():
                f.set(name, value)
            base = np.array([f.get(o) for o in f.outputs])
            assert np.all(np.isfinite(base))
            for name in inputs:
                delta = 1e-3 * max(abs(values[name]), 1.0)
                f.set(name, values[name] + delta)
                nudged = np.array([f.get(o) for o in f.outputs])
                moved.setdefault(name, set()).update(o for o, a, b in zip(f.outputs, nudged, base) if a != b)
                f.set(name, values[name])
                again = np.array([f.get(o) for o in f.outputs])
                # the outputs are functions of the inputs: putting the input back restores them
                np.testing.assert_array_equal(again, base)
    return moved


def declared(path) -> dict[str, set[str]]:
    """input -> the outputs whose ModelStructure dependencies name it (from the built FMU)."""
    md = read_model_description(str(path))
    out: dict[str, set[str]] = {v.name: set() for v in md.modelVariables if v.causality == "input"}
    for unknown in md.outputs:
        for dep in unknown.dependencies:
            assert dep.causality == "input", f"{unknown.variable.name} depends on {dep.name}, not an input"
            out[dep.name].add(unknown.variable.name)
    return out


@pytest.mark.parametrize("model", list(CONFIGS))
def test_dependencies_are_exactly_what_moves(built, model):
    expected = declared(built[model])
    union: dict[str, set[str]] = {name: set() for name in expected}
    for params in CONFIGS[model]:
        moved = moved_outputs(built[model], model, params)
        assert set(moved) == set(expected)
        for name, outs in moved.items():
            undeclared = outs - expected[name]
            assert not undeclared, f"{model} {params}: {name} moves {sorted(undeclared)}, not declared"
            union[name] |= outs
    missing = {name: sorted(expected[name] - union[name]) for name in expected if expected[name] - union[name]}
    assert not missing, f"{model}: declared but never moved: {missing}"


def test_declarations_as_measured_on_main():
    """The measurement: Cable fairlead_force.*, top_tension, shape[0].* and Rotor moment.*
    react at the defaults; the platform has no feedthrough; step means never react."""
    cable, rotor = interface.DEPENDENCIES["Cable"], interface.DEPENDENCIES["Rotor"]
    assert interface.DEPENDENCIES["Platform"] == {}
    assert {"fairlead_force.x", "fairlead_force.y", "fairlead_force.z", "top_tension",
            "shape[0].x", "shape[0].y", "shape[0].z"} <= set(cable)
    assert not any(name.startswith(("fairlead_force_mean", "fairlead_force_next", "anchor_force"))
                   for name in cable)
    assert {"moment.x", "moment.y", "moment.z"} <= set(rotor)
    assert not any(name.endswith(("_mean", "_next")) or "_mean." in name or "_next." in name for name in rotor)
