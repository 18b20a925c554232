"""Rotor.fmu alone: mean, ripple and period as parameterised, U^2 scaling, CSV table playback."""
import numpy as np
import pytest

from umpcosim.fmu import FmuInstance

pytestmark = pytest.mark.fmu


def series(path, params, t_end, h=0.01, names=("thrust", "torque", "power", "moment.x")):
    with FmuInstance(path, "rotor") as f:
        f.initialise(params)
        return f.record(names, int(round(t_end / h)), h)


def test_mean_ripple_and_period(built):
    params = {"mean_thrust": 181.0, "mean_torque": 148.0, "thrust_ripple": 0.2, "torque_ripple": 0.1,
              "ripple_frequency": 0.25, "current_speed": 0.514, "reference_speed": 0.514}
    t, x = series(built["Rotor"], params, 8.0)        # two whole periods
    thrust, torque = x[:-1, 0], x[:-1, 1]
    assert thrust.mean() == pytest.approx(181.0, rel=1e-6)
    assert torque.mean() == pytest.approx(148.0, rel=1e-6)
    assert (thrust.max() - thrust.min()) / 2 == pytest.approx(0.2 * 181.0, rel=1e-3)
    assert (torque.max() - torque.min()) / 2 == pytest.approx(0.1 * 148.0, rel=1e-3)
    assert t[np.argmax(thrust[:400])] == pytest.approx(1.0, abs=0.011)     # sin peaks at T/4
    np.testing.assert_allclose(x[:, 3], x[:, 1], rtol=1e-12)                # torque about the shaft (x)
    np.testing.assert_allclose(x[:, 2], x[:, 1] * 0.823, rtol=1e-12)        # power = torque * speed


def test_loads_scale_with_square_of_speed_and_ripple_frequency_with_speed(built):
    base = {"mean_thrust": 181.0, "mean_torque": 148.0, "ripple_frequency": 0.25}
    t, full = series(built["Rotor"], dict(base, current_speed=0.514), 8.0)
    _, half = series(built["Rotor"], dict(base, current_speed=0.257), 8.0)
    assert half[:, 0].mean() == pytest.approx(full[:, 0].mean() / 4, rel=1e-3)
    # at half the speed, time runs at half the rate: half(t) = full(t/2)/4
    np.testing.assert_allclose(half[::2, 0][:401], full[:401, 0] / 4, rtol=1e-9)


def test_csv_table_reproduced_exactly_at_its_sample_points(built, tmp_path):
    table = np.column_stack([np.arange(0, 2.01, 0.25), 150 + 30 * np.sin(np.arange(9) * 0.9),
                             120 + 10 * np.cos(np.arange(9) * 1.3)])
    table[-1, 1:] = table[0, 1:]                              # one period, closed
    path = tmp_path / "rotor_loads.csv"
    np.savetxt(path, table, delimiter=",", header="time,thrust,torque", comments="")
    t, x = series(built["Rotor"], {"force_table": str(path), "current_speed": 0.514}, 4.0, h=0.25)
    expected = np.concatenate([table[:-1, 1:], table[:-1, 1:], table[:1, 1:]])
    np.testing.assert_allclose(x[:, :2], expected, rtol=1e-12)


def test_predicted_moment_turns_with_the_platform():
    """moment_next is about the shaft axis one step ahead: the axis turned by the platform's
    angular velocity over the step (Rodrigues), the same magnitude; moment_mean stays about the
    axis at the step's start."""
    from umpcosim.physics import interface
    from umpcosim.physics.rotor import RotorModel
    m = RotorModel.from_parameters(interface.parameters(interface.ROTOR))
    axis, omega, h = np.array([1.0, 0.0, 0.0]), np.array([0.0, 3.0, 0.0]), 0.05    # spin about Y
    still = m.step_means(12.0, 0.514, h, axis)
    turned = m.step_means(12.0, 0.514, h, axis, omega)
    np.testing.assert_allclose(turned["moment_mean"], still["moment_mean"], rtol=0, atol=1e-12)
    q = np.linalg.norm(still["moment_next"])
    expected = q * np.array([np.cos(3.0 * h), 0.0, -np.sin(3.0 * h)])   # e_x turned about +Y by 0.15 rad
    np.testing.assert_allclose(turned["moment_next"], expected, rtol=0, atol=1e-9 * q)
