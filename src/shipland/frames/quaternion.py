"""Quaternion and rotation algebra: Hamilton, scalar first, body to inertial (SPEC.md 1).

A quaternion is a float64 array ``[eta0, eta1, eta2, eta3]`` of shape (4,). Angular velocities are
body-axis vectors of shape (3,) in rad/s. Every function is compiled with numba and also runs
uncompiled (``NUMBA_DISABLE_JIT=1``) for readable tracebacks and the plain-numpy benchmark.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def skew(b: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix ``S(b)`` with ``S(b) c = b x c`` (Section II.A).

    Parameters
    ----------
    b : ndarray, shape (3,)

    Returns
    -------
    ndarray, shape (3, 3)
    """
    s = np.zeros((3, 3))
    s[0, 1] = -b[2]
    s[0, 2] = b[1]
    s[1, 0] = b[2]
    s[1, 2] = -b[0]
    s[2, 0] = -b[1]
    s[2, 1] = b[0]
    return s


@njit(cache=True)
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product ``a x b`` of two 3-vectors."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def quat_multiply(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Hamilton product ``Q1 (.) Q2`` (Section II.A), scalar first."""
    out = np.empty(4)
    out[0] = q1[0] * q2[0] - q1[1] * q2[1] - q1[2] * q2[2] - q1[3] * q2[3]
    out[1] = q1[0] * q2[1] + q2[0] * q1[1] + q1[2] * q2[3] - q1[3] * q2[2]
    out[2] = q1[0] * q2[2] + q2[0] * q1[2] + q1[3] * q2[1] - q1[1] * q2[3]
    out[3] = q1[0] * q2[3] + q2[0] * q1[3] + q1[1] * q2[2] - q1[2] * q2[1]
    return out


@njit(cache=True)
def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion, ``[eta0, -eta]``."""
    out = np.empty(4)
    out[0] = q[0]
    out[1] = -q[1]
    out[2] = -q[2]
    out[3] = -q[3]
    return out


@njit(cache=True)
def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Body-to-inertial rotation ``R(Q) = (eta0^2 - eta.eta) I + 2 eta eta^T + 2 eta0 S(eta)`` (11).

    Parameters
    ----------
    q : ndarray, shape (4,)
        Unit quaternion, scalar first.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    r = np.empty((3, 3))
    d = w * w - x * x - y * y - z * z
    r[0, 0] = d + 2.0 * x * x
    r[1, 1] = d + 2.0 * y * y
    r[2, 2] = d + 2.0 * z * z
    r[0, 1] = 2.0 * (x * y - w * z)
    r[1, 0] = 2.0 * (x * y + w * z)
    r[0, 2] = 2.0 * (x * z + w * y)
    r[2, 0] = 2.0 * (x * z - w * y)
    r[1, 2] = 2.0 * (y * z - w * x)
    r[2, 1] = 2.0 * (y * z + w * x)
    return r


@njit(cache=True)
def quat_kinematics_matrix(q: np.ndarray) -> np.ndarray:
    """``G(Q) = 1/2 [-eta^T; eta0 I + S(eta)]`` of (11), so that ``Q_dot = G(Q) Omega``.

    Returns
    -------
    ndarray, shape (4, 3)
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    g = np.empty((4, 3))
    g[0, 0] = -x
    g[0, 1] = -y
    g[0, 2] = -z
    g[1, 0] = w
    g[1, 1] = -z
    g[1, 2] = y
    g[2, 0] = z
    g[2, 1] = w
    g[2, 2] = -x
    g[3, 0] = -y
    g[3, 1] = x
    g[3, 2] = w
    return 0.5 * g


@njit(cache=True)
def quat_from_euler_zyx(yaw_rad: float, pitch_rad: float, roll_rad: float) -> np.ndarray:
    """Quaternion of the ZYX (yaw, pitch, roll) Euler sequence, body to inertial.

    Equals ``Qz(yaw) (.) Qy(pitch) (.) Qx(roll)``; MATLAB's ``angle2quat(yaw, pitch, roll)`` in its
    default ``'ZYX'`` order gives the same numbers.
    """
    cy, sy = np.cos(0.5 * yaw_rad), np.sin(0.5 * yaw_rad)
    cp, sp = np.cos(0.5 * pitch_rad), np.sin(0.5 * pitch_rad)
    cr, sr = np.cos(0.5 * roll_rad), np.sin(0.5 * roll_rad)
    out = np.empty(4)
    out[0] = cr * cp * cy + sr * sp * sy
    out[1] = sr * cp * cy - cr * sp * sy
    out[2] = cr * sp * cy + sr * cp * sy
    out[3] = cr * cp * sy - sr * sp * cy
    return out


@njit(cache=True)
def euler_zyx_from_quat(q: np.ndarray) -> np.ndarray:
    """ZYX Euler angles ``[yaw, pitch, roll]`` (rad) of a unit quaternion (inverse of
    :func:`quat_from_euler_zyx` for pitch in (-pi/2, pi/2))."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out = np.empty(3)
    out[0] = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    s = 2.0 * (w * y - z * x)
    s = min(1.0, max(-1.0, s))
    out[1] = np.arcsin(s)
    out[2] = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    return out


@njit(cache=True)
def rotation_zyx(yaw_rad: float, pitch_rad: float, roll_rad: float) -> np.ndarray:
    """Rotation matrix ``Rz(yaw) Ry(pitch) Rx(roll)`` (body to inertial), shape (3, 3)."""
    return rotation_matrix(quat_from_euler_zyx(yaw_rad, pitch_rad, roll_rad))
