"""Frames and kinematics (PHYSICS.md section 1).

Inertial frame: X downstream (along the current), Y up, Z = X x Y, origin at the sea surface.
Body frame: origin at the centre of buoyancy, y along the long axis, x toward the rotor side.
Euler angles: roll phi about body x, yaw psi about body y (the long axis), pitch theta about
body z; rotation sequence psi about Y, then theta about z', then phi about x''.
All angles in rad.
"""
from __future__ import annotations

import numpy as np


def skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix S(a) with S(a) @ b == cross(a, b)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation_matrix(roll: float, yaw: float, pitch: float) -> np.ndarray:
    """Body-to-inertial rotation R = R_y(yaw) R_z(pitch) R_x(roll) (dimensionless, 3x3).

    A body vector v_b maps to the inertial frame as R @ v_b; R.T maps back.
    """
    cf, sf = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(yaw), np.sin(yaw)
    ct, st = np.cos(pitch), np.sin(pitch)
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    return ry @ rz @ rx


def euler_rate_matrix(roll: float, pitch: float) -> np.ndarray:
    """C2 with [roll_dot, yaw_dot, pitch_dot] = C2 @ omega_body (eq. 1); singular at pitch = +-90 deg."""
    cf, sf = np.cos(roll), np.sin(roll)
    ct, tt = np.cos(pitch), np.tan(pitch)
    return np.array([
        [1.0, -tt * cf, tt * sf],
        [0.0, cf / ct, -sf / ct],
        [0.0, sf, cf],
    ])
