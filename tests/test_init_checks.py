"""Physical nonsense is refused at initialisation, by name (issue 10, item 8).

Kernel level: from_parameters (parameters that contradict each other) and the checks of the
initial inputs raise ValueError naming the variables, their values and what would be valid;
legitimate neighbours of each refused case (a slack line, an anchor on the seabed, a rotor on a
strut, a fairlead on the hull axis, ...) still build. FMU and master level: the refusal is an
error at exitInitializationMode, and `umpcosim run` stops at t = 0 s, before any step.
"""
import dataclasses
import math
import re

import numpy as np
import pytest

from oracles import newton_euler_at_rest_residual
from umpcosim.packed import interface
from umpcosim.packed.physics.cable import EPS_MAX, CableDivergence, CableModel
from umpcosim.packed.physics.platform import PlatformError, PlatformModel
from umpcosim.packed.physics.rotor import AXIS_TOLERANCE, RotorError, RotorModel

CABLE = interface.parameters(interface.CABLE)
PLATFORM = interface.parameters(interface.PLATFORM)
ROTOR = interface.parameters(interface.ROTOR)
FAIRLEAD = np.array([0.25, -13.5, 0.0])            # the Cable's default fairlead input


def cable(**over) -> CableModel:
    return CableModel.from_parameters(dict(CABLE, **over))


def platform(**over) -> PlatformModel:
    return PlatformModel.from_parameters(dict(PLATFORM, **over))


def first_step(m: CableModel, top: np.ndarray):
    """One 0.05 s step from the straight line to top, the fairlead at rest."""
    r = m.straight_line(top)
    return m.advance(top, np.zeros(3), r, np.zeros_like(r), 0.05)


# -- cable: parameters ------------------------------------------------------------------------
def test_anchor_below_the_seabed_is_refused_by_name():
    with pytest.raises(ValueError) as err:
        cable(**{"anchor.y": -40.0})
    msg = str(err.value)
    assert "anchor.y = -40 m" in msg and "seabed_depth = 33.5 m" in msg and ">= -33.5 m" in msg
    # the step it replaces: the nodes next to the anchor are thrown up by the seabed contact
    m = dataclasses.replace(cable(), anchor=np.array([0.25, -40.0, 0.0]))
    with pytest.raises(CableDivergence, match="strain"):
        first_step(m, FAIRLEAD)


def test_anchor_on_or_above_the_seabed_is_accepted():
    assert cable().anchor[1] == -cable().seabed_depth                     # the default: on the seabed
    assert cable(**{"anchor.y": -20.0}).anchor[1] == -20.0               # above it
    assert cable(seabed_depth=200.0).seabed_depth == 200.0               # a deep seabed, never touched


def test_a_shallower_seabed_refuses_the_default_anchor():
    with pytest.raises(ValueError, match=r"anchor.y = -33.5 m .*seabed_depth = 10 m.*>= -10 m"):
        cable(seabed_depth=10.0)


def test_anchor_above_the_sea_surface_is_refused():
    with pytest.raises(ValueError, match=r"anchor.y = 2 m is above the sea surface.*<= 0 m"):
        cable(**{"anchor.y": 2.0})
    assert cable(**{"anchor.y": 0.0, "seabed_depth": 0.0}).anchor[1] == 0.0


# -- cable: the initial fairlead --------------------------------------------------------------
def test_fairlead_below_the_seabed_is_refused():
    with pytest.raises(ValueError) as err:
        cable().check_initial(np.array([0.25, -40.0, 0.0]))
    msg = str(err.value)
    assert "fairlead.y = -40 m" in msg and "seabed_depth = 33.5 m" in msg and ">= -33.5 m" in msg
    m = cable()
    with pytest.raises(CableDivergence, match="strain"):                 # what it replaces
        first_step(m, np.array([0.25, -40.0, 0.0]))
    m.check_initial(np.array([5.0, -33.5, 0.0]))                          # on the seabed: fine


def test_fairlead_above_the_sea_surface_is_refused():
    with pytest.raises(ValueError, match=r"fairlead.y = 0.5 m .*above the sea surface.*<= 0 m"):
        cable().check_initial(np.array([0.25, 0.5, 0.0]))
    cable().check_initial(np.array([0.25, 0.0, 0.0]))


@pytest.mark.parametrize("axis", range(3))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_initial_fairlead_is_refused(axis, bad):
    f = FAIRLEAD.copy()
    f[axis] = bad
    with pytest.raises(ValueError, match=re.escape(f"fairlead.{'xyz'[axis]} = {bad!r} m at initialisation is not finite")):
        cable().check_initial(f)


def test_fairlead_at_the_anchor_is_refused():
    m = cable()
    with pytest.raises(ValueError, match="coincide"):
        m.check_initial(m.anchor.copy())
    with pytest.raises(CableDivergence, match="coincide"):               # what it replaces
        m.fairlead_force(m.anchor, np.zeros(3), m.straight_line(m.anchor), np.zeros((m.n - 1, 3)))


def test_fairlead_out_of_the_lines_reach_is_refused_naming_length_distance_and_limit():
    m = cable()
    reach = (1.0 + EPS_MAX) * 20.0
    assert reach == 40.0
    far = m.anchor + np.array([45.0, 0.0, 0.0])
    with pytest.raises(ValueError) as err:
        m.check_initial(far)
    msg = str(err.value)
    assert "length = 20 m" in msg and "is 45 m from the anchor" in msg and "strain limit 1" in msg
    assert "less than 40 m" in msg
    # the boundary is the step's: at the reach the first step fails, just inside it succeeds
    at = m.anchor + np.array([reach, 0.0, 0.0])
    with pytest.raises(ValueError, match="out of the line's reach"):
        m.check_initial(at)
    with pytest.raises(CableDivergence, match="strain"):
        first_step(m, at)
    inside = m.anchor + np.array([0.99 * reach, 0.0, 0.0])
    m.check_initial(inside)
    first_step(m, inside)


def test_slack_and_taut_lines_are_accepted():
    """Each accepted line then pulls the platform with the force of its hand-computed shape: at
    rest and without current, the top segment's tension EA (d/L - 1) along the straight line
    towards the anchor (none when slack: a cable takes no compression) plus half the segment's
    wet weight, (mu - rho A) g l0 / 2, downwards."""
    ea = 3.9e8 * math.pi * 0.008**2 / 4                                    # E A (N)
    half_wet_weight = (1.2 - 1025.0 * math.pi * 0.008**2 / 4) * 9.81 * 1.0 / 2   # l0 = 20 m / 20
    for over, top, taut in [({}, FAIRLEAD, True),                        # default: straight, nearly unstretched
                            ({}, np.array([3.0, -30.0, 0.0]), False),     # slack: 4.6 m for 20 m of line
                            ({"anchor.x": 1.54}, FAIRLEAD, True)]:        # the calibrated cases' anchor
        m = cable(current_speed=0.0, **over)
        m.check_initial(top)
        anchor = np.array([over.get("anchor.x", 0.0), -33.5, 0.0])
        d = float(np.linalg.norm(anchor - top))
        tension = ea * (d / 20.0 - 1.0) if taut else 0.0
        expected = tension * (anchor - top) / d + np.array([0.0, -half_wet_weight, 0.0])
        r = m.straight_line(top)
        force, top_tension, _ = m.fairlead_force(top, np.zeros(3), r, np.zeros_like(r))
        np.testing.assert_allclose(force, expected, rtol=1e-9, atol=1e-9)
        assert top_tension == pytest.approx(np.linalg.norm(expected), rel=1e-9)
        first_step(m, top)                                                # and it steps


# -- platform ---------------------------------------------------------------------------------
@pytest.mark.parametrize("loc", [(0.1, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 3.4, -0.2), (-0.17, -2.0, 0.17)])
def test_rotor_hub_inside_the_hull_is_refused(loc):
    over = {f"rotor_location.{a}": v for a, v in zip("xyz", loc)}
    with pytest.raises(PlatformError) as err:
        platform(**over)
    msg = str(err.value)
    assert msg.startswith("rotor_location = (") and "inside the hull" in msg
    assert "length = 7 m" in msg and "diameter = 0.5 m" in msg and ">= 0.25 m" in msg and ">= 3.5 m" in msg


@pytest.mark.parametrize("loc", [(0.6, 0.0, 0.0), (0.25, 0.0, 0.0), (0.0, 3.5, 0.0), (0.0, -3.6, 0.0),
                                 (2.0, 1.0, 0.0), (0.0, 0.0, -0.3)])
def test_rotor_hub_on_or_outside_the_hull_is_accepted(loc):
    """The default (0.35 m off the hull), on its surface, beyond its ends, on a strut."""
    m = platform(**{f"rotor_location.{a}": v for a, v in zip("xyz", loc)})
    assert m.r_rotor.tolist() == list(loc)


@pytest.mark.parametrize("over", [{"fairlead_location.x": 0.0},                              # on the axis
                                  {"fairlead_location.x": 2.0, "fairlead_location.y": -5.0},  # a bridle
                                  {"cg.y": -5.0},                                             # ballast below
                                  {"cg.x": 0.4, "cg.y": -5.0, "cg.z": -0.3}])
def test_fairlead_and_cg_inside_or_outside_the_hull_are_accepted(over):
    """An attachment on the hull axis (tests/test_fmu_platform.py uses one) or on a bridle, and
    a CG below the hull (ballast hung under a spar), are legitimate; the model built then has the
    fairlead where asked (its position and velocity), and a cable force there accelerates it as
    Newton-Euler about the CB with the CG where asked does, by hand."""
    p = dict(PLATFORM, current_speed=0.0, **over)
    m = PlatformModel.from_parameters(p)
    r_c = np.array([p[f"fairlead_location.{a}"] for a in "xyz"])
    r_g = np.array([p[f"cg.{a}"] for a in "xyz"])
    assert m.r_fairlead.tolist() == r_c.tolist() and m.r_g.tolist() == r_g.tolist()
    # kinematics in a turned pose: SciPy's R = R_y(yaw) R_z(pitch) R_x(roll) (intrinsic Y, Z, X)
    from scipy.spatial.transform import Rotation
    pose = (0.2, 1.1, -0.3)                                                # roll, yaw, pitch
    rot = Rotation.from_euler("YZX", [pose[1], pose[2], pose[0]]).as_matrix()
    state = np.array([1.0, -13.5, 2.0, *pose, 0.3, -0.1, 0.2, 0.05, -0.4, 0.1])
    kin = m.kinematics(state)
    np.testing.assert_allclose(kin["fairlead"], state[:3] + rot @ r_c, rtol=0, atol=1e-12)
    np.testing.assert_allclose(kin["fairlead_velocity"], rot @ (state[6:9] + np.cross(state[9:12], r_c)),
                               rtol=0, atol=1e-12)
    # at rest, level, no current: the cable force at the fairlead, buoyancy minus weight at CB and CG
    f_cable = np.array([100.0, -300.0, 50.0])
    rest = np.array([0.0, -13.5, 0.0, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0])
    d = m.derivative(rest, np.concatenate([f_cable, np.zeros(6)]))
    up = np.array([0.0, 1.0, 0.0])
    mass = p["water_density"] * p["displaced_volume"] - p["net_buoyancy"] / p["gravity"]
    tau = np.concatenate([f_cable + p["net_buoyancy"] * up,
                          np.cross(r_c, f_cable) - mass * p["gravity"] * np.cross(r_g, up)])
    assert np.abs(d[6:]).max() > 1e-3                                     # it does accelerate
    np.testing.assert_allclose(newton_euler_at_rest_residual(p, d[6:], tau), 0.0, atol=1e-9 * np.abs(tau).max())


@pytest.mark.parametrize("big, others", [("xx", ("yy", "zz")), ("yy", ("xx", "zz")), ("zz", ("xx", "yy"))])
def test_inertia_violating_the_triangle_inequality_is_refused(big, others):
    over = {f"inertia.{big}": 301.0, f"inertia.{others[0]}": 100.0, f"inertia.{others[1]}": 200.0}
    with pytest.raises(PlatformError) as err:
        platform(**over)
    msg = str(err.value)
    assert f"inertia.{big} = 301 kg.m2 exceeds inertia.{others[0]} + inertia.{others[1]} = 100 + 200 kg.m2" in msg
    platform(**dict(over, **{f"inertia.{big}": 300.0}))                  # a thin plate: the sum itself


def test_inertia_of_a_thin_plate_is_accepted():
    """Izz = Ixx + Iyy (a thin plate) builds, and the model turns with exactly those moments: with
    the CG at the CB, no added mass and no top node, a moment M at rest gives dw/dt = M / I, axis
    by axis; the default's moments likewise, with its CG, added mass and top node by hand."""
    plate = {"inertia.xx": 100.0, "inertia.yy": 200.0, "inertia.zz": 300.0, "cg.y": 0.0, "top_node_mass": 0.0,
             **{f"added_mass.{k}": 0.0 for k in ("l11", "l22", "l44", "l55")}}
    rest = np.array([0.0, -13.5, 0.0, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0])
    moment = np.array([10.0, -10.0, 30.0])
    d = platform(current_speed=0.0, **plate).derivative(rest, np.concatenate([np.zeros(6), moment]))
    np.testing.assert_allclose(d[9:], [0.1, -0.05, 0.1], rtol=1e-12)
    np.testing.assert_allclose(d[6:9], [0.0, 1000.0 / (1025.0 * 1.318 - 1000.0 / 9.81), 0.0], rtol=1e-12, atol=1e-15)
    p = dict(PLATFORM, current_speed=0.0)                                  # the default
    d = PlatformModel.from_parameters(p).derivative(rest, np.concatenate([np.zeros(6), moment]))
    mass = p["water_density"] * p["displaced_volume"] - p["net_buoyancy"] / p["gravity"]
    r_g = np.array([p[f"cg.{a}"] for a in "xyz"])
    tau = np.concatenate([[0.0, p["net_buoyancy"], 0.0], moment - mass * p["gravity"] * np.cross(r_g, [0, 1, 0])])
    np.testing.assert_allclose(newton_euler_at_rest_residual(p, d[6:], tau), 0.0, atol=1e-9 * np.abs(tau).max())


def test_hull_above_the_sea_surface_is_refused():
    with pytest.raises(PlatformError) as err:
        platform(**{"initial.y": -3.0})
    msg = str(err.value)
    assert "initial.y = -3 m" in msg and "top of the hull at Y = 0.5 m" in msg and "<= -3.5 m" in msg
    platform(**{"initial.y": -3.5})                                       # its top at the surface
    # lying nearly flat (roll 1.5 rad), the hull reaches 0.5 m above its CB
    top = 3.5 * math.cos(1.5) + 0.25 * math.sin(1.5)
    platform(**{"initial.y": -1.01 * top, "initial.roll": 1.5})
    with pytest.raises(PlatformError, match=r"initial.roll = 1.5 rad"):
        platform(**{"initial.y": -0.99 * top, "initial.roll": 1.5})
    with pytest.raises(PlatformError, match=r"initial.pitch = -1.5 rad"):
        platform(**{"initial.y": -0.99 * top, "initial.pitch": -1.5})


def test_rotor_hub_above_the_sea_surface_is_refused():
    """The hull submerged (lying flat, its top 0.5 m above the CB at 1 m depth), the hub on a strut
    pointing up out of the water."""
    over = {"initial.y": -1.0, "initial.roll": 1.5, "rotor_location.z": -3.0}
    with pytest.raises(PlatformError) as err:
        platform(**over)
    msg = str(err.value)
    assert "rotor hub at Y = " in msg and "rotor_location = (0.6, 0, -3) m" in msg and "initial.y = -1 m" in msg
    platform(**dict(over, **{"initial.y": -3.5}))


def test_mass_at_or_below_zero_is_still_refused_first():
    with pytest.raises(PlatformError, match="net_buoyancy"):
        platform(net_buoyancy=2e4, **{"rotor_location.x": 0.0})


# -- rotor ------------------------------------------------------------------------------------
@pytest.mark.parametrize("axis", [(0.0, 0.0, 0.0), (1e-13, 0.0, 0.0), (math.nan, 0.0, 0.0), (1.0, math.inf, 0.0),
                                  (2.0, 0.0, 0.0), (0.0, 0.5, 0.0), (1.0, 1.0, 0.0)])
def test_shaft_axis_that_is_not_a_unit_vector_is_refused(axis):
    m = RotorModel.from_parameters(ROTOR)
    a = np.array(axis)
    with pytest.raises(RotorError, match=r"input shaft_axis = \(.*\) has length .*unit vector") as err:
        m.outputs(0.0, a, np.zeros(3))
    assert f"within {AXIS_TOLERANCE:g} of 1" in str(err.value)
    with pytest.raises(RotorError, match="shaft_axis"):
        m.step(0.0, a, np.zeros(3), 0.05, np.zeros(3))


def test_shaft_axis_near_unit_length_is_normalised():
    m = RotorModel.from_parameters(ROTOR)
    for axis in ([1.0, 0.0, 0.0], [1.005, 0.0, 0.0], [0.3, 0.0, -0.95], [0.6, 0.8, 0.0], [0.707, 0.707, 0.0]):
        a = np.array(axis)
        out = m.outputs(0.0, a, np.zeros(3))
        np.testing.assert_allclose(out["moment"], out["torque"] * a / np.linalg.norm(a), rtol=1e-15)
        mean = m.step(0.0, a, np.zeros(3), 0.05)["moment_mean"]
        np.testing.assert_allclose(mean / np.linalg.norm(mean), a / np.linalg.norm(a), rtol=1e-15)


# -- through the FMUs -------------------------------------------------------------------------
# the rotors (the paper's and the physical turbine): the parameters that give a moment after one
# step from rest, and a moment_mean component that a unit axis along it then exceeds (N.m)
ROTORS = {"Rotor": ({}, 100.0), "Turbine": ({"initial_rotor_speed": 4.0}, 5.0)}


@pytest.mark.fmu
@pytest.mark.parametrize("model", ROTORS)
def test_rotor_fmu_refuses_a_zero_shaft_axis_at_initialisation(built, model):
    from umpcosim.fmu import FMICallException, FmuInstance
    with FmuInstance(built[model], "rotor") as f:
        f.initialise(inputs={"shaft_axis.x": 0.0})
        problem = f.problem()
        assert problem.startswith("[error]") and "shaft_axis = (0, 0, 0)" in problem, f.messages
        f.set("shaft_axis.x", 1.0)                   # refused at initialisation: stays refused
        with pytest.raises(FMICallException) as err:
            f.fmu.doStep(0.0, 0.05)
        assert err.value.status == 2
        assert "step at t = 0 s refused" in f.problem() and "shaft_axis" in f.problem()


@pytest.mark.fmu
@pytest.mark.parametrize("model", ROTORS)
def test_rotor_fmu_refuses_a_step_with_a_zero_shaft_axis_and_goes_on_after(built, model):
    from umpcosim.fmu import FMICallException, FmuInstance
    params, least = ROTORS[model]
    with FmuInstance(built[model], "rotor") as f:
        f.initialise(params)
        f.fmu.doStep(0.0, 0.05)
        before = f.get_vector("moment_mean")
        f.set_vector("shaft_axis", [0.0, 0.0, 0.0])
        with pytest.raises(FMICallException) as err:
            f.fmu.doStep(0.05, 0.05)
        assert err.value.status == 2                 # discard, not error: the next input may be good
        problem = f.problem()
        assert problem.startswith("[discard]") and "shaft_axis = (0, 0, 0)" in problem, f.messages
        assert np.isfinite(f.get_vector("moment")).all()
        assert (f.get_vector("moment_mean") == before).all()
        f.set_vector("shaft_axis", [0.6, 0.8, 0.0])   # turned 53 deg from the current: u_a = 0.6 U
        f.fmu.doStep(0.05, 0.05)
        m = f.get_vector("moment_mean")
        assert m[2] == 0.0 and m[1] == pytest.approx(m[0] * 0.8 / 0.6, rel=1e-12)   # about the new axis
        assert np.linalg.norm(m) > least * (0.36 if model == "Rotor" else 1.0)   # the Rotor's: (0.6)^2 of its torque


@pytest.mark.fmu
@pytest.mark.parametrize("model", ROTORS)
def test_rotor_fmu_restores_a_state_saved_with_a_zero_shaft_axis(built, model):
    """The axis is refused for the step, not the state: a state saved while the input was zero
    is set again (setFMUstate checks its arrays against initial_state's) and steps once the
    input is a unit vector again."""
    from umpcosim.fmu import FmuInstance
    params, least = ROTORS[model]
    with FmuInstance(built[model], "rotor") as f:
        f.initialise(params)
        f.fmu.doStep(0.0, 0.05)
        f.set_vector("shaft_axis", [0.0, 0.0, 0.0])
        state = f.fmu.getFMUstate()
        restored = f.fmu.deSerializeFMUstate(f.fmu.serializeFMUstate(state))
        f.fmu.setFMUstate(restored)
        assert not any(m.startswith("[error]") for m in f.messages), f.messages
        f.set_vector("shaft_axis", [1.0, 0.0, 0.0])
        f.fmu.doStep(0.05, 0.05)
        assert f.get("moment_mean.x") > least
        for s in (state, restored):
            f.fmu.freeFMUstate(s)


@pytest.mark.fmu
@pytest.mark.parametrize("params, inputs, names", [
    ({"anchor.y": -40.0}, {}, ("anchor.y = -40 m", "seabed_depth = 33.5 m")),
    ({}, {"fairlead.y": -40.0}, ("fairlead.y = -40 m", "seabed_depth = 33.5 m")),
    ({}, {"fairlead.x": 45.0}, ("length = 20 m", "strain limit 1", "less than 40 m")),
    ({}, {"fairlead.y": math.nan}, ("fairlead.y = nan",)),
], ids=["anchor-below-seabed", "fairlead-below-seabed", "out-of-reach", "nan-fairlead"])
def test_cable_fmu_refuses_at_initialisation(built, params, inputs, names):
    from umpcosim.fmu import FMICallException, FmuInstance
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise(params, inputs=inputs)
        problem = f.problem()                        # logged before any step
        assert problem.startswith("[error]") and all(n in problem for n in names), f.messages
        with pytest.raises(FMICallException):
            f.fmu.doStep(0.0, 0.05)
        assert "refused" in f.problem()


@pytest.mark.fmu
def test_cable_fmu_checks_the_fairlead_only_when_initialisation_ends(built):
    """Outputs read in initialisation mode (the master reads top_node_mass before it has set the
    fairlead) are computed from the fairlead as it is then; the check is on the final one."""
    from umpcosim.fmu import FmuInstance
    with FmuInstance(built["Cable"], "cable") as f:
        f.fmu.setupExperiment(startTime=0.0)
        for k, v in {"anchor.y": -10.0, "seabed_depth": 10.0}.items():
            f.set(k, v)
        f.fmu.enterInitializationMode()              # the default fairlead, -13.5 m: below this seabed
        assert f.get("top_node_mass") == pytest.approx(PLATFORM["top_node_mass"], rel=1e-12)
        f.set("fairlead.y", -5.0)
        f.fmu.exitInitializationMode()
        assert not any(m.startswith("[error]") for m in f.messages), f.messages
        f.fmu.doStep(0.0, 0.05)


# -- through the master and the CLI -----------------------------------------------------------
@pytest.mark.fmu
def test_run_refuses_an_anchor_below_the_seabed_at_t0(tmp_path):
    from umpcosim.master import SimulationError
    from umpcosim.runner import run_case
    with pytest.raises(SimulationError) as err:
        run_case(sets=["cable.anchor.y=-40"], stop_time=0.1, plots=False, out=tmp_path, progress=False)
    msg = str(err.value)
    assert msg == ("cable at t = 0 s: anchor.y = -40 m is below the seabed "
                   "(seabed_depth = 33.5 m: anchor.y must be >= -33.5 m)")
    assert not (tmp_path / "results.csv").exists()   # refused at initialisation, before the first row


@pytest.mark.fmu
@pytest.mark.parametrize("sets, unit, names", [
    # the fairlead on a strut below the hull, so that the hull is clear of the seabed and the line's top is not
    (["cable.seabed_depth=20", "cable.anchor.y=-20", "platform.initial.y=-16", "platform.fairlead_location.y=-5"],
     "cable", ("fairlead.y = -21 m", "seabed_depth = 20 m")),
    (["cable.anchor.x=50"], "cable", ("length = 20 m", "from the anchor at (50, -33.5, 0) m")),
    # the platform's refusal leaves its outputs unset (a zero shaft axis, a fairlead at 0): the
    # master names the platform, not the rotor or cable that saw those
    (["platform.rotor_location.x=0.1"], "platform", ("rotor_location = (0.1, 0, 0) m", "inside the hull")),
    (["platform.initial.y=-2"], "platform", ("initial.y = -2 m", "above the sea surface")),
    (["platform.initial.y=-31"], "platform", ("initial.y = -31 m", "bottom of the hull at Y = -34.5 m",
                                              "below the seabed (seabed_depth = 33.5 m", "initial.y must be >= -30 m")),
    # the Cable's seabed is the Platform's (runner.linked): 1 m deeper, that pose is clear of it
    (["cable.seabed_depth=32", "cable.anchor.y=-32", "platform.initial.y=-28.51"], "platform",
     ("initial.y = -28.51 m", "seabed_depth = 32 m", "initial.y must be >= -28.5 m")),
    (["platform.inertia.yy=20000"], "platform", ("inertia.yy = 20000 kg.m2",)),
], ids=["fairlead-below-seabed", "out-of-reach", "rotor-in-hull", "hull-above-surface", "hull-below-seabed",
        "hull-below-the-cables-seabed", "inertia"])
def test_run_refuses_at_t0_naming_the_unit_and_the_variables(tmp_path, sets, unit, names):
    from umpcosim.master import SimulationError
    from umpcosim.runner import run_case
    with pytest.raises(SimulationError) as err:
        run_case(sets=sets, stop_time=0.1, plots=False, out=tmp_path, progress=False)
    msg = str(err.value)
    assert msg.startswith(f"{unit} at t = 0 s: ") and all(n in msg for n in names), msg
    assert "step" not in msg
    assert not (tmp_path / "results.csv").exists()


@pytest.mark.fmu
def test_cli_prints_one_line_and_exits_2(tmp_path, capsys):
    from umpcosim.cli import main
    assert main(["run", "--set", "cable.anchor.y=-40", "--stop-time", "0.1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("umpcosim: error: cable at t = 0 s: anchor.y = -40 m is below the seabed "
                   "(seabed_depth = 33.5 m: anchor.y must be >= -33.5 m)")


@pytest.mark.fmu
@pytest.mark.parametrize("sets", [[], ["cable.anchor.y=-22", "cable.seabed_depth=22"],
                                  ["platform.initial.y=-29.999"], ["seabed_depth=32", "cable.anchor.y=-32",
                                                                   "platform.initial.y=-28.499"]],
                         ids=["default", "slack", "hull-1mm-above-the-seabed", "hull-1mm-above-a-shallower-seabed"])
def test_legitimate_setups_still_initialise(tmp_path, sets):
    from umpcosim.runner import run_case
    s = run_case(sets=sets, stop_time=0.1, plots=False, out=tmp_path, progress=False)
    assert s["stop_time"] == pytest.approx(0.1)


def test_the_platforms_seabed_follows_the_cables_and_a_contradiction_is_refused():
    """The Platform's seabed_depth is the Cable's (runner.linked): set on either, both get it; set
    on both to different values, the run is refused naming both."""
    from umpcosim import runner
    from umpcosim.master import SimulationError
    system = runner.ssp.read_ssd(runner.SSP_DIR)
    for sets in (["cable.seabed_depth=40"], ["platform.seabed_depth=40"], ["seabed_depth=40"]):
        p = runner.overrides(system, runner.DEFAULT_CASE, sets)
        assert p["platform"]["seabed_depth"] == 40.0 and p["cable"]["seabed_depth"] == 40.0, sets
    assert "seabed_depth" not in runner.overrides(system, runner.DEFAULT_CASE, None).get("platform", {})
    with pytest.raises(SimulationError) as err:
        runner.overrides(system, runner.DEFAULT_CASE, ["platform.seabed_depth=30", "cable.seabed_depth=31"])
    assert str(err.value) == ("platform.seabed_depth = 30.0 and cable.seabed_depth = 31.0: they are one seabed; "
                              "give them one value (a bare seabed_depth=VALUE sets both)")
    bridle = runner.ssp.read_ssd(runner.system_folder("paper", "bridle"))      # the platform and two lines
    with pytest.raises(SimulationError) as err:
        runner.overrides(bridle, runner.DEFAULT_CASE, ["platform.seabed_depth=30", "cable2.seabed_depth=31"])
    assert str(err.value) == ("platform.seabed_depth = 30.0 and cable2.seabed_depth = 31.0: they are one seabed; "
                              "give them one value (a bare seabed_depth=VALUE sets all of them)")
    p = runner.overrides(bridle, runner.DEFAULT_CASE, ["cable2.seabed_depth=40"])
    assert [p[i]["seabed_depth"] for i in ("platform", "cable", "cable2")] == [40.0] * 3
