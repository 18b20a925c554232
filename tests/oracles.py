"""Independent formulas the kernels are tested against (not used by the kernels)."""
import math

import numpy as np


def euler_rate_matrix(roll: float, pitch: float) -> np.ndarray:
    """C2 with [roll_dot, yaw_dot, pitch_dot] = C2 @ omega_body (eq. 1); singular at pitch = +-90 deg."""
    cf, sf = math.cos(roll), math.sin(roll)
    ct, tt = math.cos(pitch), math.tan(pitch)
    return np.array([
        [1.0, -tt * cf, tt * sf],
        [0.0, cf / ct, -sf / ct],
        [0.0, sf, cf],
    ])


def rotated(axis, omega, h: float) -> np.ndarray:
    """axis turned by the constant angular velocity omega (rad/s) for h (s): SciPy's rotation
    of the rotation vector omega h."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_rotvec(np.asarray(omega, dtype=float) * h).apply(np.asarray(axis, dtype=float))


def newton_euler_at_rest_residual(p: dict, accel: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """What is left of the body-frame load tau (6,: force, moment about the CB) after the forces
    that the body-frame accelerations accel (6,) of a platform at rest need, written from
    docs/physics.md 2.2 without its matrices, for Platform parameters p: the hull's mass
    (rho V - N/g) at the CG with the inertia about the CG, the cable's top-node mass at the
    fairlead and the diagonal added mass (l11 = l33, l44 = l66). At rest no Coriolis term acts."""
    dv, dw = np.asarray(accel[:3], dtype=float), np.asarray(accel[3:], dtype=float)
    mass = p["water_density"] * p["displaced_volume"] - p["net_buoyancy"] / p["gravity"]
    r_g = np.array([p[f"cg.{a}"] for a in "xyz"])
    r_c = np.array([p[f"fairlead_location.{a}"] for a in "xyz"])
    inertia = np.array([p[f"inertia.{a}{a}"] for a in "xyz"])
    l11, l22, l44, l55 = (p[f"added_mass.{k}"] for k in ("l11", "l22", "l44", "l55"))
    a_g, a_c = dv + np.cross(dw, r_g), dv + np.cross(dw, r_c)            # accelerations of the CG, fairlead
    force = mass * a_g + p["top_node_mass"] * a_c + np.array([l11, l22, l11]) * dv
    moment = (inertia * dw + mass * np.cross(r_g, a_g) + p["top_node_mass"] * np.cross(r_c, a_c)
              + np.array([l44, l55, l44]) * dw)
    return np.asarray(tau, dtype=float) - np.concatenate([force, moment])
