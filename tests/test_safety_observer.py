"""The visibility filter (66) against real QP solvers, and the observer's error dynamics (65)."""

from __future__ import annotations

from ctypes import c_int

import daqp
import numpy as np
import pytest
import quadprog
from qp_oracles import loop_filter_qp

from shipland.control.observer import (
    observer_error_matrix,
    observer_rates_into,
    velocity_estimate_into,
)
from shipland.control.safety import barrier_bound, barrier_gradient_into
from shipland.numerics.qp import QP_OPTIMAL, make_qp_work, solve_qp_into
from shipland.vision.strapdown import BarrierGains

RNG = np.random.default_rng(2024)


def _instance():
    """A random filter instance in the paper's units: image points within ~1.5 iota, depths
    0.1-5 m, so the row L is of order 1e-5 (the scale that trips loosely tuned solvers)."""
    u, n = RNG.uniform(-0.01, 0.01, 2)
    z = RNG.uniform(0.1, 5.0)
    row = np.empty(3)
    barrier_gradient_into(u, n, z, 3.2e-3, row)
    u_nom = RNG.normal(size=3) * 2 + np.array([0, 0, 9.81])
    # the bound around L U so that about half the instances are active
    bound = row @ u_nom + RNG.normal() * np.abs(row).max() * 3
    return u_nom, row, bound


@pytest.mark.parametrize("trial", range(300))
def test_loop_qp_of_one_row_equals_the_dense_solver_and_quadprog(trial):
    """The loop projects onto the worst point's half-space in closed form (the QP (66) with one
    row); the filters' dense QP solver and quadprog are its references."""
    u_nom, row, bound = _instance()
    out, active, solved = loop_filter_qp(u_nom, row, bound)
    assert solved
    dense = np.empty(3)
    work = make_qp_work(3, 1)
    assert solve_qp_into(np.eye(3), -u_nom, row[None, :].copy(), np.array([bound]), 1, work,
                         dense) == QP_OPTIMAL
    np.testing.assert_allclose(out, dense, rtol=1e-12, atol=1e-12)
    excess = row @ u_nom - bound
    if abs(excess) > 1e-9 * np.linalg.norm(row) * np.abs(u_nom).sum():
        assert active == (work.n_active[0] > 0)  # ties within the tolerance may go either way
        assert active == (excess > 0.0)
    scale = np.linalg.norm(row)  # normalise the row for the solver (docs/paper-corrections.md §9)
    sol = quadprog.solve_qp(np.eye(3), u_nom, -(row / scale)[:, None],
                            -np.array([bound / scale]))[0]
    np.testing.assert_allclose(out, sol, atol=1e-9)
    assert row @ out <= bound + 1e-12 * max(1.0, abs(bound))
    if not active:
        np.testing.assert_array_equal(out, u_nom)  # nominal passes untouched when already safe
    else:
        assert row @ out == pytest.approx(bound, rel=1e-9, abs=1e-18)


def test_loop_qp_of_a_zero_row_that_cannot_hold_passes_u_and_says_so():
    """A zero row with a negative bound cannot hold: ``U`` passes and the filter reports the
    barrier relaxed (not solved); with a bound >= 0 it holds and ``U`` passes, solved."""
    u_nom = np.array([0.3, -0.2, 9.8])
    out, active, solved = loop_filter_qp(u_nom, np.zeros(3), -1e-3)
    np.testing.assert_array_equal(out, u_nom)
    assert not active and not solved
    out, active, solved = loop_filter_qp(u_nom, np.zeros(3), 0.0)
    np.testing.assert_array_equal(out, u_nom)
    assert not active and solved


@pytest.mark.parametrize("trial", range(100))
def test_loop_qp_of_one_row_equals_daqp(trial):
    u_nom, row, bound = _instance()
    out, _, _ = loop_filter_qp(u_nom, row, bound)
    scale = np.linalg.norm(row)
    a = (row / scale)[None, :]
    x, fval, exitflag, info = daqp.solve(
        np.eye(3), -u_nom, a, np.array([bound / scale]), np.array([-1e30]),
        np.zeros(1, dtype=c_int))
    assert exitflag == 1
    np.testing.assert_allclose(x, out, atol=1e-9)


def test_barrier_bound_is_62():
    """E collects the terms of (62) that do not multiply U."""
    row = np.array([1e-5, -2e-5, -3e-6])
    row_dot = np.array([4e-6, 1e-6, -2e-6])
    v_hat = np.array([0.3, -0.2, 0.5])
    d_hat = np.array([0.1, 0.2, -0.3])
    h, g, k1, k2 = 1e-5, 9.81, 10.0, 10.0
    expected = (row_dot @ v_hat + (k1 + k2) * row @ v_hat + k1 * k2 * h
                + row @ (np.array([0, 0, g]) - d_hat))
    got = barrier_bound(h, row, row_dot, v_hat, d_hat, g, BarrierGains(k1, k2))
    assert got == pytest.approx(expected)


def test_observer_error_eigenvalues():
    """Linearise the implemented observer around an arbitrary point: the error dynamics of
    [q_tilde, V_tilde] per axis have the eigenvalues of docs/paper-corrections.md §8, -15 +- 1j."""
    lam1 = lam2 = 15.0
    g = 9.81
    u_applied = np.array([0.2, -0.1, 9.7])
    d = np.array([0.3, -0.2, 0.1])  # D = D_hat: the estimator's error enters as an input only
    v_true = np.array([0.4, -0.3, 0.2])

    def error_rate(err):
        q_tilde, v_tilde = err[:3], err[3:]
        q = np.array([1.0, 2.0, 3.0])
        q_hat = q - q_tilde
        # choose v_o so that V_a_hat = V_a - V_tilde
        v_o = (v_true - v_tilde) + lam1 * q_tilde
        v_hat, qt = np.empty(3), np.empty(3)
        velocity_estimate_into(q, q_hat, v_o, lam1, v_hat, qt)
        q_hat_dot, v_o_dot = np.empty(3), np.empty(3)
        observer_rates_into(qt, v_hat, u_applied, d, g, lam1, lam2, q_hat_dot, v_o_dot)
        q_dot = -v_true
        v_dot = -u_applied + np.array([0, 0, g]) - d
        q_tilde_dot = q_dot - q_hat_dot
        v_hat_dot = v_o_dot - lam1 * q_tilde_dot
        return np.r_[q_tilde_dot, v_dot - v_hat_dot]

    jac = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1e-6
        jac[:, j] = (error_rate(e) - error_rate(-e)) / 2e-6
    np.testing.assert_allclose(error_rate(np.zeros(6)), 0.0, atol=1e-12)
    eig = np.linalg.eigvals(jac)
    np.testing.assert_allclose(eig.real, -15.0, atol=1e-5)
    np.testing.assert_allclose(np.sort(eig.imag), [-1, -1, -1, 1, 1, 1], atol=1e-5)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(observer_error_matrix(15, 15))),
                               [-15 - 1j, -15 + 1j], atol=1e-12)


@pytest.mark.parametrize("lam, tau", [(15.0, 0.012), (50.0, 0.012), (25.0, 0.05)])
def test_filter_aware_observer_poles(lam, tau):
    from shipland.control.observer import filtered_observer_error_matrix, filtered_observer_gains

    gains = filtered_observer_gains(lam, tau)
    eig = np.sort_complex(np.linalg.eigvals(filtered_observer_error_matrix(tau, *gains)))
    expected = np.sort_complex(np.array([-lam + 1j, -lam - 1j, -1.0 / tau]))
    np.testing.assert_allclose(eig, expected, rtol=1e-9)


def test_filter_aware_observer_error_dynamics_match_its_rates():
    """The matrix is the error dynamics of the rates: for a true system driven by the same
    input, d/dt (true - estimate) = A (true - estimate) - [0, 0, D - D_hat]."""
    from shipland.control.observer import (
        filtered_observer_error_matrix,
        filtered_observer_gains,
        filtered_observer_rates_into,
    )

    tau, lam = 0.012, 50.0
    gains = filtered_observer_gains(lam, tau)
    a = filtered_observer_error_matrix(tau, *gains)
    for _ in range(20):
        q_f, q, v = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
        q_f_hat, q_hat, v_hat = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
        u, d, d_hat = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
        rates = [np.empty(3) for _ in range(3)]
        filtered_observer_rates_into(q_f, q_f_hat, q_hat, v_hat, u, d_hat, 9.81, tau, *gains,
                                     *rates)
        true_rates = [(q - q_f) / tau, -v, -u + np.array([0, 0, 9.81]) - d]
        for axis in range(3):
            err = np.array([q_f[axis] - q_f_hat[axis], q[axis] - q_hat[axis],
                            v[axis] - v_hat[axis]])
            err_dot = np.array([true_rates[k][axis] - rates[k][axis] for k in range(3)])
            expected = a @ err - np.array([0.0, 0.0, d[axis] - d_hat[axis]])
            np.testing.assert_allclose(err_dot, expected, rtol=1e-10, atol=1e-10)


def test_filter_aware_observer_beats_reading_the_filter_output_as_q():
    """Scenario A, paper noise, improved profile (lambda1 = 50): reading the low-passed
    features as q, the observer lags by about tau times the acceleration; with the filter in
    its model the horizontal V_hat error after 1 s is about a third smaller."""
    from shipland.sim.simulate import simulate

    base = {"simulation.profile": "improved", "simulation.t0_s": 95.0}
    errors = {}
    for aware in (True, False):
        run = simulate("A", overrides={**base,
                                       "controller.observer.models_feature_filter": aware})
        errors[aware] = np.array(run.metrics["v_hat_rmse_after_1s_mps"])
    assert (errors[True][:2] < 0.85 * errors[False][:2]).all(), errors
