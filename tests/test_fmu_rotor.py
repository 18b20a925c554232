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


def test_the_loads_turn_with_the_platform_within_and_across_steps():
    """The shaft turns with the platform (Rodrigues, the angular velocity held): the means over
    the step are along the axis at its start and average the loads at the inflow along the axis
    at its start and end; those of the next step are along the axis one step ahead and average
    the loads at one and two steps ahead. Without turning, both are the loads at the start."""
    from umpcosim.packed import interface
    from umpcosim.packed.physics.rotor import RotorModel
    p = dict(interface.parameters(interface.ROTOR), thrust_ripple=0.0, torque_ripple=0.0)
    m = RotorModel.from_parameters(p)
    axis, omega, h = np.array([1.0, 0.0, 0.0]), np.array([0.0, 3.0, 0.0]), 0.05    # spin about Y
    still = m.step(12.0, axis, np.zeros(3), h)
    turned = m.step(12.0, axis, np.zeros(3), h, omega)
    c1, c2 = np.cos(3.0 * h), np.cos(6.0 * h)            # e . X one and two steps ahead
    e1 = np.array([c1, 0.0, -np.sin(3.0 * h)])           # e_x turned about +Y by 0.15 rad
    for load, q0 in (("force", 181.0), ("moment", 148.0)):
        np.testing.assert_allclose(still[f"{load}_mean"], [q0, 0, 0], rtol=1e-14)
        np.testing.assert_allclose(still[f"{load}_next"], [q0, 0, 0], rtol=1e-14)
        np.testing.assert_allclose(turned[f"{load}_mean"], 0.5 * q0 * (1 + c1 ** 2) * axis, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(turned[f"{load}_next"], 0.5 * q0 * (c1 ** 2 + c2 ** 2) * e1, rtol=1e-13, atol=1e-12)
    assert turned["travel"] == pytest.approx(12.0 + 0.5 * 0.514 * (1 + c1) * h, rel=1e-14)


def _steady(path, params, axis, hub_velocity=(0.0, 0.0, 0.0)):
    """Force, moment, thrust, torque and inflow of Rotor.fmu after one step (no ripple)."""
    with FmuInstance(path, "rotor") as f:
        f.initialise(dict({"thrust_ripple": 0.0, "torque_ripple": 0.0}, **params),
                     inputs={**{f"shaft_axis.{a}": c for a, c in zip("xyz", axis)},
                             **{f"hub_velocity.{a}": c for a, c in zip("xyz", hub_velocity)}})
        f.fmu.doStep(0.0, 0.05)
        return {k: f.get_vector(k) for k in ("force", "moment", "force_mean", "moment_mean")} | {
            k: f.get(k) for k in ("thrust", "torque", "inflow_speed")}


@pytest.mark.parametrize("gamma_deg", [0.0, 20.0, 60.0, 90.0, 150.0])
def test_thrust_acts_along_the_shaft_and_follows_the_cosine_law(built, gamma_deg):
    """A shaft turned by gamma from the current (in the X-Z plane, as the body turns about its
    long axis) sees u_a = U cos(gamma): thrust T0 cos|cos| along the shaft, torque Q0 cos|cos|
    about it; at 90 deg nothing, past 90 deg the loads reverse (a flow from behind)."""
    g = np.radians(gamma_deg)
    axis = np.array([np.cos(g), 0.0, -np.sin(g)])
    out = _steady(built["Rotor"], {}, axis)
    c = np.cos(g)
    assert out["inflow_speed"] == pytest.approx(0.514 * c, abs=1e-15)
    assert out["thrust"] == pytest.approx(181.0 * c * abs(c), rel=1e-12, abs=1e-12)
    assert out["torque"] == pytest.approx(148.0 * c * abs(c), rel=1e-12, abs=1e-12)
    for key, magnitude in (("force", out["thrust"]), ("moment", out["torque"]),
                           ("force_mean", out["thrust"]), ("moment_mean", out["torque"])):
        np.testing.assert_allclose(out[key], magnitude * axis, rtol=0, atol=1e-12, err_msg=key)


def test_relative_inflow_is_the_current_minus_the_hub_velocity_along_the_shaft(built):
    axis = np.array([0.8, 0.6, 0.0])
    hub = np.array([0.1, -0.2, 0.3])
    on = _steady(built["Rotor"], {"relative_inflow": True}, axis, hub)
    off = _steady(built["Rotor"], {}, axis, hub)
    u_a = (0.514 - 0.1) * 0.8 + 0.2 * 0.6          # (U - v_x) e_x - v_y e_y - v_z e_z
    assert on["inflow_speed"] == pytest.approx(u_a, rel=1e-14)
    assert off["inflow_speed"] == pytest.approx(0.514 * 0.8, rel=1e-14)   # the hub's motion ignored
    assert on["thrust"] == pytest.approx(181.0 * (u_a / 0.514) ** 2, rel=1e-12)


def test_the_predicted_axis_follows_an_accelerating_turn():
    """With the previous step's angular velocity, the axis one and two steps ahead follows a turn
    at a changing rate: about a fixed axis at w(t) = w0 + a t the shaft has turned by w0 h + a h^2/2
    and 2 w0 h + 2 a h^2 (exactly, the rotation vector being w tau + dw/dt tau^2 / 2); without it,
    by w0 h and 2 w0 h, off by a h^2 / 2."""
    from umpcosim.packed import interface
    from umpcosim.packed.physics.rotor import RotorModel
    p = dict(interface.parameters(interface.ROTOR), thrust_ripple=0.0, torque_ripple=0.0)
    m = RotorModel.from_parameters(p)
    axis, h, w0, a = np.array([1.0, 0.0, 0.0]), 0.05, 0.4, 6.0           # a turn about +Y
    turned = m.step(0.0, axis, np.zeros(3), h, np.array([0.0, w0, 0.0]), np.array([0.0, w0 - a * h, 0.0]))
    held = m.step(0.0, axis, np.zeros(3), h, np.array([0.0, w0, 0.0]))

    def about_y(angle):
        return np.array([np.cos(angle), 0.0, -np.sin(angle)])

    e1 = about_y(w0 * h + 0.5 * a * h * h)
    force = turned["force_next"]
    np.testing.assert_allclose(force / np.linalg.norm(force), e1, rtol=0, atol=1e-14)
    c1, c2 = e1[0], about_y(2 * w0 * h + 2 * a * h * h)[0]
    assert np.linalg.norm(force) == pytest.approx(0.5 * 181.0 * (c1 ** 2 + c2 ** 2), rel=1e-13)
    lag = np.arccos(np.clip(held["force_next"] @ e1 / np.linalg.norm(held["force_next"]), -1, 1))
    assert lag == pytest.approx(0.5 * a * h * h, rel=1e-6)


def test_with_relative_inflow_the_inflow_follows_an_accelerating_hub():
    """With relative_inflow, the inflow one and two steps ahead is taken at the hub velocity
    changed as it changed since the previous step's: for a hub surging at v(t) = v0 + a t the
    means over this step and the next are the trapezoids of the loads at v0, v0 + a h and
    v0 + 2 a h exactly; held (no previous hub velocity), they are off. Without relative_inflow
    the hub's motion changes nothing."""
    from umpcosim.packed import interface
    from umpcosim.packed.physics.rotor import RotorModel
    p = dict(interface.parameters(interface.ROTOR), thrust_ripple=0.0, torque_ripple=0.0, relative_inflow=True)
    m = RotorModel.from_parameters(p)
    axis, h, v0, a = np.array([1.0, 0.0, 0.0]), 0.05, 0.08, 1.5          # a hub surging downstream
    hub, before = np.array([v0, 0.0, 0.0]), np.array([v0 - a * h, 0.0, 0.0])
    ahead = m.step(0.0, axis, hub, h, np.zeros(3), np.zeros(3), before)
    held = m.step(0.0, axis, hub, h, np.zeros(3), np.zeros(3))
    thrust = [181.0 * ((0.514 - v) / 0.514) ** 2 for v in (v0, v0 + a * h, v0 + 2 * a * h)]
    assert ahead["force_mean"][0] == pytest.approx(0.5 * (thrust[0] + thrust[1]), rel=1e-14)
    assert ahead["force_next"][0] == pytest.approx(0.5 * (thrust[1] + thrust[2]), rel=1e-14)
    assert held["force_next"][0] == pytest.approx(thrust[0], rel=1e-14)
    assert abs(held["force_next"][0] - ahead["force_next"][0]) > 0.5        # N: the change was seen
    q = dict(p, relative_inflow=False)
    still = RotorModel.from_parameters(q)
    a1 = still.step(0.0, axis, hub, h, np.zeros(3), np.zeros(3), before)
    a2 = still.step(0.0, axis, np.zeros(3), h, np.zeros(3), np.zeros(3))
    for k in ("force_mean", "force_next", "moment_mean", "moment_next"):
        np.testing.assert_array_equal(a1[k], a2[k])


def _tilted_axis(yaw, pitch):
    """R e_x and R for R = R_y(yaw) R_z(pitch) (roll 0), multiplied out by hand."""
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    r = np.array([[cy * cp, -cy * sp, sy], [sp, cp, 0.0], [-sy * cp, sy * sp, cy]])
    return r[:, 0], r


@pytest.mark.parametrize("along", [False, True], ids=["shaft", "current"])
def test_thrust_direction_for_a_tilted_body_under_both_laws(built, along):
    """A body turned by 20 deg about its long axis and pitched by 10 deg: under the shaft law
    the thrust in the body frame is (T, 0, 0); under thrust_along_current (eq. 9 as printed,
    f = C_EB (T, 0, 0)) it is T times the first row of R, (cos y cos p, -cos y sin p, sin y),
    and inertial +X, at the zero-yaw size (the inflow is the current's along +X, not the cosine
    law's along the shaft). The torque is about the shaft under both."""
    axis, r = _tilted_axis(np.radians(20.0), np.radians(10.0))
    out = _steady(built["Rotor"], {"thrust_along_current": along}, axis)
    c = 1.0 if along else axis[0]                       # the inflow's share: cos(shaft, current) for the shaft law
    thrust = 181.0 * c * c
    assert out["inflow_speed"] == pytest.approx(0.514 * c, rel=1e-14)
    assert out["thrust"] == pytest.approx(thrust, rel=1e-12)
    body = r.T @ out["force"]
    cy, sy, cp, sp = np.cos(np.radians(20.0)), np.sin(np.radians(20.0)), np.cos(np.radians(10.0)), np.sin(np.radians(10.0))
    expected = thrust * (np.array([cy * cp, -cy * sp, sy]) if along else np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(body, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["force"], thrust * (np.array([1.0, 0.0, 0.0]) if along else axis), rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["force_mean"], out["force"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["moment"], 148.0 * c * c * axis, rtol=0, atol=1e-12)


def test_thrust_along_current_stays_along_x_while_the_shaft_turns():
    """Under thrust_along_current the shaft's predicted turning changes neither the thrust's
    direction (+X) nor its size (the inflow is along +X): the next step's mean force is the
    full 181 N along +X, its moment 148 N.m about the turned axis."""
    from umpcosim.packed import interface
    from umpcosim.packed.physics.rotor import RotorModel
    p = dict(interface.parameters(interface.ROTOR), thrust_ripple=0.0, torque_ripple=0.0, thrust_along_current=True)
    m = RotorModel.from_parameters(p)
    h = 0.05
    s = m.step(0.0, np.array([1.0, 0.0, 0.0]), np.zeros(3), h, np.array([0.0, 3.0, 0.0]))
    np.testing.assert_allclose(s["force_next"], [181.0, 0.0, 0.0], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(s["moment_next"], 148.0 * np.array([np.cos(3.0 * h), 0.0, -np.sin(3.0 * h)]),
                               rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(s["force_mean"], [181.0, 0.0, 0.0], rtol=1e-13, atol=1e-12)
    assert s["travel"] == pytest.approx(0.514 * h, rel=1e-14)


def test_ripple_ramp_is_the_quintic_smoothstep(built):
    """With ripple_ramp = R the ripple's amplitude grows as 10 s^3 - 15 s^4 + 6 s^5, s = t/R (the
    current at the reference speed: the travel's time is t), and is full from t = R on; the mean
    loads are there from the start."""
    ramp, f = 4.0, 0.262
    params = {"ripple_ramp": ramp, "thrust_ripple": 0.2, "torque_ripple": 0.1}
    t, x = series(built["Rotor"], params, 8.0)
    s = np.clip(t / ramp, 0.0, 1.0)
    share = s ** 3 * (10 - 15 * s + 6 * s ** 2)
    phase = np.sin(2 * np.pi * f * t)
    np.testing.assert_allclose(x[:, 0], 181.0 * (1 + 0.2 * share * phase), rtol=1e-12)
    np.testing.assert_allclose(x[:, 1], 148.0 * (1 + 0.1 * share * phase), rtol=1e-12)
    _, full = series(built["Rotor"], {"thrust_ripple": 0.2, "torque_ripple": 0.1}, 8.0)
    np.testing.assert_allclose(x[t >= ramp, :2], full[t >= ramp, :2], rtol=1e-14)


def test_ripple_ramp_with_a_force_table_is_refused(tmp_path):
    from umpcosim.packed import interface
    from umpcosim.packed.physics.rotor import RotorError, RotorModel
    path = tmp_path / "t.csv"
    path.write_text("0,180,150\n1,190,140\n")
    p = dict(interface.parameters(interface.ROTOR), force_table=str(path), ripple_ramp=10.0)
    with pytest.raises(RotorError, match=r"ripple_ramp = 10 s .*force_table = .* must be 0"):
        RotorModel.from_parameters(p)
    assert RotorModel.from_parameters(dict(p, ripple_ramp=0.0)).table is not None


@pytest.mark.slow                   # compiles the kernels afresh, 9 s (the slow tier: docs/testing.md)
def test_an_fmus_compiled_kernels_go_to_the_user_cache_of_its_build(built, tmp_path):
    """Inside an FMU numba keeps its compiled code in $UMPCOSIM_CACHE_DIR/numba/BUILD_ID, the
    BUILD_ID the FMU packs beside its package (umpcosim/packed/physics/jit.py), not beside the
    kernels in the folder the importer unzipped it into: each new extraction would compile again.
    In a process of its own (a process that loaded this build already keeps its first cache)."""
    import os
    import subprocess
    import sys
    import zipfile
    with zipfile.ZipFile(built["Rotor"]) as z:
        build_id = z.read("resources/umpcosim_packed/BUILD_ID").decode().strip()
    script = ("import sys; from umpcosim.fmu import FmuInstance\n"
              "with FmuInstance(sys.argv[1], 'rotor') as f:\n"
              "    f.initialise({})\n"
              "    f.record(['thrust'], 1, 0.05)\n")
    done = subprocess.run([sys.executable, "-c", script, str(built["Rotor"])], capture_output=True, text=True,
                          env={**os.environ, "UMPCOSIM_CACHE_DIR": str(tmp_path)}, timeout=300)
    assert done.returncode == 0, done.stderr
    assert list((tmp_path / "numba" / build_id).glob("rotor*.nbi")), sorted(tmp_path.rglob("*"))
