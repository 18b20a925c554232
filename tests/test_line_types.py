"""Line types (umpcosim/packed/physics/line_types.py): every material of MoorPy's line property database
against MoorPy's own getLineProps at several diameters, the paper's line as declared, each
refusal in one line, and the kernels that build a line (CableModel, the single-process
reference) seeing the catalogue's line."""
import math

import pytest

from umpcosim.packed import interface
from umpcosim.packed.physics import line_types
from umpcosim.packed.physics.cable import CableModel

helpers = pytest.importorskip("moorpy.helpers")

RHO, G = 1025.0, 9.81           # MoorPy's getLineProps defaults, and the declared ones
DIAMETERS = (0.004, 0.008, 0.024, 0.076, 0.15, 0.36)   # m, the range's ends among them
REL = 1e-12                     # the same formulas in double precision: rounding only


@pytest.fixture(scope="module")
def moorpy_props():
    return helpers.loadLineProps("default")


def test_the_catalogue_is_moorpys_database(moorpy_props):
    """Our copy names every material MoorPy's default database has, with the same coefficients
    (loadLineProps fills the missing ones with zeros, dvol_dnom from the density)."""
    assert set(line_types.MATERIALS) == set(moorpy_props)
    for material, mat in line_types.CATALOGUE.items():
        theirs = moorpy_props[material]
        for key, value in mat.items():
            if key == "density":
                continue
            assert theirs[key] == value, (material, key, value, theirs[key])
        assert math.isclose(line_types.volume_ratio(material), theirs["dvol_dnom"], rel_tol=REL), material
        for key in ("mass_d2", "EA_0", "EA_d", "EA_d2", "EA_d3", "EA_MBL", "MBL_0", "MBL_d", "MBL_d2", "MBL_d3"):
            assert theirs[key] == mat.get(key, 0.0), (material, key)


@pytest.mark.parametrize("material", line_types.MATERIALS)
@pytest.mark.parametrize("d", DIAMETERS)
def test_each_material_against_moorpys_getlineprops(material, d, moorpy_props):
    theirs = helpers.getLineProps(d * 1000.0, material, lineProps=moorpy_props, rho=RHO, g=G)
    ours = line_types.resolve({"line_type": material, "nominal_diameter": d})
    area = math.pi * ours["diameter"] ** 2 / 4.0
    pairs = {"mass_per_length": theirs["m"], "diameter": theirs["d_vol"], "axial_stiffness": theirs["EA"],
             "breaking_load": theirs["MBL"], "wet_weight": theirs["w"]}
    for name, expected in pairs.items():
        assert math.isclose(ours[name], expected, rel_tol=REL, abs_tol=1e-12), (material, d, name, expected, ours[name])
    assert math.isclose(ours["youngs_modulus"] * area, theirs["EA"], rel_tol=REL)
    # the coefficients the database gives, as MoorPy applies them; the others keep the declared value
    given = line_types.CATALOGUE[material]
    defaults = interface.parameters(interface.CABLE)
    for key, name, moorpy_key in (("Cd", "cd_normal", "Cd"), ("Cd_ax", "cd_tangential", "CdAx"),
                                  ("Ca", "ca_normal", "Ca"), ("Ca_ax", "ca_tangential", "CaAx")):
        assert ours[name] == (theirs[moorpy_key] if key in given else defaults[name]), (material, name)
    assert ours["material"] == material and ours["line_type"] == material


def test_the_paper_line_is_the_declared_one_with_nylons_strength():
    """The default: Table 1's mass, diameter and EA untouched; its breaking load EA / 5, MoorPy's
    nylon EA/MBL (the nylon of 8 mm in the database has EA = 5 MBL too)."""
    declared = interface.parameters(interface.CABLE)
    line = line_types.resolve({})
    assert line["line_type"] == "paper" and line["material"] == "nylon"
    for name in ("mass_per_length", "diameter", "youngs_modulus", "breaking_load", "cd_normal", "ca_normal"):
        assert line[name] == declared[name], name
    ea = 3.9e8 * math.pi * 0.008 ** 2 / 4.0
    assert math.isclose(line["axial_stiffness"], ea, rel_tol=REL)
    nylon = helpers.getLineProps(8.0, "nylon", source="default")
    assert math.isclose(declared["breaking_load"], ea * nylon["MBL"] / nylon["EA"], abs_tol=0.05)   # 3920.7 N
    assert declared["breaking_load"] == round(line_types.paper_breaking_load(ea), 1)         # declared to 0.1 N
    assert math.isclose(line["wet_weight"], (1.2 - RHO * math.pi * 0.008 ** 2 / 4.0) * G, rel_tol=REL)
    # a breaking load of its own is the user's, with the paper's line
    assert line_types.resolve({"breaking_load": 500.0})["breaking_load"] == 500.0


def one_line_error(params) -> str:
    with pytest.raises(ValueError) as e:
        line_types.resolve(params)
    text = str(e.value)
    assert "\n" not in text
    return text


def test_an_unknown_line_type_is_refused_with_the_known_ones():
    text = one_line_error({"line_type": "polyster"})
    assert text.startswith("line_type = 'polyster' is not a known line type: known are paper, chain, ")
    for name in line_types.LINE_TYPES:
        assert name in text


@pytest.mark.parametrize("d", [0.0039, 0.37, math.nan])
def test_a_nominal_diameter_out_of_the_range_is_refused_with_the_range(d):
    text = one_line_error({"line_type": "chain", "nominal_diameter": d})
    assert text.startswith(f"nominal_diameter = {d:.6g} m is outside the catalogue's range [0.004, 0.36] m")


def test_the_declared_range_is_the_catalogues():
    var = interface.by_name(interface.CABLE)["nominal_diameter"]
    assert (var.minimum, var.maximum) == line_types.NOMINAL_DIAMETER == (0.004, 0.36)
    assert "outside the allowed range [0.004, 0.36] m" in var.check(0.5)


def test_a_nominal_diameter_with_the_paper_line_is_refused():
    text = one_line_error({"nominal_diameter": 0.024})
    assert text.startswith("nominal_diameter = 0.024 m is read only with a catalogue line_type")


@pytest.mark.parametrize("name, value", [("mass_per_length", 2.0), ("diameter", 0.02), ("youngs_modulus", 1e9),
                                         ("breaking_load", 1e5), ("cd_normal", 1.0), ("ca_tangential", 0.3)])
def test_a_parameter_the_line_type_sets_is_refused_when_given_another_value(name, value):
    text = one_line_error({"line_type": "polyester", "nominal_diameter": 0.024, name: value})
    assert text.startswith(f"{name} = {value:.6g}") and "contradicts line_type = 'polyester'" in text


def test_a_coefficient_the_database_does_not_give_stays_the_users():
    """Polyester has no Cd_ax in the database: cd_tangential stays settable; wire has no Ca."""
    assert line_types.resolve({"line_type": "polyester", "cd_tangential": 0.02})["cd_tangential"] == 0.02
    wire = line_types.resolve({"line_type": "wire", "ca_normal": 0.8, "ca_tangential": 0.1})
    assert (wire["ca_normal"], wire["ca_tangential"]) == (0.8, 0.1)


def test_resolve_of_a_resolved_line_is_itself():
    line = line_types.resolve({"line_type": "hmpe", "nominal_diameter": 0.05})
    assert line_types.resolve(line) == line


def test_the_kernels_see_the_catalogue_line():
    """CableModel.from_parameters (the FMU, statics, equilibrium) and the single-process reference
    build their line through resolve: EA, mass, wet weight and diameter of MoorPy's 24 mm polyester."""
    from umpcosim.reference import CoupledSystem
    theirs = helpers.getLineProps(24.0, "polyester", source="default")
    cable = {"line_type": "polyester", "nominal_diameter": 0.024}
    for model in (CableModel.from_parameters(dict(interface.parameters(interface.CABLE), **cable)),
                  CoupledSystem({"cable": cable}).cables["cable"]):
        assert math.isclose(model.ea, theirs["EA"], rel_tol=REL)
        assert math.isclose(model.mu, theirs["m"], rel_tol=REL)
        assert math.isclose(model.diameter, theirs["d_vol"], rel_tol=REL)
        assert math.isclose(model.wet_weight, theirs["w"], rel_tol=REL)
        assert math.isclose(model.breaking_load, theirs["MBL"], rel_tol=REL)
        assert (model.cd_n, model.ca_n, model.ca_t) == (theirs["Cd"], theirs["Ca"], theirs["CaAx"])
    with pytest.raises(ValueError, match="contradicts line_type"):
        CoupledSystem({"cable": dict(cable, mass_per_length=3.0)})
