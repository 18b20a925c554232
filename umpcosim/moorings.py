"""The mooring layouts: which lines hold the platform, where each is attached and anchored.

Each line is an instance of the same Cable.fmu, connected to one of the Platform's attachment
groups (interface.ATTACHMENTS): group 1's connectors are `fairlead`, `cable_force`, ..., group k's
`fairlead<k>`, `cable_force<k>`, ... (interface.attachment_name). A line's instance is `cable` on
group 1 and `cable<k>` on group k, so that the single line keeps its names.

* `single`: today's line, on the hull's axis at the CB, anchored straight below (Table 1's
  system; nothing holds the heading).
* `bridle`: two lines from the hull's fore and aft sides (body x = -0.25 and +0.25 m, the hull's
  radius, at the CB's height) to two anchors 10 m further out upstream and downstream. Lines
  apart at both ends turn the platform back when it yaws (docs/mooring.md gives the stiffness and
  why two anchors, not one).
* `spread`: four lines, fore, aft and on both sides, to four anchors 10 m out, of 8 mm nylon
  (SPREAD_LINE: four of the paper's heavy line would outweigh the platform's net buoyancy).

Every line starts straight and unstretched from its fairlead at the platform's initial pose to its
anchor (the paper's start): its length is that distance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .packed import interface

DEFAULT_LAYOUT = "single"
HULL_RADIUS = 0.25        # m, the default hull's (diameter 0.5 m): the attachments sit on its side
SPREAD_SPAN = 10.0        # m, from a line's attachment to its anchor, horizontally


@dataclass(frozen=True)
class Line:
    """One line of a layout: its Cable instance, the Platform attachment group it is connected to
    (1-based), the attachment point in the body frame and the anchor (inertial), m."""

    instance: str
    group: int
    attachment: tuple[float, float, float]
    anchor: tuple[float, float, float]
    cable: tuple = ()         # the line's other parameters over the Cable's defaults, (name, value) pairs


def _default(model: str, name: str) -> float:
    return float(interface.parameters(interface.COMPONENTS[model])[name])


def _line(group: int, direction: tuple[float, float], cable: tuple = ()) -> Line:
    """A line on group `group` leaving the hull's side along the horizontal direction (x, z) to an
    anchor SPREAD_SPAN further out on the seabed."""
    dx, dz = direction
    depth = _default("Cable", "seabed_depth")
    at = (HULL_RADIUS * dx, 0.0, HULL_RADIUS * dz)
    anchor = (at[0] + SPREAD_SPAN * dx, -depth, at[2] + SPREAD_SPAN * dz)
    return Line(instance_name(group), group, at, anchor, cable)


# The spread's lines: 8 mm nylon of MoorPy's line property database. Four of the paper's line
# (1.2 kg/m, 11.3 N/m wet) 22.4 m long weigh 1009 N in water, more than the platform's net buoyancy
# (1000 N): the platform would sink 3.6 m and lay them on the seabed. Nylon is the material whose
# stretch at break the paper's line is given (docs/physics.md section 12.3); 8 mm weighs 0.037 N/m
# wet, EA 66.8 kN, MBL 13.4 kN.
SPREAD_LINE = (("line_type", "nylon"), ("nominal_diameter", 0.008))


def instance_name(group: int) -> str:
    """The Cable instance of the line on attachment group `group`."""
    return interface.attachment_name("cable", group)


LAYOUTS: dict[str, tuple[Line, ...]] = {
    "single": (Line("cable", 1, (0.0, 0.0, 0.0), (0.0, -_default("Cable", "seabed_depth"), 0.0)),),
    "bridle": (_line(1, (-1.0, 0.0)), _line(2, (1.0, 0.0))),
    "spread": tuple(_line(k, d, SPREAD_LINE) for k, d in enumerate(((-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)), 1)),
}


def initial_fairlead(line: Line) -> tuple[float, float, float]:
    """The line's fairlead at the platform's default initial pose (zero attitude), inertial."""
    cb = [_default("Platform", f"initial.{a}") for a in "xyz"]
    return tuple(c + a for c, a in zip(cb, line.attachment))


def line_length(line: Line) -> float:
    """The unstretched length: the straight distance from the initial fairlead to the anchor."""
    return math.dist(initial_fairlead(line), line.anchor)


def parameters(layout: str) -> dict[str, dict[str, object]]:
    """The parameters a layout sets over the defaults, {instance: {name: value}}: each line's anchor
    and length, the platform's attachment points and the top-node masses it carries (each line's
    own, as the master links them; the values a host without that link, libcosim say, reads)."""
    from .packed.physics.cable import CableModel
    out: dict[str, dict[str, object]] = {"platform": {}}
    if layout == DEFAULT_LAYOUT:
        return out
    cable_defaults = interface.parameters(interface.CABLE)
    for line in LAYOUTS[layout]:
        values = {**{f"anchor.{a}": v for a, v in zip("xyz", line.anchor)}, "length": line_length(line),
                  **dict(line.cable)}
        out[line.instance] = values
        mass = CableModel.from_parameters({**cable_defaults, **values}).top_node_mass
        loc = interface.attachment_name("fairlead_location", line.group)
        out["platform"].update({f"{loc}.{a}": v for a, v in zip("xyz", line.attachment)})
        out["platform"][interface.attachment_name("top_node_mass", line.group)] = float(mass)
    return out
