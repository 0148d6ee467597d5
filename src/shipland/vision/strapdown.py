"""Body-fixed (strapdown) camera: projection, image kinematics (13) and the visibility barrier of
Remark 6, (67)-(69), derived afresh (docs/paper-corrections.md §10).

Frames and symbols
------------------
``R = R(Q)`` body to inertial (:func:`shipland.frames.quaternion.rotation_matrix_into`), ``Omega``
and ``Omega_dot`` in body axes (rad/s, rad/s^2). The camera is fixed to the body: ``R_bc`` rotates
camera axes into body axes (identity: camera axes = body axes, optical axis = body z, down for a
level helicopter, as the paper) and ``r_c`` is the camera's position from the centre of mass
(m, body axes). A point ``P`` (inertial, m) has camera coordinates and image point

    (S1)  p_c = R_bc^T (R^T (P - xi) - r_c),   c_u = lambda x_c / z_c,   c_n = lambda y_c / z_c.

Write ``w = R^T (P - xi) = R_bc p_c + r_c`` (the point from the centre of mass, body axes) and
``V_a = V - V_P`` (inertial, m/s; the lumped model uses the deck velocity ``V_t`` for ``V_P``).

Derivation (``d/dt R^T = -S(Omega) R^T``, ``R_bc`` and ``r_c`` constant)
--------------------------------------------------------------------------
(S2)  p_c_dot  = R_bc^T (-R^T V_a - Omega x w)
             = -v_c - Omega_c x p_c,   v_c = R_bc^T (R^T V_a + Omega x r_c),  Omega_c = R_bc^T Omega
(S3)  [c_u_dot, c_n_dot] = J p_c_dot,   J = (1/z_c) [[lambda, 0, -c_u], [0, lambda, -c_n]]
      (from ``c_u_dot = (lambda x_c_dot - c_u z_c_dot) / z_c``). With (S2) this is
      ``L_v v_c + L_w Omega_c`` with ``L_v = -J`` and ``L_w`` the Omega matrix of (13): (13) is the
      case ``R_bc = I``, ``r_c = 0`` (its ``R^T (V - V_t)`` is ``R^T V_a``).
(S4)  p_c_ddot = R_bc^T (-R^T V_a_dot + 2 Omega x (R^T V_a) - Omega_dot x w + Omega x (Omega x w))
      (Coriolis, Euler and centripetal terms; with ``V_a_dot = -U + g e3 - D``, (15)).
(S5)  c_u_ddot = (lambda x_c_ddot - c_u z_c_ddot - 2 c_u_dot z_c_dot) / z_c, likewise c_n.
(S6)  For ``h = c0 - alpha c_u^2 - beta c_n^2``:
      ``h_dot = -2 (alpha c_u c_u_dot + beta c_n c_n_dot)`` (67),
      ``h_ddot = -2 (alpha c_u c_u_ddot + beta c_n c_n_ddot) - 2 (alpha c_u_dot^2
      + beta c_n_dot^2)`` (68). Circle: ``c0 = iota^2``, alpha = beta = 1 (``h_c``); rectangular
      sensor: ``h_u = a^2 - c_u^2`` (alpha = 1, beta = 0) and ``h_n = b^2 - c_n^2`` (0, 1).
(S7)  ``U`` enters only through ``-R_bc^T R^T V_a_dot`` in (S4), so ``h_ddot = A . U + b`` with
      ``A = R R_bc g_c``, ``g_c = -(2/z_c) [alpha lambda c_u, beta lambda c_n,
      -(alpha c_u^2 + beta c_n^2)]`` and ``b`` = ``h_ddot`` evaluated with ``V_a_dot = g e3 - D``.
(S8)  The condition (62) ``h_ddot + (k1+k2) h_dot + k1 k2 h >= 0`` is ``F U <= E`` with
      ``F = -A = R R_bc L_c^T``, ``L_c = (2/z_c) [alpha lambda c_u, beta lambda c_n,
      -(alpha c_u^2 + beta c_n^2)]`` (the ``L`` of (63) in camera coordinates) and
      ``E = b + (k1+k2) h_dot + k1 k2 h``. For ``R = R_bc = I``, ``r_c = 0`` and
      ``Omega = Omega_dot = 0`` this is exactly the virtual-plane row of
      :mod:`shipland.control.safety`.

What is wrong in the printed (69) [fix]
---------------------------------------
(67) and (68) are right (for ``R_bc = I``, ``r_c = 0``). (69) is ``d/dt`` of (13); its last matrix,
``d/dt L_w``, must be ``[[(u_dot n + u n_dot)/lambda, -2 u u_dot/lambda, n_dot],
[2 n n_dot/lambda, -(u_dot n + u n_dot)/lambda, -u_dot]]`` (entries in m/s, multiplying rad/s).
The paper prints ``-1 - 2 u u_dot/lambda`` (a spurious dimensionless ``-1``: ``d/dt lambda = 0``),
``1 + lambda n_dot n / lambda`` (spurious ``1`` and ``n n_dot`` in m^2/s instead of
``2 n n_dot / lambda``) and ``+u_dot`` (the derivative of ``-u`` is ``-u_dot``). Its ``z_dot`` is
the camera depth rate ``z_c_dot = -(R^T V_a)_3 - (Omega_1 c_n - Omega_2 c_u) z_c / lambda``, not the
virtual ``-V_az`` of (64) (the paper leaves it undefined); its ``Omega_dot`` line is right; the
paper neither treats a mounting offset (``R^T V_a -> R^T V_a + Omega x r_c``, whose derivative adds
``Omega_dot x r_c`` and the centripetal term) nor gives the row: it is ``F = R L_c^T``, not ``L``.
"t^2" in Remark 6 is ``iota^2``.

How the closed loop calls this (one control evaluation)
-------------------------------------------------------
With ``R_bc`` from :func:`camera_tilt_rotation` and ``r_c`` from the parameters, scratch arrays
``r_true, r_meas (3, 3)``, ``points_c (4, 3)``, ``cam_u, cam_n (4,)``, ``p_c, omega_dot_hat,
f_row (3,)``:

1. True image (what the camera sees): ``rotation_matrix_into(quaternion, r_true)``;
   ``project_strapdown_into(corners, position, r_true, mount, points_c, cam_u, cam_n)``
   (``mount``: :class:`CameraMount`).
2. Worst point (Remark 5): ``k = worst_point(cam_u, cam_n)`` (:mod:`shipland.control.safety`).
3. Its camera point as the controller knows it: ``rotation_matrix_into(s.q_meas_att, r_meas)``;
   ``camera_point_from_ray_into(cam_u[k], cam_n[k], q_meas[2], r_meas, mount, p_c)``
   (ray through the measured image point meets the level deck ``q_z`` below the centre of mass;
   the depth choice of docs/paper-corrections.md §9). Passing ``points_c[k]`` itself is the
   true-depth alternative.
4. ``Omega`` = the state's ``omega`` (a gyro). ``Omega_dot`` is not measured by a real vehicle:
   use the model, :func:`angular_acceleration_estimate_into` ``(omega, torque, d_tau_hat,
   inertia, omega_dot_hat)`` (``J^-1 (tau + d_tau_hat - Omega x J Omega)``), or a filtered
   derivative of the gyro. The torque of this evaluation is computed after the filter (it depends
   on ``U_con`` through ``Q_c``), so take the applied torque held from the previous control step.
5. ``bound, h, h_dot = fov_circle_constraint_into(p_c, r_meas, mount, omega, omega_dot_hat,
   v_a_hat, d_hat, gravity, fov_radius_m, gains, f_row)`` (``gains``: :class:`BarrierGains`) then
   the QP (66) on that row (:func:`shipland.control.visibility.worst_point_qp_into`).
   Rectangular sensor: ``k_u = worst_point_axis(cam_u)``, ``k_n = worst_point_axis(cam_n)``, one
   :func:`fov_rectangle_constraint_into` each (axis 0 with ``a``, axis 1 with ``b``) into the rows
   of ``f_rows (2, 3)``, ``bounds (2,)``, then the QP (66) on both rows.

The filter treats ``R``, ``Omega`` and ``Omega_dot`` as given (they depend on ``U`` only through
the attitude loop) and the thrust as along ``R_c e3 = R e3`` (``V_dot = -U + g e3 + d_t``), as
the virtual filter does. Everything called in the loop is a ``@kernel`` (no allocation).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.dynamics.helicopter import euler_rates_into
from shipland.jit import kernel


class CameraMount(NamedTuple):
    """How a camera is fixed to the body: ``R_bc`` (camera to body axes), ``r_c`` (its
    position from the centre of mass, m, body axes) and its focal length (m)."""

    r_bc: np.ndarray  # (3, 3)
    r_c_m: np.ndarray  # (3,)
    focal_length_m: float


class BarrierGains(NamedTuple):
    """The gains ``k1, k2`` (1/s) of the barrier condition (62)
    ``h_ddot + (k1 + k2) h_dot + k1 k2 h >= 0``."""

    k1: float
    k2: float

# --- small scalar helpers (tuples, no arrays) -----------------------------------------------


@kernel
def _mat_vec(m, x0, x1, x2):
    """``m @ x`` for a (3, 3) array and a vector given by its components."""
    return (m[0, 0] * x0 + m[0, 1] * x1 + m[0, 2] * x2,
            m[1, 0] * x0 + m[1, 1] * x1 + m[1, 2] * x2,
            m[2, 0] * x0 + m[2, 1] * x1 + m[2, 2] * x2)


@kernel
def _mat_t_vec(m, x0, x1, x2):
    """``m.T @ x``."""
    return (m[0, 0] * x0 + m[1, 0] * x1 + m[2, 0] * x2,
            m[0, 1] * x0 + m[1, 1] * x1 + m[2, 1] * x2,
            m[0, 2] * x0 + m[1, 2] * x1 + m[2, 2] * x2)


@kernel
def _cross(a0, a1, a2, b0, b1, b2):
    """``a x b``."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@kernel
def _lever_arm(p_c, r_bc, r_c):
    """``w = R_bc p_c + r_c``: the point from the centre of mass in body axes (m)."""
    w0, w1, w2 = _mat_vec(r_bc, p_c[0], p_c[1], p_c[2])
    return w0 + r_c[0], w1 + r_c[1], w2 + r_c[2]


@kernel
def _camera_point_velocity(p_c, r_bi, r_bc, r_c, omega, v_a):
    """(S2) ``p_c_dot = R_bc^T (-R^T V_a - Omega x w)`` as a tuple (m/s, camera axes)."""
    w0, w1, w2 = _lever_arm(p_c, r_bc, r_c)
    s0, s1, s2 = _mat_t_vec(r_bi, v_a[0], v_a[1], v_a[2])
    c0, c1, c2 = _cross(omega[0], omega[1], omega[2], w0, w1, w2)
    return _mat_t_vec(r_bc, -s0 - c0, -s1 - c1, -s2 - c2)


@kernel
def _camera_point_acceleration(p_c, r_bi, r_bc, r_c, omega, omega_dot, v_a, a0, a1, a2):
    """(S4) with ``V_a_dot = [a0, a1, a2]`` (m/s^2, inertial) as a tuple (m/s^2, camera axes)."""
    o0, o1, o2 = omega[0], omega[1], omega[2]
    w0, w1, w2 = _lever_arm(p_c, r_bc, r_c)
    s0, s1, s2 = _mat_t_vec(r_bi, v_a[0], v_a[1], v_a[2])  # R^T V_a
    b0, b1, b2 = _mat_t_vec(r_bi, a0, a1, a2)  # R^T V_a_dot
    c0, c1, c2 = _cross(o0, o1, o2, s0, s1, s2)  # Omega x R^T V_a
    e0, e1, e2 = _cross(omega_dot[0], omega_dot[1], omega_dot[2], w0, w1, w2)  # Omega_dot x w
    t0, t1, t2 = _cross(o0, o1, o2, w0, w1, w2)
    f0, f1, f2 = _cross(o0, o1, o2, t0, t1, t2)  # Omega x (Omega x w)
    return _mat_t_vec(r_bc, -b0 + 2.0 * c0 - e0 + f0, -b1 + 2.0 * c1 - e1 + f1,
                      -b2 + 2.0 * c2 - e2 + f2)


@kernel
def _image_rates(p_c, pd0, pd1, pd2, focal_length_m):
    """(S1), (S3): ``c_u, c_n, c_u_dot, c_n_dot`` from the camera point and its velocity."""
    lam = focal_length_m
    z = p_c[2]
    u = lam * p_c[0] / z
    n = lam * p_c[1] / z
    return u, n, (lam * pd0 - u * pd2) / z, (lam * pd1 - n * pd2) / z


# --- geometry ---------------------------------------------------------------------------------


@kernel
def camera_tilt_rotation_into(tilt_rad: float, out: np.ndarray) -> None:
    """Mounting rotation ``R_bc`` (camera to body) of a camera tilted about the body y axis.

    ``R_bc = R_y(tilt) = [[c, 0, s], [0, 1, 0], [-s, 0, c]]``: the optical axis (camera z) is
    ``R_bc e3 = [sin(tilt), 0, cos(tilt)]`` in body axes, so a positive tilt turns it from straight
    down (tilt 0, the paper) towards the nose (body +x). Written into ``out`` (3, 3).
    """
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    out[0, 0] = c
    out[0, 1] = 0.0
    out[0, 2] = s
    out[1, 0] = 0.0
    out[1, 1] = 1.0
    out[1, 2] = 0.0
    out[2, 0] = -s
    out[2, 1] = 0.0
    out[2, 2] = c


def camera_tilt_rotation(tilt_rad: float) -> np.ndarray:
    """``R_bc`` of :func:`camera_tilt_rotation_into` as a new (3, 3) array."""
    out = np.empty((3, 3))
    camera_tilt_rotation_into(float(tilt_rad), out)
    return out


@kernel
def camera_point_into(point_inertial: np.ndarray, position: np.ndarray, r_bi: np.ndarray,
                      mount: CameraMount, out: np.ndarray) -> None:
    """Camera coordinates (S1) ``p_c = R_bc^T (R^T (P - xi) - r_c)`` of one point.

    Parameters
    ----------
    point_inertial, position : ndarray, shape (3,)
        ``P`` and the centre of mass ``xi`` (m, inertial NED).
    r_bi : ndarray, shape (3, 3)
        ``R(Q)``, body to inertial.
    mount : CameraMount
        ``R_bc`` (camera to body) and ``r_c`` (m, body axes).
    out : ndarray, shape (3,)
        ``p_c`` (m, camera axes); ``z_c > 0`` in front of the camera.
    """
    r_bc, r_c = mount.r_bc, mount.r_c_m
    b0, b1, b2 = _mat_t_vec(r_bi, point_inertial[0] - position[0],
                            point_inertial[1] - position[1], point_inertial[2] - position[2])
    out[0], out[1], out[2] = _mat_t_vec(r_bc, b0 - r_c[0], b1 - r_c[1], b2 - r_c[2])


@kernel
def project_strapdown_into(points_inertial: np.ndarray, position: np.ndarray, r_bi: np.ndarray,
                           mount: CameraMount, points_camera: np.ndarray, u: np.ndarray,
                           n: np.ndarray) -> None:
    """Image of a strapdown camera: (S1) for each point, ``c_u = lambda x_c/z_c``,
    ``c_n = lambda y_c/z_c`` (Section III.C, actual image plane).

    Parameters
    ----------
    points_inertial : ndarray, shape (k, 3)
        Points (m, inertial).
    position, r_bi, mount
        As :func:`camera_point_into`.
    points_camera : ndarray, shape (k, 3)
        Output camera coordinates (m).
    u, n : ndarray, shape (k,)
        Output image coordinates (m).
    """
    focal_length_m = mount.focal_length_m
    for i in range(points_inertial.shape[0]):
        camera_point_into(points_inertial[i], position, r_bi, mount, points_camera[i])
        z = points_camera[i, 2]
        u[i] = focal_length_m * points_camera[i, 0] / z
        n[i] = focal_length_m * points_camera[i, 1] / z


def project_strapdown(points_inertial, position, r_bi, mount: CameraMount):
    """Allocating form of :func:`project_strapdown_into`: returns ``(points_camera, u, n)``."""
    pts = np.ascontiguousarray(points_inertial, dtype=float).reshape(-1, 3)
    pc = np.empty_like(pts)
    u = np.empty(pts.shape[0])
    n = np.empty(pts.shape[0])
    project_strapdown_into(pts, np.asarray(position, float), np.asarray(r_bi, float),
                           as_mount(mount), pc, u, n)
    return pc, u, n


def as_mount(mount: CameraMount) -> CameraMount:
    """``mount`` with float64 contiguous arrays and a float focal length (for callers from
    Python with lists)."""
    return CameraMount(np.ascontiguousarray(mount.r_bc, dtype=np.float64),
                       np.ascontiguousarray(mount.r_c_m, dtype=np.float64),
                       float(mount.focal_length_m))


@kernel
def camera_point_from_image_into(c_u: float, c_n: float, c_z: float, focal_length_m: float,
                                 out: np.ndarray) -> None:
    """Invert the projection for a known camera depth: ``p_c = [c_u z_c/lambda, c_n z_c/lambda,
    z_c]`` (m)."""
    out[0] = c_u * c_z / focal_length_m
    out[1] = c_n * c_z / focal_length_m
    out[2] = c_z


@kernel
def camera_point_from_ray_into(c_u: float, c_n: float, plane_depth_m: float, r_bi: np.ndarray,
                               mount: CameraMount, out: np.ndarray) -> float:
    """Camera point where the ray through the image point meets a level plane (Assumption 2).

    The ray is ``s d`` with ``d = [c_u/lambda, c_n/lambda, 1]`` (camera axes, so ``s = z_c``); the
    plane lies ``plane_depth_m`` below the centre of mass (inertial z, e.g. the feature ``q_z``
    of (14) for a level deck). ``e3^T (R r_c + s R R_bc d) = plane_depth_m`` gives ``s``.

    Returns ``z_c`` (m), written with ``p_c`` into ``out`` (3,); it is negative (and ``out`` then
    meaningless) when the ray does not point down to the plane.
    """
    lam, r_bc, r_c = mount.focal_length_m, mount.r_bc, mount.r_c_m
    d0, d1, d2 = _mat_vec(r_bc, c_u / lam, c_n / lam, 1.0)
    down = r_bi[2, 0] * d0 + r_bi[2, 1] * d1 + r_bi[2, 2] * d2
    offset = r_bi[2, 0] * r_c[0] + r_bi[2, 1] * r_c[1] + r_bi[2, 2] * r_c[2]
    z_c = (plane_depth_m - offset) / down
    camera_point_from_image_into(c_u, c_n, z_c, lam, out)
    return z_c


# --- kinematics -------------------------------------------------------------------------------


@kernel
def angular_acceleration_estimate_into(omega: np.ndarray, torque_nm: np.ndarray,
                                       d_tau_nm: np.ndarray, inertia: np.ndarray,
                                       out: np.ndarray) -> None:
    """Model-based ``Omega_dot = J^-1 (tau + d_tau - Omega x J Omega)`` of (11) (rad/s^2).

    No sensor measures ``Omega_dot``; a real vehicle uses this estimate (``d_tau`` from the
    adaptive bound / a disturbance estimate, or zero) or a low-pass filtered gyro derivative.

    Parameters
    ----------
    omega : ndarray, shape (3,)
        Body rates (rad/s).
    torque_nm, d_tau_nm : ndarray, shape (3,)
        Applied torque and torque disturbance estimate (N m).
    inertia : ndarray, shape (3,)
        Diagonal of ``J`` (kg m^2).
    out : ndarray, shape (3,)
    """
    euler_rates_into(omega, torque_nm, d_tau_nm, inertia, out)


@kernel
def interaction_matrix_into(u: float, n: float, z: float, focal_length_m: float,
                            out: np.ndarray) -> None:
    """Image Jacobian of (13), ``[L_v | L_w]`` (2, 6), for a camera with velocity ``v_c`` and
    rate ``Omega_c`` (camera axes): ``[c_u_dot, c_n_dot] = L_v v_c + L_w Omega_c``.

    ``L_v = [[-lambda/z, 0, u/z], [0, -lambda/z, n/z]]`` (1/s, m/s per m/s),
    ``L_w = [[u n/lambda, -lambda - u^2/lambda, n], [lambda + n^2/lambda, -u n/lambda, -u]]`` (m).
    For a strapdown camera ``v_c = R_bc^T (R^T V_a + Omega x r_c)``, ``Omega_c = R_bc^T Omega``.
    """
    lam = focal_length_m
    out[0, 0] = -lam / z
    out[0, 1] = 0.0
    out[0, 2] = u / z
    out[1, 0] = 0.0
    out[1, 1] = -lam / z
    out[1, 2] = n / z
    out[0, 3] = u * n / lam
    out[0, 4] = -lam - u * u / lam
    out[0, 5] = n
    out[1, 3] = lam + n * n / lam
    out[1, 4] = -u * n / lam
    out[1, 5] = -u


@kernel
def strapdown_image_velocity(p_c: np.ndarray, r_bi: np.ndarray, mount: CameraMount,
                             omega: np.ndarray, v_a: np.ndarray):
    """Real-image velocity (13) generalised to a mounting ``R_bc, r_c``: (S2)-(S3).

    Parameters
    ----------
    p_c : ndarray, shape (3,)
        Camera coordinates of the point (m).
    r_bi, mount
        As :func:`camera_point_into`.
    omega : ndarray, shape (3,)
        Body rates (rad/s).
    v_a : ndarray, shape (3,)
        ``V - V_P`` (m/s, inertial).

    Returns
    -------
    c_u_dot, c_n_dot : float
        m/s on the image plane.
    """
    pd0, pd1, pd2 = _camera_point_velocity(p_c, r_bi, mount.r_bc, mount.r_c_m, omega, v_a)
    _, _, ud, nd = _image_rates(p_c, pd0, pd1, pd2, mount.focal_length_m)
    return ud, nd


@kernel
def strapdown_image_acceleration(p_c: np.ndarray, r_bi: np.ndarray, mount: CameraMount,
                                 omega: np.ndarray, omega_dot: np.ndarray, v_a: np.ndarray,
                                 v_a_dot: np.ndarray):
    """Real-image acceleration, the corrected (69) with mounting: (S4)-(S5).

    Arguments as :func:`strapdown_image_velocity`, plus ``omega_dot`` (rad/s^2, body axes) and
    ``v_a_dot = V_dot - A_P`` (m/s^2, inertial). Returns ``c_u_ddot, c_n_ddot`` (m/s^2).
    """
    lam, r_bc, r_c = mount.focal_length_m, mount.r_bc, mount.r_c_m
    pd0, pd1, pd2 = _camera_point_velocity(p_c, r_bi, r_bc, r_c, omega, v_a)
    u, n, ud, nd = _image_rates(p_c, pd0, pd1, pd2, lam)
    pa0, pa1, pa2 = _camera_point_acceleration(p_c, r_bi, r_bc, r_c, omega, omega_dot, v_a,
                                               v_a_dot[0], v_a_dot[1], v_a_dot[2])
    z = p_c[2]
    udd = (lam * pa0 - u * pa2 - 2.0 * ud * pd2) / z
    ndd = (lam * pa1 - n * pa2 - 2.0 * nd * pd2) / z
    return udd, ndd


# --- barriers and constraint rows ---------------------------------------------------------------


@kernel
def image_barrier_terms_into(p_c: np.ndarray, r_bi: np.ndarray, mount: CameraMount,
                             omega: np.ndarray, omega_dot: np.ndarray, v_a: np.ndarray,
                             d: np.ndarray, gravity: float, c0: float, alpha: float, beta: float,
                             a_row: np.ndarray):
    """``h = c0 - alpha c_u^2 - beta c_n^2``, ``h_dot`` (67) and ``h_ddot = A . U + b`` (68)-(69).

    Steps (S2)-(S7) of the module docstring, with the controller's model
    ``V_a_dot = -U + g e3 - D`` (15): ``b`` is ``h_ddot`` at ``U = 0`` and ``A`` the gradient in
    ``U``, ``A = R R_bc g_c``, ``g_c = -(2/z_c) [alpha lambda c_u, beta lambda c_n,
    -(alpha c_u^2 + beta c_n^2)]``.

    Parameters
    ----------
    p_c : ndarray, shape (3,)
        Camera coordinates of the image point (m), ``z_c > 0``.
    r_bi : ndarray, shape (3, 3)
        ``R(Q)`` body to inertial.
    mount : CameraMount
        Mounting rotation (camera to body), offset from the centre of mass (m, body axes) and
        focal length (m).
    omega, omega_dot : ndarray, shape (3,)
        Body rates (rad/s) and angular acceleration (rad/s^2), body axes.
    v_a : ndarray, shape (3,)
        ``V_a = V - V_t`` (m/s, inertial), e.g. the observer's ``V_a_hat``.
    d : ndarray, shape (3,)
        Lumped ``D = V_t_dot - d_t`` (m/s^2), e.g. ``D_hat``: the point accelerates with the deck.
    gravity : float
        ``g`` (m/s^2).
    c0 : float
        ``iota^2``, ``a^2`` or ``b^2`` (m^2).
    alpha, beta : float
        Weights of ``c_u^2`` and ``c_n^2`` (1, 1: circle; 1, 0 or 0, 1: rectangle).
    a_row : ndarray, shape (3,)
        Output ``A`` (m s^2 / (m/s^2), inertial axes).

    Returns
    -------
    h : float
        m^2.
    h_dot : float
        m^2/s.
    b : float
        m^2/s^2.
    """
    lam, r_bc, r_c = mount.focal_length_m, mount.r_bc, mount.r_c_m
    z = p_c[2]
    pd0, pd1, pd2 = _camera_point_velocity(p_c, r_bi, r_bc, r_c, omega, v_a)
    u, n, ud, nd = _image_rates(p_c, pd0, pd1, pd2, lam)
    # (S4) without U: V_a_dot = g e3 - D
    pa0, pa1, pa2 = _camera_point_acceleration(p_c, r_bi, r_bc, r_c, omega, omega_dot, v_a,
                                               -d[0], -d[1], gravity - d[2])
    udd = (lam * pa0 - u * pa2 - 2.0 * ud * pd2) / z  # (S5)
    ndd = (lam * pa1 - n * pa2 - 2.0 * nd * pd2) / z
    h = c0 - alpha * u * u - beta * n * n
    h_dot = -2.0 * (alpha * u * ud + beta * n * nd)
    b = -2.0 * (alpha * u * udd + beta * n * ndd) - 2.0 * (alpha * ud * ud + beta * nd * nd)
    # (S7): p_c_ddot contains R_bc^T R^T U, so A = R R_bc g_c
    g0 = -2.0 * alpha * lam * u / z
    g1 = -2.0 * beta * lam * n / z
    g2 = 2.0 * (alpha * u * u + beta * n * n) / z
    t0, t1, t2 = _mat_vec(r_bc, g0, g1, g2)
    a_row[0], a_row[1], a_row[2] = _mat_vec(r_bi, t0, t1, t2)
    return h, h_dot, b


@kernel
def _constraint_row_into(p_c, r_bi, mount, omega, omega_dot, v_a_hat, d_hat, gravity, c0, alpha,
                         beta, gains, f_row):
    """(S8) from :func:`image_barrier_terms_into`: ``F = -A``,
    ``E = b + (k1+k2) h_dot + k1 k2 h``."""
    h, h_dot, b = image_barrier_terms_into(p_c, r_bi, mount, omega, omega_dot, v_a_hat, d_hat,
                                           gravity, c0, alpha, beta, f_row)
    for i in range(3):
        f_row[i] = -f_row[i]
    k1, k2 = gains.k1, gains.k2
    return b + (k1 + k2) * h_dot + k1 * k2 * h, h, h_dot


@kernel
def fov_circle_constraint_into(p_c: np.ndarray, r_bi: np.ndarray, mount: CameraMount,
                               omega: np.ndarray, omega_dot: np.ndarray, v_a_hat: np.ndarray,
                               d_hat: np.ndarray, gravity: float, fov_radius_m: float,
                               gains: BarrierGains, f_row: np.ndarray):
    """Row of the strapdown visibility constraint ``F U <= E`` for ``h_c = iota^2 - c_u^2 -
    c_n^2`` (Remark 6) and the condition (62) ``h_ddot + (k1+k2) h_dot + k1 k2 h >= 0``.

    ``F = R R_bc L_c^T`` with ``L_c = (2/z_c) [lambda c_u, lambda c_n, -(c_u^2 + c_n^2)]`` and
    ``E = b + (k1+k2) h_dot + k1 k2 h`` (module docstring, (S8)). Arguments as
    :func:`image_barrier_terms_into` (``v_a_hat``: ``V_a_hat`` of (65); ``d_hat``: ``D_hat`` of
    (29)); ``fov_radius_m`` is ``iota`` (m). ``F`` (inertial, m s^2) is written into ``f_row`` (3,);
    use it with ``U`` (m/s^2) in :func:`shipland.control.visibility.worst_point_qp_into`.

    Returns
    -------
    bound : float
        ``E`` (m^2/s^2).
    h, h_dot : float
        The barrier (m^2) and its rate (m^2/s), for logging.
    """
    return _constraint_row_into(p_c, r_bi, mount, omega, omega_dot, v_a_hat, d_hat, gravity,
                                fov_radius_m * fov_radius_m, 1.0, 1.0, gains, f_row)


@kernel
def fov_rectangle_constraint_into(p_c: np.ndarray, r_bi: np.ndarray, mount: CameraMount,
                                  omega: np.ndarray, omega_dot: np.ndarray, v_a_hat: np.ndarray,
                                  d_hat: np.ndarray, gravity: float, axis: int,
                                  half_width_m: float, gains: BarrierGains, f_row: np.ndarray):
    """One row ``F U <= E`` of a rectangular sensor: ``h_u = a^2 - c_u^2`` (``axis`` 0,
    ``half_width_m`` = a) or ``h_n = b^2 - c_n^2`` (``axis`` 1, b), both in m on the image plane.

    ``F = R R_bc (2/z_c) [lambda c_u, 0, -c_u^2]^T`` for ``h_u`` (``[0, lambda c_n, -c_n^2]`` for
    ``h_n``), ``E = b + (k1+k2) h_dot + k1 k2 h``; other arguments and the returns ``(bound, h,
    h_dot)`` as :func:`fov_circle_constraint_into`.
    """
    alpha = 1.0 if axis == 0 else 0.0
    return _constraint_row_into(p_c, r_bi, mount, omega, omega_dot, v_a_hat, d_hat, gravity,
                                half_width_m * half_width_m, alpha, 1.0 - alpha, gains, f_row)


def fov_circle_constraint(p_c, r_bi, mount: CameraMount, omega, omega_dot, v_a_hat, d_hat,
                          gravity, fov_radius_m, gains: BarrierGains):
    """Allocating form of :func:`fov_circle_constraint_into`: returns ``(F, E, h, h_dot)``."""
    f = np.empty(3)
    p_c, r_bi, omega, omega_dot, v_a_hat, d_hat = (
        np.asarray(x, float) for x in (p_c, r_bi, omega, omega_dot, v_a_hat, d_hat))
    e, h, h_dot = fov_circle_constraint_into(
        p_c, r_bi, as_mount(mount), omega, omega_dot, v_a_hat, d_hat, float(gravity),
        float(fov_radius_m), BarrierGains(float(gains[0]), float(gains[1])), f)
    return f, e, h, h_dot


@kernel
def worst_point_axis(c: np.ndarray) -> int:
    """Index of the point with the largest ``|c_i|`` (Remark 5 for one side of a rectangle)."""
    best = 0
    best_abs = -1.0
    for i in range(c.shape[0]):
        if abs(c[i]) > best_abs:
            best_abs = abs(c[i])
            best = i
    return best


# --- the image at the commanded attitude (safety.rows = "commanded_attitude") -------------------
#
# The rows above treat R, Omega and Omega_dot as given, but with a body-fixed camera the attitude
# is what U commands: the attitude loop turns the body to R_c(U) of (46) within about 0.1 s, and
# the image moves by about lambda tan(tilt) with it, more than the translation moves it in that
# time. The rows below constrain the image the camera will see once the body has turned to
# R_c(U) (relative degree zero in U), as angles seen from the camera:
#
# (C1)  p_c(U) = R_bc^T (R_c(U)^T p - r_c),  p = P - xi (inertial, from the centre of mass),
# (C2)  circle: h = atan(iota / lambda) - atan2(sqrt(x_c^2 + y_c^2), z_c) - margin (rad), i.e.
#       c_u^2 + c_n^2 <= iota^2 with the optical axis within the cone of the line of sight;
#       rectangle: h_u = atan(a / lambda) - |atan2(x_c, z_c)| - margin, h_n likewise with y_c
#       and b (|c_u| <= a, |c_n| <= b);
# (C3)  the row F U <= E of h(U) >= 0 linearised at U0 (central differences of step delta):
#       G = dh/dU, F = -G / ||G||, E = (h(U0) - G U0) / ||G|| (m/s^2: E - F U is the distance
#       of U from the linearised boundary). For R_bc = I, r_c = 0 and the circle, h is theta_max
#       minus the angle between U and p, whose level sets are cones about p: the row is the
#       cone's tangent plane, exact to first order in the angle.


@kernel
def line_of_sight_into(p_c: np.ndarray, r_bi: np.ndarray, mount: CameraMount, preview_s: float,
                       v_a: np.ndarray, out: np.ndarray) -> None:
    """``p = R (R_bc p_c + r_c) - preview_s V_a``: the point from the centre of mass (m,
    inertial) that (C1) needs, carried ``preview_s`` (s) ahead at the relative velocity ``V_a``
    (m/s; ``p_dot = -V_a``)."""
    w0, w1, w2 = _lever_arm(p_c, mount.r_bc, mount.r_c_m)
    l0, l1, l2 = _mat_vec(r_bi, w0, w1, w2)
    out[0] = l0 - preview_s * v_a[0]
    out[1] = l1 - preview_s * v_a[1]
    out[2] = l2 - preview_s * v_a[2]


@kernel
def _commanded_rotation_t_vec(u0, u1, u2, p0, p1, p2, yaw):
    """``R_c(U)^T p`` with ``R_c = R_46(U) R_z(yaw)``: the zero-yaw attitude (46) of ``U``
    (``R_c e3 = U / ||U||``, :func:`shipland.control.attitude.command_attitude_into`) turned by
    ``yaw`` about its thrust axis (:func:`shipland.control.attitude.yaw_command_into`), as a
    tuple."""
    norm = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    w = np.sqrt(max(0.5 + 0.5 * u2 / norm, 1e-12))
    k = 1.0 / (2.0 * norm * w)
    x = -u1 * k
    y = u0 * k
    d = w * w - x * x - y * y
    # R(Q) of (11) with z = 0 (frames.quaternion.rotation_matrix_into), transposed
    r00, r11, r22 = d + 2.0 * x * x, d + 2.0 * y * y, d
    r01, r02, r12 = 2.0 * x * y, 2.0 * w * y, -2.0 * w * x
    a0 = r00 * p0 + r01 * p1 - r02 * p2
    a1 = r01 * p0 + r11 * p1 - r12 * p2
    a2 = r02 * p0 + r12 * p1 + r22 * p2
    if yaw == 0.0:
        return a0, a1, a2
    c, s = np.cos(yaw), np.sin(yaw)
    return c * a0 + s * a1, -s * a0 + c * a1, a2


@kernel
def commanded_view_barriers(p: np.ndarray, u0: float, u1: float, u2: float, mount: CameraMount,
                            rectangle: bool, half_angle_u: float, half_angle_n: float,
                            yaw: float):
    """(C1)-(C2): the angular barriers (rad) of one point at the commanded attitude of ``U``.

    Parameters
    ----------
    p : ndarray, shape (3,)
        The point from the centre of mass, ``P - xi`` (m, inertial).
    u0, u1, u2 : float
        ``U`` (m/s^2, inertial), ``||U|| > 0``.
    mount : CameraMount
        Mounting rotation (camera to body) and offset (m, body axes).
    rectangle : bool
        Rectangular sensor (two barriers) or circle (one, returned twice).
    half_angle_u, half_angle_n : float
        ``atan(a / lambda) - margin`` and ``atan(b / lambda) - margin`` (rad); for the circle
        ``half_angle_u = atan(iota / lambda) - margin``.
    yaw : float
        Yaw of the command about its thrust axis (rad; 0: the attitude (46)).

    Returns
    -------
    (h_u, h_n) : float
        ``h >= 0`` when the point is inside the (tightened) field of view.
    """
    b0, b1, b2 = _commanded_rotation_t_vec(u0, u1, u2, p[0], p[1], p[2], yaw)
    r_c = mount.r_c_m
    x, y, z = _mat_t_vec(mount.r_bc, b0 - r_c[0], b1 - r_c[1], b2 - r_c[2])
    if rectangle:
        return (half_angle_u - abs(np.arctan2(x, z)), half_angle_n - abs(np.arctan2(y, z)))
    h = half_angle_u - np.arctan2(np.sqrt(x * x + y * y), z)
    return h, h


@kernel
def commanded_view_rows_into(p: np.ndarray, u_lin: np.ndarray, mount: CameraMount,
                             rectangle: bool, half_angle_u: float, half_angle_n: float,
                             yaw: float, rows: np.ndarray, bounds: np.ndarray,
                             start: int) -> int:
    """(C3): the rows ``F U <= E`` (unit ``F``, ``E`` in m/s^2) of one point's barriers at the
    commanded attitude, linearised at ``u_lin`` (m/s^2), written into ``rows[start:]`` and
    ``bounds[start:]``; arguments as :func:`commanded_view_barriers`. Returns the number of rows
    written (1 for the circle, 2 for a rectangle). A barrier that does not depend on ``U``
    (zero gradient) gives a zero row with ``E = +-1`` by its sign."""
    norm_u = np.sqrt(u_lin[0] ** 2 + u_lin[1] ** 2 + u_lin[2] ** 2)
    delta = 1e-4 * norm_u
    h0u, h0n = commanded_view_barriers(p, u_lin[0], u_lin[1], u_lin[2], mount, rectangle,
                                       half_angle_u, half_angle_n, yaw)
    gu0 = gu1 = gu2 = gn0 = gn1 = gn2 = 0.0
    for j in range(3):
        e0 = delta if j == 0 else 0.0
        e1 = delta if j == 1 else 0.0
        e2 = delta if j == 2 else 0.0
        hpu, hpn = commanded_view_barriers(p, u_lin[0] + e0, u_lin[1] + e1, u_lin[2] + e2,
                                           mount, rectangle, half_angle_u, half_angle_n, yaw)
        hmu, hmn = commanded_view_barriers(p, u_lin[0] - e0, u_lin[1] - e1, u_lin[2] - e2,
                                           mount, rectangle, half_angle_u, half_angle_n, yaw)
        du = (hpu - hmu) / (2.0 * delta)
        dn = (hpn - hmn) / (2.0 * delta)
        if j == 0:
            gu0, gn0 = du, dn
        elif j == 1:
            gu1, gn1 = du, dn
        else:
            gu2, gn2 = du, dn
    count = 2 if rectangle else 1
    for k in range(count):
        h0 = h0u if k == 0 else h0n
        g0, g1, g2 = (gu0, gu1, gu2) if k == 0 else (gn0, gn1, gn2)
        g_norm = np.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        row = start + k
        if g_norm > 1e-12:
            rows[row, 0] = -g0 / g_norm
            rows[row, 1] = -g1 / g_norm
            rows[row, 2] = -g2 / g_norm
            bounds[row] = (h0 - g0 * u_lin[0] - g1 * u_lin[1] - g2 * u_lin[2]) / g_norm
        else:
            rows[row, 0] = 0.0
            rows[row, 1] = 0.0
            rows[row, 2] = 0.0
            bounds[row] = 1.0 if h0 >= 0.0 else -1.0
    return count


@kernel
def derotate_into(cam_u, cam_n, r_meas, mount, virt_u, virt_n) -> None:
    """Real-image points of the body-fixed camera onto the virtual plane with the measured
    attitude: the ray ``[u/lambda, n/lambda, 1]`` turned by ``R R_bc`` into inertial axes."""
    lam, r_bc = mount.focal_length_m, mount.r_bc
    for i in range(cam_u.shape[0]):
        c0, c1, c2 = cam_u[i] / lam, cam_n[i] / lam, 1.0
        b0 = r_bc[0, 0] * c0 + r_bc[0, 1] * c1 + r_bc[0, 2] * c2
        b1 = r_bc[1, 0] * c0 + r_bc[1, 1] * c1 + r_bc[1, 2] * c2
        b2 = r_bc[2, 0] * c0 + r_bc[2, 1] * c1 + r_bc[2, 2] * c2
        d0 = r_meas[0, 0] * b0 + r_meas[0, 1] * b1 + r_meas[0, 2] * b2
        d1 = r_meas[1, 0] * b0 + r_meas[1, 1] * b1 + r_meas[1, 2] * b2
        d2 = r_meas[2, 0] * b0 + r_meas[2, 1] * b1 + r_meas[2, 2] * b2
        virt_u[i] = lam * d0 / d2
        virt_n[i] = lam * d1 / d2
