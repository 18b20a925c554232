"""Turbine.fmu alone, through fmpy: the steady power, the spin-up time constant against the
linearised one, Rotor.fmu's connectors, a table of one's own and bad tables refused by name."""
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from umpcosim.fmu import FMICallException, FmuInstance
from umpcosim.packed import interface

pytestmark = pytest.mark.fmu

P = interface.parameters(interface.TURBINE)
RHO, U, R = P["water_density"], P["current_speed"], 0.5 * P["rotor_diameter"]
AREA = math.pi * R * R
TSR, CP = 5.8, 0.4551          # the default table's design point (tests/test_turbine_kernel.py)


def series(fmu, params: dict, stop: float, h: float = 0.05, outputs=("rotor_speed", "power", "electrical_power")):
    """fmpy's run with the hub at rest and the shaft along the current (the inputs' defaults)."""
    return simulate_fmu(str(fmu), start_values=params, stop_time=stop, step_size=h, output_interval=h,
                        output=list(outputs))


def test_same_connectors_as_the_rotor(built):
    """Every input and output of Rotor.fmu, with the same causality, type and unit: the SSD swaps
    one for the other by the component's source."""
    rotor = {v.name: v for v in read_model_description(str(built["Rotor"])).modelVariables
             if v.causality in ("input", "output")}
    turbine = {v.name: v for v in read_model_description(str(built["Turbine"])).modelVariables}
    for name, v in rotor.items():
        assert name in turbine, name
        t = turbine[name]
        assert (t.causality, t.type, t.unit) == (v.causality, v.type, v.unit), name
    extra = {n for n, v in turbine.items() if v.causality == "output"} - set(rotor)
    assert extra == {"rotor_speed", "tip_speed_ratio", "generator_torque", "electrical_power", "energy"}
    units = {n: turbine[n].unit for n in extra}
    assert units == {"rotor_speed": "rad/s", "tip_speed_ratio": "1", "generator_torque": "N.m",
                     "electrical_power": "W", "energy": "J"}


def test_steady_power_after_spin_up(built):
    """From rest at 0.514 m/s, hub fixed: after 10 s the shaft power is 1/2 rho A U^3 C_P(lambda*)
    (required within 1 %; it is to round-off, since the generator's gain is built from lambda*) and
    the electrical power generator_efficiency times that."""
    r = series(built["Turbine"], {}, 10.0)
    target = 0.5 * RHO * AREA * U ** 3 * CP
    assert r["rotor_speed"][0] == 0.0
    assert r["power"][-1] == pytest.approx(target, rel=1e-9)
    assert r["electrical_power"][-1] == pytest.approx(P["generator_efficiency"] * target, rel=1e-9)
    assert r["rotor_speed"][-1] == pytest.approx(TSR * U / R, rel=1e-9)
    # it spins up within about a second
    t = r["time"]
    assert r["electrical_power"][t >= 1.5].min() > 0.99 * P["generator_efficiency"] * target


@pytest.mark.parametrize("sign", [+1, -1])
def test_spin_up_time_constant_is_the_linearised_one(built, sign):
    """Started 1 % off its design speed, the rotor returns as exp(-t/tau): tau from the slope of
    log|omega - omega*| over 0.05-0.5 s (one to five time constants; 1 % keeps the quadratic
    terms of the torques below 1 % of the linear ones) within 5 % of the linearised
    tau = J / (-d(Q_h - Q_g)/d omega) = J lambda*^2 / (3/2 rho A R^2 U C_P*) (measured: 0.06 %)."""
    w_star = TSR * U / R
    r = series(built["Turbine"], {"initial_rotor_speed": w_star * (1 + sign * 0.01)}, 0.6, h=0.005,
               outputs=("rotor_speed",))
    t, dw = r["time"], r["rotor_speed"] - w_star
    window = (t >= 0.05) & (t <= 0.5)
    assert np.all(np.sign(dw[window]) == sign)                       # no overshoot: first order
    slope = np.polyfit(t[window], np.log(np.abs(dw[window])), 1)[0]
    tau_lin = P["rotor_inertia"] * TSR ** 2 / (1.5 * RHO * AREA * R ** 2 * U * CP)
    assert -1.0 / slope == pytest.approx(tau_lin, rel=0.05)
    assert 0.09 < tau_lin < 0.12


def test_overspeed_above_rated_power(built):
    """In 0.8 m/s the rated 80 W (electrical) is reached: the generator holds it, the rotor runs
    faster than lambda*."""
    r = series(built["Turbine"], {"current_speed": 0.8}, 10.0, outputs=("electrical_power", "tip_speed_ratio"))
    assert r["electrical_power"][-1] == pytest.approx(P["rated_power"], rel=1e-9)
    assert r["tip_speed_ratio"][-1] > 6.5


def test_energy_is_the_integral_of_the_electrical_power(built):
    r = series(built["Turbine"], {}, 5.0, h=0.01, outputs=("electrical_power", "energy"))
    # the output's own integral (RK4 within each step) against the trapezoid of the samples
    assert r["energy"][-1] == pytest.approx(np.trapezoid(r["electrical_power"], r["time"]), rel=1e-4)


def test_a_table_of_ones_own_in_the_fmu(built, tmp_path):
    path = tmp_path / "flat.csv"
    # a made-up rotor: C_P 0.4 at lambda 4, C_T 0.8
    path.write_text("tip_speed_ratio,power_coefficient,thrust_coefficient\n0,0,0.2\n2,0.2,0.5\n4,0.4,0.8\n"
                    "6,0.2,0.9\n9,0,0.9\n")
    r = series(built["Turbine"], {"coefficient_table": str(path)}, 10.0, outputs=("tip_speed_ratio", "power"))
    assert r["tip_speed_ratio"][-1] == pytest.approx(4.0, rel=1e-9)
    assert r["power"][-1] == pytest.approx(0.5 * RHO * AREA * U ** 3 * 0.4, rel=1e-9)


@pytest.mark.parametrize("text, problem", [
    ("0,0,0.1\n1,0.5,x\n", "row 2 is not three numbers"),
    ("0.5,0,0.1\n1,0.5,0.4\n", "row 1: the table must start at tip_speed_ratio 0"),
    ("0,0,0.1\n1,0.5,0.4\n0.5,0.3,0.4\n", "row 3: tip_speed_ratio 0.5 does not increase"),
], ids=["not-numbers", "not-from-zero", "not-increasing"])
def test_a_bad_table_is_refused_at_initialisation_naming_file_and_row(built, tmp_path, text, problem):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with FmuInstance(built["Turbine"], "rotor") as f:
        f.initialise({"coefficient_table": str(path)})
        message = f.problem()
        assert message.startswith("[error]") and f"coefficient_table {path}: {problem}" in message, f.messages
        with pytest.raises(FMICallException) as err:
            f.fmu.doStep(0.0, 0.05)
        assert err.value.status in (2, 3)


# -- the turning shaft --------------------------------------------------------------------------
H = 0.05
OUT_STEP = ("force_mean", "moment_mean", "force_next", "moment_next")


def about_y(angle: float) -> np.ndarray:
    """e_x turned about +Y by angle (rad): the shaft of a pitching platform."""
    return np.array([math.cos(angle), 0.0, -math.sin(angle)])


def exact(model, omega: float, inflow, t0: float, t1: float) -> np.ndarray:
    """The rotor speed at t1 and the integrals from t0 of the thrust and the generator torque:
    the turbine's speed ODE solved by SciPy (DOP853, 1e-12) at the inflow(t) given."""
    from scipy.integrate import solve_ivp

    def rhs(t, y):
        rate, _, thrust, qg, _ = model.rates(y[0], inflow(t))
        return [rate, thrust, qg]
    return solve_ivp(rhs, (t0, t1), [omega, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]


def _axis(f, e):
    for a, c in zip("xyz", e):
        f.set(f"shaft_axis.{a}", float(c))


def test_the_loads_turn_with_the_shaft_within_and_across_steps(built):
    """Turbine.fmu on a shaft pitching at 3 rad/s (the shaft_axis input turned as the platform
    turns it, the angular velocity held), from 2 rad/s (spinning up): after each step the means
    over it are along the axis at its start and those of the next step along the axis turned by
    3h, their magnitudes those of the speed ODE at the inflow U cos(3t) within 1e-4 (the kernel's
    test measures 3e-5); the first step's mean with the inflow of its start alone, as the turbine
    took it, is 5e-3 below."""
    from umpcosim.packed.physics.turbine import TurbineModel
    model = TurbineModel.from_parameters(dict(P, initial_rotor_speed=2.0))
    w = 3.0
    inflow = lambda t: U * math.cos(w * t)          # noqa: E731
    with FmuInstance(built["Turbine"], "turbine") as f:
        f.initialise({"initial_rotor_speed": 2.0}, inputs={"angular_velocity.y": w})
        omega = 2.0
        for k in range(3):
            t = k * H
            _axis(f, about_y(w * t))
            f.fmu.doStep(t, H)
            means = {key: f.get_vector(key) for key in OUT_STEP}
            this = exact(model, omega, inflow, t, t + H)
            ahead = exact(model, this[0], inflow, t + H, t + 2 * H)
            assert f.get("rotor_speed") == pytest.approx(this[0], rel=1e-4)
            for key, integral, e in (("force_mean", this[1], about_y(w * t)), ("moment_mean", this[2], about_y(w * t)),
                                     ("force_next", ahead[1], about_y(w * (t + H))),
                                     ("moment_next", ahead[2], about_y(w * (t + H)))):
                np.testing.assert_allclose(means[key], integral / H * e, rtol=1e-4, atol=1e-4 * abs(integral) / H,
                                           err_msg=f"{key} after step {k}")
            if k == 0:
                assert abs(model.integrate(2.0, U, H)[1] / this[1] - 1.0) > 3e-3
            omega = f.get("rotor_speed")


def test_the_predicted_axis_follows_an_accelerating_turn(built):
    """The FMU keeps the last step's angular velocity in its state: a pitch rate of w0 - a h at
    the first step and w0 at the second, and the second step's force_next and moment_next are
    along the axis turned by w0 h + a h^2/2 (to 1e-14), as Rotor.fmu's; with the rate w0 from
    the start (no change) by w0 h."""
    w0, a = 0.4, 6.0
    with FmuInstance(built["Turbine"], "turbine") as f, FmuInstance(built["Turbine"], "steady") as g:
        f.initialise({"initial_rotor_speed": 2.0}, inputs={"angular_velocity.y": w0 - a * H})
        g.initialise({"initial_rotor_speed": 2.0}, inputs={"angular_velocity.y": w0})
        f.fmu.doStep(0.0, H)
        g.fmu.doStep(0.0, H)
        f.set("angular_velocity.y", w0)
        f.fmu.doStep(H, H)
        g.fmu.doStep(H, H)
        for fmu, angle in ((f, w0 * H + 0.5 * a * H * H), (g, w0 * H)):
            for key in ("force_next", "moment_next"):
                v = fmu.get_vector(key)
                np.testing.assert_allclose(v / np.linalg.norm(v), about_y(angle), rtol=0, atol=1e-14)


def test_a_shaft_along_the_current_is_unchanged_bit_for_bit(built):
    """The shaft along the current, hub moving: the platform rolling (turning about the shaft)
    changes no output at all, bit for bit over 40 steps, and each step's means are the kernel's
    integration at the inflow of the step's start (TurbineModel.integrate), bit for bit."""
    from umpcosim.packed.physics.turbine import TurbineModel
    model = TurbineModel.from_parameters(P)
    hub = {"hub_velocity.x": -0.05, "hub_velocity.y": 0.02}
    names = [v.name for v in read_model_description(str(built["Turbine"])).modelVariables if v.causality == "output"]
    rows = []
    with FmuInstance(built["Turbine"], "still") as f, FmuInstance(built["Turbine"], "rolling") as g:
        f.initialise({}, inputs=hub)
        g.initialise({}, inputs=dict(hub, **{"angular_velocity.x": 0.7}))
        for k in range(40):
            omega = f.get("rotor_speed")
            f.fmu.doStep(k * H, H)
            g.fmu.doStep(k * H, H)
            rows.append(([f.get(n) for n in names], [g.get(n) for n in names]))
            w, thrust, torque, _ = model.integrate(omega, U + 0.05, H)
            _, thrust_next, torque_next, _ = model.integrate(w, U + 0.05, H)
            assert f.get("rotor_speed") == w
            assert (f.get("force_mean.x"), f.get("moment_mean.x")) == (thrust / H, torque / H)
            assert (f.get("force_next.x"), f.get("moment_next.x")) == (thrust_next / H, torque_next / H)
    still, rolling = (np.array(r) for r in zip(*rows))
    assert np.array_equal(still, rolling)
    assert not np.array_equal(still[0], still[-1])
