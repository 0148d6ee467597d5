"""Quaternion and rotation algebra: Hamilton, scalar first, body to inertial
(docs/paper-corrections.md §1).

A quaternion is a float64 array ``[eta0, eta1, eta2, eta3]`` of shape (4,). Angular velocities are
body-axis vectors of shape (3,) in rad/s. Functions ending in ``_into`` write into a caller's
array (the allocation-free form the compiled loop uses); the plain names return a new array. All
are compiled with numba and also run uncompiled (``NUMBA_DISABLE_JIT=1``).
"""

from __future__ import annotations

import numpy as np

from shipland.jit import compiled, kernel


@kernel
def dot3(a: np.ndarray, b: np.ndarray) -> float:
    """``a . b`` of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def cross_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """``out = a x b = S(a) b`` (Section II.A); ``out`` must not alias ``a`` or ``b``."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@compiled
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product ``a x b`` of two 3-vectors."""
    out = np.empty(3)
    cross_into(a, b, out)
    return out


@compiled
def skew(b: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix ``S(b)`` with ``S(b) c = b x c`` (Section II.A), shape (3, 3)."""
    s = np.zeros((3, 3))
    s[0, 1] = -b[2]
    s[0, 2] = b[1]
    s[1, 0] = b[2]
    s[1, 2] = -b[0]
    s[2, 0] = -b[1]
    s[2, 1] = b[0]
    return s


@kernel
def quat_multiply_into(q1: np.ndarray, q2: np.ndarray, out: np.ndarray) -> None:
    """Hamilton product ``Q1 (.) Q2`` (Section II.A), scalar first."""
    out[0] = q1[0] * q2[0] - q1[1] * q2[1] - q1[2] * q2[2] - q1[3] * q2[3]
    out[1] = q1[0] * q2[1] + q2[0] * q1[1] + q1[2] * q2[3] - q1[3] * q2[2]
    out[2] = q1[0] * q2[2] + q2[0] * q1[2] + q1[3] * q2[1] - q1[1] * q2[3]
    out[3] = q1[0] * q2[3] + q2[0] * q1[3] + q1[1] * q2[2] - q1[2] * q2[1]


@compiled
def quat_multiply(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Hamilton product ``Q1 (.) Q2`` as a new array."""
    out = np.empty(4)
    quat_multiply_into(q1, q2, out)
    return out


@kernel
def quat_conjugate_multiply_into(q1: np.ndarray, q2: np.ndarray, out: np.ndarray) -> None:
    """``Q1^-1 (.) Q2`` for a unit ``Q1`` (its conjugate ``[eta0, -eta]``)."""
    out[0] = q1[0] * q2[0] + q1[1] * q2[1] + q1[2] * q2[2] + q1[3] * q2[3]
    out[1] = q1[0] * q2[1] - q2[0] * q1[1] - q1[2] * q2[3] + q1[3] * q2[2]
    out[2] = q1[0] * q2[2] - q2[0] * q1[2] - q1[3] * q2[1] + q1[1] * q2[3]
    out[3] = q1[0] * q2[3] - q2[0] * q1[3] - q1[1] * q2[2] + q1[2] * q2[1]


@compiled
def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion, ``[eta0, -eta]``."""
    out = np.empty(4)
    out[0] = q[0]
    out[1] = -q[1]
    out[2] = -q[2]
    out[3] = -q[3]
    return out


@kernel
def body_z_axis(q: np.ndarray) -> tuple[float, float, float]:
    """The body z axis in inertial axes, ``R(Q) e3`` of (11) (the thrust direction, reversed)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return 2.0 * (x * z + w * y), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z


@kernel
def rotation_matrix_into(q: np.ndarray, r: np.ndarray) -> None:
    """Body-to-inertial rotation ``R(Q) = (eta0^2 - eta.eta) I + 2 eta eta^T + 2 eta0 S(eta)``
    of (11), written into ``r`` (3, 3)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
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


@compiled
def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """``R(Q)`` of (11) as a new (3, 3) array."""
    r = np.empty((3, 3))
    rotation_matrix_into(q, r)
    return r


@kernel
def quat_kinematics_into(q: np.ndarray, g: np.ndarray) -> None:
    """``G(Q) = 1/2 [-eta^T; eta0 I + S(eta)]`` of (11), so that ``Q_dot = G(Q) Omega``;
    written into ``g`` (4, 3). ``G`` is linear in ``Q``: ``G(Q_dot)`` is ``G_dot``."""
    w, x, y, z = 0.5 * q[0], 0.5 * q[1], 0.5 * q[2], 0.5 * q[3]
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


@compiled
def quat_kinematics_matrix(q: np.ndarray) -> np.ndarray:
    """``G(Q)`` of (11) as a new (4, 3) array."""
    g = np.empty((4, 3))
    quat_kinematics_into(q, g)
    return g


@kernel
def quat_from_euler_zyx_into(yaw_rad: float, pitch_rad: float, roll_rad: float,
                             out: np.ndarray) -> None:
    """Quaternion of the ZYX (yaw, pitch, roll) Euler sequence, body to inertial.

    Equals ``Qz(yaw) (.) Qy(pitch) (.) Qx(roll)``; MATLAB's ``angle2quat(yaw, pitch, roll)`` in its
    default ``'ZYX'`` order gives the same numbers.
    """
    cy, sy = np.cos(0.5 * yaw_rad), np.sin(0.5 * yaw_rad)
    cp, sp = np.cos(0.5 * pitch_rad), np.sin(0.5 * pitch_rad)
    cr, sr = np.cos(0.5 * roll_rad), np.sin(0.5 * roll_rad)
    out[0] = cr * cp * cy + sr * sp * sy
    out[1] = sr * cp * cy - cr * sp * sy
    out[2] = cr * sp * cy + sr * cp * sy
    out[3] = cr * cp * sy - sr * sp * cy


@compiled
def quat_from_euler_zyx(yaw_rad: float, pitch_rad: float, roll_rad: float) -> np.ndarray:
    """ZYX Euler angles (rad) to a new quaternion; see :func:`quat_from_euler_zyx_into`."""
    out = np.empty(4)
    quat_from_euler_zyx_into(yaw_rad, pitch_rad, roll_rad, out)
    return out


@kernel
def euler_zyx_angles(q: np.ndarray):
    """ZYX Euler angles ``(yaw, pitch, roll)`` (rad) of a unit quaternion (inverse of
    :func:`quat_from_euler_zyx` for pitch in (-pi/2, pi/2))."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    s = min(1.0, max(-1.0, 2.0 * (w * y - z * x)))
    pitch = np.arcsin(s)
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    return yaw, pitch, roll


@compiled
def euler_zyx_from_quat(q: np.ndarray) -> np.ndarray:
    """``[yaw, pitch, roll]`` (rad) of a unit quaternion as a new array."""
    out = np.empty(3)
    out[0], out[1], out[2] = euler_zyx_angles(q)
    return out


@kernel
def rotation_zyx_into(yaw_rad: float, pitch_rad: float, roll_rad: float, r: np.ndarray) -> None:
    """Rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (body to inertial) written into ``r`` (3, 3)."""
    cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    r[0, 0] = cy * cp
    r[0, 1] = cy * sp * sr - sy * cr
    r[0, 2] = cy * sp * cr + sy * sr
    r[1, 0] = sy * cp
    r[1, 1] = sy * sp * sr + cy * cr
    r[1, 2] = sy * sp * cr - cy * sr
    r[2, 0] = -sp
    r[2, 1] = cp * sr
    r[2, 2] = cp * cr


@compiled
def rotation_zyx(yaw_rad: float, pitch_rad: float, roll_rad: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` as a new (3, 3) array."""
    r = np.empty((3, 3))
    rotation_zyx_into(yaw_rad, pitch_rad, roll_rad, r)
    return r
