"""The model descriptions: validator-clean, a unit on every Real (but the one declared without),
angles and angular rates shown in degrees, complete model structure."""
import zipfile
import xml.etree.ElementTree as ET

import pytest
from fmpy.validation import validate_fmu

from umpcosim.build import SCRIPTS
from umpcosim.physics import interface

pytestmark = pytest.mark.fmu
MODELS = list(SCRIPTS)
# the one Real declared without a unit: N.s or a fraction of critical damping by its sign
UNITLESS = {"Cable": ("internal_damping",)}
DEG = 57.29577951308232     # 180/pi as a double


@pytest.mark.parametrize("model", MODELS)
def test_validate_fmu_finds_no_problem(built, model):
    assert validate_fmu(str(built[model])) == []


@pytest.mark.parametrize("model", MODELS)
def test_units_descriptions_and_structure(built, model):
    with zipfile.ZipFile(built[model]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        names = z.namelist()
    assert "documentation/index.html" in names
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    variables = list(root.find("ModelVariables"))
    decl = interface.by_name(interface.COMPONENTS[model])
    assert [v.get("name") for v in variables] == [v.name for v in interface.COMPONENTS[model]]
    for sv in variables:
        assert sv.get("description")
        real = sv.find("Real")
        if real is not None and sv.get("name") not in UNITLESS.get(model, ()):
            assert real.get("unit") == decl[sv.get("name")].unit
            assert real.get("unit") in units
        elif real is not None:
            assert real.get("unit") is None and real.get("displayUnit") is None
    outputs = [i + 1 for i, v in enumerate(variables) if v.get("causality") == "output"]
    structure = root.find("ModelStructure")
    assert [int(u.get("index")) for u in structure.find("Outputs")] == outputs
    assert [int(u.get("index")) for u in structure.find("InitialUnknowns")] == outputs
    # dependencies as declared (interface.DEPENDENCIES; tests/test_model_structure.py measures them)
    index = {v.get("name"): i + 1 for i, v in enumerate(variables)}
    feedthrough = interface.DEPENDENCIES[model]
    for u in structure.find("Outputs"):
        name = variables[int(u.get("index")) - 1].get("name")
        assert u.get("dependencies") == " ".join(str(i) for i in sorted(index[d] for d in feedthrough.get(name, ())))
    assert any(u.get("dependencies") for u in structure.find("Outputs")) == (model != "Platform")
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true" and cs.get("canSerializeFMUstate") == "true"
    assert root.find("DefaultExperiment").get("stepSize") == "0.05"


def test_the_unitless_reals_are_only_those_meant():
    """A Real without a unit is a declaration that says so, not a forgotten unit."""
    found = {m: tuple(v.name for v in interface.COMPONENTS[m] if v.type == "Real" and not v.unit) for m in MODELS}
    assert {m: names for m, names in found.items() if names} == UNITLESS


@pytest.mark.parametrize("model", MODELS)
def test_angles_and_angular_rates_are_shown_in_degrees(built, model):
    """Every rad Real has displayUnit deg, every rad/s Real deg/s, and their Units define them
    with the factor 180/pi; no other Real has a display unit."""
    with zipfile.ZipFile(built[model]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    displays = {u.get("name"): [(d.get("name"), float(d.get("factor")), d.get("offset"))
                                for d in u.findall("DisplayUnit")]
                for u in root.find("UnitDefinitions")}
    expected = {"rad": "deg", "rad/s": "deg/s"}
    for unit, shown in displays.items():
        assert shown == ([(expected[unit], DEG, None)] if unit in expected else []), unit
    angles = 0
    for sv in root.find("ModelVariables"):
        real = sv.find("Real")
        if real is None:
            continue
        assert real.get("displayUnit") == expected.get(real.get("unit")), sv.get("name")
        angles += real.get("unit") in expected
    assert angles == {"Platform": 12, "Cable": 0, "Rotor": 5, "Turbine": 5}[model]
    if model == "Platform":
        for name in ("roll", "yaw", "pitch", "initial.roll", "angular_velocity.y", "angular_velocity_inertial.z"):
            real = root.find(f"ModelVariables/ScalarVariable[@name='{name}']/Real")
            assert real.get("displayUnit") == ("deg/s" if "velocity" in name else "deg"), name


@pytest.mark.parametrize("model", MODELS)
def test_input_start_values_are_the_fmus_own(built, model):
    """Every input's start value in the model description is the value the FMU holds for it before
    anyone sets it (to the last bit: a host that reads the start values gets the FMU's), and the
    declared one (umpcosim/physics/input_starts.py)."""
    from fmpy import read_model_description
    from umpcosim.fmu import FmuInstance
    inputs = [v for v in read_model_description(str(built[model])).modelVariables if v.causality == "input"]
    assert inputs
    with FmuInstance(built[model], model.lower()) as f:
        held = [f.get(v.name) for v in inputs]
    decl = interface.by_name(interface.COMPONENTS[model])
    assert [float(v.start) for v in inputs] == held == [decl[v.name].start for v in inputs]
