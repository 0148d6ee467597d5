"""Quaternion algebra against scipy's Rotation (an independent implementation)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shipland.frames.quaternion import (
    euler_zyx_from_quat,
    quat_conjugate,
    quat_from_euler_zyx,
    quat_kinematics_matrix,
    quat_multiply,
    rotation_matrix,
    rotation_zyx,
    skew,
)

RNG = np.random.default_rng(7)


def _random_quat():
    q = RNG.normal(size=4)
    return q / np.linalg.norm(q)


def _scipy(q):
    return Rotation.from_quat([q[1], q[2], q[3], q[0]])  # scipy is scalar last


@pytest.mark.parametrize("trial", range(20))
def test_rotation_matrix_matches_scipy(trial):
    q = _random_quat()
    np.testing.assert_allclose(rotation_matrix(q), _scipy(q).as_matrix(), atol=1e-14)


@pytest.mark.parametrize("trial", range(20))
def test_product_is_composition(trial):
    q1, q2 = _random_quat(), _random_quat()
    np.testing.assert_allclose(rotation_matrix(quat_multiply(q1, q2)),
                               rotation_matrix(q1) @ rotation_matrix(q2), atol=1e-14)
    np.testing.assert_allclose(quat_multiply(quat_conjugate(q1), q1), [1, 0, 0, 0], atol=1e-15)


@pytest.mark.parametrize("trial", range(20))
def test_euler_zyx_matches_scipy(trial):
    yaw, pitch, roll = RNG.uniform(-np.pi, np.pi), RNG.uniform(-1.4, 1.4), RNG.uniform(-3, 3)
    q = quat_from_euler_zyx(yaw, pitch, roll)
    ref = Rotation.from_euler("ZYX", [yaw, pitch, roll])
    np.testing.assert_allclose(rotation_matrix(q), ref.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(rotation_zyx(yaw, pitch, roll), ref.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(euler_zyx_from_quat(q), [yaw, pitch, roll], atol=1e-12)


def test_angle2quat_initial_attitude():
    """MATLAB angle2quat(10 deg, -10 deg, 0) in its default ZYX order."""
    q = quat_from_euler_zyx(np.radians(10.0), np.radians(-10.0), 0.0)
    c, s = np.cos(np.radians(5.0)), np.sin(np.radians(5.0))
    np.testing.assert_allclose(q, [c * c, s * s, -s * c, s * c], atol=1e-15)


def test_kinematics_matrix_gives_quaternion_rate():
    """Q_dot = G(Q) Omega with Omega in body axes: compare with the finite difference of
    Q(t) = Q0 (.) exp(Omega t / 2) for constant body rate."""
    q0 = _random_quat()
    omega = np.array([0.3, -0.7, 1.1])
    h = 1e-6
    dq = Rotation.from_rotvec(omega * h)
    qh = quat_multiply(q0, np.r_[dq.as_quat()[3], dq.as_quat()[:3]])
    dqm = Rotation.from_rotvec(-omega * h)
    qm = quat_multiply(q0, np.r_[dqm.as_quat()[3], dqm.as_quat()[:3]])
    np.testing.assert_allclose(quat_kinematics_matrix(q0) @ omega, (qh - qm) / (2 * h),
                               atol=1e-9)
    g = quat_kinematics_matrix(q0)
    np.testing.assert_allclose(g.T @ g, 0.25 * np.eye(3), atol=1e-15)


def test_skew_is_cross_product():
    a, b = RNG.normal(size=3), RNG.normal(size=3)
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), atol=1e-15)
