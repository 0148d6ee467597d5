"""Relative-velocity observer (65) [fix] (SPEC.md 8).

The first line of (65) is algebraic: ``V_a_hat = v_o - Lambda1 q_tilde`` with
``v_o_dot = -U + g e3 - D_hat - Lambda1 Lambda2 q_tilde - q_tilde``,
``q_hat_dot = -V_a_hat + Lambda2 q_tilde``, ``q_tilde = q - q_hat``. Its error dynamics
``[q_tilde, V_tilde]_dot = [[-Lambda2, -1], [1, -Lambda1]] [q_tilde, V_tilde]`` (per axis) have the
eigenvalues ``-(L1+L2)/2 +- sqrt(((L1-L2)/2)^2 - 1)``: ``-15 +- 1j`` for ``L1 = L2 = 15``.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def velocity_estimate(q: np.ndarray, q_hat: np.ndarray, v_o: np.ndarray, lambda1: float):
    """``V_a_hat = v_o - Lambda1 (q - q_hat)`` (m/s) and ``q_tilde`` (m)."""
    q_tilde = q - q_hat
    return v_o - lambda1 * q_tilde, q_tilde


@njit(cache=True)
def observer_rates(q_tilde, v_a_hat, u_applied, d_hat, gravity, lambda1, lambda2):
    """``q_hat_dot`` (m/s) and ``v_o_dot`` (m/s^2) of (65)."""
    q_hat_dot = -v_a_hat + lambda2 * q_tilde
    v_o_dot = -u_applied - d_hat - (lambda1 * lambda2 + 1.0) * q_tilde
    v_o_dot[2] += gravity
    return q_hat_dot, v_o_dot


def observer_error_matrix(lambda1: float, lambda2: float) -> np.ndarray:
    """Per-axis error-dynamics matrix of the observer, for ``[q_tilde, V_tilde]``."""
    return np.array([[-lambda2, -1.0], [1.0, -lambda1]])
