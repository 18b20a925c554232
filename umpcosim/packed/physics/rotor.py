"""The rotor force source (docs/physics.md section 6, eqs. 9-10).

    T = T_p(tau) s,  Q = Q_p(tau) s,  s = (u_a/U0)|u_a/U0|,  tau = travel/U0,  travel = integral of u_a dt
    T_p(tau) = T0 [1 + a_T sin(2 pi f_p tau)],  Q_p(tau) = Q0 [1 + a_Q sin(2 pi f_p tau + phase_Q)]

or, with a force table (time, thrust, torque at U0, one period), T_p and Q_p are the table
interpolated linearly at tau modulo its period. u_a is the inflow along the shaft
(shaft_inflow): the current, or with relative_inflow the current minus the hub velocity,
projected on the unit shaft axis e; only that component drives the rotor (the cosine law: a
shaft turned by gamma from the current sees U cos(gamma)), and a flow from behind reverses the
loads. The thrust acts along the shaft, T e, at the hub; the torque about it, Q e. With the
shaft along the current (e = +X, no relative inflow) this is the paper's eq. 9: T(t) along +X
scaled by (U/U0)^2, the ripple frequency f_p U/U0. With thrust_along_current the rotor is eq. 9
as printed at any attitude: e is replaced by +X for the thrust's direction and for the inflow
(so T and Q are the zero-yaw loads, scaled by the inflow along X alone), the torque stays about
the shaft. With ripple_ramp R > 0 the ripple amplitudes a_T, a_Q are multiplied by
ramp_factor(tau/R), growing from 0 to 1 over tau in [0, R]. Power = Q * rotor speed, rotor speed =
Omega0 u_a/U0. Besides the loads at the end of a step the rotor gives their means over that
step and over the next one (trapezoidal), for the platform to hold over its own step.

The shaft_axis input (the platform's body x, a unit vector) is normalised; an axis whose length
is not within AXIS_TOLERANCE (1 %) of 1 (zero, non-finite, or not a direction at all: a wrong
connection) is refused, at initialisation as an error and in a step as a refused step, never
turned into a load in an arbitrary direction.
"""
from __future__ import annotations

import csv
import io
import math
import os
import stat
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .jit import njit

AXIS_TOLERANCE = 0.01   # largest accepted | |shaft_axis| - 1 |


class RotorError(ValueError):
    """Unusable rotor parameters or force table."""


MAX_TABLE_BYTES = 16 << 20   # the largest table file read (16 MiB: a million rows of three short numbers)


def _table_text(path: str | Path, name: str) -> str:
    """The text of a table file, read only if it is a regular file of at most MAX_TABLE_BYTES
    (a device, a FIFO, a folder or a larger file is refused before a byte is read, and at most
    that many bytes are ever read); RotorError naming the parameter, the file and, for text that
    is not UTF-8, the line. No message quotes the file's content."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as e:
        raise RotorError(f"{name} {path}: cannot open it ({e.strerror or e})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            mode = info.st_mode
            kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else "a socket"
                    if stat.S_ISSOCK(mode) else "a device")
            raise RotorError(f"{name} {path}: {kind}, not a regular file")
        if info.st_size > MAX_TABLE_BYTES:
            raise RotorError(f"{name} {path}: {info.st_size} bytes, more than a table may have "
                             f"({MAX_TABLE_BYTES} bytes, 16 MiB)")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(MAX_TABLE_BYTES + 1)
    except OSError as e:
        raise RotorError(f"{name} {path}: cannot read it ({e.strerror or e})") from None
    finally:
        os.close(fd)
    if len(data) > MAX_TABLE_BYTES:          # a file that grows, or one whose size the system does not tell
        raise RotorError(f"{name} {path}: more than a table may have ({MAX_TABLE_BYTES} bytes, 16 MiB)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise RotorError(f"{name} {path}: not a text (CSV) file (line {line} is not UTF-8 text)") from None


def read_csv_table(path: str | Path, name: str, columns: str) -> tuple[np.ndarray, list[int]]:
    """The rows of three numbers of a CSV file, as (k, 3), and the file's line number of each:
    blank lines and lines starting with # are skipped, the first other line may be a header.
    RotorError naming the parameter (`name`), the file and the line ("row") for a file that is
    not a regular text file of at most MAX_TABLE_BYTES (_table_text), a row that is not three
    numbers, or fewer than two rows (`columns` names the three in the messages); no message
    quotes the file. The force table and the turbine's coefficient table are read by it;
    each checks its values itself."""
    rows, lines, first = [], [], True
    reader = csv.reader(io.StringIO(_table_text(path, name), newline=""))
    records = []
    try:
        for row in reader:
            records.append((reader.line_num - 1, row))
    except csv.Error as e:
        raise RotorError(f"{name} {path}: not a text (CSV) file (line {reader.line_num}: {e})") from None
    for i, row in records:
        if not row or not "".join(row).strip() or row[0].strip().startswith("#"):
            continue
        while not row[-1].strip():            # trailing empty cells (a spreadsheet's trailing commas)
            row = row[:-1]
        try:
            values = [float(c) for c in row]
        except ValueError:
            if first:
                first = False
                continue                      # the header
            raise RotorError(f"{name} {path}: row {i + 1} is not three numbers ({columns})") from None
        first = False
        if len(values) != 3:
            raise RotorError(f"{name} {path}: row {i + 1} has {len(values)} columns, not three ({columns})")
        rows.append(values)
        lines.append(i + 1)
    if len(rows) < 2:
        raise RotorError(f"{name} {path}: needs at least two rows of {columns}")
    return np.array(rows, dtype=float), lines


def table_file(parameter: str, name: str, resources: str | Path | None) -> Path:
    """A table parameter's file: as given, else in the FMU's resources folder; RotorError naming
    the parameter if it is in neither (the force table and the turbine's coefficient table)."""
    try:
        path = Path(name)
        if not path.is_absolute() and not path.exists() and resources is not None:
            path = Path(resources) / name
        if not path.exists():
            raise RotorError(f"{parameter} = {name!r}: file not found")
    except OSError as e:                      # a name too long for the system, ...
        raise RotorError(f"{parameter} = {name[:80]!r}{'...' if len(name) > 80 else ''}: "
                         f"{e.strerror or e}") from None
    return path


def read_force_table(path: str | Path) -> np.ndarray:
    """Read a CSV of time (s), thrust (N), torque (N.m) rows (read_csv_table: a header row and #
    lines allowed); time increasing strictly. Returns (k, 3)."""
    table, lines = read_csv_table(path, "force_table", "time, thrust, torque")
    bad = np.flatnonzero(~np.isfinite(table).all(axis=1))
    if len(bad):
        raise RotorError(f"force_table {path}: row {lines[bad[0]]} contains non-finite values")
    back = np.flatnonzero(~(np.diff(table[:, 0]) > 0))
    if len(back):
        raise RotorError(f"force_table {path}: row {lines[back[0] + 1]}: time must increase strictly")
    return table


def shaft_inflow(current: float, hub_velocity, axis, relative: bool) -> float:
    """Inflow along the shaft, u_a = u . e (m/s): u is the current (U, 0, 0) or, when `relative`,
    the current minus the hub velocity (inertial), e the unit shaft axis (inertial). Only this
    component drives the rotor (the cosine law of docs/physics.md section 6); a flow from behind
    gives a negative u_a. (_inflow_kernel, which the compiled step calls too.)"""
    return _inflow_kernel(float(current), float(hub_velocity[0]), float(hub_velocity[1]), float(hub_velocity[2]),
                          float(axis[0]), float(axis[1]), float(axis[2]), bool(relative))


# The rotor's constants, packed for the compiled step (RotorModel.kernel_parameters)
K_U, K_UREF, K_T0, K_Q0, K_AT, K_AQ, K_F, K_PHQ, K_REL, K_TABLE, K_ALONG, K_RAMP, K_SIZE = range(13)


@njit(cache=True)
def _inflow_kernel(current, h0, h1, h2, a0, a1, a2, relative):
    """shaft_inflow, compiled: the current (minus the hub velocity h, when relative) along a."""
    if relative:
        return (current - h0) * a0 - h1 * a1 - h2 * a2
    return current * a0


@njit(cache=True)
def _loads_kernel(k, table, travel, inflow):
    """RotorModel.loads, compiled: (thrust, torque) at this travel (m) and inflow (m/s)."""
    ratio = inflow / k[K_UREF]
    scale = ratio * abs(ratio)
    tau = travel / k[K_UREF]
    if k[K_TABLE] > 0.0:
        t0, t1 = table[0, 0], table[-1, 0]
        tt = t0 + np.mod(tau - t0, t1 - t0)
        thrust = np.interp(tt, table[:, 0], table[:, 1])
        torque = np.interp(tt, table[:, 0], table[:, 2])
    else:
        phase = 2.0 * math.pi * k[K_F] * tau
        a_t, a_q = k[K_AT], k[K_AQ]
        if k[K_RAMP] > 0.0 and tau < k[K_RAMP]:      # the ripple switched on smoothly (ripple_ramp)
            f = ramp_factor(tau / k[K_RAMP])
            a_t, a_q = a_t * f, a_q * f
        thrust = k[K_T0] * (1.0 + a_t * math.sin(phase))
        torque = k[K_Q0] * (1.0 + a_q * math.sin(phase + k[K_PHQ]))
    return scale * thrust, scale * torque


@njit(cache=True)
def ramp_factor(s):
    """The ripple's share at the fraction s of its ramp: 0 for s <= 0, 1 for s >= 1, the quintic
    smoothstep 10 s^3 - 15 s^4 + 6 s^5 between (its value, slope and curvature continuous at both
    ends, so that the ramp's start and end excite no transient of their own)."""
    if not s > 0.0:
        return 0.0
    if s >= 1.0:
        return 1.0
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


@njit(cache=True)
def _thrust_direction(k, a0, a1, a2):
    """The direction of the thrust, and the one the inflow is taken along: the unit shaft axis
    a, or with thrust_along_current the current's, inertial +X (the paper's eq. 9 as printed:
    f = C_EB (T, 0, 0), T the loads at zero yaw whatever the attitude, scaled by the inflow
    along X alone)."""
    if k[K_ALONG] > 0.0:
        return 1.0, 0.0, 0.0
    return a0, a1, a2


@njit(cache=True)
def _turned_kernel(a0, a1, a2, w0, w1, w2, h):
    rate = math.sqrt(w0 ** 2 + w1 ** 2 + w2 ** 2)
    angle = rate * h
    if not angle > 1e-12:
        if angle == angle:
            return a0, a1, a2
        return math.nan, math.nan, math.nan
    kx, ky, kz = w0 / rate, w1 / rate, w2 / rate
    c, s = math.cos(angle), math.sin(angle)
    d = (kx * a0 + ky * a1 + kz * a2) * (1.0 - c)
    return (a0 * c + (ky * a2 - kz * a1) * s + kx * d,
            a1 * c + (kz * a0 - kx * a2) * s + ky * d,
            a2 * c + (kx * a1 - ky * a0) * s + kz * d)


@njit(cache=True)
def _ahead_kernel(a0, a1, a2, w, dw, h):
    """The unit axis a one and two steps of h ahead, turning at the angular velocity w (rad/s)
    that changes by dw over a step: turned (_turned_kernel) by the rotation vector
    w tau + dw tau^2 / (2 h) at tau = h and 2 h, i.e. at the rates w + dw/2 over h and w + dw
    over 2 h (exact for a turn about a fixed axis at a steadily changing rate; otherwise off by
    O(h^3)). w NaN: no turning. Returns (b0, b1, b2, c0, c1, c2). The Rotor's step and the
    Turbine's take the shaft ahead from it."""
    if math.isnan(w[0]):
        return a0, a1, a2, a0, a1, a2
    b0, b1, b2 = _turned_kernel(a0, a1, a2, w[0] + 0.5 * dw[0], w[1] + 0.5 * dw[1], w[2] + 0.5 * dw[2], h)
    c0, c1, c2 = _turned_kernel(a0, a1, a2, w[0] + dw[0], w[1] + dw[1], w[2] + dw[2], 2.0 * h)
    return b0, b1, b2, c0, c1, c2


@njit(cache=True)
def _inflows_kernel(current, relative, axis, hub, dv, w, dw, h):
    """The inflow (_inflow_kernel) along the unit axis at the hub velocity of the step's start,
    and along the axis one and two steps ahead (_ahead_kernel) at the hub velocity changed by dv
    and 2 dv (as it changed over the last step); and the axis one step ahead:
    (u0, u1, u2, e1x, e1y, e1z). The Rotor's step and the Turbine's take their inflows from it."""
    a0, a1, a2 = axis[0], axis[1], axis[2]
    b0, b1, b2, c0, c1, c2 = _ahead_kernel(a0, a1, a2, w, dw, h)
    u0 = _inflow_kernel(current, hub[0], hub[1], hub[2], a0, a1, a2, relative)
    u1 = _inflow_kernel(current, hub[0] + dv[0], hub[1] + dv[1], hub[2] + dv[2], b0, b1, b2, relative)
    u2 = _inflow_kernel(current, hub[0] + 2.0 * dv[0], hub[1] + 2.0 * dv[1], hub[2] + 2.0 * dv[2],
                        c0, c1, c2, relative)
    return u0, u1, u2, b0, b1, b2


@njit(cache=True)
def step_kernel(k, table, travel, axis, hub, h, w, dw, dv, out):
    """RotorModel.step, compiled, into out (14,): [travel at the end, force_mean (3), moment_mean
    (3), force_next (3), moment_next (3), |axis|]; axis is normalised here (the caller refuses a
    length outside AXIS_TOLERANCE); w and dw (the rate's change over the last step) NaN: no
    turning; dv the hub velocity's change over the last step (the inflows ahead at hub + dv and
    hub + 2 dv: with relative_inflow the hub's surge changes the inflow within the step)."""
    norm = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    out[13] = norm
    if not norm > 0.0:                    # no direction at all (the caller refuses it)
        out[:13] = math.nan
        return
    a0, a1, a2 = axis[0] / norm, axis[1] / norm, axis[2] / norm
    if k[K_ALONG] > 0.0:     # eq. 9 as printed: the rotor as if its axis were the current's, +X
        u0, u1, u2, _, _, _ = _inflows_kernel(k[K_U], k[K_REL] > 0.0, (1.0, 0.0, 0.0), hub, dv,
                                              np.full(3, math.nan), dw, h)
        b0, b1, b2, _, _, _ = _ahead_kernel(a0, a1, a2, w, dw, h)     # the torque's axis, turning
    else:
        u0, u1, u2, b0, b1, b2 = _inflows_kernel(k[K_U], k[K_REL] > 0.0, (a0, a1, a2), hub, dv, w, dw, h)
    s1 = travel + 0.5 * (u0 + u1) * h
    s2 = s1 + 0.5 * (u1 + u2) * h
    t0, q0 = _loads_kernel(k, table, travel, u0)
    t1, q1 = _loads_kernel(k, table, s1, u1)
    t2, q2 = _loads_kernel(k, table, s2, u2)
    fm, qm, fn, qn = 0.5 * (t0 + t1), 0.5 * (q0 + q1), 0.5 * (t1 + t2), 0.5 * (q1 + q2)
    d0, d1, d2 = _thrust_direction(k, a0, a1, a2)
    e0, e1, e2 = _thrust_direction(k, b0, b1, b2)
    out[0] = s1
    out[1], out[2], out[3] = fm * d0, fm * d1, fm * d2
    out[4], out[5], out[6] = qm * a0, qm * a1, qm * a2
    out[7], out[8], out[9] = fn * e0, fn * e1, fn * e2
    out[10], out[11], out[12] = qn * b0, qn * b1, qn * b2


@njit(cache=True)
def advance_kernel(k, table, travel, u, w_prev, v_prev, h, out):
    """The Rotor FMU's step on its input array u (9,: shaft_axis, hub_velocity, angular_velocity,
    the declaration order) into out (20,): step_kernel's 14 values, then the angular velocity
    and the hub velocity (the next step's w_prev and v_prev); w NaN: no turning. Returns
    whether step_kernel's values are finite."""
    w = u[6:9]
    step_kernel(k, table, travel, u[0:3], u[3:6], h, w, w - w_prev, u[3:6] - v_prev, out[:14])
    out[14:17] = w
    out[17:20] = u[3:6]
    total = 0.0
    for i in range(14):
        total += out[i]
    return math.isfinite(total) or np.all(np.isfinite(out[:14]))


@njit(cache=True)
def outputs_kernel(k, table, travel, axis, hub, speed0, out):
    """RotorModel.output_vector, compiled, into out (10,: the order of RotorModel.OUTPUTS);
    returns |axis| (the caller refuses a length outside AXIS_TOLERANCE: then out is NaN)."""
    norm = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    if not abs(norm - 1.0) <= AXIS_TOLERANCE:
        out[:] = math.nan
        return norm
    a0, a1, a2 = axis[0] / norm, axis[1] / norm, axis[2] / norm
    d0, d1, d2 = _thrust_direction(k, a0, a1, a2)
    u = _inflow_kernel(k[K_U], hub[0], hub[1], hub[2], d0, d1, d2, k[K_REL] > 0.0)
    thrust, torque = _loads_kernel(k, table, travel, u)
    out[0], out[1], out[2] = thrust * d0, thrust * d1, thrust * d2
    out[3], out[4], out[5] = torque * a0, torque * a1, torque * a2
    out[6], out[7] = thrust, torque
    out[8] = torque * speed0 * u / k[K_UREF]
    out[9] = u
    return norm


@njit(cache=True)
def outputs_at_kernel(k, table, x, u, speed0, now, step, out):
    """Every output of the Rotor FMU from its state x (advance_kernel's 20) and input array u
    (9) into its output array: outputs_kernel's 10 values to out[now], x's four step means to
    out[step] (12). Returns |axis| (see outputs_kernel)."""
    values = np.empty(10)
    norm = outputs_kernel(k, table, x[0], u[0:3], u[3:6], speed0, values)
    for i in range(10):
        out[now[i]] = values[i]
    for i in range(12):
        out[step[i]] = x[1 + i]
    return norm


@dataclass(frozen=True)
class RotorModel:
    u_ref: float
    thrust0: float
    torque0: float
    thrust_ripple: float
    torque_ripple: float
    frequency: float
    phase_q: float
    speed0: float
    current: float
    relative_inflow: bool
    table: np.ndarray | None
    thrust_along_current: bool = False
    ripple_ramp: float = 0.0

    @classmethod
    def from_parameters(cls, p: dict, resources: str | Path | None = None) -> "RotorModel":
        table = None
        name = str(p.get("force_table", "") or "").strip()
        if name:
            table = read_force_table(table_file("force_table", name, resources))
        ramp = float(p["ripple_ramp"])
        if table is not None and ramp > 0.0:
            raise RotorError(f"ripple_ramp = {ramp:g} s ramps the parametric ripple; with force_table = {name!r} it "
                             f"must be 0 (a table has no ripple amplitude to ramp)")
        return cls(u_ref=p["reference_speed"], thrust0=p["mean_thrust"], torque0=p["mean_torque"],
                   thrust_ripple=p["thrust_ripple"], torque_ripple=p["torque_ripple"],
                   frequency=p["ripple_frequency"], phase_q=p["ripple_phase"], speed0=p["rotor_speed"],
                   current=p["current_speed"], relative_inflow=bool(p["relative_inflow"]), table=table,
                   thrust_along_current=bool(p["thrust_along_current"]), ripple_ramp=ramp)

    def loads(self, travel: float, inflow: float) -> tuple[float, float]:
        """Thrust (N) and torque (N.m) after the water has travelled `travel` (m) past the rotor
        (_loads_kernel)."""
        thrust, torque = _loads_kernel(self.kernel_parameters, self._table, float(travel), float(inflow))
        return float(thrust), float(torque)

    @cached_property
    def kernel_parameters(self) -> np.ndarray:
        """The constants packed for the compiled kernels (K_* above)."""
        k = np.empty(K_SIZE)
        k[:K_TABLE] = (self.current, self.u_ref, self.thrust0, self.torque0, self.thrust_ripple, self.torque_ripple,
                       self.frequency, self.phase_q, 1.0 if self.relative_inflow else 0.0)
        k[K_TABLE] = 0.0 if self.table is None else 1.0
        k[K_ALONG] = 1.0 if self.thrust_along_current else 0.0
        k[K_RAMP] = self.ripple_ramp
        return k

    @cached_property
    def _table(self) -> np.ndarray:
        return np.zeros((1, 3)) if self.table is None else np.ascontiguousarray(self.table, dtype=float)

    @staticmethod
    def unit_axis(shaft_axis: np.ndarray) -> np.ndarray:
        """The shaft axis normalised; RotorError unless its length is within AXIS_TOLERANCE of 1."""
        x, y, z = (float(c) for c in shaft_axis)
        norm = math.sqrt(x * x + y * y + z * z)       # as the compiled kernels take it
        if not abs(norm - 1.0) <= AXIS_TOLERANCE:
            raise RotorError(f"input shaft_axis = ({x:.10g}, {y:.10g}, {z:.10g}) has length {norm:.10g}; it must be a "
                             f"unit vector (length within {AXIS_TOLERANCE:g} of 1)")
        return shaft_axis / norm

    def step(self, travel: float, shaft_axis: np.ndarray, hub_velocity: np.ndarray, h: float,
             angular_velocity: np.ndarray | None = None, previous_angular_velocity: np.ndarray | None = None,
             previous_hub_velocity: np.ndarray | None = None) -> dict:
        """One step of h (s) from `travel` (m): the travel at its end and the force and moment
        means (trapezoidal) over this step and over the next one of the same length.

        The shaft turns with the platform: its axis one and two steps ahead is the axis turned
        by the platform's angular velocity (rad/s, inertial) over h and 2h (Rodrigues' rotation;
        no turning when it is None), the rate changing at the rate it changed since the
        previous step's (previous_angular_velocity, the input one step before: the rotation
        vector w tau + dw/dt tau^2 / 2, so that the predicted axis is off by O(h^3), not
        O(h^2); held constant when it is None), and the inflow along the shaft is taken at
        each of the three instants, at the hub velocity changing as it changed since the
        previous step's (previous_hub_velocity; held when it is None; it matters only with
        relative_inflow). The travel integrates that inflow (trapezoidal). The loads are along
        the shaft, which is fixed in the body: the means over this step are along the axis at
        its start, the platform holding them in its body frame; those of the next step along
        the axis one step ahead."""
        w = np.full(3, np.nan) if angular_velocity is None else np.asarray(angular_velocity, dtype=float)
        v = np.asarray(hub_velocity, dtype=float)
        u = np.concatenate((np.asarray(shaft_axis, dtype=float), v, w))
        out = np.empty(20)
        self.advance_into(travel, u, w if previous_angular_velocity is None
                          else np.asarray(previous_angular_velocity, dtype=float),
                          v if previous_hub_velocity is None else np.asarray(previous_hub_velocity, dtype=float),
                          h, out)
        return {"travel": float(out[0]), "force_mean": out[1:4], "moment_mean": out[4:7],
                "force_next": out[7:10], "moment_next": out[10:13]}

    def advance_into(self, travel: float, u: np.ndarray, w_prev: np.ndarray, v_prev: np.ndarray, h: float,
                     out: np.ndarray) -> None:
        """The Rotor FMU's step (advance_kernel) from its input array u (shaft_axis, hub_velocity,
        angular_velocity) and the angular and hub velocities of the step before into out (20,);
        RotorError for an axis that is not a unit vector, ArithmeticError for loads that are
        not finite."""
        finite = advance_kernel(self.kernel_parameters, self._table, float(travel), u, w_prev, v_prev, float(h), out)
        self._refuse_unless_unit(out[13], u[0:3])
        if not finite:
            raise ArithmeticError("the rotor's loads became non-finite")

    def _refuse_unless_unit(self, norm: float, shaft_axis: np.ndarray) -> None:
        """RotorError naming the axis (unit_axis) when a kernel found its length `norm` outside
        AXIS_TOLERANCE of 1."""
        if not abs(norm - 1.0) <= AXIS_TOLERANCE:
            self.unit_axis(shaft_axis)

    OUTPUTS = ("force", "moment", "thrust", "torque", "power", "inflow_speed")   # output_vector's order

    def write_outputs_at(self, x: np.ndarray, u: np.ndarray, now: np.ndarray, step: np.ndarray,
                         out: np.ndarray) -> None:
        """The Rotor FMU's outputs from its state x (20) and inputs u (9) into out[now] (the 10 of
        OUTPUTS) and out[step] (the four step means); RotorError for an axis that is no unit vector."""
        self._refuse_unless_unit(outputs_at_kernel(self.kernel_parameters, self._table, x, u, self.speed0, now, step,
                                                   out), u[0:3])

    def output_vector(self, travel: float, shaft_axis: np.ndarray, hub_velocity: np.ndarray) -> np.ndarray:
        """The loads now, as 10 floats in the order of OUTPUTS: force (3), moment (3), thrust,
        torque, power (torque times the rotor speed at this inflow), inflow speed
        (outputs_kernel); RotorError for an axis that is not a unit vector."""
        out, axis = np.empty(10), np.asarray(shaft_axis, dtype=float)
        self._refuse_unless_unit(outputs_kernel(self.kernel_parameters, self._table, float(travel), axis,
                                                np.asarray(hub_velocity, dtype=float), self.speed0, out), axis)
        return out

    def outputs(self, travel: float, shaft_axis: np.ndarray, hub_velocity: np.ndarray) -> dict:
        v = self.output_vector(travel, shaft_axis, hub_velocity)
        return {"force": v[0:3], "moment": v[3:6], "thrust": float(v[6]), "torque": float(v[7]),
                "power": float(v[8]), "inflow_speed": float(v[9])}
