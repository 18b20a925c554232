"""Frames and kinematics (docs/physics.md section 1).

Inertial frame: X downstream (along the current), Y up, Z = X x Y, origin at the sea surface.
Body frame: origin at the centre of buoyancy, y along the long axis, x toward the rotor side.
Euler angles: roll phi about body x, yaw psi about body y (the long axis), pitch theta about
body z; rotation sequence psi about Y, then theta about z', then phi about x''.
All angles in rad.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit


def skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix S(a) with S(a) @ b == cross(a, b)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def cross(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross is ~20x slower on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def rotation_entries(roll: float, yaw: float, pitch: float) -> tuple:
    """The nine entries, row by row, of R = R_y(yaw) R_z(pitch) R_x(roll), multiplied out."""
    cf, sf = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(yaw), math.sin(yaw)
    ct, st = math.cos(pitch), math.sin(pitch)
    return (cp * ct, -cp * st * cf + sp * sf, cp * st * sf + sp * cf,
            st, ct * cf, -ct * sf,
            -sp * ct, sp * st * cf + cp * sf, -sp * st * sf + cp * cf)


def rotation_matrix(roll: float, yaw: float, pitch: float) -> np.ndarray:
    """Body-to-inertial rotation R = R_y(yaw) R_z(pitch) R_x(roll) (dimensionless, 3x3).

    A body vector v_b maps to the inertial frame as R @ v_b; R.T maps back.
    """
    return np.array(rotation_entries(roll, yaw, pitch)).reshape(3, 3)
