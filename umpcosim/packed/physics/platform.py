"""The platform: a 6-DOF Newton-Euler body about its centre of buoyancy (docs/physics.md sections 2-5, 8).

State (12,): [X, Y, Z, roll, yaw, pitch, vx, vy, vz, wx, wy, wz]
    position of the CB (m, inertial), Euler angles (rad), body-frame linear velocity (m/s) and
    body-frame angular velocity (rad/s).

Equation of motion (Fossen's relative-velocity form, body frame, about the CB):

    (M_RB + M_A + M_1*) dV/dt = -C_RB(V) V - C_A(V_r) V_r + F_m(V_r) + F_G + F_rot + F_c + F_cur

with V_r = V - [R^T u_c; 0], F_cur = -M_A [w x R^T u_c; 0] for a steady current u_c = (U, 0, 0),
F_c = sum_k [R^T F_k; r_c,k x R^T F_k] the cable forces F_k of the ATTACHMENTS mooring groups at
their points r_c,k (group 1 the single line's fairlead; a group without a line has F_k = 0),
M_1* = sum_k the top cable node of group k carried as a point mass at r_c,k (eq. 14), F_m the
strip (cross-flow) hull model of docs/physics.md section 5.3 and
F_G = [R^T (0, N, 0); r_g x R^T (0, -G, 0)].
Integrated by classical RK4 with the loads held over the step; each attachment point's
acceleration at the end of the step (from RK4's last stage) is an output, for its cable to follow
within its step.

The hull is a cylinder of `length` and `diameter` about body y, the CB at mid-length. Besides
the declared ranges, from_parameters refuses (PlatformError, a ValueError naming the
parameters): a mass <= 0 (net_buoyancy too large); principal moments of inertia that no body
has (one larger than the sum of the other two); a rotor hub inside the hull; a hull or rotor
hub that starts above the sea surface (the buoyancy is that of the whole displaced volume, the
rotor's loads those of a submerged rotor); a hull that starts below the seabed (no hull-seabed
contact is modelled: the Platform FMU also refuses a step that ends there, below_seabed); a mass matrix that is not positive definite. A
fairlead or CG inside or outside the hull is accepted (an attachment on the axis, a bridle or a
strut; ballast below the hull).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .frames import rotation_entries, skew
from ..interface import ATTACHMENTS, attachment_name
from .jit import njit

N_STRIPS = 20
# The loads, inertial: [cable_force, rotor_force, rotor_moment, cable_force2 .. cable_forceN] (the
# Platform FMU's inputs in their declaration order); the single line's 9 are its first
N_LOADS = 9 + 3 * (ATTACHMENTS - 1)


def load_slice(group: int) -> slice:
    """Where the cable force of attachment group `group` (1-based) sits in the loads vector:
    [cable_force, rotor_force, rotor_moment, cable_force2, ...]."""
    start = 0 if group == 1 else 9 + 3 * (group - 2)
    return slice(start, start + 3)
STATE_NAMES = ("x", "y", "z", "roll", "yaw", "pitch", "vx", "vy", "vz", "wx", "wy", "wz")


class PlatformError(ValueError):
    """A parameter set that defines no physical platform."""


def _check_layout(p: dict, r_rotor: np.ndarray) -> None:
    """Refuse inertia, rotor position and initial pose that no submerged platform has (PlatformError)."""
    moments = {k: p[f"inertia.{k}"] for k in ("xx", "yy", "zz")}
    for k, value in moments.items():
        a, b = (o for o in moments if o != k)
        if value > (moments[a] + moments[b]) * (1.0 + 1e-12):
            raise PlatformError(
                f"inertia.{k} = {value:.10g} kg.m2 exceeds inertia.{a} + inertia.{b} = {moments[a]:.10g} + "
                f"{moments[b]:.10g} kg.m2: no body has these principal moments of inertia about its CG "
                f"(each must be <= the sum of the other two)")
    length, radius = p["length"], 0.5 * p["diameter"]
    off_axis = math.hypot(r_rotor[0], r_rotor[2])
    if abs(r_rotor[1]) < 0.5 * length and off_axis < radius:
        raise PlatformError(
            f"rotor_location = ({r_rotor[0]:.10g}, {r_rotor[1]:.10g}, {r_rotor[2]:.10g}) m is inside the hull "
            f"(length = {length:.10g} m, diameter = {p['diameter']:.10g} m about body y through the CB): its "
            f"distance from the body y axis, {off_axis:.10g} m, must be >= {radius:.10g} m, or "
            f"|rotor_location.y| >= {0.5 * length:.10g} m")
    roll, pitch, y0 = p["initial.roll"], p["initial.pitch"], p["initial.y"]
    r = rotation_entries(roll, p["initial.yaw"], pitch)
    top = hull_reach(length, radius, roll, p["initial.yaw"], pitch)
    pose = f"initial.roll = {roll:.10g} rad, initial.pitch = {pitch:.10g} rad"
    depth = p["seabed_depth"]
    if y0 - top < -depth:
        raise PlatformError(
            f"initial.y = {y0:.10g} m puts the bottom of the hull at Y = {y0 - top:.10g} m, below the seabed "
            f"(seabed_depth = {depth:.10g} m, Y = {-depth:.10g} m; the model has no hull-seabed contact): with "
            f"length = {length:.10g} m, diameter = {p['diameter']:.10g} m, {pose}, initial.y must be "
            f">= {top - depth:.10g} m")
    if y0 + top > 0.0:
        raise PlatformError(
            f"initial.y = {y0:.10g} m puts the top of the hull at Y = {y0 + top:.10g} m, above the sea surface "
            f"(Y = 0; the model's hull is submerged): with length = {length:.10g} m, diameter = "
            f"{p['diameter']:.10g} m, {pose}, initial.y must be <= {-top:.10g} m")
    hub = r[3] * r_rotor[0] + r[4] * r_rotor[1] + r[5] * r_rotor[2]
    if y0 + hub > 0.0:
        raise PlatformError(
            f"initial.y = {y0:.10g} m puts the rotor hub at Y = {y0 + hub:.10g} m, above the sea surface "
            f"(Y = 0; the rotor's loads are those of a submerged rotor): with rotor_location = "
            f"({r_rotor[0]:.10g}, {r_rotor[1]:.10g}, {r_rotor[2]:.10g}) m, {pose}, initial.y must be "
            f"<= {-hub:.10g} m")


@njit(cache=True)
def hull_reach(length, radius, roll, yaw, pitch):
    """How far (m) the hull, a cylinder of `length` and `radius` about body y through the CB,
    reaches above and below the CB in Y at this attitude: half its axis's vertical extent plus
    its rim's, (length/2)|a_Y| + radius sqrt(1 - a_Y^2), a_Y the Y component of body y."""
    axis_y = rotation_entries(roll, yaw, pitch)[4]
    return 0.5 * length * abs(axis_y) + radius * math.sqrt(max(0.0, 1.0 - axis_y * axis_y))


def point_mass_matrix(mass: float, r: np.ndarray) -> np.ndarray:
    """6x6 rigid-body mass matrix (kg, kg.m, kg.m2) of a point mass at body position r (m) about the origin."""
    s = skew(r)
    return np.block([[mass * np.eye(3), -mass * s], [mass * s, -mass * s @ s]])


def rigid_body_mass_matrix(mass: float, r_g: np.ndarray, inertia_cg: np.ndarray) -> np.ndarray:
    """M_RB about the CB (docs/physics.md 2.2): mass (kg), CG r_g (m, body), inertia about the CG (kg.m2, 3x3)."""
    m = point_mass_matrix(mass, r_g)
    m[3:, 3:] += inertia_cg
    return m


def strip_positions(length: float, n_strips: int = N_STRIPS) -> np.ndarray:
    """Centres y_j (m) of n equal strips along the long axis, CB at mid-length."""
    dy = length / n_strips
    return -0.5 * length + (np.arange(n_strips) + 0.5) * dy


@njit(cache=True)
def strip_hydrodynamics(v, w, current_body, rho, length, diameter, cd_normal, cd_axial, spin_damping, yj):
    """Hull force and moment about the CB, body frame (N, N.m), docs/physics.md section 5.3; a
    6-tuple of floats.

    v, w: body linear (m/s) and angular (rad/s) velocity; current_body: the current in the body
    frame (m/s); yj: strip centres (m, strip_positions). On strip j, at r_j = (0, y_j, 0), the
    cross-flow water velocity u_j = u_c - (v + w x r_j) has x and z components c_x + w_z y_j and
    c_z - w_x y_j, and the drag is 1/2 rho Cd_n D dy |u_j| u_j. Summing needs only the moments
    S_k = sum |u_j| y_j^k, k = 0, 1, 2. Axial drag acts on the maximum cross-section at the CB;
    spin about y is damped linearly.
    """
    c = 0.5 * rho * cd_normal * diameter * length / len(yj)
    cx, cz = current_body[0] - v[0], current_body[2] - v[2]
    s0 = s1 = s2 = 0.0
    for j in range(len(yj)):
        y = yj[j]
        ux = cx + w[2] * y
        uz = cz - w[0] * y
        q = math.sqrt(ux * ux + uz * uz)
        s0 += q
        s1 += q * y
        s2 += q * y * y
    fx = c * (cx * s0 + w[2] * s1)
    fz = c * (cz * s0 - w[0] * s1)
    mx = c * (cz * s1 - w[0] * s2)            # sum y_j fz_j
    mz = -c * (cx * s1 + w[2] * s2)           # -sum y_j fx_j
    ua = current_body[1] - v[1]
    fy = 0.5 * rho * 0.25 * math.pi * diameter**2 * cd_axial * abs(ua) * ua
    return (fx, fy, fz, mx, -spin_damping * w[1], mz)


@njit(cache=True)
def _mtv(r, f0, f1, f2):
    """R^T f for row-major R entries r (9 floats) and a 3-vector f."""
    return (r[0] * f0 + r[3] * f1 + r[6] * f2,
            r[1] * f0 + r[4] * f1 + r[7] * f2,
            r[2] * f0 + r[5] * f1 + r[8] * f2)


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


# The platform's constants, packed for the compiled functions (PlatformModel.kernel_parameters):
# rho, current, length, diameter, Cd_n, Cd_a, spin damping, net buoyancy, weight, the attachment
# points r_c,k (3 per group, group 1 first), r_rotor (3), r_g (3), diag M_A (6), M_RB + M_1* (36,
# row-major), (M_RB + M_A + M_1*)^-1 (36); M_1* holds every group's top node.
K_RHO, K_U, K_LEN, K_DIA, K_CDN, K_CDA, K_SPIN, K_NB, K_WT = range(9)
K_RC = 9
K_RR = K_RC + 3 * ATTACHMENTS
K_RG, K_MA = K_RR + 3, K_RR + 6
K_MB = K_MA + 6
K_MINV = K_MB + 36
K_SIZE = K_MINV + 36


@njit(cache=True)
def derivative_kernel(x, loads, held, k, yj, out):
    """d(state)/dt into out (12,) for state x (12,), the N_LOADS inertial loads [cable_force,
    rotor_force, rotor_moment, cable_force2, ...] and packed constants k (K_*); with held (6,) not
    NaN, held is the rotor force and moment in the body frame, replacing R^T rotor_force and
    R^T rotor_moment. The terms, in the body frame:
      -C_RB(V)V - C_A(V_r)V_r = [a1 x w ; a1 x v + a2 x w] with a = M nu, for both matrices;
      F_G = [N up_b ; -G r_g x up_b],  up_b = R^T e_Y;   F_cur = -M_A [w x u_c,b ; 0];
      cables: sum over the groups of f_b,k = R^T F_k and r_c,k x f_b,k (group 1 first, the others
      added to it, so that groups without a force leave every rounding as with one line);
      rotor: R^T F at r_rotor (+ R^T M_rotor).
    """
    roll, yaw, pitch = x[3], x[4], x[5]
    v0, v1, v2, w0, w1, w2 = x[6], x[7], x[8], x[9], x[10], x[11]
    r = rotation_entries(roll, yaw, pitch)             # row-major R (body -> inertial)
    u = k[K_U]
    cb = (u * r[0], u * r[1], u * r[2])                 # R^T (U, 0, 0)
    up = (r[3], r[4], r[5])                             # R^T (0, 1, 0)
    f0, f1, f2 = _mtv(r, loads[0], loads[1], loads[2])
    m0, m1, m2 = _cross(k[K_RC], k[K_RC + 1], k[K_RC + 2], f0, f1, f2)
    for g in range(1, ATTACHMENTS):
        j, q = 9 + 3 * (g - 1), K_RC + 3 * g
        fg = _mtv(r, loads[j], loads[j + 1], loads[j + 2])
        mk = _cross(k[q], k[q + 1], k[q + 2], fg[0], fg[1], fg[2])
        f0, f1, f2 = f0 + fg[0], f1 + fg[1], f2 + fg[2]
        m0, m1, m2 = m0 + mk[0], m1 + mk[1], m2 + mk[2]
    fc, mc = (f0, f1, f2), (m0, m1, m2)
    if math.isnan(held[0]):
        fr = _mtv(r, loads[3], loads[4], loads[5])
        mr = _mtv(r, loads[6], loads[7], loads[8])
    else:
        fr = (held[0], held[1], held[2])
        mr = (held[3], held[4], held[5])
    vr = (v0 - cb[0], v1 - cb[1], v2 - cb[2])
    a = np.zeros(6)
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += k[K_MB + 6 * i + j] * x[6 + j]
        a[i] = acc
    ma = k[K_MA:K_MA + 6]
    b = (ma[0] * vr[0], ma[1] * vr[1], ma[2] * vr[2], ma[3] * w0, ma[4] * w1, ma[5] * w2)
    hyd = strip_hydrodynamics((v0, v1, v2), (w0, w1, w2), cb, k[K_RHO], k[K_LEN], k[K_DIA], k[K_CDN],
                              k[K_CDA], k[K_SPIN], yj)
    a1w = _cross(a[0] + b[0], a[1] + b[1], a[2] + b[2], w0, w1, w2)
    a1v = _cross(a[0], a[1], a[2], v0, v1, v2)
    b1v = _cross(b[0], b[1], b[2], vr[0], vr[1], vr[2])
    a2w = _cross(a[3] + b[3], a[4] + b[4], a[5] + b[5], w0, w1, w2)
    mrot = _cross(k[K_RR], k[K_RR + 1], k[K_RR + 2], fr[0], fr[1], fr[2])
    mg = _cross(k[K_RG], k[K_RG + 1], k[K_RG + 2], up[0], up[1], up[2])
    wc = _cross(w0, w1, w2, cb[0], cb[1], cb[2])
    nb, wt = k[K_NB], k[K_WT]
    tau = np.empty(6)
    for i in range(3):
        tau[i] = a1w[i] + hyd[i] + fc[i] + fr[i] + nb * up[i] - ma[i] * wc[i]
        tau[3 + i] = a1v[i] + b1v[i] + a2w[i] + hyd[3 + i] + mc[i] + mr[i] + mrot[i] - wt * mg[i]
    out[0] = r[0] * v0 + r[1] * v1 + r[2] * v2
    out[1] = r[3] * v0 + r[4] * v1 + r[5] * v2
    out[2] = r[6] * v0 + r[7] * v1 + r[8] * v2
    cf, sf = math.cos(roll), math.sin(roll)
    ct, tt = math.cos(pitch), math.tan(pitch)
    out[3] = w0 - tt * (cf * w1 - sf * w2)             # C2 @ w (eq. 1)
    out[4] = (cf * w1 - sf * w2) / ct
    out[5] = sf * w1 + cf * w2
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += k[K_MINV + 6 * i + j] * tau[j]
        out[6 + i] = acc


@njit(cache=True)
def step_kernel(x, loads, k, yj, h, x_new, acc):
    """One classical RK4 step of h (s) with the loads held (the rotor force and moment held in
    the body frame, see PlatformModel.step): the new state into x_new (12,), and the inertial
    acceleration of every attachment point at the end of the step, from RK4's last stage, into
    acc (ATTACHMENTS, 3)."""
    r = rotation_entries(x[3], x[4], x[5])
    held = np.empty(6)
    held[0], held[1], held[2] = _mtv(r, loads[3], loads[4], loads[5])
    held[3], held[4], held[5] = _mtv(r, loads[6], loads[7], loads[8])
    k1, k2, k3, k4 = np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    derivative_kernel(x, loads, held, k, yj, k1)
    derivative_kernel(x + 0.5 * h * k1, loads, held, k, yj, k2)
    derivative_kernel(x + 0.5 * h * k2, loads, held, k, yj, k3)
    derivative_kernel(x + h * k3, loads, held, k, yj, k4)
    x_new[:] = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    fairlead_accelerations_kernel(x_new, k4, k, acc)


# The kinematic outputs: the single line's seven, then each further group's point and its velocity
KINEMATICS = ("velocity", "fairlead", "fairlead_velocity", "hub", "hub_velocity", "shaft_axis",
              "angular_velocity_inertial",
              *(attachment_name(base, g) for g in range(2, ATTACHMENTS + 1)
                for base in ("fairlead", "fairlead_velocity")))


@njit(cache=True)
def kinematics_kernel(x, k, out):
    """The rows of out (len(KINEMATICS), 3), in the order of KINEMATICS, for state x (inertial; m,
    m/s, unit): R v, X + R r_c, R (v + w x r_c), X + R r_r, R (v + w x r_r), R e_x, R w, then
    X + R r_c,k and R (v + w x r_c,k) of the groups k = 2 .. ATTACHMENTS."""
    r = rotation_entries(x[3], x[4], x[5])
    v0, v1, v2, w0, w1, w2 = x[6], x[7], x[8], x[9], x[10], x[11]
    for row, (b0, b1, b2, pos) in enumerate((
            (v0, v1, v2, False),
            (k[K_RC], k[K_RC + 1], k[K_RC + 2], True),
            (v0 + (w1 * k[K_RC + 2] - w2 * k[K_RC + 1]), v1 + (w2 * k[K_RC] - w0 * k[K_RC + 2]),
             v2 + (w0 * k[K_RC + 1] - w1 * k[K_RC]), False),
            (k[K_RR], k[K_RR + 1], k[K_RR + 2], True),
            (v0 + (w1 * k[K_RR + 2] - w2 * k[K_RR + 1]), v1 + (w2 * k[K_RR] - w0 * k[K_RR + 2]),
             v2 + (w0 * k[K_RR + 1] - w1 * k[K_RR]), False),
            (1.0, 0.0, 0.0, False),
            (w0, w1, w2, False))):
        out[row, 0] = r[0] * b0 + r[1] * b1 + r[2] * b2
        out[row, 1] = r[3] * b0 + r[4] * b1 + r[5] * b2
        out[row, 2] = r[6] * b0 + r[7] * b1 + r[8] * b2
        if pos:
            out[row, 0] += x[0]
            out[row, 1] += x[1]
            out[row, 2] += x[2]
    for g in range(1, ATTACHMENTS):
        q, row = K_RC + 3 * g, 7 + 2 * (g - 1)
        c0, c1, c2 = k[q], k[q + 1], k[q + 2]
        b0, b1, b2 = v0 + (w1 * c2 - w2 * c1), v1 + (w2 * c0 - w0 * c2), v2 + (w0 * c1 - w1 * c0)
        out[row, 0] = x[0] + (r[0] * c0 + r[1] * c1 + r[2] * c2)
        out[row, 1] = x[1] + (r[3] * c0 + r[4] * c1 + r[5] * c2)
        out[row, 2] = x[2] + (r[6] * c0 + r[7] * c1 + r[8] * c2)
        out[row + 1, 0] = r[0] * b0 + r[1] * b1 + r[2] * b2
        out[row + 1, 1] = r[3] * b0 + r[4] * b1 + r[5] * b2
        out[row + 1, 2] = r[6] * b0 + r[7] * b1 + r[8] * b2


# Every output of Platform.fmu, in the order output_kernel writes them (names of interface.PLATFORM):
# the single line's 33, then per group k = 2 .. ATTACHMENTS its point, velocity and acceleration
OUTPUTS = ("x", "y", "z", "roll", "yaw", "pitch", *(f"{v}.{a}" for v in ("velocity", "angular_velocity") for a in "xyz"),
           *(f"{v}.{a}" for v in KINEMATICS[1:6] for a in "xyz"),
           *(f"fairlead_acceleration.{a}" for a in "xyz"), *(f"angular_velocity_inertial.{a}" for a in "xyz"),
           *(f"{attachment_name(v, g)}.{a}" for g in range(2, ATTACHMENTS + 1)
             for v in ("fairlead", "fairlead_velocity", "fairlead_acceleration") for a in "xyz"))


@njit(cache=True)
def output_kernel(x, acc, k, kin, out):
    """Every output (OUTPUTS' order) of state x with the attachment points' accelerations acc
    (ATTACHMENTS, 3) into out; kin (len(KINEMATICS), 3) is scratch for kinematics_kernel."""
    kinematics_kernel(x, k, kin)
    for i in range(6):
        out[i] = x[i]
    for a in range(3):
        out[6 + a] = kin[0, a]           # velocity, inertial
        out[9 + a] = x[9 + a]            # angular velocity, body
        for row in range(1, 6):          # fairlead .. shaft_axis
            out[12 + 3 * (row - 1) + a] = kin[row, a]
        out[27 + a] = acc[0, a]
        out[30 + a] = kin[6, a]          # angular velocity, inertial
        for g in range(1, ATTACHMENTS):  # the further groups: point, velocity, acceleration
            base, row = 33 + 9 * (g - 1), 7 + 2 * (g - 1)
            out[base + a] = kin[row, a]
            out[base + 3 + a] = kin[row + 1, a]
            out[base + 6 + a] = acc[g, a]


@njit(cache=True)
def step_outputs_kernel(x, loads, k, yj, h, x_new, acc, kin, out):
    """step_kernel, then output_kernel of the new state: a step and every output in one call."""
    step_kernel(x, loads, k, yj, h, x_new, acc)
    output_kernel(x_new, acc, k, kin, out)


@njit(cache=True)
def fairlead_accelerations_kernel(x, d, k, acc):
    """Inertial acceleration of every attachment point (m/s2) into the rows of acc (ATTACHMENTS,
    3), in state x with state derivative d (fairlead_acceleration_kernel)."""
    for g in range(ATTACHMENTS):
        fairlead_acceleration_kernel(x, d, k, K_RC + 3 * g, acc[g])


@njit(cache=True)
def fairlead_acceleration_kernel(x, d, k, q, acc):
    """Inertial acceleration (m/s2) into acc (3,) of the attachment point r_c at k[q:q + 3] (group
    1's at K_RC), in state x with state derivative d:
    d/dt R (v + w x r_c) = R [w x (v + w x r_c) + dv/dt + dw/dt x r_c]."""
    r = rotation_entries(x[3], x[4], x[5])
    rc0, rc1, rc2 = k[q], k[q + 1], k[q + 2]
    wr = _cross(x[9], x[10], x[11], rc0, rc1, rc2)
    rel = (x[6] + wr[0], x[7] + wr[1], x[8] + wr[2])
    t1 = _cross(x[9], x[10], x[11], rel[0], rel[1], rel[2])
    t2 = _cross(d[9], d[10], d[11], rc0, rc1, rc2)
    b0, b1, b2 = t1[0] + d[6] + t2[0], t1[1] + d[7] + t2[1], t1[2] + d[8] + t2[2]
    acc[0] = r[0] * b0 + r[1] * b1 + r[2] * b2
    acc[1] = r[3] * b0 + r[4] * b1 + r[5] * b2
    acc[2] = r[6] * b0 + r[7] * b1 + r[8] * b2


def full_loads(loads) -> np.ndarray:
    """The N_LOADS inertial loads from N_LOADS or the single line's 9 (the other groups' forces 0)."""
    loads = np.asarray(loads, dtype=float)
    if loads.shape == (9,):
        return np.concatenate((loads, np.zeros(N_LOADS - 9)))
    if loads.shape != (N_LOADS,):
        raise ValueError(f"the platform's loads have shape {loads.shape}, not ({N_LOADS},) or (9,): "
                         "[cable_force, rotor_force, rotor_moment, cable_force2, ...]")
    return loads


@dataclass(frozen=True)
class PlatformModel:
    """Constant data of one platform, built from the FMU parameters (SI units, see interface.PLATFORM)."""

    rho: float
    g: float
    current: float
    length: float
    diameter: float
    mass: float
    weight: float
    net_buoyancy: float
    r_g: np.ndarray
    r_rotor: np.ndarray
    r_fairleads: np.ndarray     # (ATTACHMENTS, 3): every group's attachment point, body frame (m)
    top_node_masses: np.ndarray  # (ATTACHMENTS,): the top-node mass each group carries (kg)
    cd_normal: float
    cd_axial: float
    spin_damping: float
    m_body: np.ndarray      # M_RB + M_1* (rigid parts, for C_RB)
    m_added: np.ndarray     # M_A
    m_inv: np.ndarray       # (M_RB + M_A + M_1*)^-1
    initial: np.ndarray
    strips: np.ndarray      # strip centres y_j (m)
    seabed_depth: float = math.inf

    @property
    def r_fairlead(self) -> np.ndarray:
        """Group 1's attachment point (fairlead_location), body frame (m)."""
        return self.r_fairleads[0]

    def below_seabed(self, state: np.ndarray) -> str | None:
        """Why a state is refused, when the bottom of the hull (hull_reach) is below the seabed
        (Y < -seabed_depth; the model has no hull-seabed contact); None when it is clear of it."""
        bottom = state[1] - hull_reach(self.length, 0.5 * self.diameter, state[3], state[4], state[5])
        if not bottom < -self.seabed_depth:
            return None
        return (f"the bottom of the hull reached Y = {bottom:.4f} m (the CB at Y = {state[1]:.4f} m), below the seabed "
                f"at Y = {-self.seabed_depth:.10g} m (seabed_depth); the model has no hull-seabed contact "
                f"(net_buoyancy = {self.net_buoyancy:.10g} N)")

    @classmethod
    def from_parameters(cls, p: dict) -> "PlatformModel":
        rho, g, n = p["water_density"], p["gravity"], p["net_buoyancy"]
        mass = rho * p["displaced_volume"] - n / g
        if not mass > 0.0:
            raise PlatformError(
                f"net_buoyancy = {n!r} N leaves a mass of {mass:.6g} kg; it must stay below "
                f"water_density*gravity*displaced_volume = {rho * g * p['displaced_volume']:.6g} N")
        vec = lambda name: np.array([p[f"{name}.{a}"] for a in "xyz"], dtype=float)  # noqa: E731
        r_g = vec("cg")
        r_cs = np.array([vec(attachment_name("fairlead_location", g)) for g in range(1, ATTACHMENTS + 1)])
        top_masses = np.array([float(p[attachment_name("top_node_mass", g)]) for g in range(1, ATTACHMENTS + 1)])
        _check_layout(p, vec("rotor_location"))
        inertia = np.diag([p["inertia.xx"], p["inertia.yy"], p["inertia.zz"]])
        m_body = rigid_body_mass_matrix(mass, r_g, inertia)
        for m_k, r_k in zip(top_masses, r_cs):      # group 1 first: as the single line's
            m_body = m_body + point_mass_matrix(m_k, r_k)
        l11, l22, l44, l55 = (p[f"added_mass.{k}"] for k in ("l11", "l22", "l44", "l55"))
        m_added = np.diag([l11, l22, l11, l44, l55, l44])
        m_total = m_body + m_added
        try:
            np.linalg.cholesky(m_total)
        except np.linalg.LinAlgError:
            raise PlatformError("the mass matrix M_RB + M_A + M_1* is not positive definite; "
                                "check inertia.* and added_mass.*") from None
        initial = np.zeros(12)
        initial[:6] = [p[f"initial.{k}"] for k in ("x", "y", "z", "roll", "yaw", "pitch")]
        return cls(rho=rho, g=g, current=p["current_speed"], length=p["length"], diameter=p["diameter"],
                   mass=mass, weight=mass * g, net_buoyancy=n, r_g=r_g, r_rotor=vec("rotor_location"),
                   r_fairleads=r_cs, top_node_masses=top_masses, cd_normal=p["cd_normal"], cd_axial=p["cd_axial"],
                   spin_damping=p["spin_damping"], m_body=m_body, m_added=m_added,
                   m_inv=np.linalg.inv(m_total), initial=initial, strips=strip_positions(p["length"]),
                   seabed_depth=p["seabed_depth"])

    @cached_property
    def kernel_parameters(self) -> np.ndarray:
        """The constants packed for the compiled kernels (K_* above)."""
        k = np.empty(K_SIZE)
        k[:K_RC] = (self.rho, self.current, self.length, self.diameter, self.cd_normal, self.cd_axial,
                    self.spin_damping, self.net_buoyancy, self.weight)
        k[K_RC:K_RR] = self.r_fairleads.reshape(-1)
        k[K_RR:K_RR + 3], k[K_RG:K_RG + 3] = self.r_rotor, self.r_g
        k[K_MA:K_MB] = np.diag(self.m_added)
        k[K_MB:K_MINV] = self.m_body.reshape(-1)
        k[K_MINV:] = self.m_inv.reshape(-1)
        return k

    def derivative(self, state: np.ndarray, loads_inertial: np.ndarray, rotor_loads_body=None) -> np.ndarray:
        """d(state)/dt for the inertial loads [cable_force, rotor_force, rotor_moment, cable_force2,
        ...] (N_LOADS, or the single line's 9: no force on the other groups); with
        rotor_loads_body (the rotor force and moment in the body frame, 6 floats) given, those
        replace R^T rotor_force and R^T rotor_moment (derivative_kernel)."""
        out = np.empty(12)
        held = np.full(6, np.nan) if rotor_loads_body is None else np.asarray(rotor_loads_body, dtype=float)
        derivative_kernel(np.asarray(state, dtype=float), full_loads(loads_inertial), held,
                          self.kernel_parameters, self.strips, out)
        return out

    def step(self, state: np.ndarray, loads_inertial: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance the state by h (s) with the loads held constant (classical RK4, step_kernel):
        the cable force in the inertial frame, the rotor force and moment in the body frame (they
        are the thrust along and the torque about the body-fixed shaft: held in the inertial
        frame, their direction would lag the body's rotation by half a step, which in the
        paper's start-up, spinning +-117 deg, was the largest coupling error of all).

        The loads are N_LOADS (or the single line's 9, see derivative). Returns the new state and
        the inertial acceleration of every attachment point at the end of the step, (ATTACHMENTS,
        3), group 1's first (from RK4's last stage derivative, to O(h^4) in the state)."""
        x_new, acc = np.empty(12), np.empty((ATTACHMENTS, 3))
        step_kernel(np.asarray(state, dtype=float), full_loads(loads_inertial),
                    self.kernel_parameters, self.strips, float(h), x_new, acc)
        return x_new, acc

    def step_into(self, state: np.ndarray, loads_inertial: np.ndarray, h: float, x_new: np.ndarray,
                  acc: np.ndarray, out: np.ndarray) -> None:
        """step() with N_LOADS loads, into x_new (12,) and acc (ATTACHMENTS, 3), and every output
        of the new state into out (OUTPUTS' order) (step_outputs_kernel)."""
        step_outputs_kernel(state, loads_inertial, self.kernel_parameters, self.strips, float(h), x_new, acc,
                            self._kinematics_scratch, out)

    @cached_property
    def _kinematics_scratch(self) -> np.ndarray:
        """Scratch rows for kinematics_kernel inside step_into (overwritten by every call: the step
        loop allocates nothing for them)."""
        return np.empty((len(KINEMATICS), 3))

    def output_vector(self, state: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """Every output of a state with the attachment points' accelerations acc (ATTACHMENTS, 3)
        (OUTPUTS' order)."""
        out = np.empty(len(OUTPUTS))
        output_kernel(np.asarray(state, dtype=float), np.asarray(acc, dtype=float), self.kernel_parameters,
                      np.empty((len(KINEMATICS), 3)), out)
        return out

    def fairlead_acceleration(self, state: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Inertial acceleration of group 1's fairlead (m/s2) in state with state derivative d:
        d/dt R (v + w x r_c) = R [w x (v + w x r_c) + dv/dt + dw/dt x r_c]."""
        acc = np.empty(3)
        fairlead_acceleration_kernel(np.asarray(state, dtype=float), np.asarray(d, dtype=float),
                                     self.kernel_parameters, K_RC, acc)
        return acc

    def fairlead_accelerations(self, state: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Inertial acceleration of every attachment point (ATTACHMENTS, 3; m/s2), group 1's first,
        in state with state derivative d (fairlead_acceleration)."""
        acc = np.empty((ATTACHMENTS, 3))
        fairlead_accelerations_kernel(np.asarray(state, dtype=float), np.asarray(d, dtype=float),
                                      self.kernel_parameters, acc)
        return acc

    def outputs(self, state: np.ndarray) -> dict:
        """Every output of Platform.fmu (interface.PLATFORM) that a state gives, of every group
        (the accelerations need the state's derivative too: fairlead_accelerations)."""
        out = dict(zip(("x", "y", "z", "roll", "yaw", "pitch"), state[:6].tolist()))
        out["angular_velocity"] = state[9:12]
        out.update(self.kinematics(state))
        return out

    def kinematics(self, state: np.ndarray) -> dict[str, np.ndarray]:
        """Inertial velocity, every group's fairlead and its velocity, hub and shaft axis of a state
        (m, m/s, unit vector), by the names of KINEMATICS; kinematics_kernel."""
        out = np.empty((len(KINEMATICS), 3))
        kinematics_kernel(np.asarray(state, dtype=float), self.kernel_parameters, out)
        return dict(zip(KINEMATICS, out))
