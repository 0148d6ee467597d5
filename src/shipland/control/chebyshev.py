"""Chebyshev neural-network estimator of ``D``: basis (32), its rate (33), output (29) and the
velocity-free realisation of the update law (30), corrected (docs/paper-corrections.md §6).

The basis has 19 terms: ``[1, T1(zeta1), T2(zeta1), T3(zeta1), T1(zeta2), T2(zeta2), T3(zeta2)]``
with ``T1(x) = x``, ``T2(x) = 2x^2 - 1``, ``T3(x) = 4x^3 - 3x`` per component.

Update law. The paper's (30) integrates ``W_hat_dot = chi s1 Phi^T - sigma chi W_hat`` by parts; its
left side is ``W_hat`` itself. Without velocity it is realised by two matrix states ``M``, ``N``::

    W_hat = (chi / k_gamma) (M + zeta2_dot Phi^T) - sigma chi N
    M_dot = (l1 zeta2 + l2 zeta2_dot + alpha^2 delta1) Phi^T - zeta2_dot Phi_dot^T
    N_dot = W_hat,          M(0) = N(0) = 0.

With a rate that varies in time (``controller.estimator.full_rate_height_m``: ``chi(t)``, set by
the feature height), ``W_hat_dot = chi(t) (s1 Phi^T - sigma W_hat)`` is realised the same way,
with ``A = (M + zeta2_dot Phi^T) / k_gamma`` (so that ``A_dot = s1 Phi^T``) and a state ``P``
in place of ``sigma chi N``::

    W_hat = chi A - P,      P_dot = chi_dot A + sigma chi W_hat,      P(0) = 0,

since ``d(chi A)/dt = chi_dot A + chi A_dot``; with ``chi`` constant ``P = sigma chi N``.
"""

from __future__ import annotations

import numpy as np

from shipland.framework.fields import Field
from shipland.jit import compiled, inline_kernel, kernel

#: State of the weight law (30) (a slice of the packed state, ``sim.layout``).
ESTIMATOR_STATE = (
    Field("w_m", 57, "1", "weight-law integral M (30), 3x19 row-major"),
    Field("w_n", 57, "s", "weight-law integral N (30), 3x19 row-major"),
)

#: State of the weight law (30) with a rate set by the feature height: ``P`` in place of ``N``
#: and the low-passed height that sets the rate (:func:`height_scaled_rate`).
ESTIMATOR_STATE_HEIGHT_RATE = (
    Field("w_m", 57, "1", "weight-law integral M (30), 3x19 row-major"),
    Field("w_p", 57, "1", "weight-law state P of (30) at a varying rate, 3x19 row-major"),
    Field("rate_height", 1, "m", "feature height low-passed for the rate of (30)"),
)

N_BASIS = 19


@kernel
def chebyshev_basis_into(zeta1: np.ndarray, zeta2: np.ndarray, phi: np.ndarray) -> None:
    """Basis vector ``Phi(zeta1, zeta2)`` of (32), shape (19,)."""
    phi[0] = 1.0
    for i in range(3):
        x = zeta1[i]
        phi[1 + i] = x
        phi[4 + i] = 2.0 * x * x - 1.0
        phi[7 + i] = 4.0 * x * x * x - 3.0 * x
        y = zeta2[i]
        phi[10 + i] = y
        phi[13 + i] = 2.0 * y * y - 1.0
        phi[16 + i] = 4.0 * y * y * y - 3.0 * y


@kernel
def chebyshev_basis_rate_into(zeta1, zeta1_dot, zeta2, zeta2_dot, dphi) -> None:
    """Time derivative ``Phi_dot`` of the basis, (33), shape (19,), 1/s."""
    dphi[0] = 0.0
    for i in range(3):
        x, dx = zeta1[i], zeta1_dot[i]
        dphi[1 + i] = dx
        dphi[4 + i] = 4.0 * x * dx
        dphi[7 + i] = 12.0 * x * x * dx - 3.0 * dx
        y, dy = zeta2[i], zeta2_dot[i]
        dphi[10 + i] = dy
        dphi[13 + i] = 4.0 * y * dy
        dphi[16 + i] = 12.0 * y * y * dy - 3.0 * dy


@compiled
def chebyshev_basis(zeta1: np.ndarray, zeta2: np.ndarray) -> np.ndarray:
    """``Phi`` of (32) as a new array."""
    phi = np.empty(N_BASIS)
    chebyshev_basis_into(zeta1, zeta2, phi)
    return phi


@inline_kernel  # once per evaluation of the closed loop: a call cost about half its time
def weight_estimate_into(m_int, n_int, zeta2_dot, phi, chi, k_gamma, sigma, w) -> None:
    """``W_hat = (chi/k_gamma)(M + zeta2_dot Phi^T) - sigma chi N``, shape (3, 19), from ``M``
    and ``N`` as the state holds them: flat, (57,) row-major."""
    c = chi / k_gamma
    for r in range(3):
        for j in range(N_BASIS):
            w[r, j] = (c * (m_int[r * N_BASIS + j] + zeta2_dot[r] * phi[j])
                       - sigma * chi * n_int[r * N_BASIS + j])


@kernel
def height_scaled_rate(chi: float, height_m: float, full_rate_height_m: float
                       ) -> tuple[float, float]:
    """The rate of (30) at the (low-passed) feature height ``height_m``: ``chi`` up to
    ``full_rate_height_m``, ``chi (full_rate_height_m / height_m)^2`` above it; and its
    derivative with respect to the height (1/(s m))."""
    if height_m <= full_rate_height_m:
        return chi, 0.0
    ratio = full_rate_height_m / height_m
    return chi * ratio * ratio, -2.0 * chi * ratio * ratio / height_m


@inline_kernel
def varying_rate_weight_estimate_into(m_int, p_int, zeta2_dot, phi, chi, k_gamma, a,
                                      w) -> None:
    """``A = (M + zeta2_dot Phi^T) / k_gamma`` into ``a`` and ``W_hat = chi A - P`` into ``w``
    (3, 19), from ``M`` and ``P`` as the state holds them: flat, (57,) row-major."""
    for r in range(3):
        for j in range(N_BASIS):
            a[r, j] = (m_int[r * N_BASIS + j] + zeta2_dot[r] * phi[j]) / k_gamma
            w[r, j] = chi * a[r, j] - p_int[r * N_BASIS + j]


@inline_kernel  # once per evaluation of the closed loop: a call cost about half its time
def weight_integral_rate_into(zeta2, zeta2_dot, delta1, phi, dphi, alpha, l1, l2, out) -> None:
    """``M_dot = (l1 zeta2 + l2 zeta2_dot + alpha^2 delta1) Phi^T - zeta2_dot Phi_dot^T``,
    (3, 19) written flat into ``out`` (57,), row-major, as the state holds ``M``."""
    for r in range(3):
        g = l1 * zeta2[r] + l2 * zeta2_dot[r] + alpha * alpha * delta1[r]
        for j in range(N_BASIS):
            out[r * N_BASIS + j] = g * phi[j] - zeta2_dot[r] * dphi[j]


@inline_kernel  # once per evaluation of the closed loop: a call cost about half its time
def disturbance_estimate_into(w_hat, phi, theta_d, d_hat, raw) -> None:
    """Output (29): ``D_hat = Sat_Theta(W_hat Phi)`` (m/s^2) and the unsaturated ``W_hat Phi``."""
    for r in range(3):
        acc = 0.0
        for j in range(N_BASIS):
            acc += w_hat[r, j] * phi[j]
        raw[r] = acc
        d_hat[r] = min(max(acc, -theta_d[r]), theta_d[r])


@kernel
def update_freeze(frozen, w_hold, w_hat, d_hat_raw, theta_d) -> bool:
    """Literal freeze branch of (30): freeze row i while ``|(W_hat Phi)_i| >= Theta_i``.
    Returns True when a row froze or was released."""
    changed = False
    for r in range(3):
        if frozen[r] == 0.0 and abs(d_hat_raw[r]) >= theta_d[r]:
            frozen[r] = 1.0
            for j in range(w_hat.shape[1]):
                w_hold[r, j] = w_hat[r, j]
            changed = True
        elif frozen[r] > 0.0 and abs(d_hat_raw[r]) < theta_d[r]:
            frozen[r] = 0.0
            changed = True
    return changed


@kernel
def release_offsets(frozen_before, frozen, w_hold, w_offset, w_hat_unfrozen) -> None:
    """Offsets that keep ``W_hat`` continuous when a frozen row is released."""
    for r in range(3):
        if frozen_before[r] > 0.0 and frozen[r] == 0.0:
            for j in range(w_offset.shape[1]):
                w_offset[r, j] += w_hold[r, j] - w_hat_unfrozen[r, j]
