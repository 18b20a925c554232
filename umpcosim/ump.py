"""What the generic master (umpcosim.master) is told about this package's system, the moored
platform of ssp/SystemStructure.ssd; nothing here is needed to run another SSD.

* `top_node_mass`: the platform carries the cable's top node as a point mass (eq. 14), so the
  cable's output is copied into the platform's parameter before initialisation ends (unless the
  user sets it);
* `_next` -> `_mean`: the cable and the rotor publish their prediction of the mean force over
  the coming step (`*_next`, for importers that step every FMU from the same instant: Jacobi,
  libcosim) and their exact mean over the step just taken (`*_mean`); in Gauss-Seidel, where
  they step before the platform, the platform gets the latter;
* the columns a run keeps in memory by default (the pose and the top tension), which the
  summaries and the sweep tables are made of;
* the design monitor (umpcosim.design.DesignAccumulator), fed every recorded row, whose totals
  become the "design" block of summary.json.
"""
from __future__ import annotations

from .design import DesignAccumulator
from .wiring import Wiring

POSE = [f"platform.{k}" for k in ("x", "y", "z", "roll", "yaw", "pitch")]
SUMMARY_COLUMNS = POSE + ["cable.top_tension"]

WIRING = Wiring(parameter_links=((("cable", "top_node_mass"), ("platform", "top_node_mass")),),
                mean_for_next=("_next", "_mean"), keep=tuple(SUMMARY_COLUMNS),
                monitor=DesignAccumulator)
