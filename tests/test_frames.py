"""Kinematics (docs/physics.md section 1): R is a rotation and C2 maps body rates to Euler rates."""
import numpy as np
import pytest

from oracles import euler_rate_matrix, rotation, skew as oracle_skew
from umpcosim.packed.physics.frames import cross, rotation_matrix, skew


@pytest.mark.parametrize("angles", [(0.1, -0.4, 0.2), (-0.3, 2.0, -0.5), (0.0, 0.0, 0.0)])
def test_rotation_is_orthonormal_and_right_handed(angles):
    R = rotation_matrix(*angles)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


def test_rotation_sequence_yaw_then_pitch_then_roll():
    # yaw alone turns body x toward inertial -Z (rotation about +Y)
    np.testing.assert_allclose(rotation_matrix(0, np.pi / 2, 0) @ [1, 0, 0], [0, 0, -1], atol=1e-15)
    # pitch alone turns body x toward +Y (rotation about body z)
    np.testing.assert_allclose(rotation_matrix(0, 0, np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    # roll alone turns body y toward +Z (rotation about body x)
    np.testing.assert_allclose(rotation_matrix(np.pi / 2, 0, 0) @ [0, 1, 0], [0, 0, 1], atol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_rotation_matches_scipys_intrinsic_yzx(seed):
    """R = R_y(yaw) R_z(pitch) R_x(roll) against SciPy's Rotation (tests/oracles.py), angles of
    every sign and beyond 90 degrees, so that a swapped angle, sign or order cannot pass."""
    angles = np.random.default_rng(seed).uniform(-3.0, 3.0, 3)
    np.testing.assert_allclose(rotation_matrix(*angles), rotation(*angles), rtol=0, atol=1e-14)


def test_skew_is_the_cross_product():
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -1.1])
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), rtol=1e-15)
    np.testing.assert_array_equal(skew(a), oracle_skew(a))


def test_euler_rates_match_dR_dt():
    """dR/dt = R S(w) with [roll, yaw, pitch]' = C2 w: checked by central differences."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        eta = rng.uniform(-0.6, 0.6, 3)
        w = rng.normal(size=3)
        rates = euler_rate_matrix(eta[0], eta[2]) @ w
        dt = 1e-6
        dR = (rotation_matrix(*(eta + dt * rates)) - rotation_matrix(*(eta - dt * rates))) / (2 * dt)
        np.testing.assert_allclose(dR, rotation_matrix(*eta) @ skew(w), atol=1e-8)


def test_cross_matches_numpy():
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -1.1])
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), rtol=1e-15)
