"""The model descriptions: validator-clean, a unit on every Real, complete model structure."""
import zipfile
import xml.etree.ElementTree as ET

import pytest
from fmpy.validation import validate_fmu

from umpcosim.build import SCRIPTS
from umpcosim.physics import interface

pytestmark = pytest.mark.fmu
MODELS = list(SCRIPTS)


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
        if real is not None:
            assert real.get("unit") == decl[sv.get("name")].unit
            assert real.get("unit") in units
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
