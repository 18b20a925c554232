"""Each declared parameter moved away from its default changes the output it drives by what the
equations of docs/physics.md say, computed here by hand: a parameter left at a
default of 1, 0 or U0 hides a missing factor, an ignored phase or a dropped speed ratio.

Kernel level (no FMU): the platform's accelerations at rest against Newton-Euler written out
(tests/oracles.py), the line's force at the fairlead against the straight line's tension and wet
weight, the rotor's loads against eqs. (9)-(11) at U != U0 with a phase, a negative inflow, the
turbine's steady power against 1/2 rho A U^3 Cp and its spin-up against the J scaling law.
tests/test_parameter_coverage.py names, for every parameter, the test that exercises it.
"""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from oracles import newton_euler_at_rest_residual
from umpcosim.packed import interface
from umpcosim.packed.physics.cable import CableModel
from umpcosim.packed.physics.platform import PlatformModel
from umpcosim.packed.physics.rotor import RotorModel
from umpcosim.packed.physics.turbine import TurbineModel

PLATFORM = interface.parameters(interface.PLATFORM)
CABLE = interface.parameters(interface.CABLE)
ROTOR = interface.parameters(interface.ROTOR)
TURBINE = interface.parameters(interface.TURBINE)
X = np.array([1.0, 0.0, 0.0])
ZERO = np.zeros(3)


def rest(y=-13.5):
    return np.array([0.0, y, 0.0, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0], dtype=float)


# -- platform ------------------------------------------------------------------------------------
# every mass, geometry and environment parameter away from its default (negative net buoyancy:
# the platform sinks; a CG off every axis; the rotor hub on a strut)
MOVED = {"water_density": 1000.0, "gravity": 9.5, "current_speed": 0.8, "length": 5.0, "diameter": 0.6,
         "displaced_volume": 2.0, "net_buoyancy": -500.0, "cg.x": 0.05, "cg.y": -0.9, "cg.z": 0.1,
         "inertia.xx": 4000.0, "inertia.yy": 60.0, "inertia.zz": 4050.0, "added_mass.l11": 900.0,
         "added_mass.l22": 30.0, "added_mass.l44": 1500.0, "added_mass.l55": 7.0, "cd_normal": 0.5,
         "rotor_location.x": 0.7, "rotor_location.y": 0.2, "rotor_location.z": -0.4, "fairlead_location.x": 0.1,
         "fairlead_location.y": -0.3, "fairlead_location.z": 0.2, "top_node_mass": 3.0}


def test_platform_at_rest_in_a_current_accelerates_as_newton_euler_by_hand():
    """Level and at rest in the current U: every strip sees U across it, so the hull's drag is
    1/2 rho Cd_n D L U^2 along x and no moment (the strips are symmetric about the CB); the
    buoyancy-minus-weight N acts at the CB, the weight (rho V - N/g) g at the CG; the rotor's
    force acts at the hub, its moment about it, the cable's force at the fairlead."""
    p = dict(PLATFORM, **MOVED)
    m = PlatformModel.from_parameters(p)
    f_cable, f_rotor, m_rotor = np.array([30.0, -200.0, 40.0]), np.array([-20.0, 10.0, 80.0]), np.array([5.0, -3.0, 7.0])
    d = m.derivative(rest(), np.concatenate([f_cable, f_rotor, m_rotor]))
    drag = 0.5 * 1000.0 * 0.5 * 0.6 * 5.0 * 0.8**2                       # 480 N
    mass = 1000.0 * 2.0 + 500.0 / 9.5
    r_g, r_r, r_c = np.array([0.05, -0.9, 0.1]), np.array([0.7, 0.2, -0.4]), np.array([0.1, -0.3, 0.2])
    up = np.array([0.0, 1.0, 0.0])
    tau = np.concatenate([[drag, -500.0, 0.0] + f_cable + f_rotor,
                          np.cross(r_c, f_cable) + np.cross(r_r, f_rotor) + m_rotor - mass * 9.5 * np.cross(r_g, up)])
    np.testing.assert_allclose(newton_euler_at_rest_residual(p, d[6:], tau), 0.0, atol=1e-9 * np.abs(tau).max())
    assert np.all(np.abs(d[6:]) > 1e-4)                                   # every DOF is driven


def test_axial_drag_and_spin_damping_by_hand():
    """Moving along its axis at v (no current), the hull meets 1/2 rho pi D^2/4 Cd_a |v| v against
    it (no cross-flow, no Coriolis term: everything is along y); spinning about its axis at w_y it
    meets -spin_damping w_y (the strips see no cross-flow)."""
    p = dict(PLATFORM, current_speed=0.0, diameter=0.6, cd_axial=0.7, spin_damping=12.0, water_density=1000.0,
             **{"inertia.yy": 50.0, "added_mass.l55": 7.0})
    m = PlatformModel.from_parameters(p)
    for v in (0.9, -0.9):                                                 # the drag is odd in v
        x = rest()
        x[7] = v
        d = m.derivative(x, np.zeros(9))
        fy = -0.5 * 1000.0 * math.pi * 0.36 / 4 * 0.7 * abs(v) * v
        tau = np.array([0.0, p["net_buoyancy"] + fy, 0.0, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(newton_euler_at_rest_residual(p, d[6:], tau), 0.0, atol=1e-9 * abs(tau).max())
        assert d[1] == v                                                   # dY/dt, level
    x = rest()
    x[10] = 0.3
    d = m.derivative(x, np.zeros(9))
    tau = np.array([0.0, p["net_buoyancy"], 0.0, 0.0, -12.0 * 0.3, 0.0])
    np.testing.assert_allclose(newton_euler_at_rest_residual(p, d[6:], tau), 0.0, atol=1e-9 * abs(tau).max())
    assert d[10] == pytest.approx(-3.6 / 57.0, rel=1e-12)                # (Iyy + l55) dw/dt = -c w, r_g on y


def test_initial_pose_places_the_hub_and_fairlead_as_scipys_rotation_does():
    init = {"initial.x": 3.0, "initial.y": -20.0, "initial.z": -2.0, "initial.roll": 0.3, "initial.yaw": -0.7,
            "initial.pitch": 0.2}
    m = PlatformModel.from_parameters(dict(PLATFORM, **init, **{"fairlead_location.x": 0.25}))
    assert m.initial.tolist() == [3.0, -20.0, -2.0, 0.3, -0.7, 0.2] + [0.0] * 6
    rot = Rotation.from_euler("YZX", [-0.7, 0.2, 0.3]).as_matrix()       # R_y(yaw) R_z(pitch) R_x(roll)
    kin = m.kinematics(m.initial)
    np.testing.assert_allclose(kin["hub"], [3.0, -20.0, -2.0] + rot @ [0.6, 0.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(kin["fairlead"], [3.0, -20.0, -2.0] + rot @ [0.25, 0.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(kin["shaft_axis"], rot[:, 0], rtol=0, atol=1e-15)


# -- cable ---------------------------------------------------------------------------------------
def test_straight_line_force_with_every_line_parameter_moved():
    """A straight line at rest without current pulls the fairlead with its tension EA (d/L - 1)
    towards the anchor plus half its top segment's wet weight (mu - rho pi d^2/4) g L/n/2 down;
    its top node carries l0/2 (mu + Ca_n rho A). Moving the fairlead along the line at s adds
    BA s / l0 to the tension (BA in N.s, or -z of critical: z l0 sqrt(EA mu))."""
    over = {"length": 30.0, "segments": 10, "mass_per_length": 2.0, "diameter": 0.01, "youngs_modulus": 1e9,
            "water_density": 1000.0, "gravity": 9.7, "current_speed": 0.0, "anchor.x": 1.0, "anchor.y": -40.0,
            "anchor.z": 2.0, "seabed_depth": 45.0, "ca_normal": 0.8, "internal_damping": 50.0}
    m = CableModel.from_parameters(dict(CABLE, **over))
    anchor, top = np.array([1.0, -40.0, 2.0]), np.array([3.0, -10.0, -1.0])
    area = math.pi * 0.01**2 / 4
    ea, l0 = 1e9 * area, 3.0
    d = float(np.linalg.norm(top - anchor))
    e = (anchor - top) / d
    weight = np.array([0.0, -(2.0 - 1000.0 * area) * 9.7 * l0 / 2, 0.0])
    r = m.straight_line(top)
    force, tension, _ = m.fairlead_force(top, ZERO, r, np.zeros_like(r))
    np.testing.assert_allclose(force, ea * (d / 30.0 - 1.0) * e + weight, rtol=1e-9)
    assert m.top_node_mass == pytest.approx(l0 / 2 * (2.0 + 0.8 * 1000.0 * area), rel=1e-12)
    for damping, ba in ((50.0, 50.0), (-0.3, 0.3 * l0 * math.sqrt(ea * 2.0))):
        m = CableModel.from_parameters(dict(CABLE, **dict(over, internal_damping=damping, cd_tangential=0.0)))
        s = 0.2                                                            # away from the anchor, along the line
        force, _, _ = m.fairlead_force(top, -s * e, r, np.zeros_like(r))
        np.testing.assert_allclose(force, (ea * (d / 30.0 - 1.0) + ba * s / l0) * e + weight, rtol=1e-9)


def test_drag_on_the_top_half_segment_by_hand():
    """A horizontal line at rest across a current U along its normal: the top node's half segment
    takes 1/2 rho d Cd_n U^2 l0/2 downstream; moving along the line at s, the tangential drag
    at the mean velocity of its ends, s/2 (docs/physics.md 7), 1/2 rho pi d Cd_t (s/2)^2 l0/2 opposes
    the motion."""
    over = {"length": 10.0, "segments": 10, "current_speed": 0.0, "water_density": 1000.0, "gravity": 9.81,
            "anchor.x": 0.0, "anchor.y": -20.0, "anchor.z": 0.0, "cd_normal": 1.5, "cd_tangential": 0.05,
            "mass_per_length": 1000.0 * math.pi * 0.008**2 / 4, "internal_damping": 0.0}   # neutrally buoyant
    top = np.array([0.0, -20.0, 10.0])                                   # the line along z, unstretched
    m = CableModel.from_parameters(dict(CABLE, **dict(over, current_speed=0.7)))
    r = m.straight_line(top)
    force, _, _ = m.fairlead_force(top, ZERO, r, np.zeros_like(r))
    np.testing.assert_allclose(force, [0.5 * 1000.0 * 0.008 * 1.5 * 0.49 * 0.5, 0.0, 0.0], rtol=1e-9, atol=1e-12)
    m = CableModel.from_parameters(dict(CABLE, **over))
    force, _, _ = m.fairlead_force(top, np.array([0.0, 0.0, 0.4]), r, np.zeros_like(r))
    # the segment moves at the mean of its ends' velocities, 0.2 m/s, along itself; BA = 0
    t_drag = 0.5 * 1000.0 * math.pi * 0.008 * 0.05 * 0.2**2 * 0.5
    np.testing.assert_allclose(force, [0.0, 0.0, -t_drag], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("along", ["vertical", "horizontal"])
def test_node_acceleration_under_its_wet_weight_by_hand(along):
    """An unstretched straight line at rest without current: the free nodes carry equal tensions
    on both sides, so each accelerates under its wet weight alone, through its mass and the
    added mass along the line (Ca_t) or across it (Ca_n): a_Y = -(mu - rho A) g / (mu + rho A Ca)."""
    over = {"current_speed": 0.0, "ca_normal": 1.3, "ca_tangential": 0.5, "mass_per_length": 1.5,
            "anchor.x": 0.0, "anchor.y": -33.5 if along == "vertical" else -20.0, "anchor.z": 0.0}
    m = CableModel.from_parameters(dict(CABLE, **over))
    top = np.array([0.0, -13.5, 0.0]) if along == "vertical" else np.array([0.0, -20.0, 20.0])
    r = m.straight_line(top)
    area = math.pi * 0.008**2 / 4
    ca = 0.5 if along == "vertical" else 1.3
    a_y = -(1.5 - 1025.0 * area) * 9.81 / (1.5 + 1025.0 * area * ca)
    acc = m.acceleration(top, ZERO, r, np.zeros_like(r))
    np.testing.assert_allclose(acc, np.tile([0.0, a_y, 0.0], (m.n - 1, 1)), rtol=1e-9, atol=1e-12)


def test_seabed_depth_sets_where_the_contact_starts():
    """A free node 1 cm below Y = -seabed_depth, at rest, is pushed up by MoorDyn's contact law,
    kBot d l0 depth with kBot = 3e6 Pa/m (docs/physics.md 7); 1 cm above it, by nothing."""
    rr = np.array([[0.0, -13.0, 0.0], [0.0, -14.0, 0.0], [0.0, -15.0, 0.0]])
    vv = np.zeros_like(rr)
    forces = {}
    for depth in (13.99, 14.01, 1000.0):
        m = CableModel.from_parameters(dict(CABLE, seabed_depth=depth, **{"anchor.y": -13.5}))
        forces[depth] = m.segment_loads(rr, vv).force
    np.testing.assert_array_equal(forces[14.01], forces[1000.0])
    extra = forces[13.99] - forces[1000.0]
    assert extra[1, 1] == pytest.approx(3e6 * 0.008 * 1.0 * 0.01, rel=1e-6)
    extra[1, 1] = 0.0
    assert np.abs(extra).max() == 0.0


# -- rotor ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rotor_loads_at_another_speed_with_a_phase(sign):
    """Eqs. (9)-(11), docs/physics.md 6.2: T = T0 s (1 + a_T sin 2 pi f tau), Q = Q0 s (1 + a_Q
    sin(2 pi f tau + phi)), s = (u/U0)|u/U0|, tau = travel/U0, power = Q omega0 u/U0; with the
    shaft against the current (sign -1) the inflow is -U and s < 0."""
    over = {"current_speed": 0.3, "reference_speed": 0.6, "mean_thrust": 200.0, "mean_torque": -50.0,
            "thrust_ripple": 0.3, "torque_ripple": 0.5, "ripple_frequency": 0.4, "ripple_phase": math.pi / 2,
            "rotor_speed": 2.0}
    m = RotorModel.from_parameters(dict(ROTOR, **over))
    axis = sign * X
    for travel in (0.0, 0.2, 0.375, 1.1):
        tau = travel / 0.6
        s = sign * 0.25
        thrust = 200.0 * s * (1 + 0.3 * math.sin(2 * math.pi * 0.4 * tau))
        torque = -50.0 * s * (1 + 0.5 * math.cos(2 * math.pi * 0.4 * tau))     # sin(x + pi/2) = cos x
        out = m.outputs(travel, axis, ZERO)
        assert out["inflow_speed"] == pytest.approx(sign * 0.3, rel=1e-15)
        assert out["thrust"] == pytest.approx(thrust, rel=1e-12)
        assert out["torque"] == pytest.approx(torque, rel=1e-12)
        assert out["power"] == pytest.approx(torque * 2.0 * sign * 0.5, rel=1e-12)
        np.testing.assert_allclose(out["force"], thrust * axis, rtol=1e-12)
        np.testing.assert_allclose(out["moment"], torque * axis, rtol=1e-12)


# -- turbine -------------------------------------------------------------------------------------
def _run(m: TurbineModel, seconds: float, h: float = 0.05) -> dict:
    state = m.initial_state(X, ZERO)
    for _ in range(int(round(seconds / h))):
        state = m.advance(state, X, ZERO, ZERO, h)
    return m.outputs(state, X, ZERO)


def test_turbine_steady_power_with_its_parameters_moved():
    """Below rated power the rotor settles at the design tip-speed ratio lambda* = 5.8 of the
    default table (C_P = 0.4551): shaft power 1/2 rho pi R^2 U^3 C_P, electrical eta times it, rotor
    speed lambda* U / R; above rated the electrical power is the rated one and the shaft's that / eta."""
    over = {"water_density": 1000.0, "current_speed": 0.55, "rotor_diameter": 1.2, "generator_efficiency": 0.8,
            "rated_power": 500.0, "initial_rotor_speed": 2.0}
    out = _run(TurbineModel.from_parameters(dict(TURBINE, **over)), 10.0)
    power = 0.5 * 1000.0 * math.pi * 0.36 * 0.55**3 * 0.4551
    assert out["rotor_speed"] == pytest.approx(5.8 * 0.55 / 0.6, rel=1e-9)
    assert out["power"] == pytest.approx(power, rel=1e-9)
    assert out["electrical_power"] == pytest.approx(0.8 * power, rel=1e-9)
    out = _run(TurbineModel.from_parameters(dict(TURBINE, **dict(over, rated_power=30.0))), 40.0)
    assert out["electrical_power"] == pytest.approx(30.0, rel=1e-9)
    assert out["power"] == pytest.approx(30.0 / 0.8, rel=1e-9)


def test_turbine_spin_up_scales_with_the_rotor_inertia():
    """J dw/dt = Q_h(w) - Q_g(w) with a steady inflow: doubling J doubles the time, so the rotor
    speed at 2t with 2J is the one at t with J (and not the one at 2t)."""
    one = TurbineModel.from_parameters(dict(TURBINE, rotor_inertia=1.0))
    two = TurbineModel.from_parameters(dict(TURBINE, rotor_inertia=2.0))
    w1, w2 = _run(one, 0.4, h=0.01)["rotor_speed"], _run(two, 0.8, h=0.02)["rotor_speed"]
    assert w2 == pytest.approx(w1, rel=1e-6)
    assert abs(_run(one, 0.8, h=0.01)["rotor_speed"] - w1) > 0.1 * w1


def test_generator_torque_from_the_design_point_given():
    """Below rated power the generator holds Q_g = k w^2 with k = 1/2 rho pi R^5 Cp* / lambda*^3
    (docs/physics.md 15.3) for the design tip-speed ratio and power coefficient given."""
    over = {"design_tip_speed_ratio": 5.0, "design_power_coefficient": 0.3, "initial_rotor_speed": 3.0,
            "rotor_diameter": 1.2, "water_density": 1000.0, "rated_power": 1e6}
    m = TurbineModel.from_parameters(dict(TURBINE, **over))
    out = m.outputs(m.initial_state(X, ZERO), X, ZERO)
    k = 0.5 * 1000.0 * math.pi * 0.6**5 * 0.3 / 5.0**3
    assert out["rotor_speed"] == 3.0
    assert out["generator_torque"] == pytest.approx(k * 9.0, rel=1e-12)
    assert out["electrical_power"] == pytest.approx(0.9 * k * 27.0, rel=1e-12)


def test_turbine_inflow_without_the_hub_velocity():
    """relative_inflow = false (the default is true): the inflow along the shaft is the current's,
    U e_x, whatever the hub does; true: (U - v_hub) . e."""
    axis, hub = np.array([0.6, 0.8, 0.0]), np.array([-0.2, 0.1, 0.3])
    for relative, u in ((False, 0.514 * 0.6), (True, (0.514 + 0.2) * 0.6 - 0.1 * 0.8)):
        m = TurbineModel.from_parameters(dict(TURBINE, relative_inflow=relative, initial_rotor_speed=2.0))
        out = m.outputs(m.initial_state(axis, hub), axis, hub)
        assert out["inflow_speed"] == pytest.approx(u, rel=1e-14)
        assert out["tip_speed_ratio"] == pytest.approx(2.0 * 0.73 / u, rel=1e-12)
