"""The moored system's quasi-static equilibrium (docs/physics.md section 9.5): `--start equilibrium`
and the state `umpcosim modes` linearises about.

The settled state of the single-process coupled system (umpcosim.reference.CoupledSystem, the
kernels the FMUs pack) under the rotor's mean loads (ripple amplitudes 0): every velocity zero,
the cable at its static shape for the fairlead (umpcosim.packed.physics.statics), and the platform's
six generalised forces (gravity, buoyancy, the hull's drag in the current at rest, the rotor's
mean thrust and torque, the cable's pull at the fairlead) in balance. The six pose unknowns
are solved by scipy.optimize.root (MINPACK hybrd) with the cable's shape solved inside every
evaluation (warm-started from the last one), from a first guess that puts the fairlead where a
straight line from the anchor, stretched by the pull, would hold it against the other loads.

Only the paper's parametric rotor is handled (its mean loads are its parameters); a force
table or another rotor model is refused. The rotor's ripple phase is not part of the
equilibrium: a run started from it still starts its ripple at phase 0.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from .errors import SimulationError
from .packed import interface
from .packed.physics.cable import EPS_MAX
from .packed.physics.platform import hull_reach, load_slice
from .packed.physics.statics import StaticsError, static_shape
from .reference import CoupledSystem

POSE = ("x", "y", "z", "roll", "yaw", "pitch")
FORCE_TOLERANCE = 1e-6      # N (and N.m): the largest generalised force left on the platform
# the diagonal of the quasi-static stiffness (Equilibrium.stiffness), by pose coordinate and unit
STIFFNESS_KEYS = ("surge_N_m", "heave_N_m", "sway_N_m", "roll_N_m_rad", "yaw_N_m_rad", "pitch_N_m_rad")


class EquilibriumError(SimulationError):
    """No equilibrium for these parameters (a usage error: nothing was run)."""


def mean_load_parameters(params: dict[str, dict], what: str = "the equilibrium") -> dict[str, dict]:
    """The parameters with the rotor's ripple amplitudes set to 0 (its mean loads); refuses a
    rotor that is not the paper's parametric one."""
    p = copy.deepcopy(params)
    rotor = p.setdefault("rotor", {})
    table = str(rotor.get("force_table", "") or "").strip()
    if table:
        raise EquilibriumError(f"{what} needs the paper's parametric rotor (mean_thrust, mean_torque); "
                               f"rotor.force_table = {table!r} is not supported")
    rotor["thrust_ripple"] = 0.0
    rotor["torque_ripple"] = 0.0
    return p


def check_rotor(rotor: str, what: str = "the equilibrium") -> None:
    """EquilibriumError unless the rotor model (the rotor instance's FMU) is the paper's Rotor,
    the only one with an equilibrium here."""
    if rotor != "Rotor":
        raise EquilibriumError(f"{what} needs the paper's rotor (Rotor.fmu); this system's rotor is {rotor}.fmu "
                               f"(use --start paper)")


def coupled(params: dict[str, dict], what: str = "the equilibrium", rotor: str = "Rotor",
            lines=(("cable", 1),)) -> CoupledSystem:
    """The coupled system at mean rotor loads; EquilibriumError for parameters a kernel refuses
    or a rotor model (the rotor instance's FMU) that is not the paper's Rotor. lines: the mooring
    lines (CoupledSystem's)."""
    check_rotor(rotor, what)
    try:
        return CoupledSystem(mean_load_parameters(params, what), lines=lines)
    except ValueError as e:
        raise EquilibriumError(str(e)) from None


@dataclass
class Equilibrium:
    """A settled state of a CoupledSystem: `state` is its full state vector (velocities 0,
    rotor travel 0); per line (its instance) the free-node positions, the top tension and the
    fairlead."""

    state: np.ndarray
    pose: np.ndarray           # X, Y, Z (m), roll, yaw, pitch (rad)
    shapes: dict               # {line: free-node positions (n-1, 3), m}
    platform_residual: float   # largest generalised force left on the platform (N, N.m)
    cable_residual: float      # largest net force left on a free node of any line (N)
    top_tensions: dict         # {line: N}
    fairleads: dict            # {line: (3,) m}
    stiffness: np.ndarray      # (6, 6) -d(generalised force)/d(pose) with the lines static: N/m, N, N.m/rad

    @property
    def top_tension(self) -> float:
        """The largest top tension of the lines (N)."""
        return max(self.top_tensions.values())

    def initial_sets(self) -> list[str]:
        """The platform's initial pose as --set items (exact round trip of the floats)."""
        return [f"platform.initial.{k}={float(v)!r}" for k, v in zip(POSE, self.pose)]

    def as_dict(self) -> dict:
        out = {"pose": dict(zip(POSE, map(float, self.pose))), "top_tension_N": self.top_tension,
               "platform_residual": self.platform_residual, "cable_residual_N": self.cable_residual,
               "lines": {inst: {"top_tension_N": float(self.top_tensions[inst]),
                                "fairlead": list(map(float, self.fairleads[inst]))} for inst in self.top_tensions}}
        if len(self.fairleads) == 1:
            out["fairlead"] = list(map(float, next(iter(self.fairleads.values()))))
        out["stiffness"] = {name: float(self.stiffness[i, i]) for i, name in enumerate(STIFFNESS_KEYS)}
        return out


def _mass_matrix(system: CoupledSystem) -> np.ndarray:
    return system.platform.m_body + system.platform.m_added


def _at_rest(system: CoupledSystem, x: np.ndarray) -> dict:
    """Every line straight from its fairlead at platform state x, at rest ({line: (r, v)})."""
    k = system.platform.kinematics(x)
    return {inst: (cable.straight_line(system.top(k, inst)[0]), np.zeros((system.nf[inst], 3)))
            for inst, cable in system.cables.items()}


def _other_loads(system: CoupledSystem):
    """(pose x, kinematics, force): the resultant (inertial, N) of every load on the platform
    but the lines', at its initial pose at rest."""
    x = system.platform.initial.copy()
    x[6:] = 0.0
    k, loads, _ = system.loads(x, _at_rest(system, x), system.rotor_block.initial())
    for group in system.group.values():               # everything but the lines
        loads[load_slice(group)] = 0.0
    other = _mass_matrix(system) @ system.platform.derivative(x, loads)[6:12]
    from .packed.physics.frames import rotation_entries
    r = np.array(rotation_entries(*x[3:6])).reshape(3, 3)
    return x, k, r @ other[:3]                        # inertial


def _on_the_seabed(system: CoupledSystem, problem: str) -> str | None:
    """Why the search for the equilibrium met the seabed, in the user's terms, when the platform's
    lift cannot hold the whole line up (else None): how much of the line it holds, where the
    fairlead would settle (a catenary touching down, docs/physics.md section 9.5) and what works.
    For the single line only."""
    if "below the seabed" not in problem or len(system.cables) != 1:
        return None
    _x, _k, force = _other_loads(system)
    cable = next(iter(system.cables.values()))
    w = cable.wet_weight                              # N/m
    length = cable.n * cable.l0
    lift, pull = float(force[1]), float(math.hypot(force[0], force[2]))
    if not (w > 0 and 0 < lift < w * length):
        return None
    held = lift / w                                   # m of line hanging from the fairlead
    a = pull / w
    height = math.sqrt(a * a + held * held) - a if a > 0 else held
    radius = 0.5 * system.p["platform"]["diameter"]
    where = (f"the hull (diameter {2 * radius:g} m) on it, and the model has no seabed contact for the platform"
             if height < radius else "and the search for the equilibrium went below the seabed")
    return (f"no equilibrium clear of the seabed: platform.net_buoyancy = {system.p['platform']['net_buoyancy']:g} N "
            f"(with the rotor's mean loads, {lift:.3g} N up) holds up only {held:.2g} m of the {length:g} m line "
            f"(wet weight {w:.3g} N/m, {w * length:.3g} N in all): the rest lies on the seabed and the fairlead would "
            f"settle about {height:.2g} m above it, {where}; give the platform a net buoyancy nearer the line's "
            f"wet weight ({w * length:.3g} N) or more")


def _first_guess(system: CoupledSystem) -> np.ndarray:
    """The initial pose moved against the other loads' resultant: with one line, so that the
    fairlead sits on a straight line from the anchor along it, stretched by it; with several,
    by the displacement the lines take it with as springs: EA/L along their chords, and across
    them a pendulum's T/L with the resultant shared evenly (T). EquilibriumError if that
    resultant points down."""
    x, k, force = _other_loads(system)
    if not force[1] > 0.0:
        raise EquilibriumError(
            f"no equilibrium: the platform's net buoyancy with the rotor's mean loads is {force[1]:.6g} N "
            f"(platform.net_buoyancy = {system.p['platform']['net_buoyancy']:.6g} N): it sinks, the lines can "
            f"only pull it down and the model has no seabed contact for the platform (net_buoyancy must be > 0)")
    if len(system.cables) == 1:
        (inst, cable), = system.cables.items()
        length = cable.n * cable.l0
        pull = float(np.linalg.norm(force))
        fairlead = cable.anchor + length * (1.0 + pull / cable.ea) * force / pull
        x[:3] += fairlead - system.top(k, inst)[0]
        return x[:6]
    share = float(np.linalg.norm(force)) / len(system.cables)       # each line's tension, guessed
    stiffness = np.zeros((3, 3))
    for inst, cable in system.cables.items():
        chord = system.top(k, inst)[0] - cable.anchor
        length = cable.n * cable.l0
        along = np.outer(chord, chord) / float(chord @ chord)
        stiffness += cable.ea / length * along + share / length * (np.eye(3) - along)   # axial, pendulum
    x[:3] += np.linalg.solve(stiffness, force)
    return x[:6]


def _free_pose(jac: np.ndarray, force: np.ndarray) -> np.ndarray:
    """The pose coordinates to solve for: all six, unless the yaw moment is zero at every pose
    near the guess (its row of the Jacobian and its value vanish: with the line attached on the
    axis and the thrust along the shaft nothing turns the body about its long axis, a neutral
    heading). Then any heading is an equilibrium, and the yaw is held at its initial value
    (platform.initial.yaw) instead of being left to a singular Newton step."""
    scale = np.abs(jac).max()
    if np.abs(jac[4]).max() <= 1e-9 * scale and abs(force[4]) <= FORCE_TOLERANCE:
        return np.array([0, 1, 2, 3, 5])
    return np.arange(6)


def solve(system: CoupledSystem) -> Equilibrium:
    """The equilibrium of a coupled system (at the loads its parameters give; see `coupled`)."""
    platform = system.platform
    mass = _mass_matrix(system)
    zero_v = {inst: np.zeros((system.nf[inst], 3)) for inst in system.cables}
    rotor0 = system.rotor_block.initial()          # the rotor's state at t0 (its travel 0)
    last = dict.fromkeys(system.cables)
    left_on_nodes = {}

    def state(pose):
        x = np.zeros(12)
        x[:6] = pose
        return x

    def shapes(x):
        k = platform.kinematics(x)
        out = {}
        for inst, cable in system.cables.items():
            top = system.top(k, inst)[0]
            cable.check_initial(top)
            r, left = static_shape(cable, top, guess=last[inst])
            last[inst], out[inst], left_on_nodes[inst] = r, r, left
        return out

    def generalised_force(pose):
        x = state(pose)
        r = shapes(x)
        _, loads, _ = system.loads(x, {inst: (r[inst], zero_v[inst]) for inst in r}, rotor0)
        return mass @ platform.derivative(x, loads)[6:12]

    known = {}                       # the last Jacobian, by its pose

    def jacobian(pose):              # central differences, steps of 1e-6 m and 1e-6 rad
        key = pose.tobytes()         # the guess's is asked for twice: for the free pose, then by hybr
        if key not in known:
            jac = np.empty((6, 6))
            for j in range(6):
                step = np.zeros(6)
                step[j] = 1e-6 * (max(1.0, abs(pose[j])) if j < 3 else 1.0)
                jac[:, j] = (generalised_force(pose + step) - generalised_force(pose - step)) / (2.0 * step[j])
            known.clear()
            known[key] = jac
        return known[key]

    guess = _first_guess(system)
    try:
        with np.errstate(all="ignore"):
            free = _free_pose(jacobian(guess), generalised_force(guess))

            def full(q):                  # the pose with the free coordinates q, the others as guessed
                pose = guess.copy()
                pose[free] = q
                return pose

            sol = root(lambda q: generalised_force(full(q))[free], guess[free],
                       jac=lambda q: jacobian(full(q))[np.ix_(free, free)], method="hybr",
                       options={"xtol": 1e-13, "factor": 1.0})
        pose = full(sol.x)
        x = state(pose)
        r = shapes(x)
        cable_left = max(left_on_nodes.values())
        left = float(np.abs(generalised_force(pose)).max())
    except (ValueError, StaticsError) as e:           # out of the line's reach, no static shape, the seabed
        raise EquilibriumError(_on_the_seabed(system, str(e)) or f"no equilibrium found: {e}") from None
    except (ArithmeticError, RuntimeError) as e:      # a divergent cable state on the way
        raise EquilibriumError(f"no equilibrium found: {e}") from None
    if not left <= FORCE_TOLERANCE:
        raise EquilibriumError(f"no equilibrium found: a generalised force of {left:.3g} N (or N.m) is left on "
                               f"the platform after {sol.nfev} evaluations ({sol.message.strip()})")
    k = platform.kinematics(x)
    y = np.zeros(system.n_state)
    y[:12] = x
    tops, tensions = {}, {}
    for inst, cable in system.cables.items():
        top = system.top(k, inst)[0]
        full_line = np.vstack((top, r[inst], cable.anchor))
        strain = np.linalg.norm(np.diff(full_line, axis=0), axis=1).max() / cable.l0 - 1.0
        if strain > EPS_MAX:
            raise EquilibriumError(f"no equilibrium within the line's strain limit: {inst} would be strained "
                                   f"{strain:.3g} (limit {EPS_MAX:g}; youngs_modulus or length too small for the loads)")
        y[system.slices[inst][0]] = r[inst].reshape(-1)
        tops[inst] = top
        tensions[inst] = float(cable.fairlead_force(top, np.zeros(3), r[inst], zero_v[inst])[1])
    y[system.n_state - system.rotor_block.n:] = rotor0
    with np.errstate(all="ignore"):
        stiffness = -jacobian(pose)
    return Equilibrium(state=y, pose=pose.copy(), shapes=r, platform_residual=left, cable_residual=cable_left,
                       top_tensions=tensions, fairleads=tops, stiffness=stiffness)


def check_pose(params: dict[str, dict], eq: Equilibrium, lines=(("cable", 1),)) -> None:
    """EquilibriumError unless the platform can start at the equilibrium pose: not with its hull
    below the seabed (a net buoyancy that holds up only part of the line), nor above the sea
    surface (a line too long for the depth lets the platform float up)."""
    plat = dict(interface.parameters(interface.PLATFORM), **params.get("platform", {}))
    bottom = eq.pose[1] - hull_reach(plat["length"], 0.5 * plat["diameter"], *eq.pose[3:6])
    if bottom < -plat["seabed_depth"]:
        raise EquilibriumError(
            f"no equilibrium clear of the seabed: the platform would settle with the bottom of its hull at "
            f"Y = {bottom:.4f} m (its CB at Y = {eq.pose[1]:.4f} m), below the seabed at Y = "
            f"{-plat['seabed_depth']:.10g} m (seabed_depth), and the model has no hull-seabed contact; give the "
            f"platform more net buoyancy (platform.net_buoyancy = {plat['net_buoyancy']:.10g} N)")
    p = copy.deepcopy(params)
    p.setdefault("platform", {}).update({f"initial.{k}": float(v) for k, v in zip(POSE, eq.pose)})
    try:
        CoupledSystem(p, lines=lines)
    except ValueError as e:
        raise EquilibriumError(f"no equilibrium under water: {e}") from None


def find(params: dict[str, dict], what: str = "the equilibrium", rotor: str = "Rotor",
         lines=(("cable", 1),)) -> tuple[CoupledSystem, Equilibrium]:
    """The coupled system at mean rotor loads and its equilibrium, checked (EquilibriumError);
    rotor: the rotor instance's FMU (only the paper's Rotor has an equilibrium here); lines: the
    mooring lines (umpcosim.ump.mooring_lines)."""
    system = coupled(params, what, rotor, lines)
    eq = solve(system)
    check_pose(params, eq, lines)
    if not all(math.isfinite(v) for v in eq.pose):
        raise EquilibriumError("no equilibrium found (non-finite pose)")
    return system, eq
