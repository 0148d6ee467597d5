"""Velocity-free sliding-mode translational control: auxiliary systems (23)-(25), control (28),
thrust (31). Units: features in m, accelerations in m/s^2. Vector functions write into ``out``.

Notation: ``zeta1, zeta1_dot, zeta2, rho`` are the auxiliary states (m, m/s, m, m/s);
``delta1 = q - q_d - zeta1 - zeta2`` (m); ``zeta2_dot = rho + k_gamma delta1`` (24).
"""

from __future__ import annotations

import numpy as np

from shipland.framework.fields import Field
from shipland.jit import kernel

#: State of the auxiliary systems (23)-(24) (a slice of the packed state, ``sim.layout``).
TRANSLATIONAL_STATE = (
    Field("zeta1", 3, "m", "auxiliary state zeta1 (23)"),
    Field("zeta1_dot", 3, "m/s", "auxiliary state rate zeta1_dot (23)"),
    Field("zeta2", 3, "m", "auxiliary state zeta2 (24)"),
    Field("rho", 3, "m/s", "auxiliary state rho (24)"),
)


@kernel
def error_variable_into(q, q_d, zeta1, zeta2, out) -> None:
    """``delta1 = q - q_d - zeta1 - zeta2`` (Section IV.B.1), m."""
    for i in range(3):
        out[i] = q[i] - q_d[i] - zeta1[i] - zeta2[i]


@kernel
def zeta2_rate_into(rho, delta1, k_gamma, out) -> None:
    """``zeta2_dot = rho + k_gamma delta1``, first line of (24), m/s."""
    for i in range(3):
        out[i] = rho[i] + k_gamma * delta1[i]


@kernel
def saturating_term(zeta1_i, zeta1_dot_i, k_alpha, k_beta, k_m, k_n) -> float:
    """``k_alpha tanh(k_m zeta1 + k_n zeta1_dot) + k_beta tanh(k_n zeta1_dot)`` of (23), (28),
    one component, m/s^2."""
    return (k_alpha * np.tanh(k_m * zeta1_i + k_n * zeta1_dot_i)
            + k_beta * np.tanh(k_n * zeta1_dot_i))


@kernel
def saturating_terms_into(zeta1, zeta1_dot, k_alpha, k_beta, k_m, k_n, out) -> None:
    """:func:`saturating_term` of each component, m/s^2: (23) and (28) share it, so the closed
    loop computes it once per evaluation (four tanh per component otherwise)."""
    for i in range(3):
        out[i] = saturating_term(zeta1[i], zeta1_dot[i], k_alpha, k_beta, k_m, k_n)


@kernel
def zeta1_acceleration_into(saturating, zeta2, zeta2_dot, l1, l2, out) -> None:
    """Auxiliary system (23): ``zeta1_ddot = -k_alpha Tanh(.) - k_beta Tanh(.) + l1 zeta2
    + l2 zeta2_dot``, m/s^2, with the saturating terms of :func:`saturating_terms_into`."""
    for i in range(3):
        out[i] = -saturating[i] + l1 * zeta2[i] + l2 * zeta2_dot[i]


@kernel
def rho_rate_into(delta1, zeta2, zeta2_dot, alpha, k_gamma, l1, l2, out) -> None:
    """Second line of (24): ``rho_dot = k_gamma alpha delta1 - l1 zeta2 - l2 zeta2_dot
    - alpha^2 delta1``, m/s^2."""
    for i in range(3):
        out[i] = (k_gamma * alpha * delta1[i] - l1 * zeta2[i] - l2 * zeta2_dot[i]
                  - alpha * alpha * delta1[i])


def zeta2_acceleration(s1, zeta2, zeta2_dot, delta1, alpha, k_gamma, l1, l2):
    """Closed form (25): ``zeta2_ddot = k_gamma s1 - l1 zeta2 - l2 zeta2_dot - alpha^2 delta1``.

    Needs the sliding variable ``s1 = delta1_dot + alpha delta1`` and so the true relative
    velocity: used only to check (24) against (25), never by the controller.
    """
    return k_gamma * s1 - l1 * zeta2 - l2 * zeta2_dot - alpha * alpha * delta1


@kernel
def control_input_into(saturating, d_hat, gravity, out) -> None:
    """Control (28): ``U = g e3 - k_alpha Tanh(.) - k_beta Tanh(.) - D_hat``, m/s^2, with the
    saturating terms of :func:`saturating_terms_into`."""
    for i in range(3):
        out[i] = -saturating[i] - d_hat[i]
    out[2] += gravity
