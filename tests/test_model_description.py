"""The model descriptions: validator-clean, a unit on every Real (but the one declared without),
angles and angular rates shown in degrees, complete model structure."""
import zipfile
import xml.etree.ElementTree as ET

import pytest

from umpcosim import ssp
from fmpy.validation import validate_fmu

from umpcosim.build import SCRIPTS
from umpcosim.packed import interface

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
    declared one (umpcosim/packed/input_starts.py)."""
    from fmpy import read_model_description
    from umpcosim.fmu import FmuInstance
    inputs = [v for v in read_model_description(str(built[model])).modelVariables if v.causality == "input"]
    assert inputs
    with FmuInstance(built[model], model.lower()) as f:
        held = [f.get(v.name) for v in inputs]
    decl = interface.by_name(interface.COMPONENTS[model])
    assert [float(v.start) for v in inputs] == held == [decl[v.name].start for v in inputs]


# -- every attribute, by its meaning ----------------------------------------
# The SI base-unit exponents each unit name means, written out by hand from the names (not
# from interface.UNITS, which build.py writes them from): N = kg m s-2, Pa = N/m2, W = J/s, ...
SI_EXPONENTS = {
    "1": {}, "rad": {"rad": 1}, "m": {"m": 1}, "m2": {"m": 2}, "m3": {"m": 3}, "s": {"s": 1},
    "Hz": {"s": -1},                                        # 1/s
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "rad/s": {"rad": 1, "s": -1},
    "kg": {"kg": 1}, "kg/m": {"kg": 1, "m": -1}, "kg/m3": {"kg": 1, "m": -3}, "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},                        # kg m/s2
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},     # N m per rad/s
    "Pa": {"kg": 1, "m": -1, "s": -2},                      # N/m2
    "W": {"kg": 1, "m": 2, "s": -3},                        # N m/s
    "J": {"kg": 1, "m": 2, "s": -2},                        # N m
}
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")   # FMI 2.0's BaseUnit exponents


def _base_unit_exponents(base) -> dict[str, int]:
    """The nonzero exponents of a BaseUnit element (absent = 0); a factor or offset other than
    the defaults would change the unit's meaning."""
    assert float(base.get("factor", "1")) == 1.0 and float(base.get("offset", "0")) == 0.0
    assert set(base.attrib) <= set(BASE_UNITS) | {"factor", "offset"}, base.attrib
    return {k: int(base.get(k)) for k in BASE_UNITS if base.get(k) not in (None, "0")}


def _parsed(text: str, type_: str):
    return {"Real": float, "Integer": int, "Boolean": {"true": True, "false": False}.__getitem__,
            "String": str}[type_](text)


@pytest.mark.parametrize("model", MODELS)
def test_every_variable_has_the_declared_causality_variability_initial_and_start(built, model):
    """FMI 2.0 by meaning: a parameter is fixed (no declaration makes one tunable: the FMUs take
    parameters before initialisation only) with initial exact and its declared default as start;
    an input is continuous (Real) with a start, the declared one, and no initial; an output is
    continuous with no start (initial calculated, the default, or absent); the type element is the
    declared type."""
    with zipfile.ZipFile(built[model]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    decl = interface.by_name(interface.COMPONENTS[model])
    seen = set()
    for sv in root.find("ModelVariables"):
        var = decl[sv.get("name")]
        seen.add(var.name)
        typed = sv[0]
        assert typed.tag == var.type, var.name
        assert sv.get("causality") == var.causality, var.name
        start = typed.get("start")
        if var.causality == "parameter":
            assert (sv.get("variability"), sv.get("initial")) == ("fixed", "exact"), var.name
            assert start is not None and _parsed(start, var.type) == var.start, var.name
            assert type(_parsed(start, var.type)) is type(var.start) or var.type == "Real", var.name
        elif var.causality == "input":
            assert sv.get("variability") == ("continuous" if var.type == "Real" else "discrete"), var.name
            assert sv.get("initial") is None, var.name
            assert start is not None and _parsed(start, var.type) == var.start, var.name
        else:
            assert var.causality == "output"
            assert sv.get("variability") == ("continuous" if var.type == "Real" else "discrete"), var.name
            assert sv.get("initial") in (None, "calculated") and start is None, var.name
        if var.type in ("Real", "Integer") and var.causality == "parameter":
            # the model description states no range of its own that could contradict the declaration
            for bound, declared in (("min", var.minimum), ("max", var.maximum)):
                if typed.get(bound) is not None:
                    assert float(typed.get(bound)) == declared, (var.name, bound)
    assert seen == set(decl)
    assert {v.get("causality") for v in root.find("ModelVariables")} == {"parameter", "input", "output"}


@pytest.mark.parametrize("model", MODELS)
def test_every_unit_means_what_its_name_says(built, model):
    """Every Real's unit is in UnitDefinitions, each defined once, and its BaseUnit exponents are
    the SI meaning of its name (SI_EXPONENTS, written by hand); no unit is defined unused."""
    with zipfile.ZipFile(built[model]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    definitions = list(root.find("UnitDefinitions"))
    names = [u.get("name") for u in definitions]
    assert len(names) == len(set(names))
    for u in definitions:
        assert u.get("name") in SI_EXPONENTS, f"{u.get('name')}: add its SI meaning to SI_EXPONENTS"
        assert _base_unit_exponents(u.find("BaseUnit")) == SI_EXPONENTS[u.get("name")], u.get("name")
    used = {sv.find("Real").get("unit") for sv in root.find("ModelVariables") if sv.find("Real") is not None} - {None}
    assert used == set(names)


@pytest.mark.parametrize("variant", ["ssp", *(f"variants/{name}" for name in ssp.VARIANTS)])
def test_ssd_connectors_match_the_fmus_they_stand_for(built, variant):
    """Each component's connectors in the shipped SSD (and its variant) are the variables of the
    FMU it names, one for one: kind = causality, the type element = the variable's type, the same
    unit; the SSD's Units mean what their names say."""
    from umpcosim.runner import SSP_DIR
    folder = SSP_DIR if variant == "ssp" else SSP_DIR / variant
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
    root = ET.parse(folder / "SystemStructure.ssd").getroot()
    components = root.findall(".//ssd:Component", ns)
    assert [c.get("name") for c in components] == list(ssp.instances(None if variant == "ssp" else variant.split("/")[1]))
    for comp in components:
        model = comp.get("source").removeprefix("resources/").removesuffix(".fmu")
        with zipfile.ZipFile(built[model]) as z:
            fmu = {sv.get("name"): sv for sv in ET.fromstring(z.read("modelDescription.xml")).find("ModelVariables")}
        connectors = comp.findall("ssd:Connectors/ssd:Connector", ns)
        assert [c.get("name") for c in connectors] == list(fmu), model
        for c in connectors:
            sv = fmu[c.get("name")]
            (typed,) = list(c)
            assert c.get("kind") == sv.get("causality"), (model, c.get("name"))
            assert typed.tag == f"{{{ns['ssc']}}}{sv[0].tag}", (model, c.get("name"))
            assert typed.get("unit") == sv[0].get("unit"), (model, c.get("name"))
    units = root.findall("ssd:Units/ssc:Unit", ns)
    assert len(units) >= 15
    for u in units:
        assert _base_unit_exponents(u.find("ssc:BaseUnit", ns)) == SI_EXPONENTS[u.get("name")], u.get("name")
