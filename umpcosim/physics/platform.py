"""The platform: a 6-DOF Newton-Euler body about its centre of buoyancy (PHYSICS.md sections 2-5, 8).

State (12,): [X, Y, Z, roll, yaw, pitch, vx, vy, vz, wx, wy, wz]
    position of the CB (m, inertial), Euler angles (rad), body-frame linear velocity (m/s) and
    body-frame angular velocity (rad/s).

Equation of motion (Fossen's relative-velocity form, body frame, about the CB):

    (M_RB + M_A + M_1*) dV/dt = -C_RB(V) V - C_A(V_r) V_r + F_m(V_r) + F_G + F_rot + F_c + F_cur

with V_r = V - [R^T u_c; 0], F_cur = -M_A [w x R^T u_c; 0] for a steady current u_c = (U, 0, 0),
M_1* the top cable node carried as a point mass at the fairlead (eq. 14), F_m the strip
(cross-flow) hull model of section 5.3 and F_G = [R^T (0, N, 0); r_g x R^T (0, -G, 0)].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frames import euler_rate_matrix, rotation_matrix, skew

N_STRIPS = 20
STATE_NAMES = ("x", "y", "z", "roll", "yaw", "pitch", "vx", "vy", "vz", "wx", "wy", "wz")


class PlatformError(ValueError):
    """A parameter set that defines no physical platform."""


def point_mass_matrix(mass: float, r: np.ndarray) -> np.ndarray:
    """6x6 rigid-body mass matrix (kg, kg.m, kg.m2) of a point mass at body position r (m) about the origin."""
    s = skew(r)
    return np.block([[mass * np.eye(3), -mass * s], [mass * s, -mass * s @ s]])


def rigid_body_mass_matrix(mass: float, r_g: np.ndarray, inertia_cg: np.ndarray) -> np.ndarray:
    """M_RB about the CB (section 2): mass (kg), CG r_g (m, body), inertia about the CG (kg.m2, 3x3)."""
    m = point_mass_matrix(mass, r_g)
    m[3:, 3:] += inertia_cg
    return m


def coriolis_force(mass_matrix: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """-C(nu) nu for a symmetric 6x6 mass matrix, C from Fossen's m2c (N, N.m)."""
    v, w = nu[:3], nu[3:]
    a1 = mass_matrix[:3, :3] @ v + mass_matrix[:3, 3:] @ w
    a2 = mass_matrix[3:, :3] @ v + mass_matrix[3:, 3:] @ w
    return -np.concatenate((np.cross(w, a1), np.cross(v, a1) + np.cross(w, a2)))


def strip_hydrodynamics(v, w, current_body, rho, length, diameter, cd_normal, cd_axial, spin_damping,
                        n_strips: int = N_STRIPS) -> np.ndarray:
    """Hull force and moment about the CB, body frame (N, N.m), section 5.3.

    v, w: body linear (m/s) and angular (rad/s) velocity; current_body: the current in the body
    frame (m/s). Cross-flow drag on n strips along the long axis y, axial drag on the
    maximum cross-section at the CB, and linear spin damping about y.
    """
    dy = length / n_strips
    yj = -0.5 * length + (np.arange(n_strips) + 0.5) * dy
    # water velocity relative to strip j: u_c - (v + w x r_j), r_j = (0, y_j, 0)
    unx = current_body[0] - v[0] + w[2] * yj
    unz = current_body[2] - v[2] - w[0] * yj
    k = 0.5 * rho * cd_normal * diameter * dy * np.hypot(unx, unz)
    fx, fz = k * unx, k * unz
    ua = current_body[1] - v[1]
    area = 0.25 * np.pi * diameter**2
    fy = 0.5 * rho * area * cd_axial * abs(ua) * ua
    return np.array([fx.sum(), fy, fz.sum(), (yj * fz).sum(), -spin_damping * w[1], -(yj * fx).sum()])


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
                   m_inv=np.linalg.inv(m_total), initial=initial)

    def body_loads(self, R: np.ndarray, cable_force, rotor_force, rotor_moment) -> np.ndarray:
        """External loads given in the inertial frame, as a body-frame wrench about the CB (N, N.m)."""
        fc = R.T @ cable_force
        fr = R.T @ rotor_force
        return np.concatenate((fc + fr, np.cross(self.r_fairlead, fc) + R.T @ rotor_moment
                               + np.cross(self.r_rotor, fr)))

    def derivative(self, state: np.ndarray, loads_inertial: np.ndarray) -> np.ndarray:
        """d(state)/dt for the 9 inertial load components [cable_force, rotor_force, rotor_moment]."""
        roll, yaw, pitch = state[3:6]
        v, w = state[6:9], state[9:12]
        R = rotation_matrix(roll, yaw, pitch)
        current_b = R.T @ np.array([self.current, 0.0, 0.0])
        nu = state[6:12]
        nu_r = np.concatenate((v - current_b, w))
        tau = (coriolis_force(self.m_body, nu) + coriolis_force(self.m_added, nu_r)
               + strip_hydrodynamics(v, w, current_b, self.rho, self.length, self.diameter,
                                     self.cd_normal, self.cd_axial, self.spin_damping)
               + self.body_loads(R, loads_inertial[0:3], loads_inertial[3:6], loads_inertial[6:9]))
        # gravity and buoyancy: net buoyancy at the CB, the weight's moment about the CB
        tau[:3] += R.T[:, 1] * self.net_buoyancy
        tau[3:] += np.cross(self.r_g, -self.weight * R.T[:, 1])
        tau -= self.m_added @ np.concatenate((np.cross(w, current_b), np.zeros(3)))
        out = np.empty(12)
        out[:3] = R @ v
        out[3:6] = euler_rate_matrix(roll, pitch) @ w
        out[6:] = self.m_inv @ tau
        return out

    def step(self, state: np.ndarray, loads_inertial: np.ndarray, h: float) -> np.ndarray:
        """Advance the state by h (s) with the loads held constant (classical RK4)."""
        k1 = self.derivative(state, loads_inertial)
        k2 = self.derivative(state + 0.5 * h * k1, loads_inertial)
        k3 = self.derivative(state + 0.5 * h * k2, loads_inertial)
        k4 = self.derivative(state + h * k3, loads_inertial)
        return state + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def kinematics(self, state: np.ndarray) -> dict[str, np.ndarray]:
        """Inertial velocity, fairlead, hub and shaft axis of a state (m, m/s, unit vector)."""
        R = rotation_matrix(*state[3:6])
        pos, v, w = state[:3], state[6:9], state[9:12]
        return {
            "velocity": R @ v,
            "fairlead": pos + R @ self.r_fairlead,
            "fairlead_velocity": R @ (v + np.cross(w, self.r_fairlead)),
            "hub": pos + R @ self.r_rotor,
            "hub_velocity": R @ (v + np.cross(w, self.r_rotor)),
            "shaft_axis": R[:, 0].copy(),
        }
