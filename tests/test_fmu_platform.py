"""Platform.fmu alone, driven through fmpy with inputs set by the test (no cable, no rotor: zero
loads, set, since the inputs' start values are the default system's loads at t0)."""
import numpy as np
import pytest

from umpcosim.fmu import FmuInstance
from umpcosim.physics import interface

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
