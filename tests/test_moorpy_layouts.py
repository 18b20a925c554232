"""Each mooring layout's equilibrium (umpcosim.equilibrium.find, the state `umpcosim modes
--mooring M` and `--start equilibrium` use) against MoorPy's multi-line System with the same
lines and body: the platform's CB and every fairlead within 1 cm, every line's top tension within
1 %, for the layouts single, bridle and spread (docs/VALIDATION.md, "Several lines: the
equilibrium against MoorPy"; `PYTHONPATH=. python3 tests/test_moorpy_layouts.py` prints its tables).

The MoorPy System is built from our parameters, not from our solution: the seabed depth, the
water, each line's anchor, unstretched length and line type (mass per length, the
volume-equivalent diameter, EA = E pi d^2/4, Cd and the axial Cd, resolved from its line_type as
runner.resolved_cable gives them: the paper's line as declared, the spread's 8 mm nylon from
MoorPy's database), and one free 6-DOF Body that is the platform: its mass at its CG, its
displaced volume at the body origin (our CB; the hull is submerged: no waterplane area, so that
MoorPy's hydrostatics are the buoyancy at the CB and nothing else), the lines' attachment points on it.
MoorPy starts from the platform's initial pose, not from our equilibrium. Our frame has Y up and
Z across, MoorPy's Z up: ours (x, y, z) is MoorPy's (x, -z, y) (umpcosim.moordyn_file.to_md).

Not under test here: the loads on the platform that are neither the lines' nor its weight and
buoyancy (the rotor's mean thrust at the hub and its torque, the hull's drag and Munk moment in the
current) are taken from our platform kernel at our equilibrium pose and given to MoorPy as the
body's external load (f6Ext, fixed in the global frame). What is compared is how the lines and the
body's weight and buoyancy balance them: the line statics (our 20-segment lumped-mass line solved
by umpcosim.packed.physics.statics against MoorPy's elastic catenary) and the body's equilibrium.

Two comparisons per layout:
* with the current on the lines: MoorPy 1.3 has a current (System(current=...), currentMod 1);
  it takes each line's drag summed over its last profile as a uniform load per length added to
  the weight and turns the catenary into that load's direction. Its drag law is ours (normal:
  1/2 rho Cd d |u_n| u_n, axial: 1/2 rho Cd_ax pi d |u_t| u_t). A line whose anchor lies exactly
  on the seabed keeps, in that turned frame, a seabed through its anchor across the load: the
  spread's nylon (drag up to 1.7 N/m against a wet weight of 0.037 N/m) then "lies" up to 16 m
  on a seabed that stands across the current (MoorPy's LBot), the CB 13 cm off (on_the_seabed). Our lines do not
  touch the seabed (asserted: every free node is more than 0.5 m above it), so MoorPy's anchors are
  put ANCHOR_LIFT = 1 um above the seabed, where MoorPy leaves the seabed out of reach of a line
  in a current, as it does for any line whose ends are both off the seabed.
* with the lines in still water (each line's current_speed = 0, the platform's loads unchanged):
  the statics without MoorPy's approximation of the drag as a uniform load.

In the current the bridle is 8 mm from MoorPy, 1 mm in still water. That gap is MoorPy's uniform
drag: the drag per length on a sagging line changes with its slope, more on its steep upper part
than on its lower, and MoorPy spreads the same total evenly. A third reference tells which
is right: a continuous elastic line with the drag on its local tangent (continuous_line_force,
solved by shooting with SciPy), at our fairleads, held. It is MoorPy's catenary in still water
(within 4e-5), ours in the current within (1/n)^2 (0.1 % for the bridle's cable2, where
MoorPy's is 0.38 % off; 1.3 % for the spread's cable2). And the whole gap is the lines': their
pulls' difference at the held fairleads, through our stiffness, predicts it within 0.24 mm.
"""
from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import pytest

moorpy = pytest.importorskip("moorpy")
from moorpy.helpers import rotationMatrix  # noqa: E402

from umpcosim import equilibrium, runner  # noqa: E402
from umpcosim.parameters import parameter_values  # noqa: E402
from umpcosim.packed import interface  # noqa: E402
from umpcosim.packed.physics.frames import rotation_matrix  # noqa: E402
from umpcosim.ump import mooring_lines  # noqa: E402

LAYOUTS = ("single", "bridle", "spread")
POSITION_TOLERANCE = 0.01      # m: the CB and every fairlead (the bar)
TENSION_TOLERANCE = 0.01       # relative: every line's top tension (the bar)
ANCHOR_LIFT = 1e-6             # m: MoorPy's anchors above its seabed (see the module's docstring)
# the largest force (N) or moment (N.m) MoorPy may leave on its body, relative to the net buoyancy
# (1000 N): 0.01 N, which moves the platform 0.3 mm at most, along its softest stiffness (the
# bridle's sway, 35 N/m: Equilibrium.stiffness), well inside POSITION_TOLERANCE
RESIDUAL = 1e-5
MOORPY_SEGMENTS = 100          # MoorPy's profile points per line (its sum of the drag over the line)
# ours (x, y, z) -> MoorPy's (x, -z, y); a proper rotation, so moments map as forces do
TO_MOORPY = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def ours(layout: str, still_lines: bool = False):
    """(CoupledSystem, Equilibrium, lines) of a layout's shipped system (the default case), with
    every line's current_speed 0 if still_lines."""
    folder = runner.system_folder(mooring=layout)
    desc, _, _ = runner.plan(runner.DEFAULT_CASE, [], system_path=folder)
    lines = mooring_lines(desc)
    sets = [f"{inst}.current_speed=0" for inst, _ in lines] if still_lines else []
    desc, overrides, _ = runner.plan(runner.DEFAULT_CASE, sets, system_path=folder)
    system, eq = equilibrium.find(parameter_values(desc, overrides), lines=lines)
    return system, eq, lines


def external_load(system, eq) -> tuple[np.ndarray, np.ndarray]:
    """The force and the moment about the CB (inertial, N and N.m) of every load on the platform
    at rest at the equilibrium pose but the lines' and its weight and buoyancy: our platform
    kernel's generalised force with the lines' forces left out, less its weight and buoyancy
    (F_G of umpcosim/packed/physics/platform.py)."""
    pl = system.platform
    x = eq.state[:12]
    _, loads, _ = system.loads(x, {}, system.rotor_block.initial())       # no line: their forces 0
    tau = (pl.m_body + pl.m_added) @ pl.derivative(x, loads)[6:12]         # body frame, about the CB
    r = rotation_matrix(*x[3:6])
    up = r.T @ np.array([0.0, 1.0, 0.0])
    tau[:3] -= pl.net_buoyancy * up
    tau[3:] += pl.weight * np.cross(pl.r_g, up)
    return r @ tau[:3], r @ tau[3:]


def moorpy_equilibrium(system, lines, force, moment, lift: float = ANCHOR_LIFT) -> dict:
    """MoorPy's equilibrium of the same body and lines under the external load (inertial, ours),
    its anchors `lift` above its seabed: the CB, its rotation matrix, each line's fairlead (ours),
    top tension (N) and length on the seabed (m), and the largest force (N) or moment (N.m) left
    on the body."""
    plat = system.p["platform"]
    cables = {inst: runner.resolved_cable(system.p, inst) for inst, _ in lines}
    speeds = {c["current_speed"] for c in cables.values()}
    depths = {c["seabed_depth"] for c in cables.values()} | {plat["seabed_depth"]}
    assert len(speeds) == 1 and len(depths) == 1, (speeds, depths)
    rho, g, volume = plat["water_density"], plat["gravity"], plat["displaced_volume"]
    speed = speeds.pop()
    current = {"current": TO_MOORPY @ np.array([speed, 0.0, 0.0])} if speed else {}     # currentMod 1
    ms = moorpy.System(depth=depths.pop(), rho=rho, g=g, **current)
    cg = [plat[f"cg.{a}"] for a in "xyz"]
    start = [plat[f"initial.{a}"] for a in "xyz"]
    body = ms.addBody(0, np.concatenate((TO_MOORPY @ start, np.zeros(3))), m=volume * rho - plat["net_buoyancy"] / g,
                      v=volume, rCG=TO_MOORPY @ cg, AWP=0.0, rM=np.zeros(3),
                      f6Ext=np.concatenate((TO_MOORPY @ force, TO_MOORPY @ moment)))
    fairleads = {}
    for inst, group in lines:
        c = cables[inst]
        line_type(ms, inst, c)
        anchor = ms.addPoint(1, TO_MOORPY @ anchor_of(c) + [0.0, 0.0, lift])
        at = [plat[f"{interface.attachment_name('fairlead_location', group)}.{a}"] for a in "xyz"]
        fairleads[inst] = ms.addPoint(1, TO_MOORPY @ at, body=body.number)
        ms.addLine(c["length"], inst, nSegs=MOORPY_SEGMENTS, pointA=anchor.number, pointB=fairleads[inst].number)
    ms.initialize()
    with warnings.catch_warnings():          # the single line's attachment at the body origin: MoorPy
        warnings.simplefilter("ignore")      # divides its rotational tolerance by that radius, 0
        last = None
        for _ in range(30):                  # the drag is lagged: taken from the last solve's profile
            ms.solveEquilibrium(tol=1e-7, maxIter=1000)
            if last is not None and np.abs(body.r6 - last).max() < 1e-9:
                break
            last = body.r6.copy()
        else:
            raise AssertionError(f"MoorPy's equilibrium with its lagged current drag did not settle: {body.r6}")
    rot = rotationMatrix(*body.r6[3:])
    return {"position": TO_MOORPY.T @ body.r6[:3], "rotation": TO_MOORPY.T @ rot @ TO_MOORPY,
            "fairleads": {inst: TO_MOORPY.T @ p.r for inst, p in fairleads.items()},
            "tensions": {inst: ln.TB for (inst, _), ln in zip(lines, ms.lineList)},
            "on_seabed": {inst: ln.LBot for (inst, _), ln in zip(lines, ms.lineList)},
            "residual": float(np.abs(body.getForces(all_DOFs=True)).max())}


def line_type(ms, name: str, c: dict) -> None:
    """MoorPy's line type `name` of a resolved cable c (runner.resolved_cable)."""
    ms.setLineType(dnommm=1e3 * c["nominal_diameter"], name=name, mass=c["mass_per_length"], d_vol=c["diameter"],
                   EA=c["youngs_modulus"] * math.pi * c["diameter"] ** 2 / 4.0, Cd=c["cd_normal"], CdAx=c["cd_tangential"])


def anchor_of(c: dict) -> np.ndarray:
    return np.array([c[f"anchor.{a}"] for a in "xyz"])


def moorpy_line_force(c: dict, fairlead: np.ndarray) -> np.ndarray:
    """MoorPy's force (N, inertial, ours) of the resolved cable c on a fixed fairlead (ours, m), its
    lagged current drag settled."""
    current = {"current": TO_MOORPY @ np.array([c["current_speed"], 0.0, 0.0])} if c["current_speed"] else {}
    ms = moorpy.System(depth=c["seabed_depth"], rho=c["water_density"], g=c["gravity"], **current)
    line_type(ms, "line", c)
    anchor = ms.addPoint(1, TO_MOORPY @ anchor_of(c) + [0.0, 0.0, ANCHOR_LIFT])
    top = ms.addPoint(1, TO_MOORPY @ fairlead)
    ms.addLine(c["length"], "line", nSegs=MOORPY_SEGMENTS, pointA=anchor.number, pointB=top.number)
    ms.initialize()
    line, last = ms.lineList[0], None
    for _ in range(100):                   # nothing is free: each solve is one catenary, with the last drag
        ms.solveEquilibrium(tol=1e-7)     # its catenaries solved to 1e-9
        if last is not None and np.abs(line.fB - last).max() < 1e-9:
            break
        last = line.fB.copy()
    return TO_MOORPY.T @ line.fB


def continuous_line_force(c: dict, fairlead: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """The force (N, inertial, ours) on a fixed fairlead of a continuous elastic line with the
    resolved cable c's properties and the current's drag where it acts (on the local tangent; our
    drag law, MoorPy's too), by shooting from the anchor along the unstretched length s:
    dT/ds = -(wet weight + drag per unstretched length), dr/ds = (1 + |T|/EA) T/|T|, the anchor's
    force T(0) solved (scipy.optimize.root) so that r(L) is the fairlead; guess: the fairlead's
    force of a nearby solution."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import root
    rho, d, length = c["water_density"], c["diameter"], c["length"]
    ea, weight = c["axial_stiffness"], np.array([0.0, -c["wet_weight"], 0.0])
    u = np.array([c["current_speed"], 0.0, 0.0])
    anchor = anchor_of(c)

    def rhs(_s, y):
        t = y[:3]
        tension = np.linalg.norm(t)
        tangent, stretch = t / tension, 1.0 + tension / ea
        u_t = (u @ tangent) * tangent
        u_n = u - u_t
        drag = 0.5 * rho * d * (c["cd_normal"] * np.linalg.norm(u_n) * u_n
                                + c["cd_tangential"] * math.pi * np.linalg.norm(u_t) * u_t) * stretch
        return np.concatenate((-(weight + drag), stretch * tangent))

    def shoot(t0):
        return solve_ivp(rhs, (0.0, length), np.concatenate((t0, anchor)), method="DOP853", rtol=1e-11, atol=1e-11).y[:, -1]

    t0 = -(guess - weight * length)          # the anchor's pull, the line's weight taken off the guess
    sol = root(lambda t: shoot(t)[3:] - fairlead, t0, tol=1e-10)
    end = shoot(sol.x)
    assert np.abs(end[3:] - fairlead).max() < 1e-8, (sol.message, end[3:], fairlead)     # m
    return -end[:3]


@functools.lru_cache(maxsize=None)
def compare(layout: str, still_lines: bool = False) -> dict:
    """Ours and MoorPy's equilibrium of a layout, and at our equilibrium's fairlead, held, each
    line's force on the platform (N, inertial): ours, MoorPy's and the continuous line's."""
    system, eq, lines = ours(layout, still_lines)
    held = {}
    for inst, _ in lines:
        c, fairlead = runner.resolved_cable(system.p, inst), eq.fairleads[inst]
        mine = system.cables[inst].fairlead_force(fairlead, np.zeros(3), eq.shapes[inst], np.zeros_like(eq.shapes[inst]))[0]
        held[inst] = {"ours": mine, "moorpy": moorpy_line_force(c, fairlead),
                      "continuous": continuous_line_force(c, fairlead, mine)}
    return {"system": system, "eq": eq, "lines": lines, "moorpy": moorpy_equilibrium(system, lines, *external_load(system, eq)),
            "held": held}


def gap_and_lines_share(c: dict) -> tuple[np.ndarray, np.ndarray]:
    """Our CB less MoorPy's (m), and the part of it that the lines' difference alone accounts for:
    our equilibrium's stiffness (Equilibrium.stiffness, the lines static) applied, inverted, to
    the generalised force (body frame, about the CB) of our lines' pulls less MoorPy's at our
    fairleads, held. The single line's neutral heading is left out of the solve."""
    eq, system = c["eq"], c["system"]
    r = rotation_matrix(*eq.pose[3:])
    force = np.zeros(6)
    for inst, group in c["lines"]:
        extra = r.T @ (c["held"][inst]["ours"] - c["held"][inst]["moorpy"])
        force[:3] += extra
        force[3:] += np.cross(system.platform.r_fairleads[group - 1], extra)
    free = equilibrium._free_pose(-eq.stiffness, np.zeros(6))
    shift = np.zeros(6)
    shift[free] = np.linalg.solve(eq.stiffness[np.ix_(free, free)], force[free])
    return eq.pose[:3] - c["moorpy"]["position"], shift[:3]


def angles(rot: np.ndarray) -> np.ndarray:
    """Our (roll, yaw, pitch) (rad) of a rotation R = R_y(yaw) R_z(pitch) R_x(roll)."""
    return np.array([math.atan2(-rot[1, 2], rot[1, 1]), math.atan2(-rot[2, 0], rot[0, 0]), math.asin(rot[1, 0])])


@pytest.fixture(scope="module", params=[(layout, still) for still in (False, True) for layout in LAYOUTS],
                ids=lambda p: f"{p[0]}-{'still lines' if p[1] else 'current'}")
def compared(request):
    return compare(*request.param)


def test_moorpy_settles_clear_of_the_seabed(compared):
    """MoorPy's body is at rest (its solver converged, the lagged drag included), and neither
    side's lines touch the seabed (what ANCHOR_LIFT relies on)."""
    system, eq, theirs = compared["system"], compared["eq"], compared["moorpy"]
    assert theirs["residual"] < RESIDUAL * system.platform.net_buoyancy, theirs["residual"]
    for inst, _ in compared["lines"]:
        clear = eq.shapes[inst][:, 1].min() + system.cables[inst].seabed_depth
        assert clear > 0.5, (inst, clear)                     # our lowest free node, m above the seabed
        assert theirs["on_seabed"][inst] == 0.0, (inst, theirs["on_seabed"][inst])


def test_the_platform_settles_where_moorpys_does(compared):
    """The CB and every fairlead (the attitude with them) within 1 cm of MoorPy's."""
    eq, theirs = compared["eq"], compared["moorpy"]
    off = np.linalg.norm(theirs["position"] - eq.pose[:3])
    assert off < POSITION_TOLERANCE, f"CB: ours {eq.pose[:3]}, MoorPy {theirs['position']}, {1e3 * off:.2f} mm apart"
    for inst, _ in compared["lines"]:
        off = np.linalg.norm(theirs["fairleads"][inst] - eq.fairleads[inst])
        assert off < POSITION_TOLERANCE, (f"{inst}'s fairlead: ours {eq.fairleads[inst]}, MoorPy "
                                          f"{theirs['fairleads'][inst]}, {1e3 * off:.2f} mm apart")


def test_each_line_pulls_as_the_continuous_line(compared):
    """At our fairleads, held, each line's force on the platform is the continuous line's (the
    drag where it acts, continuous_line_force) within (1/n)^2 of its tension: the lumped line's
    error is second order in its segment length (it quarters as the segments double, 10 to 80;
    docs/VALIDATION.md), 0.25 % for the shipped 20 segments."""
    for inst, _ in compared["lines"]:
        held = compared["held"][inst]
        bar = 1.0 / compared["system"].cables[inst].n ** 2
        off = np.linalg.norm(held["ours"] - held["continuous"]) / np.linalg.norm(held["continuous"])
        assert off < bar, f"{inst}: ours {held['ours']}, the continuous line's {held['continuous']} N ({100 * off:.3f} %)"


def test_the_gap_to_moorpy_is_the_lines_own(compared):
    """What separates our platform from MoorPy's is the two line models' pull at the same
    fairleads, nothing of the body (its weight, buoyancy, CG, attachment points): that difference
    through our stiffness predicts the gap within a tenth of it (+ 0.01 mm), what a first-order
    prediction leaves (the gap's second order, the line models' different stiffnesses)."""
    gap, lines_share = gap_and_lines_share(compared)
    left = np.linalg.norm(gap - lines_share)
    assert left < 0.1 * np.linalg.norm(gap) + 1e-5, f"gap {1e3 * gap} mm, the lines' share {1e3 * lines_share} mm"


@pytest.mark.parametrize("layout", LAYOUTS)
def test_the_continuous_line_is_moorpys_catenary_in_still_water(layout):
    """Without a current the continuous line (the oracle above) is MoorPy's elastic catenary: each
    line's force at the held fairlead within 1e-4 of its tension (both solved to 1e-9 and better;
    the largest gap is 3.6e-5, the spread's nylon)."""
    c = compare(layout, True)
    for inst, _ in c["lines"]:
        held = c["held"][inst]
        off = np.linalg.norm(held["moorpy"] - held["continuous"]) / np.linalg.norm(held["continuous"])
        assert off < 1e-4, f"{inst}: MoorPy's {held['moorpy']}, the continuous line's {held['continuous']} N"


def test_every_top_tension_is_moorpys(compared):
    """Each line's top tension within 1 % of MoorPy's fairlead tension."""
    eq, theirs = compared["eq"], compared["moorpy"]
    for inst, _ in compared["lines"]:
        ours_t, their_t = eq.top_tensions[inst], theirs["tensions"][inst]
        assert ours_t == pytest.approx(their_t, rel=TENSION_TOLERANCE), f"{inst}: ours {ours_t:.3f} N, MoorPy {their_t:.3f} N"


def table(layout: str, still_lines: bool) -> list[str]:
    """A Markdown table of one comparison: the pose and the tensions, ours against MoorPy's, and
    at our fairleads, held, each line's force on the platform off the continuous line's."""
    c = compare(layout, still_lines)
    eq, theirs = c["eq"], c["moorpy"]
    mine_angles, their_angles = np.degrees(eq.pose[3:]), np.degrees(angles(theirs["rotation"]))
    rows = [f"**{layout}**, {'the lines in still water' if still_lines else 'the current on the lines'}:", "",
            "| | ours | MoorPy | ours − MoorPy |", "|---|---|---|---|"]
    for i, a in enumerate("XYZ"):
        mine, their = eq.pose[i], theirs["position"][i]
        rows.append(f"| CB {a} (m) | {mine:.4f} | {their:.4f} | {1e3 * (mine - their):+.2f} mm |")
    for i, a in enumerate(("roll", "yaw", "pitch")):
        rows.append(f"| {a} (°) | {mine_angles[i]:.4f} | {their_angles[i]:.4f} | {mine_angles[i] - their_angles[i]:+.4f}° |")
    for inst, _ in c["lines"]:
        off = np.linalg.norm(theirs["fairleads"][inst] - eq.fairleads[inst])
        mine, their = eq.top_tensions[inst], theirs["tensions"][inst]
        rows.append(f"| `{inst}` top tension (N); its fairlead | {mine:.2f} | {their:.2f} | "
                    f"{100 * (mine / their - 1):+.3f} %; {1e3 * off:.2f} mm |")
    for inst, _ in c["lines"]:
        held = c["held"][inst]
        rel = [np.linalg.norm(held[k] - held["continuous"]) / np.linalg.norm(held["continuous"]) for k in ("ours", "moorpy")]
        rows.append(f"| `{inst}` at our fairlead, held: force off the continuous line's | {100 * rel[0]:.3f} % | "
                    f"{100 * rel[1]:.3f} % | {np.array2string(held['ours'] - held['moorpy'], precision=3)} N |")
    gap, share = gap_and_lines_share(c)
    rows.append(f"| CB gap, the lines' share of it (mm) | | | {np.array2string(1e3 * gap, precision=3)}, "
                f"{np.array2string(1e3 * share, precision=3)} |")
    return rows + [""]


def on_the_seabed(layout: str = "spread") -> list[str]:
    """A Markdown table: MoorPy's equilibrium of a layout in the current with its anchors on its
    seabed (no ANCHOR_LIFT) against ours."""
    c = compare(layout)
    theirs = moorpy_equilibrium(c["system"], c["lines"], *external_load(c["system"], c["eq"]), lift=0.0)
    gap = 1e3 * np.linalg.norm(theirs["position"] - c["eq"].pose[:3])
    rows = [f"| {layout}, MoorPy's anchors on its seabed | MoorPy's length on the seabed (m) | top tension, "
            f"ours − MoorPy |", "|---|---|---|"]
    for inst, _ in c["lines"]:
        mine, their = c["eq"].top_tensions[inst], theirs["tensions"][inst]
        rows.append(f"| `{inst}` | {theirs['on_seabed'][inst]:.2f} | {100 * (mine / their - 1):+.1f} % |")
    return rows + [f"| CB apart | | {gap:.1f} mm |", ""]


def summary() -> list[str]:
    """A Markdown table: per layout and case, the largest gaps to MoorPy (CB or fairlead, top
    tension) and, at our fairleads held, the largest force off the continuous line's."""
    rows = ["| layout | lines | CB or a fairlead apart | top tension apart | CB gap left after the lines' share | "
            "held: ours off the continuous line | held: MoorPy off it |", "|---|---|---|---|---|---|---|"]
    for still in (False, True):
        for layout in LAYOUTS:
            c = compare(layout, still)
            eq, theirs = c["eq"], c["moorpy"]
            insts = [inst for inst, _ in c["lines"]]
            apart = max([np.linalg.norm(theirs["position"] - eq.pose[:3])]
                        + [np.linalg.norm(theirs["fairleads"][i] - eq.fairleads[i]) for i in insts])
            tension = max(abs(eq.top_tensions[i] / theirs["tensions"][i] - 1.0) for i in insts)
            held = [max(np.linalg.norm(c["held"][i][k] - c["held"][i]["continuous"])
                        / np.linalg.norm(c["held"][i]["continuous"]) for i in insts) for k in ("ours", "moorpy")]
            gap, share = gap_and_lines_share(c)
            rows.append(f"| {layout} | {'still water' if still else 'in the current'} | {1e3 * apart:.2f} mm | "
                        f"{100 * tension:.3f} % | {1e3 * np.linalg.norm(gap - share):.3f} mm | {100 * held[0]:.3f} % | "
                        f"{100 * held[1]:.3f} % |")
    return rows + [""]


def convergence(layout: str, segments=(10, 20, 40, 80)) -> list[str]:
    """A Markdown table: each line's force at our fairlead, held, off the continuous line's (%)
    as our lines' segment count grows (the current on the lines)."""
    folder = runner.system_folder(mooring=layout)
    lines = mooring_lines(runner.plan(runner.DEFAULT_CASE, [], system_path=folder)[0])
    rows = [f"| {layout}: segments | " + " | ".join(f"`{inst}`" for inst, _ in lines) + " |",
            "|---|" + "---|" * len(lines)]
    for n in segments:
        desc, overrides, _ = runner.plan(runner.DEFAULT_CASE, [f"{inst}.segments={n}" for inst, _ in lines],
                                         system_path=folder)
        system, eq = equilibrium.find(parameter_values(desc, overrides), lines=lines)
        cells = []
        for inst, _ in lines:
            fairlead = eq.fairleads[inst]
            mine = system.cables[inst].fairlead_force(fairlead, np.zeros(3), eq.shapes[inst], np.zeros_like(eq.shapes[inst]))[0]
            exact = continuous_line_force(runner.resolved_cable(system.p, inst), fairlead, mine)
            cells.append(f"{100 * np.linalg.norm(mine - exact) / np.linalg.norm(exact):.4f} %")
        rows.append(f"| {n} | " + " | ".join(cells) + " |")
    return rows + [""]


if __name__ == "__main__":
    print("\n".join(summary()))
    for still in (False, True):
        for name in LAYOUTS:
            print("\n".join(table(name, still)))
    for name in LAYOUTS[1:]:
        print("\n".join(convergence(name)))
    print("\n".join(on_the_seabed()))
