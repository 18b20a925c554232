"""What the generic master (umpcosim.master) is told about this package's system, the moored
platform of ssp/SystemStructure.ssd and its variants; nothing here is needed to run another SSD.

* the mooring lines: every Cable instance whose fairlead is connected to one of the platform's
  attachment groups (`mooring_lines`, read from the SSD's connections, so that no count and no
  instance name is assumed);
* `top_node_mass`: the platform carries each line's top node as a point mass at its attachment
  (eq. 14), so each line's output is copied into its group's parameter (`top_node_mass`,
  `top_node_mass2`, ...) before initialisation ends (unless the user sets it);
* `_next` -> `_mean`: the cables and the rotor publish their prediction of the mean force over
  the coming step (`*_next`, for importers that step every FMU from the same instant: Jacobi,
  libcosim) and their exact mean over the step just taken (`*_mean`); in Gauss-Seidel, where
  they step before the platform, the platform gets the latter;
* the columns a run keeps in memory by default (the pose and every line's top tension), which
  the summaries and the sweep tables are made of, and the outputs of the platform's unused
  attachment groups, which are not recorded;
* the design monitor (umpcosim.design), fed every recorded row, whose totals become the
  "design" blocks of summary.json.
"""
from __future__ import annotations

import re
from pathlib import Path

from .design import accumulator
from .wiring import Wiring
from .packed import interface

POSE = [f"platform.{k}" for k in ("x", "y", "z", "roll", "yaw", "pitch")]
SINGLE = (("cable", 1),)          # the default system's line: instance `cable` on group 1
_GROUP = re.compile(r"fairlead([0-9]*)\.x")
# the platform's outputs of one attachment group (group 1's names; interface.attachment_name)
GROUP_OUTPUTS = ("fairlead", "fairlead_velocity", "fairlead_acceleration")


def mooring_lines(system=None) -> tuple[tuple[str, int], ...]:
    """(Cable instance, the platform's attachment group it hangs from) of every line of an
    ssp.System, in the SSD's order (the Gauss-Seidel order); the default system's without one."""
    if system is None:
        return SINGLE
    lines = []
    for c in system.connections:
        (src, out), (dst, inp) = c.start, c.end
        comp = system.components.get(dst)
        match = _GROUP.fullmatch(out)
        if src == "platform" and inp == "fairlead.x" and match and comp is not None \
                and Path(comp.source).stem == "Cable":
            lines.append((dst, int(match.group(1) or 1)))
    order = list(system.components)
    return tuple(sorted(lines, key=lambda line: order.index(line[0])))


def summary_columns(lines=SINGLE) -> list[str]:
    """The columns the summaries are made of: the pose and each line's top tension."""
    return POSE + [f"{inst}.top_tension" for inst, _ in lines]


SUMMARY_COLUMNS = summary_columns()


def unrecorded(lines=SINGLE) -> tuple[str, ...]:
    """The platform's outputs of the attachment groups that no line of `lines` uses."""
    used = {group for _inst, group in lines}
    return tuple(f"platform.{interface.attachment_name(base, k)}.{a}"
                 for k in range(1, interface.ATTACHMENTS + 1) if k not in used
                 for base in GROUP_OUTPUTS for a in interface.AXES)


def wiring(system=None) -> Wiring:
    """The Wiring of a system of this package (an ssp.System; None: the default system)."""
    lines = mooring_lines(system)
    return Wiring(parameter_links=tuple(((inst, "top_node_mass"),
                                         ("platform", interface.attachment_name("top_node_mass", group)))
                                        for inst, group in lines),
                  mean_for_next=("_next", "_mean"), keep=tuple(summary_columns(lines)),
                  monitor=accumulator(tuple(inst for inst, _ in lines)), unrecorded=unrecorded(lines))


WIRING = wiring()
