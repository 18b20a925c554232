"""The platform kernel against an independent, plain matrix form of docs/physics.md sections 2-5 and 8.

`PlatformModel.derivative` is written on floats for speed; tests/oracles.py assembles the same
equation of motion again from full 6x6 matrices, Fossen's m2c and a strip-by-strip loop, with its
own strip centres and SciPy's rotation, and the two are compared.
"""
import numpy as np
import pytest

from umpcosim.packed import interface
from oracles import attachment_points, platform_derivative, platform_mass_matrices, rotation
from umpcosim.packed.physics import platform
from umpcosim.packed.physics.platform import PlatformError, PlatformModel


# mooring groups 2-4 at their own points, each with its own top-node mass, away from group 1 and
# from each other (a bridle's two points and two of a spread)
GROUPS = {"fairlead_location2.x": 0.3, "fairlead_location2.y": 2.5, "fairlead_location2.z": -0.2,
          "top_node_mass2": 0.8,
          "fairlead_location3.x": -0.25, "fairlead_location3.y": -2.0, "fairlead_location3.z": 0.15,
          "top_node_mass3": 1.7,
          "fairlead_location4.x": 0.05, "fairlead_location4.y": 0.4, "fairlead_location4.z": 0.35,
          "top_node_mass4": 0.35}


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
    p.update({"fairlead_location.x": 0.25, "fairlead_location.z": 0.1, "rotor_location.y": 0.4, **GROUPS})
    model = PlatformModel.from_parameters(p)
    state = rng.normal(size=12)
    R = rotation(*state[3:6])
    pos, v, w = state[:3], state[6:9], state[9:12]
    k = model.kinematics(state)
    rr = np.array([p[f"rotor_location.{a}"] for a in "xyz"])
    expected = {"velocity": R @ v, "hub": pos + R @ rr, "hub_velocity": R @ (v + np.cross(w, rr)),
                "shaft_axis": R[:, 0], "angular_velocity_inertial": R @ w}
    for g, rc in enumerate(attachment_points(p), start=1):
        suffix = "" if g == 1 else str(g)
        expected[f"fairlead{suffix}"] = pos + R @ rc
        expected[f"fairlead_velocity{suffix}"] = R @ (v + np.cross(w, rc))
    assert len(expected) == 7 + 2 * (interface.ATTACHMENTS - 1)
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
    p.update({"fairlead_location.x": 0.25, "fairlead_location.z": 0.1, **GROUPS})
    model = PlatformModel.from_parameters(p)
    # the rotor's force and moment are held in the body frame over a step and re-read at the next,
    # so across steps they are piecewise: the continuous inertial loads are the cables'
    loads = np.array([300.0, 800.0, -200.0, 0.0, 0.0, 0.0, 80.0, -120.0, 150.0,
                      0.0, 0.0, 0.0, 150.0, -100.0, -250.0, 0.0, -60.0, 0.0])
    h, n = 1e-3, 3000
    x = model.initial.copy()
    rows = []
    for _ in range(n):
        x, acc = model.step(x, loads, h)
        k = model.kinematics(x)
        rows.append({**k, "x": x[:3].copy(), "fairlead_acceleration": acc[0],
                     **{f"fairlead_acceleration{g}": acc[g - 1] for g in range(2, interface.ATTACHMENTS + 1)}})
    series = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    assert np.ptp(np.array([r["shaft_axis"] for r in rows]), axis=0).max() > 0.5     # it does tumble

    def check(rate, of):
        d = (series[of][2:] - series[of][:-2]) / (2 * h)
        got = series[rate][1:-1]
        scale = np.abs(got).max()
        assert np.abs(d - got).max() <= 1e-4 * max(scale, 1.0), (rate, of, np.abs(d - got).max(), scale)

    check("fairlead_velocity", "fairlead")
    check("fairlead_acceleration", "fairlead_velocity")
    for g in range(2, interface.ATTACHMENTS + 1):
        check(f"fairlead_velocity{g}", f"fairlead{g}")
        check(f"fairlead_acceleration{g}", f"fairlead_velocity{g}")
    check("hub_velocity", "hub")
    check("velocity", "x")
    e = series["shaft_axis"]
    de = (e[2:] - e[:-2]) / (2 * h)
    np.testing.assert_allclose(de, np.cross(series["angular_velocity_inertial"][1:-1], e[1:-1]), atol=1e-4)


@pytest.mark.parametrize("seed", range(4))
def test_forces_on_several_groups_give_the_matrix_forms_derivative(seed):
    """Cable forces on all four groups at their points (and every group's top-node mass) against
    the oracle's sum of f_k and r_k x f_k and its mass matrix with each point mass, at a moving,
    tilted state; then each group's force alone, so that a force put on the wrong point shows."""
    rng = np.random.default_rng(200 + seed)
    p = interface.parameters(interface.PLATFORM)
    p.update({"fairlead_location.x": 0.1, "fairlead_location.y": -0.3, "fairlead_location.z": 0.2, **GROUPS})
    model = PlatformModel.from_parameters(p)
    state = np.concatenate((rng.normal(size=3), rng.uniform(-0.6, 0.6, 3), rng.normal(scale=0.3, size=6)))
    loads = rng.normal(scale=300.0, size=platform.N_LOADS)
    np.testing.assert_allclose(model.derivative(state, loads), platform_derivative(p, state, loads),
                               rtol=1e-11, atol=1e-12)
    for g in range(2, interface.ATTACHMENTS + 1):
        alone = np.zeros(platform.N_LOADS)
        alone[9 + 3 * (g - 2):12 + 3 * (g - 2)] = loads[9 + 3 * (g - 2):12 + 3 * (g - 2)]
        got = model.derivative(state, alone)
        np.testing.assert_allclose(got, platform_derivative(p, state, alone), rtol=1e-11, atol=1e-12)
        # and the angular acceleration differs from that of the same force at group 1's point
        moved = np.zeros(platform.N_LOADS)
        moved[0:3] = alone[9 + 3 * (g - 2):12 + 3 * (g - 2)]
        assert np.abs(got[9:] - model.derivative(state, moved)[9:]).max() > 1e-3


def test_mass_matrix_carries_each_groups_top_node_at_its_point():
    """M_RB + M_1* and M_A of the model against the oracle's, with every group's top-node mass
    at its own point: M_1* = sum_k m_k [I, -S(r_k); S(r_k), -S(r_k)^2]."""
    p = interface.parameters(interface.PLATFORM)
    p.update(GROUPS)
    model = PlatformModel.from_parameters(p)
    mrb, m1, ma = platform_mass_matrices(p)
    np.testing.assert_allclose(model.m_body, mrb + m1, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(model.m_added, ma, rtol=0, atol=0)
    np.testing.assert_allclose(model.m_inv @ (mrb + m1 + ma), np.eye(6), atol=1e-12)
    assert model.top_node_masses.tolist() == [p["top_node_mass"], 0.8, 1.7, 0.35]
    assert model.r_fairleads.tolist() == [r.tolist() for r in attachment_points(p)]
    assert model.r_fairlead.tolist() == [0.0, 0.0, 0.0]
    # group 3's mass alone: its translational block is m_3 more, its coupling m_3 S(r_3)
    only3 = PlatformModel.from_parameters({**interface.parameters(interface.PLATFORM),
                                           **{k: v for k, v in GROUPS.items() if "3" in k}})
    base = PlatformModel.from_parameters(interface.parameters(interface.PLATFORM))
    diff = only3.m_body - base.m_body
    np.testing.assert_allclose(diff[:3, :3], 1.7 * np.eye(3), atol=1e-12)
    r3 = np.array([-0.25, -2.0, 0.15])
    np.testing.assert_allclose(diff[3:, :3] @ np.array([1.0, 0.0, 0.0]), 1.7 * np.cross(r3, [1.0, 0.0, 0.0]),
                               atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_each_groups_acceleration_is_the_rigid_body_formula(seed):
    """fairlead_accelerations (ATTACHMENTS, 3) against R [dv + dw x r + w x (v + w x r)] with the
    oracle's derivative, group by group; fairlead_acceleration is group 1's; step's second value
    is the same formula at the step's end, with RK4's last stage (its own derivative)."""
    rng = np.random.default_rng(300 + seed)
    p = interface.parameters(interface.PLATFORM)
    p.update({"fairlead_location.x": 0.25, "fairlead_location.z": -0.1, **GROUPS})
    model = PlatformModel.from_parameters(p)
    state = rng.normal(scale=0.5, size=12)
    loads = rng.normal(scale=300.0, size=platform.N_LOADS)
    d = platform_derivative(p, state, loads)
    R = rotation(*state[3:6])
    v, w, dv, dw = state[6:9], state[9:12], d[6:9], d[9:12]
    expected = np.array([R @ (dv + np.cross(dw, r) + np.cross(w, v + np.cross(w, r))) for r in attachment_points(p)])
    got = model.fairlead_accelerations(state, model.derivative(state, loads))
    assert got.shape == (interface.ATTACHMENTS, 3)
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10)
    np.testing.assert_array_equal(model.fairlead_acceleration(state, d), model.fairlead_accelerations(state, d)[0])
    assert np.abs(expected[2] - expected[0]).max() > 1e-2      # the groups do differ


def test_unconnected_groups_change_nothing_bit_for_bit():
    """Groups 2-4 with no force and no mass, wherever their points are, leave the single line's
    derivative, step and outputs identical to the last bit; a load vector of 9 is the one of 18
    with zeros after; and their outputs are their points' kinematics."""
    p = interface.parameters(interface.PLATFORM)
    single = PlatformModel.from_parameters(p)
    placed = PlatformModel.from_parameters({**p, **{k: v for k, v in GROUPS.items() if "top_node" not in k}})
    rng = np.random.default_rng(7)
    state = np.concatenate((rng.normal(size=3), rng.uniform(-0.5, 0.5, 3), rng.normal(scale=0.3, size=6)))
    loads9 = rng.normal(scale=300.0, size=9)
    loads = np.concatenate((loads9, np.zeros(platform.N_LOADS - 9)))
    d = single.derivative(state, loads9)
    np.testing.assert_array_equal(single.derivative(state, loads), d)
    np.testing.assert_array_equal(placed.derivative(state, loads), d)
    x1, acc1 = single.step(state, loads9, 0.05)
    x2, acc2 = placed.step(state, loads, 0.05)
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(acc1[0], acc2[0])
    out = np.empty(len(platform.OUTPUTS))
    placed.step_into(state, loads, 0.05, np.empty(12), np.empty((interface.ATTACHMENTS, 3)), out)
    ref = single.output_vector(x1, acc1)
    np.testing.assert_array_equal(out[:33], ref[:33])
    names = dict(zip(platform.OUTPUTS, out))
    k = placed.kinematics(x2)
    for g in range(2, interface.ATTACHMENTS + 1):
        np.testing.assert_array_equal([names[f"fairlead{g}.{a}"] for a in "xyz"], k[f"fairlead{g}"])
        np.testing.assert_array_equal([names[f"fairlead_acceleration{g}.{a}"] for a in "xyz"], acc2[g - 1])
    with pytest.raises(ValueError, match="loads have shape"):
        single.derivative(state, np.zeros(12))


def test_outputs_order_and_names():
    """OUTPUTS: the single line's 33 first, then per group k = 2..4 its point, velocity and
    acceleration; every one a declared output, in the declaration order (the slave's fast path)."""
    declared = [v.name for v in interface.PLATFORM if v.causality == "output"]
    assert list(platform.OUTPUTS) == declared
    assert len(platform.OUTPUTS) == 33 + 9 * (interface.ATTACHMENTS - 1)
    assert platform.OUTPUTS[33:42] == tuple(f"{b}.{a}" for b in ("fairlead2", "fairlead_velocity2",
                                                                   "fairlead_acceleration2") for a in "xyz")
    assert [interface.attachment_name("cable_force", g) for g in (1, 2, 4)] == ["cable_force", "cable_force2",
                                                                                "cable_force4"]
    with pytest.raises(ValueError, match="numbered from 1"):
        interface.attachment_name("cable_force", 0)
    inputs = [v.name for v in interface.PLATFORM if v.causality == "input"]
    assert inputs[9:] == [f"cable_force{g}.{a}" for g in range(2, interface.ATTACHMENTS + 1) for a in "xyz"]
    assert len(inputs) == platform.N_LOADS == 18
