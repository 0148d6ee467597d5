"""Virtual-image-plane camera: projection, velocity relation (12) and image features (14).

The virtual frame has its origin at the camera (the helicopter's centre of mass) and axes parallel
to the inertial NED axes (a choice, docs/paper-corrections.md §1); depths ``z`` are positive below
the camera. Image coordinates ``u, n`` are in metres on the image plane (focal length ``lambda``
in m).
"""

from __future__ import annotations

import numpy as np

from shipland.jit import kernel

#: The noise samples of a step, held over its RK4 stages (docs/paper-corrections.md §2): two
#: on the features ``q_x, q_y`` (m), then three on the measured roll, pitch and yaw (rad).
HELD_FEATURE_NOISE = 0
HELD_ATTITUDE_NOISE = 2
HELD_SIZE = 5

#: A camera frame: the measured features q (3, m) and the image points the visibility filter
#: sees, u (4) then n (4) (m; the real image of a body-fixed camera, else the virtual plane),
#: the wave-off flag (1: the perception lost the target and the set-point climbs) and the blind
#: flag (1: no detection in this frame; the features are then the observer's own estimate
#: ``q_hat``, propagated by its model, and the image points those of the last detection). Only a
#: rendered camera sets the flags (:mod:`shipland.perception.perception`). Then the detector's
#: four corners in pixels, column (4) then row (4), of the detection the image points are from
#: (NaN but with a rendered camera).
CAMERA_FRAME_SIZE = 21
FRAME_WAVE_OFF = 11
FRAME_BLIND = 12
FRAME_PIXELS = 13
#: The least side (px) of a marker the rendered camera's detector finds
#: (:class:`shipland.perception.detect.MarkerDetector`): the camera's range, with the marker's
#: size and the lens's focal length.
DETECTOR_MIN_SIDE_PX = 8.0


@kernel
def project_points_into(points_virtual: np.ndarray, focal_length_m: float, u: np.ndarray,
                        n: np.ndarray) -> None:
    """Perspective projection ``u = lambda x / z``, ``n = lambda y / z`` (Section III.C).

    Parameters
    ----------
    points_virtual : ndarray, shape (k, 3)
        Points in the virtual frame (m), depth ``z > 0``.
    focal_length_m : float
    u, n : ndarray, shape (k,)
        Output image coordinates (m).
    """
    for i in range(points_virtual.shape[0]):
        z = points_virtual[i, 2]
        u[i] = focal_length_m * points_virtual[i, 0] / z
        n[i] = focal_length_m * points_virtual[i, 1] / z


@kernel
def image_point_velocity(u: float, n: float, z: float, v_a: np.ndarray, focal_length_m: float):
    """Image velocity of one point from (12): ``[u_dot, n_dot] = L_v (V - V_t)``.

    Parameters
    ----------
    u, n : float
        Image coordinates (m).
    z : float
        Depth (m).
    v_a : ndarray, shape (3,)
        Relative velocity ``V_a = V - V_t`` in the virtual frame (m/s).

    Returns
    -------
    u_dot, n_dot : float
        m/s on the image plane.
    """
    lam = focal_length_m
    u_dot = (-lam * v_a[0] + u * v_a[2]) / z
    n_dot = (-lam * v_a[1] + n * v_a[2]) / z
    return u_dot, n_dot


@kernel
def desired_area(half_side_m: float, focal_length_m: float, desired_depth_m: float) -> float:
    """``a* = mu20 + mu02`` of the target square seen level from ``z*`` (14); 8.192e-5 m^2 for the
    paper's 0.2 m square, 3.2 mm lens and z* = 0.1 m."""
    c = focal_length_m * half_side_m / desired_depth_m
    return 8.0 * c * c


@kernel
def image_features_into(u: np.ndarray, n: np.ndarray, focal_length_m: float,
                        desired_depth_m: float, desired_area_m2: float, q: np.ndarray) -> None:
    """Image features ``q = [q_x, q_y, q_z]`` of (14) from the virtual-plane points.

    ``q_z = z* sqrt(a*/a)``, ``q_x = q_z u_g / lambda``, ``q_y = q_z n_g / lambda`` with the
    barycentre ``(u_g, n_g)`` and ``a = mu20 + mu02`` (centred moments). For a level deck ``q`` is
    the target centre relative to the camera in inertial axes (m).
    """
    k = u.shape[0]
    ug = 0.0
    ng = 0.0
    for i in range(k):
        ug += u[i]
        ng += n[i]
    ug /= k
    ng /= k
    a = 0.0
    for i in range(k):
        a += (u[i] - ug) ** 2 + (n[i] - ng) ** 2
    q[2] = desired_depth_m * np.sqrt(desired_area_m2 / a)
    q[0] = q[2] * ug / focal_length_m
    q[1] = q[2] * ng / focal_length_m
