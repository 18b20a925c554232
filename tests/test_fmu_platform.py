"""Platform.fmu alone, driven through fmpy with inputs set by the test (no cable, no rotor: zero
loads, set, since the inputs' start values are the default system's loads at t0)."""
import numpy as np
import pytest

from umpcosim.fmu import FmuInstance
from umpcosim.packed import interface
from umpcosim.packed.physics import platform

pytestmark = pytest.mark.fmu
P = interface.parameters(interface.PLATFORM)
NO_LOADS = {v.name: 0.0 for v in interface.PLATFORM if v.causality == "input"}


def run(path, params, t_end, h=0.05, names=("roll",)):
    with FmuInstance(path, "platform") as f:
        f.initialise(params, stop_time=t_end, inputs=NO_LOADS)
        return f.record(names, int(round(t_end / h)), h)


def zero_crossing_period(t, x):
    s = np.signbit(x)
    idx = np.nonzero(s[1:] != s[:-1])[0]
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])   # linear interpolation
    return 2.0 * np.mean(np.diff(tc))


def test_free_roll_period_matches_analytic(built):
    """Neutrally buoyant in still water: T = 2 pi sqrt(I_eff / (G |y_g|)), with the roll coupled to a
    free sway through the CG offset: I_eff = I_xx(CB) + l44 - (m y_g)^2 / (m + l33)."""
    params = {"net_buoyancy": 0.0, "current_speed": 0.0, "top_node_mass": 0.0, "initial.roll": 0.03}
    t, x = run(built["Platform"], params, 60.0)
    m = P["water_density"] * P["displaced_volume"]
    yg = P["cg.y"]
    i_cb = P["inertia.xx"] + m * yg**2
    i_eff = i_cb + P["added_mass.l44"] - (m * yg) ** 2 / (m + P["added_mass.l11"])
    expected = 2 * np.pi * np.sqrt(i_eff / (m * P["gravity"] * abs(yg)))
    assert zero_crossing_period(t, x[:, 0]) == pytest.approx(expected, rel=0.02)
    # and it decays (hull drag), slowly
    peaks = np.abs(x[:, 0])
    assert peaks[-200:].max() < peaks[:200].max()


def test_released_from_rest_accelerates_up_at_net_buoyancy_over_mass(built):
    params = {"net_buoyancy": 1000.0, "current_speed": 0.0}
    t, x = run(built["Platform"], params, 0.2, names=("velocity.y", "y"))
    m = P["water_density"] * P["displaced_volume"] - 1000.0 / P["gravity"]
    expected = 1000.0 / (m + P["added_mass.l22"] + P["top_node_mass"])
    assert x[-1, 0] / t[-1] == pytest.approx(expected, rel=0.01)
    assert x[-1, 1] - x[0, 1] == pytest.approx(0.5 * expected * t[-1] ** 2, rel=0.01)


def test_constant_force_at_fairlead_gives_outputs_in_inertial_frame(built):
    """A steady cable pull straight down at the on-axis fairlead balances the net buoyancy."""
    with FmuInstance(built["Platform"], "platform") as f:
        f.initialise({"current_speed": 0.0, "fairlead_location.x": 0.0},
                     inputs={**NO_LOADS, "cable_force.y": -1000.0})
        for k in range(100):
            f.fmu.doStep(k * 0.05, 0.05)
        np.testing.assert_allclose(f.get_vector("velocity"), 0.0, atol=1e-9)
        np.testing.assert_allclose(f.get_vector("fairlead"), [0.0, -13.5, 0.0], atol=1e-9)
        np.testing.assert_allclose(f.get_vector("shaft_axis"), [1.0, 0.0, 0.0], atol=1e-12)


GROUP3 = {"current_speed": 0.0, "fairlead_location3.x": -0.25, "fairlead_location3.y": -2.0,
          "fairlead_location3.z": 0.15, "top_node_mass3": 1.7}
PULL3 = {"cable_force3.x": 150.0, "cable_force3.y": -600.0, "cable_force3.z": -250.0}


def test_a_force_on_group_3_moves_the_platform_as_the_kernel_does(built):
    """cable_force3 at fairlead_location3 (with top_node_mass3 carried there), through fmpy: every
    output after 2 s equals the kernel's stepped with the same loads (index 12-14 of its 18), and
    the motion is that of a force at group 3's point: rolled and pitched, unlike the same force
    at group 1's point on the axis."""
    names = platform.OUTPUTS
    n, h = 40, 0.05
    with FmuInstance(built["Platform"], "platform") as f:
        f.initialise(GROUP3, stop_time=n * h, inputs={**NO_LOADS, **PULL3})
        _, got = f.record(names, n, h)
    model = platform.PlatformModel.from_parameters({**P, **GROUP3})
    loads = np.zeros(platform.N_LOADS)
    loads[12:15] = [PULL3[f"cable_force3.{a}"] for a in "xyz"]
    x = model.initial.copy()
    for _ in range(n):
        x, acc = model.step(x, loads, h)
    np.testing.assert_allclose(got[-1], model.output_vector(x, acc), rtol=1e-12, atol=1e-12)
    out = dict(zip(names, got[-1]))
    at_group1 = platform.PlatformModel.from_parameters({**P, "current_speed": 0.0, "top_node_mass3": 1.7})
    moved = np.zeros(platform.N_LOADS)
    moved[0:3] = loads[12:15]
    x1 = at_group1.initial.copy()
    for _ in range(n):
        x1, _acc = at_group1.step(x1, moved, h)
    assert abs(out["roll"] - x1[3]) > 1e-3 and abs(out["pitch"] - x1[5]) > 1e-3
    # group 3's outputs are its point's kinematics: X + R r_3
    np.testing.assert_allclose([out[f"fairlead3.{a}"] for a in "xyz"], model.kinematics(x)["fairlead3"], atol=1e-12)


def test_an_unconnected_group_changes_nothing(built):
    """Groups 2-4 with their points moved but no force and no mass: every output of the single
    line identical, to the last bit, to the default FMU's under the same cable and rotor loads;
    and a force on group 2 put at group 1's point is the same force as on group 1 (its input
    is read as group 2's, nothing else)."""
    loads = {**NO_LOADS, "cable_force.x": 40.0, "cable_force.y": -900.0, "rotor_force.x": 181.0,
             "rotor_moment.x": 148.0}
    names = platform.OUTPUTS[:33]
    placed = {"fairlead_location2.x": 0.3, "fairlead_location2.y": 2.5, "fairlead_location3.z": -0.4,
              "fairlead_location4.y": -3.0}

    def run_with(params, inputs):
        with FmuInstance(built["Platform"], "platform") as f:
            f.initialise(params, stop_time=2.0, inputs=inputs)
            return f.record(names, 40, 0.05)[1]

    single = run_with({}, loads)
    np.testing.assert_array_equal(run_with(placed, loads), single)
    swapped = {**loads, "cable_force.x": 0.0, "cable_force.y": 0.0, "cable_force2.x": 40.0, "cable_force2.y": -900.0}
    np.testing.assert_allclose(run_with({}, swapped), single, rtol=1e-12, atol=1e-12)
