"""The turbine's kernel (umpcosim/packed/physics/turbine.py) without FMI: its default table against the
published measurements, the interpolation against SciPy's, the design point, the generator law,
the cosine law, the integration of the rotor speed and the step means, and the tables refused."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import PchipInterpolator

from oracles import rotated
from umpcosim.packed import interface
from umpcosim.packed.physics.rotor import RotorError
from umpcosim.packed.physics.turbine import BAHAJ_2007, STEP_OUTPUTS, X_HUB, X_LOADS, X_RATE, TurbineModel, read_coefficient_table

DEFAULTS = interface.parameters(interface.TURBINE)
X = np.array([1.0, 0.0, 0.0])
ZERO = np.zeros(3)
RHO, U = DEFAULTS["water_density"], DEFAULTS["current_speed"]

# Bahaj, Molland, Chaplin & Batten (2007), Renewable Energy 32:407-426, cavitation tunnel, 20 deg
# hub pitch: the points as digitised by the pyBEMT project (examples/run_tidal.py)
CP_TSR = [4.170616, 4.423381, 4.660348, 4.897314, 5.134281, 5.371248, 5.371248, 5.592417, 5.845182, 6.082148,
          6.303318, 6.540284, 6.777251, 7.014218, 7.219589, 7.440758, 7.693523]
CP = [0.413793, 0.430885, 0.437181, 0.446177, 0.445277, 0.454273, 0.457871, 0.452474, 0.454273, 0.452474,
      0.449775, 0.447976, 0.441679, 0.435382, 0.429085, 0.412894, 0.409295]
CT_TSR = [4.184953, 4.435737, 4.670846, 4.905956, 5.141066, 5.39185, 5.376176, 5.611285, 5.862069, 5.877743,
          6.097179, 6.097179, 6.316614, 6.551724, 6.786834, 7.021944, 7.257053, 7.460815, 7.711599]
CT = [0.64451, 0.672997, 0.701484, 0.726409, 0.740653, 0.753116, 0.77270, 0.778042, 0.795846, 0.802967,
      0.811869, 0.817211, 0.820772, 0.836795, 0.851039, 0.859941, 0.874184, 0.884866, 0.890208]


def model(**over) -> TurbineModel:
    return TurbineModel.from_parameters(dict(DEFAULTS, **over))


def run(m: TurbineModel, seconds: float, axis=X, hub=ZERO, h=0.05, state=None) -> dict:
    state = state or m.initial_state(axis, hub)
    for _ in range(int(round(seconds / h))):
        state = m.advance(state, axis, hub, ZERO, h)
    return state


def design_power(m: TurbineModel, u: float = U) -> float:
    """1/2 rho A u^3 C_P(lambda*) (W)."""
    return 0.5 * RHO * m.area * u ** 3 * m.power_coefficient(m.design_tsr)


# -- the table ----------------------------------------------------------------------------------
def test_default_table_is_the_fit_of_the_measurements():
    """Between tip-speed ratios 4 and 8 the default rows are the least-squares quadratics of the
    measured points, rounded to 4 decimals (so within 5e-5); the quadratics fit the points to
    their scatter (rms 0.0027 in C_P, 0.0047 in C_T)."""
    cp_fit, ct_fit = np.polyfit(CP_TSR, CP, 2), np.polyfit(CT_TSR, CT, 2)
    assert np.sqrt(np.mean((np.polyval(cp_fit, CP_TSR) - CP) ** 2)) < 0.003
    assert np.sqrt(np.mean((np.polyval(ct_fit, CT_TSR) - CT) ** 2)) < 0.005
    band = [row for row in BAHAJ_2007 if 4.0 <= row[0] <= 8.0]
    assert len(band) == 10
    for lam, cp, ct in band:
        assert cp == pytest.approx(np.polyval(cp_fit, lam), abs=5e-5), lam
        assert ct == pytest.approx(np.polyval(ct_fit, lam), abs=5e-5), lam
    # the fit's peak (lambda 5.81, C_P 0.4551) is a row: the design point
    lam = np.linspace(4.0, 8.0, 40001)
    peak = lam[np.argmax(np.polyval(cp_fit, lam))]
    assert peak == pytest.approx(5.8, abs=0.01)
    assert max(BAHAJ_2007, key=lambda r: r[1])[:2] == (5.8, 0.4551)


def test_interpolation_is_scipys_pchip():
    """C_P and C_T between the rows: the monotone cubic (Fritsch-Carlson) of SciPy's
    PchipInterpolator, to round-off; C_Q = C_P / lambda with its derivative; no overshoot."""
    m = model()
    x, cp, ct = (np.array(c) for c in zip(*BAHAJ_2007))
    lam = np.linspace(0.0, x[-1], 2301)[1:-1]          # inside the table
    scipy_cp, scipy_ct = PchipInterpolator(x, cp), PchipInterpolator(x, ct)
    ours_cp = np.array([m.power_coefficient(v) for v in lam])
    ours_ct = np.array([m.thrust_coefficient(v) for v in lam])
    np.testing.assert_allclose(ours_cp, scipy_cp(lam), rtol=0, atol=1e-14)
    np.testing.assert_allclose(ours_ct, scipy_ct(lam), rtol=0, atol=1e-14)
    cq = np.array([m.torque_coefficient(v) for v in lam])
    np.testing.assert_allclose(cq[:, 0], scipy_cp(lam) / lam, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cq[:, 1], (scipy_cp(lam, 1) * lam - scipy_cp(lam)) / lam ** 2, rtol=1e-9, atol=1e-12)
    assert ours_cp.max() <= cp.max() and ours_ct.max() <= ct.max()
    # the starting torque coefficient is C_P's slope at 0; beyond the table its end values
    assert m.torque_coefficient(0.0)[0] == pytest.approx(scipy_cp(0.0, 1), rel=1e-12) and m.torque_coefficient(0.0)[0] > 0
    assert m.power_coefficient(20.0) == cp[-1] and m.thrust_coefficient(20.0) == ct[-1]


def test_design_point_and_generator_gain():
    m = model()
    assert (m.design_tsr, m.design_cp) == (5.8, 0.4551)
    R = 0.5 * DEFAULTS["rotor_diameter"]
    assert m.gain == pytest.approx(0.5 * RHO * math.pi * R ** 2 * R ** 3 * 0.4551 / 5.8 ** 3, rel=1e-15)
    # at the rated speed the generator delivers the rated electrical power, from both sides
    w = m.rated_speed
    for side in (w * (1 - 1e-12), w * (1 + 1e-12)):
        q, _ = m.generator_torque(side)
        assert m.efficiency * q * side == pytest.approx(DEFAULTS["rated_power"], rel=1e-9)
    # given instead of the table's
    g = model(design_tip_speed_ratio=5.0)
    assert g.design_cp == pytest.approx(g.power_coefficient(5.0), rel=1e-15)
    assert model(design_tip_speed_ratio=5.0, design_power_coefficient=0.3).design_cp == 0.3


# -- the laws -----------------------------------------------------------------------------------
def test_steady_power_at_the_design_tip_speed_ratio():
    """From rest in the default current, hub fixed: after 10 s (about 100 time constants) the
    rotor holds lambda* exactly (k is made for it), so the shaft power is 1/2 rho A U^3 C_P(lambda*)
    and the electrical power efficiency times that, to round-off (the test the turbine is
    asked to pass is 1 %)."""
    m = model()
    out = m.outputs(run(m, 10.0), X, ZERO)
    assert out["tip_speed_ratio"] == pytest.approx(5.8, rel=1e-9)
    assert out["power"] == pytest.approx(design_power(m), rel=1e-9)
    assert out["electrical_power"] == pytest.approx(0.9 * design_power(m), rel=1e-9)
    assert out["torque"] == pytest.approx(out["generator_torque"], rel=1e-9)
    # the default sizing: the paper rotor's mean thrust, 181 N, within 1 %; about 53 W from the flow
    assert out["thrust"] == pytest.approx(181.0, rel=0.01)
    assert 50.0 < out["power"] < 56.0
    np.testing.assert_array_equal(out["force"], out["thrust"] * X)
    np.testing.assert_array_equal(out["moment"], out["generator_torque"] * X)


def test_above_rated_the_generator_holds_rated_power_and_the_rotor_overspeeds():
    m = model()
    out = m.outputs(run(m, 10.0, hub=np.array([-0.3, 0.0, 0.0])), X, np.array([-0.3, 0.0, 0.0]))  # 0.814 m/s
    assert out["inflow_speed"] == pytest.approx(0.814)
    assert out["electrical_power"] == pytest.approx(DEFAULTS["rated_power"], rel=1e-9)
    assert out["tip_speed_ratio"] > 6.5           # past the power peak, where Q_h falls faster than P/omega
    assert out["power"] == pytest.approx(DEFAULTS["rated_power"] / 0.9, rel=1e-9)


@pytest.mark.parametrize("yaw_deg", [10.0, 30.0, 60.0])
def test_cosine_law(yaw_deg):
    """A shaft yawed by gamma sees u_a = U cos(gamma): at the design tip-speed ratio the thrust
    scales with cos^2, the power with cos^3, both along the shaft."""
    m = model()
    g = math.radians(yaw_deg)
    axis = np.array([math.cos(g), 0.0, -math.sin(g)])
    straight, yawed = (m.outputs(run(m, 20.0, axis=a), a, ZERO) for a in (X, axis))
    assert yawed["inflow_speed"] == pytest.approx(U * math.cos(g), rel=1e-15)
    assert yawed["tip_speed_ratio"] == pytest.approx(5.8, rel=1e-9)
    assert yawed["thrust"] == pytest.approx(straight["thrust"] * math.cos(g) ** 2, rel=1e-9)
    assert yawed["power"] == pytest.approx(straight["power"] * math.cos(g) ** 3, rel=1e-9)
    np.testing.assert_allclose(yawed["force"], yawed["thrust"] * axis, rtol=1e-15)


def test_flow_from_behind_drives_nothing_and_pushes_downstream():
    m = model(initial_rotor_speed=4.0)
    back = np.array([-1.0, 0.0, 0.0])
    out = m.outputs(m.initial_state(back, ZERO), back, ZERO)
    assert out["inflow_speed"] == -U and out["torque"] == 0.0
    assert out["thrust"] < 0.0 and out["force"][0] > 0.0         # along the current, +X
    later = m.outputs(run(m, 5.0, axis=back), back, ZERO)
    assert 0.0 < later["rotor_speed"] < 1.0                        # the generator brakes it


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
def test_a_non_finite_inflow_gives_nan_not_an_exception():
    """hub_velocity.z = inf across an axis with no z: the inflow is NaN (inf * 0); the loads are
    NaN (the FMU refuses the step for its input), never an IndexError (found by tests/test_fuzz.py)."""
    m = model()
    out = m.outputs(m.initial_state(X, ZERO), X, np.array([0.0, 0.0, math.inf]))
    assert math.isnan(out["inflow_speed"]) and math.isnan(out["thrust"]) and math.isnan(out["force"][0])
    assert all(math.isnan(v) for v in m.coefficients(math.nan))


def test_no_inflow_no_loads():
    m = model(initial_rotor_speed=2.0, current_speed=0.0)
    out = m.outputs(m.initial_state(X, ZERO), X, ZERO)
    assert (out["thrust"], out["torque"], out["tip_speed_ratio"]) == (0.0, 0.0, 0.0)
    assert out["generator_torque"] > 0.0
    assert m.outputs(run(m, 2.0), X, ZERO)["rotor_speed"] < 2.0


def test_linearised_time_constant():
    """-d(dot omega)/d omega at the design point (the kernel's own derivative, checked against a
    central difference) is 3 x 1/2 rho A R^2 U C_P* / (J lambda*^2): the hydrodynamic torque's
    slope is -C_P*/lambda*^2 (C_P flat at its peak), the generator's 2 k omega."""
    m = model()
    w = m.design_tsr * U / m.radius
    _, a, *_ = m.rates(w, U)
    d = 1e-6 * w
    central = (m.rates(w + d, U)[0] - m.rates(w - d, U)[0]) / (2 * d)
    assert a == pytest.approx(central, rel=1e-6)
    tau = m.inertia * m.design_tsr ** 2 / (1.5 * RHO * m.area * m.radius ** 2 * U * m.design_cp)
    assert -1.0 / a == pytest.approx(tau, rel=1e-9)
    assert 0.09 < tau < 0.12                                       # s, the default rotor


# -- the integration ----------------------------------------------------------------------------
def test_rk4_substeps_are_accurate():
    """The spin-up from rest, in steps of 0.05 s (the run's) and of 0.002 s: the rotor speed and
    the energy after 2 s agree to 1e-6 relative (RK4 substeps of at most a quarter of the time
    constant: a local error of about (1/4)^5/120, 1e-5 of a substep's change)."""
    m = model()
    coarse, fine = run(m, 2.0, h=0.05), run(m, 2.0, h=0.002)
    assert coarse["omega"] == pytest.approx(fine["omega"], rel=1e-6)
    assert coarse["energy"] == pytest.approx(fine["energy"], rel=1e-6)
    assert 30.0 < coarse["energy"] < 90.0                         # J: most of 2 s at 47.7 W


@pytest.mark.parametrize("h", [0.05, 0.037, 0.1, 0.5, 2.0])
def test_one_step_against_a_thousand(h):
    """integrate() over h against 1000 calls over h/1000 (converged to 1e-9), from speeds across
    the spin-up and inflows across the platform's motions and above rated: the speed within 1e-4
    relative and the integrals within 5e-4 relative or 1e-6 of their full-scale values over h
    (100 N, 10 N.m, 50 W). Measured: the speed 7e-5, the integrals 4e-4 at most, in a step that
    crosses the rated speed (where the generator law has a kink, which RK4's order does not
    survive), 1e-5 where it crosses rows of the table, 1e-8 elsewhere. This also keeps every
    substep off the quasi-steady shortcut (which once took a step's last sliver to the
    equilibrium)."""
    m = model()
    scale = 1e-6 * h * np.array([100.0, 10.0, 50.0])
    for omega in (0.0, 0.5, 1.5, 2.6, 3.5, 4.08, 4.5, 6.0):
        for u in (0.25, 0.4, 0.514, 0.7):
            whole = np.array(m.integrate(omega, u, h))
            w, parts = omega, np.zeros(3)
            for _ in range(1000):
                w, *more = m.integrate(w, u, h / 1000)
                parts += more
            assert whole[0] == pytest.approx(w, rel=1e-4), (omega, u)
            np.testing.assert_array_less(np.abs(whole[1:] - parts), np.maximum(5e-4 * np.abs(parts), scale),
                                         err_msg=f"{omega}, {u}")


def test_a_rotor_much_faster_than_the_step_is_quasi_steady():
    """A 100 m rotor with 1e-3 kg.m2 (a time constant of microseconds): each step takes the
    exponential-Euler substeps and lands on the design tip-speed ratio."""
    m = model(rotor_diameter=100.0, rotor_inertia=1e-3, rated_power=1e9)
    state = run(m, 0.5)
    out = m.outputs(state, X, ZERO)
    assert out["tip_speed_ratio"] == pytest.approx(5.8, rel=1e-6)
    means = m.step_outputs(state)
    assert set(means) == set(STEP_OUTPUTS) == set(interface.STEP_OUTPUTS["Turbine"])
    assert means["force_mean"][0] == pytest.approx(out["thrust"], rel=1e-6)
    assert all(np.all(np.isfinite(means[k])) for k in STEP_OUTPUTS)


def test_step_means_and_the_prediction_of_the_next_step():
    m = model()
    state = run(m, 0.3)                                            # still spinning up
    nxt = m.advance(state, X, ZERO, ZERO, 0.05)
    before, after = m.step_outputs(state), m.step_outputs(nxt)
    # held inputs, no rotation: the prediction of the next step is that step's mean, exactly
    np.testing.assert_array_equal(before["force_next"], after["force_mean"])
    np.testing.assert_array_equal(before["moment_next"], after["moment_mean"])
    # the mean is the time average of the thrust over the step: against fine steps and the
    # trapezoidal rule, 1e-6 (measured 3e-7, the fine reference's own error being of that order)
    fine, thrust = dict(state), []
    for _ in range(500):
        thrust.append(m.outputs(fine, X, ZERO)["thrust"])
        fine = m.advance(fine, X, ZERO, ZERO, 1e-4)
    thrust.append(m.outputs(fine, X, ZERO)["thrust"])
    assert after["force_mean"][0] == pytest.approx(np.trapezoid(thrust, dx=1e-4) / 0.05, rel=1e-6)
    # a platform turning at a steady rate (the state's rate of the last step the same): the next
    # step's loads along the axis turned over the step (Rodrigues' rotation, as the Rotor turns it)
    omega = np.array([0.0, 0.3, 0.1])
    steady = dict(state, x=state["x"].copy())
    steady["x"][X_RATE] = omega
    turned = m.step_outputs(m.advance(steady, X, ZERO, omega, 0.05))
    ahead = rotated(X, omega, 0.05)
    np.testing.assert_allclose(turned["force_next"] / np.linalg.norm(turned["force_next"]), ahead, rtol=1e-12)
    np.testing.assert_allclose(turned["moment_next"] / np.linalg.norm(turned["moment_next"]), ahead, rtol=1e-12)


# -- the turning shaft ----------------------------------------------------------------------------
def about_y(angle: float) -> np.ndarray:
    """e_x turned about +Y by angle (rad): the shaft of a platform pitching."""
    return np.array([math.cos(angle), 0.0, -math.sin(angle)])


def exact(m: TurbineModel, omega: float, inflow, t0: float, t1: float) -> np.ndarray:
    """The rotor speed at t1 and the integrals from t0 of the thrust, the generator torque and
    the electrical power, the speed ODE solved by SciPy (DOP853, 1e-12) at the inflow(t) given."""
    def rhs(t, y):
        rate, _, thrust, qg, electrical = m.rates(y[0], inflow(t))
        return [rate, thrust, qg, electrical]
    sol = solve_ivp(rhs, (t0, t1), [omega, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12)
    return sol.y[:, -1]


def spinning_up(m: TurbineModel, rate=ZERO, h=0.05, hub=ZERO) -> dict:
    """The state 0.3 s into the spin-up from rest (the speed still changing fast), with `rate` and
    `hub` as the angular velocity and the hub velocity of the last step's start."""
    state = run(m, 0.3, h=h)
    state["x"][X_RATE], state["x"][X_HUB] = rate, hub
    return state


def test_the_loads_turn_with_the_shaft_within_and_across_steps():
    """The shaft pitching steadily at 3 rad/s (0.15 rad a step: far faster than the platform, to
    show the effect): the inflow along it, U cos(3 t), falls over the step and the next. The rotor
    speed, the energy and the means over the step (along the axis at its start) and over the next
    (along the axis turned by 3h) against the speed ODE solved at that inflow: within 1e-4
    (measured: the thrust's 2.6e-5 and 3.1e-5, the generator torque's 1.1e-5 and 4e-7, the speed
    9e-6, the energy 1.8e-5; the quadratic through the inflow at 0, h and 2h misses its cubic
    terms); integrated at the inflow of the start (as the turbine did) the mean was 5.3e-3 off
    and the prediction 2.4e-2."""
    m, h, w = model(), 0.05, 3.0
    state = spinning_up(m, np.array([0.0, w, 0.0]))
    new = m.advance(state, X, ZERO, np.array([0.0, w, 0.0]), h)
    means = m.step_outputs(new)
    inflow = lambda t: U * math.cos(w * t)                       # noqa: E731
    this = exact(m, state["omega"], inflow, 0.0, h)
    ahead = exact(m, this[0], inflow, h, 2.0 * h)
    assert new["omega"] == pytest.approx(this[0], rel=1e-4)
    assert new["energy"] - state["energy"] == pytest.approx(this[3], rel=1e-4)
    for key, integral, axis in (("force_mean", this[1], X), ("moment_mean", this[2], X),
                                ("force_next", ahead[1], about_y(w * h)), ("moment_next", ahead[2], about_y(w * h))):
        np.testing.assert_allclose(means[key], integral / h * axis, rtol=1e-4, atol=1e-12 * abs(integral), err_msg=key)
    assert means["force_mean"][1:].tolist() == [0.0, 0.0]          # exactly along the axis at the start
    # the shaft's turning matters at this rate: the inflow of the start alone is far off
    held = m.integrate(state["omega"], U, h)
    assert abs(held[1] / this[1] - 1.0) > 3e-3


def test_the_predicted_axis_follows_an_accelerating_turn():
    """As Rotor.fmu's: with the state's angular velocity of the last step, a pitch at the rate
    w(t) = w0 + a t has turned the shaft by w0 h + a h^2/2 one step ahead: force_next and
    moment_next along it (to 1e-14); with the rate held (the last step's rate the same) it lags
    by a h^2/2. The prediction's mean against the speed ODE at the inflow U cos(w0 t + a t^2/2):
    within 2e-4 (measured 8.7e-5; held, 1.1e-3)."""
    m, h, w0, a = model(), 0.05, 0.4, 6.0
    rate = np.array([0.0, w0, 0.0])
    accelerating = m.advance(spinning_up(m, np.array([0.0, w0 - a * h, 0.0])), X, ZERO, rate, h)
    held = m.advance(spinning_up(m, rate), X, ZERO, rate, h)
    e1 = about_y(w0 * h + 0.5 * a * h * h)
    for key in ("force_next", "moment_next"):
        v = m.step_outputs(accelerating)[key]
        np.testing.assert_allclose(v / np.linalg.norm(v), e1, rtol=0, atol=1e-14)
    force = m.step_outputs(held)["force_next"]
    lag = np.arccos(np.clip(force @ e1 / np.linalg.norm(force), -1, 1))
    assert lag == pytest.approx(0.5 * a * h * h, rel=1e-6)
    inflow = lambda t: U * math.cos(w0 * t + 0.5 * a * t * t)      # noqa: E731
    start = spinning_up(m)["omega"]
    ahead = exact(m, exact(m, start, inflow, 0.0, h)[0], inflow, h, 2.0 * h)
    predicted = np.linalg.norm(m.step_outputs(accelerating)["force_next"]) * h
    assert predicted == pytest.approx(ahead[1], rel=2e-4)
    assert abs(np.linalg.norm(force) * h / ahead[1] - 1.0) > 5e-4   # the held rate's prediction is worse


def test_the_inflow_follows_an_accelerating_hub():
    """The hub surging downstream at v(t) = 0.1 m/s + 0.05 m/s2 t (relative inflow, the default):
    with the state's hub velocity of the last step (0.1 - 0.05 h) the inflow U - v(t) falls
    over the step and the next as it does, and the rotor speed, the energy and the four means are
    the speed ODE's at that inflow within 1e-6 (measured 2e-7 at most: the quadratic is exact for
    a linear change, what is left is RK4's); with the hub velocity held (the last step's the
    same) they were off by 1.5e-3 (the speed) to 1.4e-2 (the prediction's thrust)."""
    m, h, v0, a = model(), 0.05, 0.1, 0.05
    inflow = lambda t: U - v0 - a * t                              # noqa: E731
    errors = []
    for previous in (v0 - a * h, v0):
        state = spinning_up(m, hub=np.array([previous, 0.0, 0.0]))
        new = m.advance(state, X, np.array([v0, 0.0, 0.0]), ZERO, h)
        this = exact(m, state["omega"], inflow, 0.0, h)
        ahead = exact(m, this[0], inflow, h, 2.0 * h)
        means = m.step_outputs(new)
        errors.append(np.abs(np.array([new["omega"], new["energy"] - state["energy"], means["force_mean"][0] * h,
                                       means["moment_mean"][0] * h, means["force_next"][0] * h,
                                       means["moment_next"][0] * h])
                             / np.array([this[0], this[3], this[1], this[2], ahead[1], ahead[2]]) - 1.0))
    extrapolated, held = errors
    assert extrapolated.max() < 1e-6, extrapolated
    assert held.min() > 1e-3, held


@pytest.mark.parametrize("hub", [ZERO, np.array([-0.1, 0.05, 0.02])], ids=["hub-at-rest", "hub-moving"])
def test_a_shaft_along_the_current_is_unchanged_bit_for_bit(hub):
    """A shaft along the current that does not turn, or turns about itself (the platform rolling),
    at a steady hub velocity: the axis ahead is the axis exactly, the inflow constant, and each
    step is the integration at the inflow of its start, as before the inflow changed within the
    step: bit for bit, this step and the prediction of the next."""
    m = model()
    for rate in (ZERO, np.array([0.7, 0.0, 0.0])):
        state = spinning_up(m, rate, hub=hub)
        new = m.advance(state, X, hub, rate, 0.05)
        u = m.inflow(X, hub)
        omega, thrust, torque, energy = m.integrate(state["omega"], u, 0.05)
        _, thrust_next, torque_next, _ = m.integrate(omega, u, 0.05)
        assert (new["omega"], new["energy"]) == (omega, state["energy"] + energy)
        expected = np.concatenate([v / 0.05 * X for v in (thrust, torque, thrust_next, torque_next)])
        np.testing.assert_array_equal(new["x"][X_LOADS], expected)
        np.testing.assert_array_equal(new["x"][X_RATE], rate)
        np.testing.assert_array_equal(new["x"][X_HUB], hub)


def test_a_fast_rotor_follows_the_turning_shaft_quasi_steadily():
    """The quasi-steady rotor (test_a_rotor_much_faster_than_the_step_is_quasi_steady) on a shaft
    pitching at 3 rad/s: it ends the step at lambda* of the inflow at its end (to 1e-9), and the
    mean thrust is that of lambda* at the inflow over the step, 1/2 rho A C_T(lambda*) U^2
    mean(cos^2 3t), within 1e-4 (Simpson's rule over three quasi-steady speeds; measured 3.6e-5,
    the quadratic inflow's error at this rate)."""
    m, h, w = model(rotor_diameter=100.0, rotor_inertia=1e-3, rated_power=1e9), 0.05, 3.0
    state = run(m, 0.5)
    state["x"][X_RATE] = (0.0, w, 0.0)
    new = m.advance(state, X, ZERO, np.array([0.0, w, 0.0]), h)
    assert new["omega"] * m.radius / (U * math.cos(w * h)) == pytest.approx(m.design_tsr, rel=1e-9)
    mean_cos2 = 0.5 + math.sin(2 * w * h) / (4 * w * h)
    thrust = 0.5 * RHO * m.area * m.thrust_coefficient(m.design_tsr) * U * U * mean_cos2
    assert m.step_outputs(new)["force_mean"][0] == pytest.approx(thrust, rel=1e-4)


def test_shaft_axis_refused_like_the_rotors():
    m = model()
    with pytest.raises(RotorError, match=r"input shaft_axis = \(2, 0, 0\) has length 2; it must be a unit vector"):
        m.outputs(m.initial_state(X, ZERO), np.array([2.0, 0.0, 0.0]), ZERO)
    state = m.step_outputs(m.initial_state(np.zeros(3), ZERO))     # refused later, at initialisation's end
    assert np.isnan(state["force_mean"]).all() and np.isnan(state["moment_next"]).all()


# -- tables -------------------------------------------------------------------------------------
def test_a_table_of_ones_own_is_read(tmp_path):
    path = tmp_path / "mine.csv"
    path.write_text("# my rotor\ntip_speed_ratio,power_coefficient,thrust_coefficient\n"
                    + "\n".join(f"{a},{b},{c}" for a, b, c in BAHAJ_2007) + "\n")
    np.testing.assert_array_equal(read_coefficient_table(path), np.array(BAHAJ_2007))
    mine, default = model(coefficient_table=str(path)), model()
    assert mine.outputs(run(mine, 2.0), X, ZERO)["power"] == default.outputs(run(default, 2.0), X, ZERO)["power"]
    # a relative name not found as it is is looked up in the FMU's resources folder
    assert TurbineModel.from_parameters(dict(DEFAULTS, coefficient_table="mine.csv"), tmp_path).design_cp == 0.4551


BAD_TABLES = [
    ("0,0,0.1\n1,0.1\n", "row 2 has 2 columns, not three"),
    ("0,0,0.1\n1,zero,0.3\n", "row 2 is not three numbers"),
    ("0,0,0.1\n", "needs at least two rows"),
    ("1,0,0.1\n2,0.3,0.5\n", "row 1: the table must start at tip_speed_ratio 0 with power_coefficient 0"),
    ("0,0.1,0.1\n2,0.3,0.5\n", "row 1: the table must start at tip_speed_ratio 0 with power_coefficient 0"),
    ("0,0,0.1\n2,0.3,0.5\n2,0.4,0.6\n", "row 3: tip_speed_ratio 2 does not increase"),
    ("0,0,0.1\n2,1.2,0.5\n", "row 2: power_coefficient 1.2 is above 1"),
    ("0,0,0.1\n2,0.3,-0.5\n", "row 2: thrust_coefficient -0.5 is outside [0, 3]"),
    ("0,0,0.1\n2,nan,0.5\n", "row 2: 2.0, nan, 0.5 is not three finite numbers"),
    ("0,0,0.1\n2,-0.1,0.5\n", "no row has a positive power_coefficient"),
    ("lambda,cp,ct\nzero,0,0.1\n2,0.3,0.5\n", "row 2 is not three numbers"),     # one header only
]


@pytest.mark.parametrize("text, problem", BAD_TABLES, ids=[p.split(":")[-1].strip()[:30] for _t, p in BAD_TABLES])
def test_bad_tables_are_refused_naming_file_row_and_problem(tmp_path, text, problem):
    path = tmp_path / "table.csv"
    path.write_text(text)
    with pytest.raises(RotorError) as err:
        model(coefficient_table=str(path))
    assert str(err.value).startswith(f"coefficient_table {path}: ") and problem in str(err.value), str(err.value)


def test_missing_table_and_inconsistent_design_point_are_refused(tmp_path):
    with pytest.raises(RotorError, match="coefficient_table = 'nowhere.csv': file not found"):
        model(coefficient_table="nowhere.csv")
    for content, problem in ((bytes(range(128, 256)), "not a text"), (b"0,0,0.1\n1,\x00,2\n", "row 2 is not three")):
        binary = tmp_path / "table.bin"
        binary.write_bytes(content)
        with pytest.raises(RotorError, match=f"coefficient_table {binary}: {problem}"):
            model(coefficient_table=str(binary))
    path = tmp_path / "t.csv"
    path.write_text("0,0,0.1\n2,0.3,0.5\n4,0,0.6\n")
    with pytest.raises(RotorError, match="power_coefficient at the design tip-speed ratio 5 is 0"):
        model(coefficient_table=str(path), design_tip_speed_ratio=5.0)


def test_one_reader_for_the_force_table_and_the_coefficient_table(tmp_path):
    """rotor.read_csv_table reads both: # lines and blank lines skipped, a header allowed before
    the first row (also after comments, for the force table too now), rows of three numbers
    and nothing else, each refusal naming the parameter, the file and the row."""
    from umpcosim.packed.physics.rotor import read_csv_table, read_force_table
    path = tmp_path / "loads.csv"
    path.write_text("# one period\ntime,thrust,torque\n0,180,150\n\n1,200,140\n2,180,150\n")
    np.testing.assert_array_equal(read_force_table(path), [[0, 180, 150], [1, 200, 140], [2, 180, 150]])
    assert read_csv_table(path, "force_table", "time, thrust, torque")[1] == [3, 5, 6]
    # a spreadsheet's trailing commas are empty cells, not a fourth column (nor a header row)
    path.write_text("time,thrust,torque,\n0,180,150,\n1,200,140,,\n2,180,150\n")
    np.testing.assert_array_equal(read_force_table(path), [[0, 180, 150], [1, 200, 140], [2, 180, 150]])
    path.write_text("0,180,150,\n1,200,140,\n")
    np.testing.assert_array_equal(read_force_table(path), [[0, 180, 150], [1, 200, 140]])
    for text, problem in (("0,180,150\n1,x,140\n", "force_table {}: row 2 is not three numbers (time, thrust, torque)"),
                          ("0,180,150,1\n1,200,140,1\n", "force_table {}: row 1 has 4 columns, not three"),
                          ("0,180,150\n", "force_table {}: needs at least two rows of time, thrust, torque"),
                          ("0,180,150\n0,190,150\n", "force_table {}: row 2: time must increase strictly"),
                          ("0,180,150\n1,nan,150\n", "force_table {}: row 2 contains non-finite values")):
        path.write_text(text)
        with pytest.raises(RotorError) as err:
            read_force_table(path)
        assert str(err.value).startswith(problem.format(path)), str(err.value)
    path.write_bytes(bytes(range(128, 256)))
    with pytest.raises(RotorError, match="force_table .*: not a text"):
        read_force_table(path)
