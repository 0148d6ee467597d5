"""Velocity-free sliding-mode translational control: auxiliary systems (23)-(25), control (28),
thrust (31). Units: features in m, accelerations in m/s^2.

Notation: ``zeta1, zeta1_dot, zeta2, rho`` are the auxiliary states (m, m/s, m, m/s);
``delta1 = q - q_d - zeta1 - zeta2`` (m); ``zeta2_dot = rho + k_gamma delta1`` (24).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def error_variable(q: np.ndarray, q_d: np.ndarray, zeta1: np.ndarray, zeta2: np.ndarray):
    """``delta1 = q - q_d - zeta1 - zeta2`` (Section IV.B.1), m."""
    return q - q_d - zeta1 - zeta2


@njit(cache=True)
def zeta2_rate(rho: np.ndarray, delta1: np.ndarray, k_gamma: float) -> np.ndarray:
    """``zeta2_dot = rho + k_gamma delta1``, first line of (24), m/s."""
    return rho + k_gamma * delta1


@njit(cache=True)
def saturating_terms(zeta1, zeta1_dot, k_alpha, k_beta, k_m, k_n) -> np.ndarray:
    """``k_alpha Tanh(k_m zeta1 + k_n zeta1_dot) + k_beta Tanh(k_n zeta1_dot)`` of (23), (28)."""
    return k_alpha * np.tanh(k_m * zeta1 + k_n * zeta1_dot) + k_beta * np.tanh(k_n * zeta1_dot)


@njit(cache=True)
def zeta1_acceleration(zeta1, zeta1_dot, zeta2, zeta2_dot, k_alpha, k_beta, k_m, k_n, l1, l2):
    """Auxiliary system (23): ``zeta1_ddot``, m/s^2."""
    return -saturating_terms(zeta1, zeta1_dot, k_alpha, k_beta, k_m, k_n) + l1 * zeta2 + l2 * zeta2_dot


@njit(cache=True)
def rho_rate(delta1, zeta2, zeta2_dot, alpha, k_gamma, l1, l2):
    """Second line of (24): ``rho_dot = k_gamma alpha delta1 - l1 zeta2 - l2 zeta2_dot
    - alpha^2 delta1``, m/s^2."""
    return k_gamma * alpha * delta1 - l1 * zeta2 - l2 * zeta2_dot - alpha * alpha * delta1


@njit(cache=True)
def zeta2_acceleration(s1, zeta2, zeta2_dot, delta1, alpha, k_gamma, l1, l2):
    """Closed form (25): ``zeta2_ddot = k_gamma s1 - l1 zeta2 - l2 zeta2_dot - alpha^2 delta1``.

    Needs the sliding variable ``s1 = delta1_dot + alpha delta1`` and so the true relative
    velocity: used only to check (24) against (25), never by the controller.
    """
    return k_gamma * s1 - l1 * zeta2 - l2 * zeta2_dot - alpha * alpha * delta1


@njit(cache=True)
def control_input(zeta1, zeta1_dot, d_hat, gravity, k_alpha, k_beta, k_m, k_n) -> np.ndarray:
    """Control (28): ``U = g e3 - k_alpha Tanh(.) - k_beta Tanh(.) - D_hat``, m/s^2."""
    u = -saturating_terms(zeta1, zeta1_dot, k_alpha, k_beta, k_m, k_n) - d_hat
    u[2] += gravity
    return u


@njit(cache=True)
def thrust_from_input(u: np.ndarray, mass_kg: float) -> float:
    """Thrust (31): ``T = m ||U||``, N."""
    return mass_kg * np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
