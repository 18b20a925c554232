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
