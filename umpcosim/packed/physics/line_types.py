"""Mooring line types: the paper's line, or a material of MoorPy's line property database by
its nominal diameter (docs/physics.md sections 7.6, 12.3 and 12.4).

    resolve(params) -> params with the line's properties filled in

A cable parameter set (interface.CABLE names) names its line with `line_type`:

* ``"paper"`` (the default): Table 1's line as declared: mass_per_length 1.2 kg/m, diameter
  8 mm, youngs_modulus 390 MPa (EA = 19.6 kN), and a breaking load of EA / 5 = 3.92 kN, the
  strength a line of that stiffness has if it stretches as MoorPy's nylon does (EA = 5 MBL,
  breaking at 20 % strain; the paper's 390 MPa is read as the modulus, so it cannot also be the
  strength). Its `material` is therefore "nylon". `nominal_diameter` is not read: a value other
  than its default is refused.
* a catalogue material, by MoorPy's name: ``chain`` (R4 studless), ``chain_studlink`` (R4),
  ``wire`` (wire rope), ``polyester``, ``nylon``, ``hmpe``. With d the nominal diameter (m;
  of a chain its bar diameter):

      mass_per_length = mass_d2 d^2                                    (kg/m, in air)
      diameter        = dvol_dnom d          (volume-equivalent: buoyancy, drag, added mass)
      MBL             = MBL_0 + MBL_d d + MBL_d2 d^2 + MBL_d3 d^3      (N)  -> breaking_load
      EA              = EA_0 + EA_d d + EA_d2 d^2 + EA_d3 d^3 + EA_MBL MBL   (N, quasi-static)
      youngs_modulus  = EA / (pi diameter^2 / 4)                       (the kernel's EA is E A)
      cd_normal, cd_tangential, ca_normal, ca_tangential = Cd, Cd_ax, Ca, Ca_ax where the
      database gives them (on the volume-equivalent diameter, as MoorDyn applies them)

  as MoorPy's getLineProps computes them. A coefficient the database does not give for a
  material (Cd_ax of wire and the fibre ropes, Ca and Ca_ax of wire) is not taken: the
  parameter keeps its value (MoorPy itself fills zeros there). The wet weight follows from the
  mass and the volume-equivalent diameter, (mass_per_length - rho pi diameter^2 / 4) g. The
  fibre ropes' dynamic stiffness (EAd_MBL, EAD_LM) is not modelled: the line is linear elastic
  at the quasi-static EA.

  Every parameter a catalogue type sets must then stay at its declared default: one given
  another value contradicts the line type and is refused (ValueError, one line naming both),
  so that no line runs with a value the user did not see win. The nominal diameter must lie
  within NOMINAL_DIAMETER (the declared range of nominal_diameter).

resolve adds three keys: `material` (the database's name; "nylon" for the paper's line, the
material of its strength), `axial_stiffness` (EA, N) and `wet_weight` (N/m); a dict that has
`material` is resolved already and comes back as it is. The module uses nothing beyond the
standard library (it is packed into Cable.fmu; MoorPy is needed by the tests only).
"""
from __future__ import annotations

import math

from ..interface import CABLE, parameters

DEFAULT_LINE_TYPE = "paper"

# MoorPy's line property coefficients, copied from MoorPy 1.3.0, moorpy/library/
# MoorProps_default.yaml (https://github.com/NREL/MoorPy; BSD 3-Clause License, Copyright (c)
# 2021, Alliance for Sustainable Energy, LLC), unchanged; the names are MoorPy's. Coefficients
# not listed are zero (MoorPy's loadLineProps does the same), except that a missing Cd, Cd_ax,
# Ca or Ca_ax is not taken (see the docstring). `density` (kg/m3, fibre ropes) stands for
# dvol_dnom = sqrt(mass_d2 / density * 4 / pi), as loadLineProps computes it.
# Sources the file states: chain R4 grade (MBL equal for studless and studlink; EA from
# DNV-OS-E301 2013), Cd and Cd_ax from DNV-OS-E301 adjusted for the volumetric diameter, Ca and
# Ca_ax from Bureau Veritas NR 493 (2021-07). tests/test_line_types.py compares every material
# with MoorPy's getLineProps.
CATALOGUE: dict[str, dict[str, float]] = {
    "chain": {"mass_d2": 20.0e3, "EA_d3": -3.93e7, "EA_d2": 85.6e9, "MBL_d3": -2.19e9, "MBL_d2": 1.21e9,
              "MBL_d": 9.11e2, "dvol_dnom": 1.80, "Cd": 1.333, "Cd_ax": 0.639, "Ca": 1.0, "Ca_ax": 0.5},
    "chain_studlink": {"mass_d2": 21.9e3, "EA_d2": 88.0e9, "MBL_d3": -2.19e9, "MBL_d2": 1.21e9, "MBL_d": 9.11e2,
                       "dvol_dnom": 1.89, "Cd": 1.376, "Cd_ax": 0.741, "Ca": 1.0, "Ca_ax": 0.5},
    "wire": {"mass_d2": 5293.0, "dvol_dnom": 1.18, "MBL_d2": 1022e6, "EA_d2": 97.1e9, "Cd": 1.021},
    "polyester": {"mass_d2": 679.0, "MBL_d2": 308e6, "EA_MBL": 14.0, "density": 1380.0, "Cd": 2.021, "Ca": 1.1,
                  "Ca_ax": 0.15},
    "nylon": {"mass_d2": 585.0, "MBL_d3": 230e6, "MBL_d2": 207e6, "EA_MBL": 5.0, "density": 1140.0, "Cd": 1.979,
              "Ca": 1.1, "Ca_ax": 0.15},
    "hmpe": {"mass_d2": 496.0, "MBL_d3": 651e6, "MBL_d2": 580e6, "EA_MBL": 56.0, "density": 975.0, "Cd": 1.988,
             "Ca": 1.1, "Ca_ax": 0.15},
}
MATERIALS = tuple(CATALOGUE)
LINE_TYPES = (DEFAULT_LINE_TYPE, *MATERIALS)
PAPER_MATERIAL = "nylon"      # the material whose EA/MBL gives the paper's line its breaking load

# The parameters each database coefficient sets
COEFFICIENTS = {"Cd": "cd_normal", "Cd_ax": "cd_tangential", "Ca": "ca_normal", "Ca_ax": "ca_tangential"}
PROPERTIES = ("mass_per_length", "diameter", "youngs_modulus", "breaking_load")

_DECLARED = {v.name: v for v in CABLE}
_DEFAULTS = parameters(CABLE)
# MoorPy states no valid diameters (d_min, d_max unset): the declared range of nominal_diameter,
# 4 mm (half the paper's line; the fits are extrapolated below the offshore sizes they were made
# for) to 360 mm (beyond about 368 mm the chain's cubic MBL falls, as the database notes)
NOMINAL_DIAMETER = (_DECLARED["nominal_diameter"].minimum, _DECLARED["nominal_diameter"].maximum)


def _c(mat: dict, key: str) -> float:
    return mat.get(key, 0.0)


def volume_ratio(material: str) -> float:
    """Volume-equivalent diameter per nominal diameter (dvol_dnom) of a database material."""
    mat = CATALOGUE[material]
    if "density" in mat:
        return math.sqrt(mat["mass_d2"] / mat["density"] * 4.0 / math.pi)
    return mat.get("dvol_dnom", 1.0)


def line_properties(material: str, nominal_diameter: float) -> dict[str, float]:
    """A database material at a nominal diameter (m): mass_per_length (kg/m), diameter (the
    volume-equivalent one, m), axial_stiffness (EA, N), breaking_load (MBL, N), and the drag and
    added-mass coefficients the database gives (cd_normal, cd_tangential, ca_normal,
    ca_tangential). No range check (resolve makes it)."""
    mat, d = CATALOGUE[material], float(nominal_diameter)
    mbl = _c(mat, "MBL_0") + _c(mat, "MBL_d") * d + _c(mat, "MBL_d2") * d**2 + _c(mat, "MBL_d3") * d**3
    ea = (_c(mat, "EA_0") + _c(mat, "EA_d") * d + _c(mat, "EA_d2") * d**2 + _c(mat, "EA_d3") * d**3
          + _c(mat, "EA_MBL") * mbl)
    out = {"mass_per_length": mat["mass_d2"] * d**2, "diameter": volume_ratio(material) * d,
           "axial_stiffness": ea, "breaking_load": mbl}
    out.update({name: mat[key] for key, name in COEFFICIENTS.items() if key in mat})
    return out


def set_by(line_type: str) -> tuple[str, ...]:
    """The parameters a line type sets: none for the paper's line; for a database material the
    four properties and the coefficients it gives."""
    if line_type not in CATALOGUE:
        return ()
    return (*PROPERTIES, *(name for key, name in COEFFICIENTS.items() if key in CATALOGUE[line_type]))


def paper_breaking_load(axial_stiffness: float) -> float:
    """The paper's line's breaking load (N) for its EA (N): EA / EA_MBL of PAPER_MATERIAL."""
    return axial_stiffness / CATALOGUE[PAPER_MATERIAL]["EA_MBL"]


def _fmt(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else repr(value)


def _unit(name: str) -> str:
    unit = _DECLARED[name].unit
    return "" if unit in ("", "1") else f" {unit}"


def resolve(params: dict) -> dict:
    """The cable parameters `params` (interface.CABLE names; missing ones take their declared
    defaults) with the line's properties filled from its `line_type` (module docstring), plus
    `material`, `axial_stiffness` (N) and `wet_weight` (N/m). ValueError, in one line naming the
    parameters and the allowed values, for an unknown line type, a nominal diameter outside
    NOMINAL_DIAMETER, a nominal diameter given with the paper's line, or a parameter the line
    type sets given another value."""
    if "material" in params:         # resolved already (CableModel.from_parameters of resolve's dict)
        return dict(params)
    p = dict(_DEFAULTS, **params)
    line_type = p["line_type"]
    if line_type not in LINE_TYPES:
        raise ValueError(f"line_type = {line_type!r} is not a known line type: known are "
                         f"{', '.join(LINE_TYPES)} ({DEFAULT_LINE_TYPE!r} is the default, Table 1's line; the "
                         f"others are MoorPy's line property database)")
    d = float(p["nominal_diameter"])
    if line_type == DEFAULT_LINE_TYPE:
        if d != _DEFAULTS["nominal_diameter"]:
            raise ValueError(f"nominal_diameter = {_fmt(d)} m is read only with a catalogue line_type "
                             f"({', '.join(MATERIALS)}); with line_type = {DEFAULT_LINE_TYPE!r} the line's diameter "
                             f"is `diameter`: set a line_type or leave nominal_diameter at "
                             f"{_fmt(_DEFAULTS['nominal_diameter'])} m")
        p["material"] = PAPER_MATERIAL
        p["axial_stiffness"] = p["youngs_modulus"] * math.pi * p["diameter"] ** 2 / 4.0
    else:
        lo, hi = NOMINAL_DIAMETER
        if not (math.isfinite(d) and lo <= d <= hi):
            raise ValueError(f"nominal_diameter = {_fmt(d)} m is outside the catalogue's range [{lo:g}, {hi:g}] m "
                             f"(line_type = {line_type!r})")
        props = line_properties(line_type, d)
        props["youngs_modulus"] = props.pop("axial_stiffness") / (math.pi * props["diameter"] ** 2 / 4.0)
        for name, value in props.items():
            if p[name] != _DEFAULTS[name]:
                raise ValueError(f"{name} = {_fmt(p[name])}{_unit(name)} contradicts line_type = {line_type!r}, "
                                 f"which sets it ({_fmt(value)}{_unit(name)} at nominal_diameter = {_fmt(d)} m): "
                                 f"leave {name} at its default {_fmt(_DEFAULTS[name])}{_unit(name)} or use "
                                 f"line_type = {DEFAULT_LINE_TYPE!r}")
        p.update(props)
        p["material"] = line_type
        p["axial_stiffness"] = p["youngs_modulus"] * math.pi * p["diameter"] ** 2 / 4.0
    p["wet_weight"] = (p["mass_per_length"] - p["water_density"] * math.pi * p["diameter"] ** 2 / 4.0) * p["gravity"]
    return p
