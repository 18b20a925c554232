"""The platform: a 6-DOF Newton-Euler body about its centre of buoyancy (docs/physics.md sections 2-5, 8).

State (12,): [X, Y, Z, roll, yaw, pitch, vx, vy, vz, wx, wy, wz]
    position of the CB (m, inertial), Euler angles (rad), body-frame linear velocity (m/s) and
    body-frame angular velocity (rad/s).

Equation of motion (Fossen's relative-velocity form, body frame, about the CB):

    (M_RB + M_A + M_1*) dV/dt = -C_RB(V) V - C_A(V_r) V_r + F_m(V_r) + F_G + F_rot + F_c + F_cur

with V_r = V - [R^T u_c; 0], F_cur = -M_A [w x R^T u_c; 0] for a steady current u_c = (U, 0, 0),
M_1* the top cable node carried as a point mass at the fairlead (eq. 14), F_m the strip
(cross-flow) hull model of docs/physics.md section 5.3 and
F_G = [R^T (0, N, 0); r_g x R^T (0, -G, 0)].
Integrated by classical RK4 with the loads held over the step; the fairlead acceleration at the
end of the step (from RK4's last stage) is an output, for the cable to follow within its step.

The hull is a cylinder of `length` and `diameter` about body y, the CB at mid-length. Besides
the declared ranges, from_parameters refuses (PlatformError, a ValueError naming the
parameters): a mass <= 0 (net_buoyancy too large); principal moments of inertia that no body
has (one larger than the sum of the other two); a rotor hub inside the hull; a hull or rotor
hub that starts above the sea surface (the buoyancy is that of the whole displaced volume, the
rotor's loads those of a submerged rotor); a mass matrix that is not positive definite. A
fairlead or CG inside or outside the hull is accepted (an attachment on the axis, a bridle or a
strut; ballast below the hull).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .frames import cross, rotation_entries, rotation_matrix, skew

N_STRIPS = 20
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
    axis_y = r[4]                                   # Y component of the hull axis (body y)
    top = 0.5 * length * abs(axis_y) + radius * math.sqrt(max(0.0, 1.0 - axis_y * axis_y))
    pose = f"initial.roll = {roll:.10g} rad, initial.pitch = {pitch:.10g} rad"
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


def strip_hydrodynamics(v, w, current_body, rho, length, diameter, cd_normal, cd_axial, spin_damping,
                        yj: np.ndarray | None = None) -> tuple:
    """Hull force and moment about the CB, body frame (N, N.m), docs/physics.md 5.3; a 6-tuple of floats.

    v, w: body linear (m/s) and angular (rad/s) velocity; current_body: the current in the body
    frame (m/s); yj: strip centres (m), default N_STRIPS equal strips. On strip j, at
    r_j = (0, y_j, 0), the cross-flow water velocity u_j = u_c - (v + w x r_j) has x and z
    components c_x + w_z y_j and c_z - w_x y_j, and the drag is 1/2 rho Cd_n D dy |u_j| u_j.
    Summing needs only the moments S_k = sum |u_j| y_j^k, k = 0, 1, 2. Axial drag acts on the
    maximum cross-section at the CB; spin about y is damped linearly.
    """
    if yj is None:
        yj = strip_positions(length)
    c = 0.5 * rho * cd_normal * diameter * length / len(yj)
    cx, cz = current_body[0] - v[0], current_body[2] - v[2]
    ux = cx + w[2] * yj
    uz = cz - w[0] * yj
    s0, s1, s2 = (np.sqrt(ux * ux + uz * uz) @ _powers(yj)).tolist()
    fx = c * (cx * s0 + w[2] * s1)
    fz = c * (cz * s0 - w[0] * s1)
    mx = c * (cz * s1 - w[0] * s2)            # sum y_j fz_j
    mz = -c * (cx * s1 + w[2] * s2)           # -sum y_j fx_j
    ua = current_body[1] - v[1]
    fy = 0.5 * rho * 0.25 * math.pi * diameter**2 * cd_axial * abs(ua) * ua
    return (fx, fy, fz, mx, -spin_damping * w[1], mz)


def _powers(yj: np.ndarray) -> np.ndarray:
    """(n, 3) columns 1, y, y^2 (cached per strip array)."""
    cached = _POWERS.get(id(yj))
    if cached is None or cached[0] is not yj:
        cached = _POWERS[id(yj)] = (yj, np.column_stack((np.ones_like(yj), yj, yj * yj)))
    return cached[1]


_POWERS: dict = {}


def _mtv(r, f):
    """R^T f for row-major R entries r (9 floats) and a 3-vector f."""
    return (r[0] * f[0] + r[3] * f[1] + r[6] * f[2],
            r[1] * f[0] + r[4] * f[1] + r[7] * f[2],
            r[2] * f[0] + r[5] * f[1] + r[8] * f[2])


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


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
    r_fairlead: np.ndarray
    cd_normal: float
    cd_axial: float
    spin_damping: float
    m_body: np.ndarray      # M_RB + M_1* (rigid parts, for C_RB)
    m_added: np.ndarray     # M_A
    m_inv: np.ndarray       # (M_RB + M_A + M_1*)^-1
    initial: np.ndarray
    strips: np.ndarray      # strip centres y_j (m)

    @cached_property
    def m_added_diag(self) -> tuple:
        return tuple(np.diag(self.m_added).tolist())

    @cached_property
    def rc(self) -> tuple:
        return tuple(self.r_fairlead.tolist())

    @cached_property
    def rr(self) -> tuple:
        return tuple(self.r_rotor.tolist())

    @cached_property
    def rg(self) -> tuple:
        return tuple(self.r_g.tolist())

    @classmethod
    def from_parameters(cls, p: dict) -> "PlatformModel":
        rho, g, n = p["water_density"], p["gravity"], p["net_buoyancy"]
        mass = rho * p["displaced_volume"] - n / g
        if not mass > 0.0:
            raise PlatformError(
                f"net_buoyancy = {n!r} N leaves a mass of {mass:.6g} kg; it must stay below "
                f"water_density*gravity*displaced_volume = {rho * g * p['displaced_volume']:.6g} N")
        vec = lambda name: np.array([p[f"{name}.{a}"] for a in "xyz"], dtype=float)  # noqa: E731
        r_g, r_c = vec("cg"), vec("fairlead_location")
        _check_layout(p, vec("rotor_location"))
        inertia = np.diag([p["inertia.xx"], p["inertia.yy"], p["inertia.zz"]])
        m_body = rigid_body_mass_matrix(mass, r_g, inertia) + point_mass_matrix(p["top_node_mass"], r_c)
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
                   r_fairlead=r_c, cd_normal=p["cd_normal"], cd_axial=p["cd_axial"],
                   spin_damping=p["spin_damping"], m_body=m_body, m_added=m_added,
                   m_inv=np.linalg.inv(m_total), initial=initial, strips=strip_positions(p["length"]))

    def derivative(self, state: np.ndarray, loads_inertial: np.ndarray, rotor_moment_body=None) -> np.ndarray:
        """d(state)/dt for the 9 inertial load components [cable_force, rotor_force, rotor_moment];
        with rotor_moment_body (body frame, 3 floats) given, that replaces R^T rotor_moment.

        Written on Python floats (3-vectors as tuples) because it runs four times per step:
        NumPy's per-call overhead on 3-vectors would dominate. The terms, in the body frame:
          -C_RB(V)V - C_A(V_r)V_r = [a1 x w ; a1 x v + a2 x w] with a = M nu, for both matrices;
          F_G = [N up_b ; -G r_g x up_b],  up_b = R^T e_Y;   F_cur = -M_A [w x u_c,b ; 0];
          cable and rotor: f_b = R^T F, moments r x f_b (+ R^T M_rotor).
        """
        x = state.tolist()
        roll, yaw, pitch = x[3], x[4], x[5]
        v, w = x[6:9], x[9:12]
        r = rotation_entries(roll, yaw, pitch)             # row-major R (body -> inertial)
        u = self.current
        cb = (u * r[0], u * r[1], u * r[2])                 # R^T (U, 0, 0)
        up = (r[3], r[4], r[5])                             # R^T (0, 1, 0)
        L = loads_inertial.tolist()
        fc = _mtv(r, L[0:3])
        fr = _mtv(r, L[3:6])
        mr = _mtv(r, L[6:9]) if rotor_moment_body is None else rotor_moment_body
        vr = (v[0] - cb[0], v[1] - cb[1], v[2] - cb[2])
        a = (self.m_body @ state[6:12]).tolist()
        ma = self.m_added_diag
        b = (ma[0] * vr[0], ma[1] * vr[1], ma[2] * vr[2], ma[3] * w[0], ma[4] * w[1], ma[5] * w[2])
        hyd = strip_hydrodynamics(v, w, cb, self.rho, self.length, self.diameter, self.cd_normal,
                                  self.cd_axial, self.spin_damping, self.strips)
        a1w = _cross((a[0] + b[0], a[1] + b[1], a[2] + b[2]), w)
        a1v = _cross(a[0:3], v)
        b1v = _cross(b[0:3], vr)
        a2w = _cross((a[3] + b[3], a[4] + b[4], a[5] + b[5]), w)
        mc = _cross(self.rc, fc)
        mrot = _cross(self.rr, fr)
        mg = _cross(self.rg, up)
        wc = _cross(w, cb)
        nb, wt = self.net_buoyancy, self.weight
        tau = np.array([
            a1w[i] + hyd[i] + fc[i] + fr[i] + nb * up[i] - ma[i] * wc[i] for i in range(3)
        ] + [
            a1v[i] + b1v[i] + a2w[i] + hyd[3 + i] + mc[i] + mr[i] + mrot[i] - wt * mg[i] for i in range(3)
        ])
        out = np.empty(12)
        out[0:3] = (r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
                    r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
                    r[6] * v[0] + r[7] * v[1] + r[8] * v[2])
        cf, sf = math.cos(roll), math.sin(roll)
        ct, tt = math.cos(pitch), math.tan(pitch)
        out[3:6] = (w[0] - tt * (cf * w[1] - sf * w[2]),      # C2 @ w (eq. 1)
                    (cf * w[1] - sf * w[2]) / ct,
                    sf * w[1] + cf * w[2])
        out[6:] = self.m_inv @ tau
        return out

    def step(self, state: np.ndarray, loads_inertial: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance the state by h (s) with the loads held constant (classical RK4): the cable and
        rotor forces in the inertial frame, the rotor moment in the body frame (it is the shaft
        torque, about the body-fixed shaft: held in the inertial frame, its direction would lag
        the body's spin by half a step, which in the paper's start-up, spinning +-117 deg, was the
        largest coupling error of all).

        Returns the new state and the last stage's derivative k4 (at the end of the step, to
        O(h^4) in the state), from which the end-of-step acceleration is taken."""
        mb = _mtv(rotation_entries(*state[3:6].tolist()), loads_inertial[6:9].tolist())
        k1 = self.derivative(state, loads_inertial, mb)
        k2 = self.derivative(state + 0.5 * h * k1, loads_inertial, mb)
        k3 = self.derivative(state + 0.5 * h * k2, loads_inertial, mb)
        k4 = self.derivative(state + h * k3, loads_inertial, mb)
        return state + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4), k4

    def outputs(self, state: np.ndarray) -> dict:
        """Every output of Platform.fmu (interface.PLATFORM) from a state."""
        out = dict(zip(("x", "y", "z", "roll", "yaw", "pitch"), state[:6].tolist()))
        out["angular_velocity"] = state[9:12]
        out.update(self.kinematics(state))
        return out

    def fairlead_acceleration(self, state: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Inertial acceleration of the fairlead (m/s2) in state with state derivative d:
        d/dt R (v + w x r_c) = R [w x (v + w x r_c) + dv/dt + dw/dt x r_c]."""
        R = rotation_matrix(*state[3:6])
        v, w = state[6:9], state[9:12]
        rel = v + cross(w, self.r_fairlead)
        return R @ (cross(w, rel) + d[6:9] + cross(d[9:12], self.r_fairlead))

    def kinematics(self, state: np.ndarray) -> dict[str, np.ndarray]:
        """Inertial velocity, fairlead, hub and shaft axis of a state (m, m/s, unit vector)."""
        R = rotation_matrix(*state[3:6])
        pos, v, w = state[:3], state[6:9], state[9:12]
        return {
            "velocity": R @ v,
            "fairlead": pos + R @ self.r_fairlead,
            "fairlead_velocity": R @ (v + cross(w, self.r_fairlead)),
            "hub": pos + R @ self.r_rotor,
            "hub_velocity": R @ (v + cross(w, self.r_rotor)),
            "shaft_axis": R[:, 0].copy(),
            "angular_velocity_inertial": R @ w,
        }
