"""The mooring cable: a lumped-mass line (docs/physics.md section 7; Buckham et al. 2003, MoorDyn).

Nodes 0..n, node 0 at the fairlead (prescribed by the platform), node n at the anchor (fixed).
Segment j joins nodes j and j+1, unstretched length l0 = L/n. On each segment:

    tension   T_j = EA*max(eps_j, 0) + BA*deps_j/dt      (BA also in slack segments, as MoorDyn)
    weight    (mu - rho*A)*g*l0 along -Y, half to each end node
    drag      1/2 rho d Cd_n |u_n| u_n l_j + 1/2 rho pi d Cd_t |u_t| u_t l_j,
              u = current - mean velocity of the two nodes, half to each end node

Node i has mass mu*l0 (half of each neighbour segment) and added mass
rho*A*(Ca_n (I - t t^T) + Ca_t t t^T)*l0 with t the mean tangent of its segments. Free nodes
below the seabed (Y < -seabed_depth) meet MoorDyn's contact law: an upward force
kBot*d*l0*depth - cBot*d*l0*v_y (kBot = 3e6 Pa/m, cBot = 3e5 Pa.s/m).

The law is written once, compiled by numba (cable_ros2._segment, summed over the line with the
seabed contact by cable_ros2._segments): the ROS2 loop, the outputs, node_forces /
segment_loads (the static shape, statics.py) and acceleration (the reference's ODE) all call it.

The free nodes 1..n-1 are integrated with the two-stage linearly implicit Rosenbrock method
ROS2 (Verwer et al. 1999; L-stable, second order for any Jacobian approximation). Its W
matrix is block-tridiagonal (3x3 blocks), so one step costs two force evaluations, one
Jacobian and one block elimination, linear in the segment count. The internal-step loop runs
compiled by numba (cable_ros2.py; the tests hold its step equal to an independent NumPy/SciPy
one with a banded LU, tests/cable_ros2_oracle.py). This module imports no SciPy (Cable.fmu runs
without it; only the static start, statics.py, needs it). The
internal step is chosen from ROS2's embedded first-order solution, its local error measured as
a force on the line (`tolerance`, N: a node's position error times the line's axial stiffness
EA/L plus its velocity error times BA/L), never longer than `max_internal_step`. Within a step the top
node follows position + velocity*tau + acceleration*tau^2/2 (the platform's fairlead), as part
of the implicit step. Besides the force at the end of a step, the line gives its mean over the
step (the impulse / h, the impulse integrated by ROS2 as one more state) and a prediction of its mean over
the next step (2*end - mean), for importers that step every FMU from the same instant.

The line's properties (mu, d, EA = E*pi*d^2/4, the breaking load and the drag and added-mass
coefficients) are those of its line_type (line_types.py): the paper's line as declared, or a
material of MoorPy's line property database at a nominal diameter, d then its volume-equivalent
diameter.

The line is modelled submerged (buoyant and in the current everywhere) above a flat seabed:
from_parameters refuses an anchor below the seabed (anchor.y < -seabed_depth) or above the
sea surface (anchor.y > 0), and check_initial (the Cable FMU calls it at
exitInitializationMode, with the fairlead the master has settled) a fairlead that is not
finite, below the seabed or above the surface, that coincides with the anchor, or that is as
far from it as the line reaches at the strain limit (length * (1 + EPS_MAX)) or farther, where
every step would fail. A slack line (distance < length) is fine.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import NamedTuple

import numpy as np

from . import cable_ros2, line_types

SEABED_STIFFNESS = 3.0e6   # Pa/m (MoorDyn's default kBot)
SEABED_DAMPING = 3.0e5     # Pa.s/m (MoorDyn's default cBot)
EPS_MAX = 1.0      # strain beyond which the state is called divergent
MAX_SEGMENT_STEPS = 400_000  # internal steps x segments of one advance beyond which it is refused
                             # (20 000 internal steps for 20 segments: a few seconds at most)


_ZERO3 = np.zeros(3)
_NO_BLOCKS = np.empty((0, 3, 3))      # K, C, D of segment_loads without the Jacobian


class CableDivergence(RuntimeError):
    """The line left the range where the model holds (non-finite state, absurd strain)."""


class CableStep(NamedTuple):
    """What CableModel.advance gives: the new state, its outputs and its work."""

    r: np.ndarray              # free-node positions (n-1, 3) (m)
    v: np.ndarray              # free-node velocities (n-1, 3) (m/s)
    force_mean: np.ndarray     # mean fairlead force over the step (N, inertial)
    dt: float                  # the internal step to try next time (s)
    force_end: np.ndarray      # fairlead force at the end of the step (N, inertial)
    internal_steps: int        # ROS2 steps tried, rejected ones included
    top: np.ndarray            # the top node at the end of the step (m): r_top0 + h v_top + h^2/2 a_top
    top_v: np.ndarray          # its velocity (m/s): v_top + h a_top
    force_next: np.ndarray     # mean fairlead force predicted for the next step (N): 2 force_end - force_mean


class SegmentLoads(NamedTuple):
    """What CableModel.segment_loads gives (k segments)."""

    force: np.ndarray          # net force on every node (k+1, 3) (N), seabed contact included
    tangent: np.ndarray        # unit tangent of every segment (k, 3), from its upper node to its lower
    tension: np.ndarray        # tension of every segment (k,) (N)
    K: np.ndarray | None       # d(f_j)/d(r_j+1 - r_j) (k, 3, 3) (N/m), f_j segment j's tension force on node j
    C: np.ndarray | None       # d(f_j)/d(v_j+1 - v_j) (k, 3, 3) (N.s/m)
    D: np.ndarray | None       # d(share_j)/d(v_j) = d(share_j)/d(v_j+1) (k, 3, 3) (N.s/m), share_j the drag share


@dataclass(frozen=True)
class CableModel:
    """Constant data of one line (SI units, see interface.CABLE)."""

    n: int
    l0: float
    ea: float
    ba: float
    mu: float
    diameter: float
    rho: float
    g: float
    current: np.ndarray
    cd_n: float
    cd_t: float
    ca_n: float
    ca_t: float
    anchor: np.ndarray
    max_step: float
    tolerance: float
    seabed_depth: float
    breaking_load: float = math.inf     # N: above it the FMU warns

    @classmethod
    def from_parameters(cls, p: dict) -> "CableModel":
        """The model of a parameter set (interface.CABLE names, missing ones at their defaults),
        its line resolved from its line_type (line_types.resolve: the paper's line, or a material
        of MoorPy's database at a nominal diameter); ValueError, naming the parameters, for a line
        type resolve refuses, or an anchor below the seabed or above the sea surface."""
        p = line_types.resolve(p)
        anchor_y, depth = p["anchor.y"], p["seabed_depth"]
        if anchor_y < -depth:
            raise ValueError(f"anchor.y = {anchor_y:.10g} m is below the seabed (seabed_depth = {depth:.10g} m: "
                             f"anchor.y must be >= {-depth:.10g} m)")
        if anchor_y > 0.0:
            raise ValueError(f"anchor.y = {anchor_y:.10g} m is above the sea surface (the line is modelled "
                             f"submerged: anchor.y must be <= 0 m)")
        n = int(p["segments"])
        l0 = p["length"] / n
        area = 0.25 * np.pi * p["diameter"] ** 2
        ea = p["youngs_modulus"] * area
        ba = p["internal_damping"]
        if ba < 0.0:  # -zeta: zeta of critical damping of one segment (MoorDyn)
            ba = -ba * l0 * np.sqrt(ea * p["mass_per_length"])
        return cls(n=n, l0=l0, ea=ea, ba=ba, mu=p["mass_per_length"], diameter=p["diameter"],
                   rho=p["water_density"], g=p["gravity"], current=np.array([p["current_speed"], 0.0, 0.0]),
                   cd_n=p["cd_normal"], cd_t=p["cd_tangential"], ca_n=p["ca_normal"], ca_t=p["ca_tangential"],
                   anchor=np.array([p[f"anchor.{a}"] for a in "xyz"], dtype=float),
                   max_step=p["max_internal_step"], tolerance=p["tolerance"], seabed_depth=p["seabed_depth"],
                   breaking_load=p.get("breaking_load", math.inf))

    @property
    def area(self) -> float:
        return 0.25 * np.pi * self.diameter**2

    @cached_property
    def _cn(self) -> float:
        """Normal drag per unit length and |u_n| u_n (N.s2/m3): 1/2 rho d Cd_n."""
        return 0.5 * self.rho * self.diameter * self.cd_n

    @cached_property
    def _ct(self) -> float:
        """Tangential drag per unit length and |u_t| u_t (N.s2/m3): 1/2 rho pi d Cd_t."""
        return 0.5 * self.rho * np.pi * self.diameter * self.cd_t

    @cached_property
    def _current_floats(self) -> tuple:
        return tuple(self.current.tolist())

    @property
    def wet_weight(self) -> float:
        """Submerged weight per unit length (N/m)."""
        return (self.mu - self.rho * self.area) * self.g

    @property
    def top_node_mass(self) -> float:
        """Mass plus normal added mass of the top node (kg)."""
        return 0.5 * self.l0 * (self.mu + self.rho * self.area * self.ca_n)

    def check_initial(self, fairlead: np.ndarray) -> None:
        """Refuse (ValueError, naming the variables) an initial fairlead (m) from which the line
        cannot start: not finite, below the seabed, above the sea surface, at the anchor, or
        as far from the anchor as length * (1 + EPS_MAX) or farther, where the straight initial line,
        and any other shape between the two ends, has a segment strained to EPS_MAX or beyond (the
        step refuses strains beyond it)."""
        f = [float(c) for c in fairlead]
        for axis, c in zip("xyz", f):
            if not math.isfinite(c):
                raise ValueError(f"input fairlead.{axis} = {c!r} m at initialisation is not finite")
        depth = self.seabed_depth
        if f[1] < -depth:
            raise ValueError(f"input fairlead.y = {f[1]:.10g} m at initialisation is below the seabed "
                             f"(seabed_depth = {depth:.10g} m: fairlead.y must be >= {-depth:.10g} m)")
        if f[1] > 0.0:
            raise ValueError(f"input fairlead.y = {f[1]:.10g} m at initialisation is above the sea surface "
                             f"(the line is modelled submerged: fairlead.y must be <= 0 m)")
        a = self.anchor.tolist()
        distance = math.hypot(f[0] - a[0], f[1] - a[1], f[2] - a[2])
        length = self.n * self.l0
        where = (f"the fairlead at ({f[0]:.10g}, {f[1]:.10g}, {f[2]:.10g}) m is {distance:.10g} m "
                 f"from the anchor at ({a[0]:.10g}, {a[1]:.10g}, {a[2]:.10g}) m")
        if distance <= 1e-9 * length:
            raise ValueError(f"{where}: the two ends of the line coincide, and the initial straight line "
                             f"has no direction (length = {length:.10g} m)")
        reach = (1.0 + EPS_MAX) * length
        if distance >= reach:                       # at the limit itself, any sag is too much
            raise ValueError(f"{where}, out of the line's reach: length = {length:.10g} m stretched to "
                             f"the strain limit {EPS_MAX:.10g} reaches {reach:.10g} m (the distance must be "
                             f"less than {reach:.10g} m)")

    def straight_line(self, fairlead: np.ndarray) -> np.ndarray:
        """Free-node positions (n-1, 3) evenly spaced on the straight line fairlead-anchor (m)."""
        s = np.arange(1, self.n)[:, None] / self.n
        return fairlead + s * (self.anchor - fairlead)

    # ------------------------------------------------------------------------------------------
    def segment_loads(self, rr: np.ndarray, vv: np.ndarray, jacobian: bool = False) -> "SegmentLoads":
        """The loads of a line through the nodes rr moving at vv (k+1, 3; m, m/s; k >= 1
        segments), by the compiled law (cable_ros2._segment and _segments, the one statement of it):
        net node forces (k+1, 3) N with seabed contact on the inner nodes, segment tangents
        (k, 3), tensions (k,) N and, with jacobian, the 3x3 blocks K, C, D (k, 3, 3) the ROS2
        step uses. CableDivergence if two nodes coincide."""
        rr, vv = np.asarray(rr, dtype=float), np.asarray(vv, dtype=float)
        k = rr.shape[0] - 1
        f, t, tension = np.empty((k + 1, 3)), np.empty((k, 3)), np.empty(k)
        blocks = tuple(np.empty((k, 3, 3)) for _ in range(3)) if jacobian else (_NO_BLOCKS,) * 3
        status = cable_ros2.loads(self.kernel_parameters, rr, vv, jacobian, f, t, tension, *blocks)
        if status != cable_ros2.OK:
            raise CableDivergence(cable_ros2.MESSAGES[status])
        return SegmentLoads(f, t, tension, *(blocks if jacobian else (None, None, None)))

    def node_forces(self, rr: np.ndarray, vv: np.ndarray) -> np.ndarray:
        """Net force (n+1, 3) on every node of the full line rr, vv (n+1, 3) (N; segment_loads)."""
        return self.segment_loads(rr, vv).force

    @cached_property
    def _kb(self) -> float:
        """Seabed stiffness per node (N/m): MoorDyn's kBot 3e6 Pa/m on d * l0."""
        return SEABED_STIFFNESS * self.diameter * self.l0

    @cached_property
    def _cb(self) -> float:
        """Seabed damping per node (N.s/m): MoorDyn's cBot 3e5 Pa.s/m on d * l0."""
        return SEABED_DAMPING * self.diameter * self.l0

    @cached_property
    def mass_coefficients(self) -> tuple[float, float]:
        """(alpha, beta) of the free-node mass matrix M = alpha*I + beta*t t^T (kg), t the node's
        unit mean tangent (cable_ros2._tangents)."""
        added = self.rho * self.area * self.l0
        return self.mu * self.l0 + added * self.ca_n, added * (self.ca_t - self.ca_n)

    def fairlead_force(self, r_top: np.ndarray, v_top: np.ndarray, r: np.ndarray, v: np.ndarray):
        """Cable force on the platform at the fairlead (N, inertial), fairlead tension |force| (N), anchor force (N).

        The force is the resultant on node 0 from the rest of the line (top-segment tension,
        half of its drag and wet weight); node 0's inertia belongs to the platform (eq. 14).
        Only the two end segments are evaluated (cable_ros2.end_loads, the compiled law of
        cable_ros2._end_force that the ROS2 loop uses too)."""
        out = self._end_loads(r_top, v_top, r, v, 0)
        return out[0:3], float(out[3]), out[4:7]

    def _end_loads(self, r_top, v_top, r, v, stations: int) -> np.ndarray:
        out = np.empty(7 + 3 * stations)
        if not cable_ros2.end_loads(self.kernel_parameters, self.anchor, np.asarray(r_top, dtype=float),
                                    np.asarray(v_top, dtype=float), r, v, self._shape_matrix(stations), out):
            raise CableDivergence("two cable nodes coincide")
        return out

    def write_end_loads(self, r_top, v_top, r, v, stations: int, positions: np.ndarray, out: np.ndarray) -> None:
        """The end loads and the shape, fairlead_force (3), top_tension, anchor_force (3), shape
        (stations x 3, station by station), written to out[positions] (an int array of 7 + 3
        stations: an FMU's output array)."""
        if not cable_ros2.end_loads_at(self.kernel_parameters, self.anchor, r_top, v_top, r, v,
                                       self._shape_matrix(stations), positions, out):
            raise CableDivergence("two cable nodes coincide")

    def outputs(self, r_top, v_top, r, v, stations: int = 21) -> dict:
        """Every output of Cable.fmu (interface.CABLE) with the top node at r_top, v_top."""
        out = self._end_loads(r_top, v_top, r, v, stations)
        return {"fairlead_force": out[0:3], "top_tension": float(out[3]), "anchor_force": out[4:7],
                "top_node_mass": self.top_node_mass, "shape": out[7:].reshape(stations, 3)}

    def _full(self, r_top, v_top, r, v):
        rr = np.empty((self.n + 1, 3))
        vv = np.zeros((self.n + 1, 3))
        rr[0], rr[1:-1], rr[-1] = r_top, r, self.anchor
        vv[0], vv[1:-1] = v_top, v
        return rr, vv

    # ------------------------------------------------------------------------------------------
    def acceleration(self, r_top, v_top, r, v) -> np.ndarray:
        """Free-node accelerations M^-1 F (n-1, 3) (m/s2), the top node at r_top moving at v_top
        (cable_ros2.acceleration: the compiled law and mass matrix of the ROS2 loop)."""
        out = np.empty((self.n - 1, 3))
        status = cable_ros2.acceleration(self.kernel_parameters, self.anchor, np.asarray(r_top, dtype=float),
                                         np.asarray(v_top, dtype=float), np.asarray(r, dtype=float),
                                         np.asarray(v, dtype=float), out)
        if status != cable_ros2.OK:
            raise CableDivergence(cable_ros2.MESSAGES[status])
        return out

    @cached_property
    def kernel_parameters(self) -> np.ndarray:
        """The constants of the compiled ROS2 loop (cable_ros2.P_* order)."""
        alpha, beta = self.mass_coefficients
        return np.array([self.ea / self.l0, self.ba / self.l0, self.l0, self._cn, self._ct,
                         self.wet_weight * self.l0, *self._current_floats, alpha, beta, self._kb, self._cb,
                         self.seabed_depth, self.tolerance, self.max_step], dtype=float)

    def advance(self, r_top0, v_top, r, v, h, a_top=None, dt=None):
        """Advance by h (s), the top node on the path r_top0 + v_top*tau + a_top*tau^2/2.

        Internal steps are chosen by the ROS2 error estimate so that the local error, as a
        force on the line (position error times EA/L, velocity error times BA/L), stays below
        `tolerance` (N); no step is longer than max_step
        and the last one ends exactly at h. dt is the step to try first (the last accepted one).
        Returns a CableStep: r, v, the mean fairlead force over the step (N, inertial: the
        impulse integrated by ROS2 with the state, see cable_ros2.step), the step to try next time,
        the fairlead force at the end of the step, the internal steps taken, the top node's
        position and velocity at the end of the step and the mean force predicted for the next step.
        The loop runs compiled (cable_ros2.advance).
        """
        a_top = _ZERO3 if a_top is None else a_top
        dt = min(self.max_step, h) if dt is None else min(dt, self.max_step)
        limit = max(1, MAX_SEGMENT_STEPS // self.n)
        if h / self.max_step > limit:               # refused at once rather than after `limit` steps
            raise RuntimeError(f"a step of {h:g} s needs at least {math.ceil(h / self.max_step)} internal steps "
                               f"of max_internal_step = {self.max_step:g} s; at most {limit} are allowed "
                               f"with {self.n} segments (take shorter macro steps)")
        forces = np.empty((5, 3))
        status, r, v, dt, longest, count = cable_ros2.advance(
            self.kernel_parameters, self.anchor, r_top0, v_top, a_top, r, v, float(h), float(dt), limit, forces)
        if status != cable_ros2.OK:
            raise (RuntimeError(f"a step of {h:g} s needs more than {limit} internal steps with {self.n} segments")
                   if status == cable_ros2.TOO_MANY_STEPS else CableDivergence(cable_ros2.MESSAGES[status]))
        strain = longest / self.l0 - 1.0
        if strain > EPS_MAX:
            raise CableDivergence(f"cable strain {strain:.3g} exceeds {EPS_MAX:g}")
        return CableStep(r, v, forces[0], dt, forces[1], count, forces[2], forces[3], forces[4])

    def shape(self, r_top, r, stations: int) -> np.ndarray:
        """Line positions (stations, 3) at evenly spaced unstretched arc length, fairlead to anchor (m)."""
        full, _ = self._full(r_top, np.zeros(3), r, r)
        return self._shape_matrix(stations) @ full

    def _shape_matrix(self, stations: int) -> np.ndarray:
        """Linear interpolation from the n+1 nodes to `stations` evenly spaced stations."""
        return shape_matrix(self.n, stations)


@lru_cache(maxsize=64)
def shape_matrix(n: int, stations: int) -> np.ndarray:
    """Linear interpolation (stations, n+1) from the n+1 nodes of a line of n segments to
    `stations` evenly spaced stations (one array per (n, stations): not to be modified)."""
    s = np.linspace(0.0, 1.0, stations) * n
    i = np.minimum(np.floor(s).astype(int), n - 1)
    w = s - i
    m = np.zeros((stations, n + 1))
    m[np.arange(stations), i] = 1.0 - w
    m[np.arange(stations), i + 1] += w
    return m
