"""Relative-velocity observer (65) [fix] (SPEC.md 8).

The first line of (65) is algebraic: ``V_a_hat = v_o - Lambda1 q_tilde`` with
``v_o_dot = -U + g e3 - D_hat - Lambda1 Lambda2 q_tilde - q_tilde``,
``q_hat_dot = -V_a_hat + Lambda2 q_tilde``, ``q_tilde = q - q_hat``. Its error dynamics
``[q_tilde, V_tilde]_dot = [[-Lambda2, -1], [1, -Lambda1]] [q_tilde, V_tilde]`` (per axis, plus the
input ``-(D - D_hat)`` on ``V_tilde``) have the eigenvalues ``-15 +- 1j`` for ``L1 = L2 = 15``.
"""

from __future__ import annotations

import numpy as np

from shipland.jit import kernel


@kernel
def velocity_estimate_into(q, q_hat, v_o, lambda1, v_a_hat, q_tilde) -> None:
    """``q_tilde = q - q_hat`` (m) and ``V_a_hat = v_o - Lambda1 q_tilde`` (m/s)."""
    for i in range(3):
        q_tilde[i] = q[i] - q_hat[i]
        v_a_hat[i] = v_o[i] - lambda1 * q_tilde[i]


@kernel
def observer_rates_into(q_tilde, v_a_hat, u_applied, d_hat, gravity, lambda1, lambda2,
                        q_hat_dot, v_o_dot) -> None:
    """``q_hat_dot`` (m/s) and ``v_o_dot`` (m/s^2) of (65); ``U`` is the applied ``U_con``."""
    for i in range(3):
        q_hat_dot[i] = -v_a_hat[i] + lambda2 * q_tilde[i]
        v_o_dot[i] = -u_applied[i] - d_hat[i] - (lambda1 * lambda2 + 1.0) * q_tilde[i]
    v_o_dot[2] += gravity


def observer_error_matrix(lambda1: float, lambda2: float) -> np.ndarray:
    """Per-axis error-dynamics matrix of the observer, for ``[q_tilde, V_tilde]``."""
    return np.array([[-lambda2, -1.0], [1.0, -lambda1]])
