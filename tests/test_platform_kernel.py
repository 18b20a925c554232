"""The platform kernel against an independent, plain matrix form of docs/physics.md sections 2-5 and 8.

`PlatformModel.derivative` is written on floats for speed; tests/oracles.py assembles the same
equation of motion again from full 6x6 matrices, Fossen's m2c and a strip-by-strip loop, with its
own strip centres and SciPy's rotation, and the two are compared.
"""
import numpy as np
import pytest

from umpcosim.physics import interface
from oracles import platform_derivative, rotation
from umpcosim.physics.platform import PlatformError, PlatformModel


@pytest.mark.parametrize("seed", range(6))
def test_derivative_matches_matrix_form(seed):
    rng = np.random.default_rng(seed)
    p = interface.parameters(interface.PLATFORM)
    p["cd_normal"] = 0.85 if seed % 2 else 0.0168
    p["added_mass.l55"] = 3.0 * (seed % 3)
    model = PlatformModel.from_parameters(p)
    state = np.concatenate((rng.normal(size=3), rng.uniform(-0.5, 0.5, 3), rng.normal(scale=0.3, size=6)))
    loads = rng.normal(scale=300.0, size=9)
    np.testing.assert_allclose(model.derivative(state, loads), platform_derivative(p, state, loads),
                               rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_derivative_matches_matrix_form_away_from_the_defaults(seed):
    """As above with every parameter the derivative reads moved from its default (the CG, the
    fairlead and the hub off every axis, xx != zz, a current against X, another hull, water and
    gravity), so that a term that vanishes at a default value cannot pass unseen."""
    rng = np.random.default_rng(100 + seed)
    p = interface.parameters(interface.PLATFORM)
    p.update({"water_density": 1010.0, "gravity": 9.7, "current_speed": -0.4 if seed % 2 else 0.9,
              "length": 6.2, "diameter": 0.55, "displaced_volume": 1.45, "net_buoyancy": 800.0,
              "cg.x": 0.03, "cg.y": -1.2, "cg.z": -0.04, "inertia.xx": 4800.0, "inertia.yy": 45.0,
              "inertia.zz": 4830.0, "added_mass.l11": 1250.0, "added_mass.l22": 20.0,
              "added_mass.l44": 2900.0, "added_mass.l55": 2.5, "cd_normal": 0.6, "cd_axial": 0.45,
              "spin_damping": 7.0, "rotor_location.x": 0.55, "rotor_location.y": 0.3,
              "rotor_location.z": -0.2, "fairlead_location.x": 0.1, "fairlead_location.y": 0.2,
              "fairlead_location.z": -0.15, "top_node_mass": 0.9})
    model = PlatformModel.from_parameters(p)
    state = np.concatenate((rng.normal(size=3), rng.uniform(-1.2, 1.2, 3), rng.normal(scale=0.3, size=6)))
    loads = rng.normal(scale=300.0, size=9)
    np.testing.assert_allclose(model.derivative(state, loads), platform_derivative(p, state, loads),
                               rtol=1e-11, atol=1e-12)


def test_equilibrium_at_rest_without_loads_and_zero_net_buoyancy():
    p = dict(interface.parameters(interface.PLATFORM), net_buoyancy=0.0, current_speed=0.0)
    model = PlatformModel.from_parameters(p)
    np.testing.assert_allclose(model.derivative(model.initial, np.zeros(9)), 0.0, atol=1e-14)


def test_mass_must_stay_positive():
    p = dict(interface.parameters(interface.PLATFORM), net_buoyancy=2e4)
    with pytest.raises(PlatformError, match="net_buoyancy"):
        PlatformModel.from_parameters(p)


def test_kinematics_of_fairlead_and_hub():
    p = interface.parameters(interface.PLATFORM)
    model = PlatformModel.from_parameters(p)
    state = np.zeros(12)
    state[:3] = [1.0, -13.5, 0.2]
    state[4] = np.pi / 2          # yaw 90 deg: body x points to inertial -Z
    state[10] = 0.1               # spin about the long axis
    k = model.kinematics(state)
    np.testing.assert_allclose(k["hub"], [1.0, -13.5, 0.2 - 0.6], atol=1e-14)
    np.testing.assert_allclose(k["shaft_axis"], [0, 0, -1], atol=1e-15)
    # hub velocity = w x r_hub in the inertial frame: (0, 0.1, 0) x (0, 0, -0.6) = (-0.06, 0, 0)
    np.testing.assert_allclose(k["hub_velocity"], [-0.06, 0, 0], atol=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_kinematics_match_the_matrix_formulas(seed):
    """The compiled kinematics against R v, X + R r, R (v + w x r), R e_x, R w with NumPy."""
    rng = np.random.default_rng(seed)
    p = interface.parameters(interface.PLATFORM)
    p.update({"fairlead_location.x": 0.25, "fairlead_location.z": 0.1, "rotor_location.y": 0.4})
    model = PlatformModel.from_parameters(p)
    state = rng.normal(size=12)
    R = rotation(*state[3:6])
    pos, v, w = state[:3], state[6:9], state[9:12]
    k = model.kinematics(state)
    rc = np.array([p[f"fairlead_location.{a}"] for a in "xyz"])
    rr = np.array([p[f"rotor_location.{a}"] for a in "xyz"])
    expected = {"velocity": R @ v, "fairlead": pos + R @ rc, "fairlead_velocity": R @ (v + np.cross(w, rc)),
                "hub": pos + R @ rr, "hub_velocity": R @ (v + np.cross(w, rr)), "shaft_axis": R[:, 0],
                "angular_velocity_inertial": R @ w}
    assert set(k) == set(expected)
    for name, value in expected.items():
        np.testing.assert_allclose(k[name], value, rtol=1e-13, atol=1e-13, err_msg=name)


def test_kinematic_outputs_are_the_derivatives_of_their_integrals():
    """Along a tumbling trajectory (an off-axis force and a moment about all three axes, loads
    held), each rate output equals the central difference of the quantity it is the rate of:
    fairlead_velocity of fairlead, fairlead_acceleration (the step's end value) of
    fairlead_velocity, hub_velocity of hub, velocity of the CB position, and the inertial angular
    velocity turning the shaft axis (d/dt e = w x e). A central difference over +-h is exact to
    O(h^2): at h = 1e-3 s and rates of order 1 the mismatch must stay below 1e-4 of the signal."""
    p = interface.parameters(interface.PLATFORM)
    p.update({"fairlead_location.x": 0.25, "fairlead_location.z": 0.1})
    model = PlatformModel.from_parameters(p)
    # the rotor's force and moment are held in the body frame over a step and re-read at the next,
    # so across steps they are piecewise: the continuous inertial load is the cable's
    loads = np.array([300.0, 800.0, -200.0, 0.0, 0.0, 0.0, 80.0, -120.0, 150.0])
    h, n = 1e-3, 3000
    x = model.initial.copy()
    rows = []
    for _ in range(n):
        x, acc = model.step(x, loads, h)
        k = model.kinematics(x)
        rows.append({**k, "x": x[:3].copy(), "fairlead_acceleration": acc[0]})
    series = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    assert np.ptp(np.array([r["shaft_axis"] for r in rows]), axis=0).max() > 0.5     # it does tumble

    def check(rate, of):
        d = (series[of][2:] - series[of][:-2]) / (2 * h)
        got = series[rate][1:-1]
        scale = np.abs(got).max()
        assert np.abs(d - got).max() <= 1e-4 * max(scale, 1.0), (rate, of, np.abs(d - got).max(), scale)

    check("fairlead_velocity", "fairlead")
    check("fairlead_acceleration", "fairlead_velocity")
    check("hub_velocity", "hub")
    check("velocity", "x")
    e = series["shaft_axis"]
    de = (e[2:] - e[:-2]) / (2 * h)
    np.testing.assert_allclose(de, np.cross(series["angular_velocity_inertial"][1:-1], e[1:-1]), atol=1e-4)
