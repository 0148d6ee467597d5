"""Visibility safety filter: barrier (60)-(62), its derivatives (63)-(64) [fix] and the QP (66).

``h = iota^2 - u^2 - n^2`` for the point with the largest ``u^2 + n^2`` (Remark 5), depth
``z = q_z``. With ``L = 2 [lambda u/z, lambda n/z, -(u^2+n^2)/z]``: ``h_dot = L V_a`` (63) and
``h_ddot = L_dot V_a + L V_a_dot`` (64); ``V_a_dot = -U + g e3 - D`` (15) with ``R = R_c``. The
condition (62) ``h_ddot + (k1+k2) h_dot + k1 k2 h >= 0`` becomes the half-space ``L U <= E``,
``E = L_dot V_a + (k1+k2) L V_a + k1 k2 h + L (g e3 - D)``. The QP (66) with this one row is a
projection, ``U_con = U - max(0, L U - E) L^T / ||L||^2``
(:func:`shipland.numerics.slack_qp.project_halfspace_into`), which
:mod:`shipland.control.visibility` uses for one row; two or more rows go to the dense QP solver.
The tests check the projection against quadprog, daqp and that solver.
"""

from __future__ import annotations

import numpy as np

from shipland.frames.quaternion import dot3
from shipland.jit import kernel
from shipland.vision.camera import image_point_velocity


@kernel
def worst_point(u: np.ndarray, n: np.ndarray) -> int:
    """Index of the point with the largest ``u^2 + n^2`` (Remark 5)."""
    best = 0
    best_r2 = -1.0
    for i in range(u.shape[0]):
        r2 = u[i] * u[i] + n[i] * n[i]
        if r2 > best_r2:
            best_r2 = r2
            best = i
    return best


@kernel
def barrier_value(u: float, n: float, fov_radius_m: float) -> float:
    """``h = iota^2 - u^2 - n^2`` (61), m^2."""
    return fov_radius_m * fov_radius_m - u * u - n * n


@kernel
def barrier_gradient_into(u: float, n: float, z: float, focal_length_m: float,
                          out: np.ndarray) -> None:
    """Row ``L = 2 [lambda u/z, lambda n/z, -(u^2+n^2)/z]`` with ``h_dot = L V_a`` (63), m s."""
    out[0] = 2.0 * focal_length_m * u / z
    out[1] = 2.0 * focal_length_m * n / z
    out[2] = -2.0 * (u * u + n * n) / z


@kernel
def barrier_gradient_rate_into(u: float, n: float, z: float, v_a: np.ndarray,
                               focal_length_m: float, out: np.ndarray) -> None:
    """``L_dot`` of (64) [fix] along the relative velocity ``v_a`` (m/s).

    ``u_dot, n_dot`` from (12), ``z_dot = -V_az``; the third entry is
    ``-2 (2 (u u_dot + n n_dot) z - (u^2 + n^2) z_dot) / z^2`` (the paper prints ``+``).
    """
    lam = focal_length_m
    u_dot, n_dot = image_point_velocity(u, n, z, v_a, lam)
    z_dot = -v_a[2]
    out[0] = 2.0 * lam * (u_dot * z - u * z_dot) / (z * z)
    out[1] = 2.0 * lam * (n_dot * z - n * z_dot) / (z * z)
    out[2] = -2.0 * (2.0 * (u * u_dot + n * n_dot) * z - (u * u + n * n) * z_dot) / (z * z)


@kernel
def barrier_bound(h, l_row, l_dot_row, v_a_hat, d_hat, gravity, gains) -> float:
    """``E = L_dot V_a + (k1+k2) L V_a + k1 k2 h + L (g e3 - D)`` of (66) [fix], with the
    gains ``(k1, k2)`` of :class:`shipland.vision.strapdown.BarrierGains` (1/s)."""
    k1, k2 = gains.k1, gains.k2
    e = dot3(l_dot_row, v_a_hat) + (k1 + k2) * dot3(l_row, v_a_hat) + k1 * k2 * h
    return e - dot3(l_row, d_hat) + l_row[2] * gravity
