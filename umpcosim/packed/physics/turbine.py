"""The physical turbine (docs/physics.md section 15): a horizontal-axis rotor whose speed is a state.

    u_a = u . e                         inflow along the shaft (m/s), e the unit shaft axis, u the
                                        current (U, 0, 0), minus the hub velocity with relative_inflow
    lambda = omega R / |u_a|            tip-speed ratio (omega the rotor speed, rad/s; R = D/2)
    T   = 1/2 rho A C_T(lambda) u_a |u_a|        thrust (N), on the platform along e
    Q_h = 1/2 rho A R C_Q(lambda) u_a^2          hydrodynamic torque (N.m), C_Q = C_P / lambda;
                                                 0 when the flow comes from behind (u_a <= 0)
    Q_g = k omega^2                     generator torque (N.m) below rated power, tracking the
                                        design tip-speed ratio: k = 1/2 rho A R^3 C_P* / lambda*^3
        = P_rated / (eta omega)         above: the electrical power held at rated_power
    J d(omega)/dt = Q_h - Q_g           J = rotor_inertia (rotor, generator, entrained water)
    dE/dt = eta Q_g omega               electrical power and energy (eta = generator_efficiency)

lambda* and C_P* are design_tip_speed_ratio and design_power_coefficient, or where these are 0 the
table's row of largest C_P and the table's C_P at lambda*. The platform gets the thrust along the
shaft, force = T e, and the generator's reaction, moment = Q_g e: the stator is fixed to the
platform, so the platform is turned the way the rotor turns (the sign of Rotor.fmu's
moment = torque * axis). The rotor speed is relative to the platform; the platform's own rotation
(the gyroscopic moment J omega e x Omega and J dOmega/dt) is left out (docs/physics.md section 15.7).

C_P and C_T are interpolated in the table of (lambda, C_P, C_T) rows by monotone cubic Hermite
interpolation (Fritsch-Carlson, as SciPy's PchipInterpolator): no overshoot between rows, a zero
slope at a row of largest C_P, so that lambda* is an equilibrium with a linearisable neighbourhood.
The table starts at lambda = 0 with C_P = 0 (a rotor at rest takes no power); below 0 C_Q and C_T
keep their values at 0 (C_Q(0) is the table's end slope there, the starting torque), beyond the
last row C_P and C_T keep its values. The default is the three-blade 0.8 m model rotor of Bahaj,
Molland, Chaplin & Batten (2007), Renewable Energy 32(3):407-426, cavitation tunnel, 20 deg hub
pitch: between lambda = 4 and 8 the least-squares quadratics of their measurements (17 C_P and
19 C_T points, lambda 4.2-7.7, as digitised by the pyBEMT project), outside them our estimates
(the stall side below 4, the approach to runaway at 11.5):

    lambda   0     1     2     3     4      4.5    5      5.5    5.8    6      6.5    7      7.5    8      9     10    11    11.5
    C_P      0     0.04  0.11  0.30  0.4095 0.4312 0.4460 0.4538 0.4551 0.4546 0.4484 0.4353 0.4152 0.3881 0.313 0.210 0.079 0
    C_T      0.10  0.22  0.36  0.50  0.6289 0.6817 0.7289 0.7706 0.7930 0.8068 0.8375 0.8627 0.8823 0.8963 0.91  0.92  0.93  0.93

The inflow over a step and the next is the quadratic in time through u_a at the step's start,
one step and two steps ahead: the shaft axis turned as Rotor.fmu turns it (by the platform's
angular velocity, its rate changing as it changed since the previous step's: rotor._ahead_kernel),
the hub velocity changing as it changed since the previous step's (the state keeps both inputs of
the last step). The speed is integrated at that inflow, in classical RK4 substeps (each stage at
the inflow of its time) of at most a quarter of the linearised time constant 1/|d(dot omega)/d omega|
(RK4_STEP) that change omega by at most 2 % of its scale (MAX_CHANGE: the table's cubics are only
once differentiable at the rows), together with the step's integrals of T, Q_g and the electrical
power (1e-5 of the step's values, 4e-4 in a step that crosses the rated speed, the kink of the
generator law); a rotor whose time constant is below h / 50 (MAX_SUBSTEPS of those quarters)
follows its quasi-steady speed, where the torques balance, instead. Like Rotor.fmu each step
publishes the loads' means over it (force_mean, moment_mean, along the shaft axis at its start)
and over the next step of the same length (force_next, moment_next: integrated on from the
step's end, along the axis one step ahead). A shaft that does not turn (or turns about itself)
at a steady hub velocity sees a constant inflow, the inflow of the step's start.
The shaft axis is normalised and refused like Rotor.fmu's (rotor.RotorModel.unit_axis).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .rotor import RotorError, RotorModel, table_file, _inflows_kernel, read_csv_table, shaft_inflow

# (tip-speed ratio, power coefficient, thrust coefficient): the default table (docs/physics.md section 15.2)
BAHAJ_2007 = (
    (0.0, 0.0, 0.10), (1.0, 0.04, 0.22), (2.0, 0.11, 0.36), (3.0, 0.30, 0.50),
    (4.0, 0.4095, 0.6289), (4.5, 0.4312, 0.6817), (5.0, 0.4460, 0.7289), (5.5, 0.4538, 0.7706),
    (5.8, 0.4551, 0.7930), (6.0, 0.4546, 0.8068), (6.5, 0.4484, 0.8375), (7.0, 0.4353, 0.8627),
    (7.5, 0.4152, 0.8823), (8.0, 0.3881, 0.8963), (9.0, 0.313, 0.91), (10.0, 0.210, 0.92),
    (11.0, 0.079, 0.93), (11.5, 0.0, 0.93),
)
RK4_STEP = 0.25        # largest RK4 substep, in linearised time constants
MAX_CHANGE = 0.02      # largest change of the rotor speed in a substep, relative to its scale
MAX_SUBSTEPS = 200     # substeps of one step at most; beyond, the quasi-steady speed
MIN_INFLOW = 1e-12     # m/s: an axial inflow below this is none (no loads, tip-speed ratio 0)
# the state's step means, published by each step (interface.STEP_OUTPUTS["Turbine"]), in the
# state's array x (TurbineModel.advance): [force_mean, moment_mean, force_next, moment_next (3 each),
# the angular velocity and the hub velocity of the last step's start (3 each)]
STEP_OUTPUTS = ("force_mean", "moment_mean", "force_next", "moment_next")
X_LOADS, X_RATE, X_HUB, STATE_SIZE = slice(0, 12), slice(12, 15), slice(15, 18), 18
TABLE_COLUMNS = "tip_speed_ratio, power_coefficient, thrust_coefficient"
MAX_POWER_COEFFICIENT = 1.0   # a power coefficient above this is refused (more than the flow through the disk brings)
MAX_THRUST_COEFFICIENT = 3.0  # likewise a thrust coefficient (momentum theory's turbulent-wake state stays below 2)


def _pchip(x: tuple, y: tuple) -> tuple:
    """Per-interval cubics a + b s + c s^2 + d s^3 (s = x - x_i) of the monotone piecewise cubic
    Hermite interpolant through (x, y), with the slopes of Fritsch and Carlson (harmonic means
    inside, the shape-preserving three-point formula at the ends, as SciPy's PchipInterpolator)."""
    n = len(x)
    h = [x[i + 1] - x[i] for i in range(n - 1)]
    d = [(y[i + 1] - y[i]) / h[i] for i in range(n - 1)]
    if n == 2:
        m = [d[0], d[0]]
    else:
        m = [0.0] * n
        for i in range(1, n - 1):
            if d[i - 1] * d[i] > 0.0:
                w1, w2 = 2.0 * h[i] + h[i - 1], h[i] + 2.0 * h[i - 1]
                m[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i])
        for end, (h0, h1, d0, d1) in ((0, (h[0], h[1], d[0], d[1])), (n - 1, (h[-1], h[-2], d[-1], d[-2]))):
            s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
            if s * d0 <= 0.0:
                s = 0.0
            elif d0 * d1 <= 0.0 and abs(s) > 3.0 * abs(d0):
                s = 3.0 * d0
            m[end] = s
    return tuple((y[i], m[i], (3.0 * d[i] - 2.0 * m[i] - m[i + 1]) / h[i], (m[i] + m[i + 1] - 2.0 * d[i]) / (h[i] * h[i]))
                 for i in range(n - 1))


def read_coefficient_table(path: str | Path) -> np.ndarray:
    """A CSV of tip-speed ratio, power coefficient, thrust coefficient rows (rotor.read_csv_table:
    a header row and lines starting with # are allowed); returns (k, 3). RotorError naming the
    file, the row and what is wrong for a table the turbine cannot use."""
    table, lines = read_csv_table(path, "coefficient_table", TABLE_COLUMNS)
    rows = table.tolist()
    for line, (lam, cp, ct), before in zip(lines, rows, [None] + rows[:-1]):
        where = f"coefficient_table {path}: row {line}"
        if not all(math.isfinite(v) for v in (lam, cp, ct)):
            raise RotorError(f"{where}: {lam!r}, {cp!r}, {ct!r} is not three finite numbers")
        if before is None and (lam != 0.0 or cp != 0.0):
            raise RotorError(f"{where}: the table must start at tip_speed_ratio 0 with power_coefficient 0 "
                             f"(a rotor at rest takes no power), not {lam:g}, {cp:g}")
        if before is not None and not lam > before[0]:
            raise RotorError(f"{where}: tip_speed_ratio {lam:g} does not increase (the row before has {before[0]:g})")
        if not cp <= MAX_POWER_COEFFICIENT:
            raise RotorError(f"{where}: power_coefficient {cp:g} is above {MAX_POWER_COEFFICIENT:g}")
        if not 0.0 <= ct <= MAX_THRUST_COEFFICIENT:
            raise RotorError(f"{where}: thrust_coefficient {ct:g} is outside [0, {MAX_THRUST_COEFFICIENT:g}]")
    if not table[:, 1].max() > 0.0:
        raise RotorError(f"coefficient_table {path}: no row has a positive power_coefficient (the rotor would "
                         "take no power at any tip-speed ratio)")
    return table


@dataclass(frozen=True)
class TurbineModel:
    """The turbine's constants: rho (kg/m3), current U (m/s), radius R (m), swept area A (m2),
    inertia J (kg.m2), rated electrical power (W), efficiency, the generator gain k (N.m.s2/rad2)
    and the rated-power speed (rad/s), the design point (lambda*, C_P*), the table and its cubics."""

    rho: float
    current: float
    radius: float
    area: float
    inertia: float
    rated_power: float
    efficiency: float
    design_tsr: float
    design_cp: float
    gain: float
    rated_speed: float
    initial_speed: float
    relative_inflow: bool
    table: np.ndarray
    knots: tuple
    cp_cubics: tuple
    ct_cubics: tuple

    @classmethod
    def from_parameters(cls, p: dict, resources: str | Path | None = None) -> "TurbineModel":
        name = str(p.get("coefficient_table", "") or "").strip()
        table = read_coefficient_table(table_file("coefficient_table", name, resources)) if name else np.array(BAHAJ_2007, dtype=float)
        knots = tuple(table[:, 0].tolist())
        cp_cubics = _pchip(knots, tuple(table[:, 1].tolist()))
        ct_cubics = _pchip(knots, tuple(table[:, 2].tolist()))
        radius = 0.5 * p["rotor_diameter"]
        area = math.pi * radius * radius
        design_tsr = p["design_tip_speed_ratio"] or float(table[int(np.argmax(table[:, 1])), 0])
        if not design_tsr > 0.0:
            raise RotorError(f"the table's largest power_coefficient is at tip-speed ratio {design_tsr:g}; "
                             "set design_tip_speed_ratio > 0")
        model = cls(rho=p["water_density"], current=p["current_speed"], radius=radius, area=area,
                    inertia=p["rotor_inertia"], rated_power=p["rated_power"], efficiency=p["generator_efficiency"],
                    design_tsr=design_tsr, design_cp=0.0, gain=0.0, rated_speed=0.0,
                    initial_speed=p["initial_rotor_speed"], relative_inflow=bool(p["relative_inflow"]),
                    table=table, knots=knots, cp_cubics=cp_cubics, ct_cubics=ct_cubics)
        design_cp = p["design_power_coefficient"] or model.power_coefficient(design_tsr)
        if not design_cp > 0.0:
            raise RotorError(f"the table's power_coefficient at the design tip-speed ratio {design_tsr:g} is "
                             f"{design_cp:g}; the generator law needs a positive one (set design_power_coefficient)")
        gain = 0.5 * model.rho * area * radius ** 3 * design_cp / design_tsr ** 3
        rated_speed = (model.rated_power / (model.efficiency * gain)) ** (1.0 / 3.0)
        return replace(model, design_cp=design_cp, gain=gain, rated_speed=rated_speed)

    # -- the coefficients ---------------------------------------------------------------------
    def _value(self, column: int, lam: float) -> float:
        """The table's column (1: C_P, 2: C_T) interpolated at lam; its end values outside it."""
        if lam >= self.knots[-1]:
            return float(self.table[-1, column])
        if lam <= 0.0:
            return float(self.table[0, column])
        i = min(bisect.bisect_right(self.knots, lam), len(self.knots) - 1) - 1     # a NaN gives NaN
        a, b, c, d = (self.cp_cubics if column == 1 else self.ct_cubics)[i]
        s = lam - self.knots[i]
        return a + s * (b + s * (c + s * d))

    def power_coefficient(self, lam: float) -> float:
        """C_P at tip-speed ratio lam (the table's interpolant; its end values outside it)."""
        return self._value(1, lam)

    def thrust_coefficient(self, lam: float) -> float:
        """C_T at tip-speed ratio lam."""
        return self._value(2, lam)

    def torque_coefficient(self, lam: float) -> tuple[float, float]:
        """C_Q = C_P / lambda and its derivative dC_Q/dlambda at lam (C_Q(0), the starting torque
        coefficient, is the slope of C_P at 0; below 0 it stays at that)."""
        return self.coefficients(lam)[1:]

    def coefficients(self, lam: float) -> tuple[float, float, float]:
        """C_T, C_Q and dC_Q/dlambda at tip-speed ratio lam >= 0 (one look-up for the three)."""
        knots = self.knots
        if lam >= knots[-1]:
            ct = self.thrust_coefficient(lam)
            cp = self.power_coefficient(lam)
            return ct, cp / lam, -cp / (lam * lam)
        if lam <= 0.0:
            return self.ct_cubics[0][0], self.cp_cubics[0][1], 0.0
        i = min(bisect.bisect_right(knots, lam), len(knots) - 1) - 1               # a NaN gives NaNs
        s = lam - knots[i]
        a, b, c, d = self.ct_cubics[i]
        ct = a + s * (b + s * (c + s * d))
        a, b, c, d = self.cp_cubics[i]
        if i == 0:                      # C_P(0) = 0: C_Q = b + c s + d s^2 exactly, no division
            return ct, b + s * (c + s * d), c + 2.0 * d * s
        cp = a + s * (b + s * (c + s * d))
        slope = b + s * (2.0 * c + 3.0 * d * s)
        return ct, cp / lam, (slope * lam - cp) / (lam * lam)

    # -- the loads ----------------------------------------------------------------------------
    def inflow(self, axis: np.ndarray, hub_velocity: np.ndarray) -> float:
        """u_a (m/s) along the unit shaft axis (rotor.shaft_inflow), a Python float."""
        return float(shaft_inflow(self.current, hub_velocity, axis, self.relative_inflow))

    def tip_speed_ratio(self, omega: float, u: float) -> float:
        return omega * self.radius / abs(u) if abs(u) > MIN_INFLOW else 0.0

    def hydrodynamics(self, omega: float, u: float) -> tuple[float, float, float]:
        """Thrust T (N), hydrodynamic torque Q_h (N.m) and dQ_h/domega (N.m.s/rad) at rotor speed
        omega (rad/s) and axial inflow u (m/s)."""
        if abs(u) <= MIN_INFLOW:
            return 0.0, 0.0, 0.0
        q = 0.5 * self.rho * self.area * u * abs(u)          # N, signed with the flow
        ct, cq, dcq = self.coefficients(omega * self.radius / abs(u))
        if u <= 0.0:                                         # flow from behind: no driving torque
            return q * ct, 0.0, 0.0
        return q * ct, q * self.radius * cq, q * self.radius * self.radius * dcq / u

    def generator_torque(self, omega: float) -> tuple[float, float]:
        """Q_g (N.m) and dQ_g/domega: k omega^2 up to the rated speed, rated power / (eta omega)
        above (odd in omega: it always opposes the rotation)."""
        w = abs(omega)
        if w <= self.rated_speed:
            return self.gain * omega * w, 2.0 * self.gain * w
        q = self.rated_power / (self.efficiency * w)
        return math.copysign(q, omega), -q / w

    def rates(self, omega: float, u: float) -> tuple[float, float, float, float, float]:
        """d(omega)/dt (rad/s2), its derivative in omega (1/s), thrust (N), Q_g (N.m) and the
        electrical power (W) at omega and u."""
        thrust, qh, dqh = self.hydrodynamics(omega, u)
        qg, dqg = self.generator_torque(omega)
        return ((qh - qg) / self.inertia, (dqh - dqg) / self.inertia, thrust, qg,
                self.efficiency * qg * omega)

    def integrate(self, omega: float, u: float, h: float, slope: float = 0.0,
                  curvature: float = 0.0) -> tuple[float, float, float, float]:
        """The rotor speed after h (s), and the integrals over h of the thrust (N.s), the generator
        torque (N.m.s) and the electrical power (J), at the inflow u + slope s + curvature s^2 at
        the time s (s) into the step (constant when slope and curvature are 0; advance() makes
        this quadratic from the inflow along the turning shaft).

        Classical RK4 substeps, each stage at the inflow of its own time, each substep at most
        RK4_STEP linearised time constants (1/|df/domega| at its start) and changing omega by at
        most MAX_CHANGE of the speed scale (|omega| or the design speed at the inflow of its start),
        but not shorter than h / MAX_SUBSTEPS; once the time constant alone would ask for shorter
        ones, the rest of the step is quasi-steady (_quasi_steady)."""
        varying = slope != 0.0 or curvature != 0.0
        w, thrust, torque, energy, elapsed = omega, 0.0, 0.0, 0.0, 0.0
        floor = h / MAX_SUBSTEPS
        ua = um = ue = u
        while elapsed < h:
            if varying:
                ua = u + elapsed * (slope + elapsed * curvature)
            f, a, t0, q0, p0 = self.rates(w, ua)
            if not (math.isfinite(f) and math.isfinite(a)):
                raise ArithmeticError(f"the rotor's acceleration is not finite at omega = {w!r} rad/s")
            limit = RK4_STEP / abs(a) if a else math.inf
            if limit < floor:                 # a rotor much faster than the step
                if varying:
                    w1, t1, q1, p1 = self._quasi_steady_along(w, u, slope, curvature, elapsed, h)
                else:
                    w1, t1, q1, p1 = self._quasi_steady(w, u, h - elapsed)
                return w1, thrust + t1, torque + q1, energy + p1
            change = MAX_CHANGE * max(abs(w), self.design_tsr * abs(ua) / self.radius)
            if f and change < limit * abs(f):
                limit = max(change / abs(f), floor)
            dt = h - elapsed
            last = not limit < dt * (1.0 - 1e-9)   # the last substep, which ends the step exactly
            if not last:
                dt = limit
            if varying:
                mid, end = elapsed + 0.5 * dt, h if last else elapsed + dt
                um = u + mid * (slope + mid * curvature)
                ue = u + end * (slope + end * curvature)
            f2, _, t2, q2, p2 = self.rates(w + 0.5 * dt * f, um)
            f3, _, t3, q3, p3 = self.rates(w + 0.5 * dt * f2, um)
            f4, _, t4, q4, p4 = self.rates(w + dt * f3, ue)
            w += dt / 6.0 * (f + 2.0 * (f2 + f3) + f4)
            thrust += dt / 6.0 * (t0 + 2.0 * (t2 + t3) + t4)
            torque += dt / 6.0 * (q0 + 2.0 * (q2 + q3) + q4)
            energy += dt / 6.0 * (p0 + 2.0 * (p2 + p3) + p4)
            elapsed = h if last else elapsed + dt
        return w, thrust, torque, energy

    def _quasi_steady_along(self, omega: float, u: float, slope: float, curvature: float, start: float,
                            h: float) -> tuple[float, float, float, float]:
        """_quasi_steady from the time `start` to h into the step at the inflow u + slope s +
        curvature s^2: the quasi-steady speed at the start, the middle and the end of that time
        (each bracketed from the one before) and the integrals by Simpson's rule over it; the
        speed at the end."""
        rest, speed, parts = h - start, omega, []
        for s in (start, start + 0.5 * (h - start), h):
            speed, *loads = self._quasi_steady(speed, u + s * (slope + s * curvature), 1.0)
            parts.append(loads)
        (ta, qa, pa), (tm, qm, pm), (tb, qb, pb) = parts
        return (speed, rest / 6.0 * (ta + 4.0 * tm + tb), rest / 6.0 * (qa + 4.0 * qm + qb),
                rest / 6.0 * (pa + 4.0 * pm + pb))

    def _quasi_steady(self, omega: float, u: float, h: float) -> tuple[float, float, float, float]:
        """integrate() for a rotor much faster than h (a time constant below h / (MAX_SUBSTEPS /
        RK4_STEP)): it reaches its quasi-steady speed at once and holds it over h. In one dimension
        the speed moves monotonically, from omega the way d(omega)/dt points, to the first speed
        where the torques balance; that speed is bracketed and bisected, and the integrals are h
        times the loads there (the transient, shorter than h / 50, is left out)."""
        f0 = self.rates(omega, u)[0]
        if f0 == 0.0:
            w = omega
        else:
            direction = 1.0 if f0 > 0.0 else -1.0
            span = max(abs(omega), self.design_tsr * abs(u) / self.radius, 1e-6)
            near, far = omega, omega
            for _ in range(200):
                far = near + direction * span
                if direction * self.rates(far, u)[0] <= 0.0:
                    break
                near, span = far, 2.0 * span
            else:
                raise ArithmeticError(f"the rotor runs away: no speed balances the torques at an inflow of {u:g} m/s")
            for _ in range(200):
                mid = 0.5 * (near + far)
                if mid in (near, far):
                    break
                if direction * self.rates(mid, u)[0] > 0.0:
                    near = mid
                else:
                    far = mid
            w = far if abs(self.rates(far, u)[0]) < abs(self.rates(near, u)[0]) else near
        _, _, thrust, torque, electrical = self.rates(w, u)
        return w, h * thrust, h * torque, h * electrical

    # -- the FMU's state and outputs ----------------------------------------------------------
    unit_axis = staticmethod(RotorModel.unit_axis)

    def initial_state(self, shaft_axis: np.ndarray, hub_velocity: np.ndarray,
                      angular_velocity: np.ndarray | None = None) -> dict:
        """The state at t0: the initial rotor speed, no energy, and x (STATE_SIZE): the step means
        the loads at t0, the angular velocity (zero if None) and the hub velocity at t0 (the first
        step takes both as held). An axis that is no direction (refused at the end of
        initialisation) gives NaN loads."""
        state = {"omega": float(self.initial_speed), "energy": 0.0}
        try:
            now = self.outputs(state, shaft_axis, hub_velocity, step_outputs=False)
            force, moment = now["force"], now["moment"]
        except RotorError:
            force = moment = np.full(3, np.nan)
        x = np.empty(STATE_SIZE)
        x[X_LOADS] = np.concatenate((force, moment, force, moment))
        x[X_RATE] = 0.0 if angular_velocity is None else angular_velocity
        x[X_HUB] = hub_velocity
        return {**state, "x": x}

    def inflows_ahead(self, axis: np.ndarray, hub_velocity: np.ndarray, angular_velocity: np.ndarray | None,
                      previous_angular_velocity: np.ndarray | None, h: float,
                      previous_hub_velocity: np.ndarray | None = None) -> tuple[float, float, float, np.ndarray]:
        """(u0, u1, u2, e1): the inflow along the unit shaft axis at a step's start, one step and
        two steps of h ahead, and the axis one step ahead (_inflows_kernel): the axis turned as
        Rotor.fmu turns it (by the angular velocity, its rate changing as it changed since the
        previous step's, rotor._ahead_kernel), the hub velocity changing as it changed since the
        previous step's (linearly; the Rotor holds it). No turning when angular_velocity is None;
        the rate, or the hub velocity, held when the previous one is None."""
        w = np.full(3, np.nan) if angular_velocity is None else np.asarray(angular_velocity, dtype=float)
        dw = np.zeros(3) if previous_angular_velocity is None else w - previous_angular_velocity
        v = np.asarray(hub_velocity, dtype=float)
        dv = np.zeros(3) if previous_hub_velocity is None else v - previous_hub_velocity
        u0, u1, u2, e0, e1, e2 = _inflows_kernel(float(self.current), self.relative_inflow, axis, v, dv, w, dw,
                                                 float(h))
        return u0, u1, u2, np.array((e0, e1, e2))

    def advance(self, state: dict, shaft_axis: np.ndarray, hub_velocity: np.ndarray,
                angular_velocity: np.ndarray | None, h: float) -> dict:
        """The state after a step of h (s) from the inputs of its start, the shaft turning.

        The inflow along the shaft over this step and the next is the quadratic in time through
        its values at the step's start, one step and two steps ahead (inflows_ahead: the axis
        turned by the platform's angular velocity, the rate changing at the rate it changed since
        the previous step's; the hub velocity changing as it changed since the previous step's;
        the state keeps both), and the rotor speed is integrated at it (integrate), this step from
        the state's speed and the next from the end of this one. The means over this step are
        along the axis at its start (the platform holds them in its body frame), those of the next
        step along the axis one step ahead. With the shaft not turning and the hub velocity not
        changing the inflow is constant, and the step is integrate()'s at the inflow of its start,
        bit for bit. ArithmeticError for a state or a step mean that is not finite."""
        axis = self.unit_axis(shaft_axis)
        x = state["x"]
        rate, hub = x[X_RATE], x[X_HUB]              # NaN (a step without turning, a restored t0): held
        u0, u1, u2, ahead = self.inflows_ahead(axis, hub_velocity, angular_velocity,
                                               rate if math.isfinite(rate.sum()) else None, h,
                                               hub if math.isfinite(hub.sum()) else None)
        d1, d2 = u1 - u0, u2 - u1                    # exactly 0 for a shaft that does not turn
        slope, curvature = (3.0 * d1 - d2) / (2.0 * h), (d2 - d1) / (2.0 * h * h)
        omega, thrust, torque, energy = self.integrate(state["omega"], u0, h, slope, curvature)
        # the next step: the same quadratic from h on, through u1 and u2
        _, thrust_next, torque_next, _ = self.integrate(omega, u1, h, slope + 2.0 * curvature * h, curvature)
        new = np.empty(STATE_SIZE)
        new[0:3], new[3:6] = thrust / h * axis, torque / h * axis
        new[6:9], new[9:12] = thrust_next / h * ahead, torque_next / h * ahead
        new[X_RATE] = np.nan if angular_velocity is None else angular_velocity
        new[X_HUB] = hub_velocity
        energy += state["energy"]
        if not math.isfinite(omega + energy + float(new[X_LOADS].sum())):
            bad = [n for n, v in (("rotor speed", omega), ("energy", energy)) if not math.isfinite(v)] + [
                k for k, v in self.step_outputs({"x": new}).items() if not np.all(np.isfinite(v))]
            if bad:
                raise ArithmeticError(f"the turbine's {bad[0]} became non-finite")
        return {"omega": omega, "energy": energy, "x": new}

    @staticmethod
    def step_outputs(state: dict) -> dict:
        """The step means, from the state alone (views of its x)."""
        x = state["x"]
        return {"force_mean": x[0:3], "moment_mean": x[3:6], "force_next": x[6:9], "moment_next": x[9:12]}

    def outputs(self, state: dict, shaft_axis: np.ndarray, hub_velocity: np.ndarray, step_outputs: bool = True) -> dict:
        """Every output at the state and the current inputs (the step means from the state)."""
        axis = self.unit_axis(shaft_axis)
        omega = state["omega"]
        u = self.inflow(axis, hub_velocity)
        thrust, qh, _ = self.hydrodynamics(omega, u)
        qg, _ = self.generator_torque(omega)
        out = {
            "force": thrust * axis, "moment": qg * axis,
            "thrust": thrust, "torque": qh, "power": qh * omega, "inflow_speed": u,
            "rotor_speed": omega, "tip_speed_ratio": self.tip_speed_ratio(omega, u),
            "generator_torque": qg, "electrical_power": self.efficiency * qg * omega, "energy": state["energy"],
        }
        if step_outputs:
            out.update(self.step_outputs(state))
        return out
