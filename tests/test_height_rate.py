"""The update law (30) at a rate set by the feature height
(``controller.estimator.full_rate_height_m``): the rate, the realisation ``W_hat = chi A - P``
against a direct integration of ``W_hat_dot = chi(t) (A_dot - sigma W_hat)``, and the loop."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.config.loader import ScenarioValidationError
from shipland.control.chebyshev import (
    N_BASIS,
    height_scaled_rate,
    varying_rate_weight_estimate_into,
)


def test_the_rate_is_chi_up_to_the_full_rate_height_and_falls_with_its_square_above():
    chi, full = 20.0, 2.5
    assert height_scaled_rate(chi, 1.0, full) == (chi, 0.0)
    assert height_scaled_rate(chi, full, full) == (chi, 0.0)
    rate, slope = height_scaled_rate(chi, 5.0, full)
    assert rate == pytest.approx(chi / 4.0)
    step = 1e-6  # the slope is the rate's derivative in the height
    numeric = (height_scaled_rate(chi, 5.0 + step, full)[0]
               - height_scaled_rate(chi, 5.0 - step, full)[0]) / (2.0 * step)
    assert slope == pytest.approx(numeric, rel=1e-6)


def _a_of(t: float) -> np.ndarray:
    """A smooth A(t) (3, 19) for the realisation's check."""
    rows = np.arange(3)[:, None]
    cols = np.arange(N_BASIS)[None, :]
    return np.sin(0.7 * t * (1 + rows) + 0.1 * cols) + 0.05 * cols * t


def _a_dot(t: float) -> np.ndarray:
    rows = np.arange(3)[:, None]
    cols = np.arange(N_BASIS)[None, :]
    return 0.7 * (1 + rows) * np.cos(0.7 * t * (1 + rows) + 0.1 * cols) + 0.05 * cols


def _height(t: float) -> float:
    return 8.0 - 1.5 * t  # from 8 m to 3.5 m over 3 s: the rate grows 5.2 times


def test_chi_a_minus_p_is_the_law_at_a_varying_rate():
    """With ``M = k_gamma A`` and ``zeta2_dot = 0``, ``W_hat = chi A - P`` (``P_dot = chi_dot A +
    sigma chi W_hat``, the kernels) against RK4 of ``W_hat_dot = chi (A_dot - sigma W_hat)``,
    the rate growing fivefold as the height falls towards the full-rate height (the
    independent reference never forms P). Across the full-rate height itself ``chi_dot`` jumps
    and RK4 over that step is of first order: the two then agree as the step shrinks (halving
    it halves their difference), not to RK4's accuracy."""
    chi0, full, sigma, k_gamma = 20.0, 2.5, 0.3, 2.0
    zeta2_dot, phi = np.zeros(3), np.ones(N_BASIS)
    a_work, w_work = np.zeros((3, N_BASIS)), np.zeros((3, N_BASIS))

    def w_of(t, p_flat):
        chi = height_scaled_rate(chi0, _height(t), full)[0]
        m_flat = (k_gamma * _a_of(t)).ravel()
        varying_rate_weight_estimate_into(m_flat, p_flat, zeta2_dot, phi, chi, k_gamma,
                                          a_work, w_work)
        return w_work.copy()

    def p_rate(t, p_flat):
        chi, dchi_dh = height_scaled_rate(chi0, _height(t), full)
        w = w_of(t, p_flat)
        return (dchi_dh * -1.5 * _a_of(t) + sigma * chi * w).ravel()  # height rate -1.5 m/s

    def w_rate(t, w):
        chi = height_scaled_rate(chi0, _height(t), full)[0]
        return chi * (_a_dot(t) - sigma * w)

    dt, n = 1e-3, 3000
    p = np.zeros(3 * N_BASIS)
    w = w_of(0.0, p)  # the same start: W(0) = chi(0) A(0)
    for k in range(n):
        t = k * dt
        k1 = p_rate(t, p)
        k2 = p_rate(t + dt / 2, p + dt / 2 * k1)
        k3 = p_rate(t + dt / 2, p + dt / 2 * k2)
        k4 = p_rate(t + dt, p + dt * k3)
        p = p + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        j1 = w_rate(t, w)
        j2 = w_rate(t + dt / 2, w + dt / 2 * j1)
        j3 = w_rate(t + dt / 2, w + dt / 2 * j2)
        j4 = w_rate(t + dt, w + dt * j3)
        w = w + dt / 6 * (j1 + 2 * j2 + 2 * j3 + j4)
    realised = w_of(n * dt, p)
    np.testing.assert_allclose(realised, w, rtol=0, atol=1e-9)
    assert np.max(np.abs(w)) > 1.0  # a test of something: W moved
    # and without the varying rate (chi fixed), P would not be sigma chi N: chi's fall matters
    assert np.max(np.abs(realised - chi0 * _a_of(n * dt))) > 1.0


def test_the_rate_is_not_combined_with_the_literal_freeze_rule():
    with pytest.raises(ScenarioValidationError,
                       match="controller.estimator.full_rate_height_m: not with freeze_rule"):
        load_scenario("A", {"controller.estimator.full_rate_height_m": 2.5,
                            "controller.estimator.freeze_rule": True})


@pytest.mark.slow
def test_the_loop_at_a_rate_that_never_falls_is_the_loop_of_30():
    """A's improved landing with a full-rate height above every height it flies: the same
    landing as (30)'s realisation with N, to rounding (the variant's wiring, state and start)."""
    from shipland.sim.simulate import simulate

    over = {"simulation.t0_s": 95.0, "simulation.profile": "improved"}
    plain = simulate("A", overrides=over)
    scaled = simulate("A", overrides={**over, "controller.estimator.full_rate_height_m": 999.0})
    assert scaled.status == plain.status
    for name in ("d_hat", "position", "u_applied"):
        np.testing.assert_allclose(np.asarray(scaled.signals[name]),
                                   np.asarray(plain.signals[name]), rtol=0, atol=1e-9)
    low = simulate("A", overrides={**over, "controller.estimator.full_rate_height_m": 0.5})
    assert np.max(np.abs(np.asarray(low.signals["d_hat"])[:2000]
                         - np.asarray(plain.signals["d_hat"])[:2000])) > 1e-3
