"""Attitude loop: command extraction (46), command filter (49), desired rates (47)-(48), error
kinematics (50), sliding-mode torque (52) and adaptive bound (53). Quaternions scalar first,
rates in rad/s (body axes), torques in N m.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from shipland.frames.quaternion import (
    cross,
    quat_conjugate,
    quat_kinematics_matrix,
    quat_multiply,
    rotation_matrix,
)


@njit(cache=True)
def command_attitude(u: np.ndarray) -> np.ndarray:
    """Commanded attitude (46) from the translational input ``U`` (m/s^2).

    ``eta0c = sqrt(1/2 + U_z/(2||U||))``, ``eta_c = [-U_y, U_x, 0] / (2 ||U|| eta0c)``; it satisfies
    ``R(Q_c) e3 = U / ||U||`` with zero yaw.
    """
    norm = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    qc = np.empty(4)
    qc[0] = np.sqrt(max(0.5 + 0.5 * u[2] / norm, 1e-12))
    k = 1.0 / (2.0 * norm * qc[0])
    qc[1] = -u[1] * k
    qc[2] = u[0] * k
    qc[3] = 0.0
    return qc


@njit(cache=True)
def command_filter_rate(x1, x2, q_c, damping, frequency_radps) -> np.ndarray:
    """Second-order command filter (49): returns ``X2_dot = -2 lambda_n omega_n X2
    - omega_n^2 (X1 - Q_c)``; ``X1_dot = X2``. ``X2`` stands for ``Q_c_dot``, ``X2_dot`` for
    ``Q_c_ddot``."""
    return -2.0 * damping * frequency_radps * x2 - frequency_radps**2 * (x1 - q_c)


@njit(cache=True)
def desired_rates(q_c, q_c_dot, q_c_ddot):
    """Desired angular velocity (47) ``Omega_c = 4 G_c^T Q_c_dot`` and its rate (48) [fix]
    ``Omega_c_dot = 4 G_c^T (Q_c_ddot - G(Q_c_dot) Omega_c)``."""
    g_c = quat_kinematics_matrix(q_c)
    omega_c = 4.0 * (g_c.T @ q_c_dot)
    g_c_dot = quat_kinematics_matrix(q_c_dot)
    omega_c_dot = 4.0 * (g_c.T @ (q_c_ddot - g_c_dot @ omega_c))
    return omega_c, omega_c_dot


@njit(cache=True)
def attitude_error(q_c: np.ndarray, q: np.ndarray):
    """Error quaternion ``Q_e = Q_c^-1 (.) Q`` and ``R_e = R^T R_c`` (50)."""
    q_e = quat_multiply(quat_conjugate(q_c), q)
    r_e = rotation_matrix(q).T @ rotation_matrix(q_c)
    return q_e, r_e


@njit(cache=True)
def attitude_torque(q_e, r_e, omega, omega_c, omega_c_dot, d_tau_hat, inertia, beta, k_s, varpi):
    """Sliding-mode torque (52) with ``s2 = eta_e + beta Omega_e``.

    ``tau = -(k_s/beta) s2 + S(Omega) J Omega - J S(Omega_e) R_e Omega_c + J R_e Omega_c_dot
    - (1/(2 beta)) J (eta0e I + S(eta_e)) Omega_e - d_tau_hat o Tanh(s2 / varpi)``.

    Parameters
    ----------
    inertia : ndarray, shape (3,)
        Diagonal of ``J`` (kg m^2).

    Returns
    -------
    torque : ndarray, shape (3,)
        N m.
    s2 : ndarray, shape (3,)
        Sliding variable.
    """
    eta0e = q_e[0]
    eta_e = q_e[1:]
    r_omega_c = r_e @ omega_c
    omega_e = omega - r_omega_c
    s2 = eta_e + beta * omega_e
    j_omega = inertia * omega
    quat_rate_term = eta0e * omega_e + cross(eta_e, omega_e)  # (eta0e I + S(eta_e)) Omega_e
    torque = (
        -(k_s / beta) * s2
        + cross(omega, j_omega)
        - inertia * cross(omega_e, r_omega_c)
        + inertia * (r_e @ omega_c_dot)
        - inertia * quat_rate_term / (2.0 * beta)
        - d_tau_hat * np.tanh(s2 / varpi)
    )
    return torque, s2


@njit(cache=True)
def adaptive_bound_rate(s2, d_tau_hat, gamma, beta, k_d, varpi) -> np.ndarray:
    """Adaptive law (53): ``d_tau_hat_dot = gamma beta (s2 o Tanh(s2/varpi) - k_d d_tau_hat)``."""
    return gamma * beta * (s2 * np.tanh(s2 / varpi) - k_d * d_tau_hat)
