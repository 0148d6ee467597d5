"""Every derivative the controller uses, against finite differences of simulated signals:
(12) image velocity, (25) zeta2_ddot, (33) Phi_dot, (47)-(48) desired rates, (63)-(64) barrier
rates; and the attitude extraction (46)."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.control.attitude import command_attitude, desired_rates_into
from shipland.control.chebyshev import chebyshev_basis, chebyshev_basis_rate_into
from shipland.control.safety import barrier_gradient_into, barrier_gradient_rate_into
from shipland.control.translational import zeta2_acceleration
from shipland.frames.quaternion import quat_kinematics_matrix, rotation_matrix
from shipland.vision.camera import image_point_velocity


def _central(signal, dt):
    """Central difference of a sampled signal along axis 0 (interior samples)."""
    return (signal[2:] - signal[:-2]) / (2 * dt)


def test_image_velocity_12(run_level_deck):
    r = run_level_deck
    dt = r.config.simulation.dt_s
    lam = r.config.camera.focal_length_m
    u, n = r["image_u"], r["image_n"]
    depth = r["feature"][:, 2]  # level deck: every point at the depth q_z
    v_a = r["v_a"]
    du, dn = _central(u, dt), _central(n, dt)
    scale = max(np.abs(du).max(), np.abs(dn).max())
    for k in range(1, len(u) - 1, 97):
        for i in range(4):
            ud, nd = image_point_velocity(u[k, i], n[k, i], depth[k], v_a[k], lam)
            assert ud == pytest.approx(du[k - 1, i], abs=1e-5 * scale)
            assert nd == pytest.approx(dn[k - 1, i], abs=1e-5 * scale)


def test_feature_dynamics_15(run_level_deck):
    """q_bar_dot = -V_a on a level deck (15)."""
    r = run_level_deck
    dq = _central(r["feature"], r.config.simulation.dt_s)
    np.testing.assert_allclose(dq, -r["v_a"][1:-1], atol=1e-6 * np.abs(dq).max())


def test_zeta2_closed_form_25(run_level_deck):
    """The realisation (24) has zeta2_ddot = k_gamma s1 - l1 zeta2 - l2 zeta2_dot - alpha^2 delta1
    with s1 = delta1_dot + alpha delta1 and delta1_dot = -V_a - zeta1_dot - zeta2_dot."""
    r = run_level_deck
    t = r.config.controller.translational
    dt = r.config.simulation.dt_s
    delta1, z1d, z2, z2d = r["delta1"], r["zeta1_dot"], r["zeta2"], r["zeta2_dot"]
    s1 = (-r["v_a"] - z1d - z2d) + t.alpha * delta1
    closed = zeta2_acceleration(s1, z2, z2d, delta1, t.alpha, t.k_gamma, t.l1, t.l2)
    fd = _central(z2d, dt)
    k = slice(500, None)  # after the first 50 ms
    scale = np.abs(fd[k]).max()
    np.testing.assert_allclose(closed[1:-1][k], fd[k], atol=1e-4 * scale)


def test_chebyshev_rate_33(run_level_deck):
    r = run_level_deck
    dt = r.config.simulation.dt_s
    z1, z1d, z2, z2d = r["zeta1"], r["zeta1_dot"], r["zeta2"], r["zeta2_dot"]
    phi = np.array([chebyshev_basis(a, b) for a, b in zip(z1, z2, strict=True)])
    fd = _central(phi, dt)
    dphi = np.empty(19)
    scale = np.abs(fd[500:]).max(axis=0) + 1e-12
    for k in range(501, len(z1) - 1, 53):
        chebyshev_basis_rate_into(z1[k], z1d[k], z2[k], z2d[k], dphi)
        np.testing.assert_array_less(np.abs(dphi - fd[k - 1]), 1e-4 * scale + 1e-12)


def _command_trajectory(t):
    """A smooth unit-quaternion trajectory Q_c(t) and its first two derivatives (analytic)."""
    a = np.array([1.0, 0.3 * np.sin(2 * t), 0.2 * np.cos(t), 0.1 * np.sin(3 * t)])
    da = np.array([0.0, 0.6 * np.cos(2 * t), -0.2 * np.sin(t), 0.3 * np.cos(3 * t)])
    dda = np.array([0.0, -1.2 * np.sin(2 * t), -0.2 * np.cos(t), -0.9 * np.sin(3 * t)])
    n = np.linalg.norm(a)
    dn = a @ da / n
    ddn = (da @ da + a @ dda - dn * dn) / n
    q = a / n
    dq = da / n - a * dn / n**2
    ddq = dda / n - 2 * da * dn / n**2 - a * ddn / n**2 + 2 * a * dn**2 / n**3
    return q, dq, ddq


def _rates_at(t):
    q, dq, ddq = _command_trajectory(t)
    omega, omega_dot = np.empty(3), np.empty(3)
    desired_rates_into(q, dq, ddq, np.empty((4, 3)), np.empty((4, 3)), omega, omega_dot)
    return omega, omega_dot


def test_desired_rates_47_48():
    """(47): integrating Q_dot = G(Q) Omega_c reproduces Q_c(t); (48): Omega_c_dot equals the
    finite difference of Omega_c."""
    h = 1e-3
    q = _command_trajectory(0.0)[0]
    for k in range(2000):  # RK4 of the attitude kinematics driven by (47)
        t = k * h

        def f(tt, qq):
            return quat_kinematics_matrix(qq) @ _rates_at(tt)[0]

        k1 = f(t, q)
        k2 = f(t + h / 2, q + h / 2 * k1)
        k3 = f(t + h / 2, q + h / 2 * k2)
        k4 = f(t + h, q + h * k3)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(q, _command_trajectory(2000 * h)[0], atol=1e-9)
    for t in (0.1, 0.7, 1.9):
        fd = (_rates_at(t + 1e-5)[0] - _rates_at(t - 1e-5)[0]) / 2e-5
        np.testing.assert_allclose(_rates_at(t)[1], fd, atol=1e-8)


@pytest.mark.parametrize("trial", range(25))
def test_attitude_extraction_46(trial):
    rng = np.random.default_rng(trial)
    u = rng.normal(size=3) + np.array([0, 0, 9.81])
    q_c = command_attitude(u)
    assert abs(np.linalg.norm(q_c) - 1) < 1e-14
    np.testing.assert_allclose(rotation_matrix(q_c)[:, 2], u / np.linalg.norm(u), atol=1e-14)
    assert q_c[3] == 0.0  # no yaw command


def _worst_point_windows(worst):
    """Sample indices whose neighbours share the same worst point."""
    same = (worst[2:] == worst[1:-1]) & (worst[:-2] == worst[1:-1])
    return np.nonzero(same)[0] + 1


def test_barrier_rates_63_64(run_level_deck):
    """h_dot = L V_a (63) and h_ddot = L_dot V_a + L V_a_dot (64, with the fixed sign), both
    against finite differences of the simulated h."""
    r = run_level_deck
    dt = r.config.simulation.dt_s
    lam = r.config.camera.focal_length_m
    h, worst = r["h"], r["worst_point"].astype(int)
    u, n, depth, v_a = r["image_u"], r["image_n"], r["feature"][:, 2], r["v_a"]
    h_dot_fd = _central(h, dt)
    h_ddot_fd = (h[2:] - 2 * h[1:-1] + h[:-2]) / dt**2
    v_a_dot = _central(v_a, dt)
    row, row_dot = np.empty(3), np.empty(3)
    checked = 0
    for k in _worst_point_windows(worst)[2000::411]:
        i = worst[k]
        barrier_gradient_into(u[k, i], n[k, i], depth[k], lam, row)
        barrier_gradient_rate_into(u[k, i], n[k, i], depth[k], v_a[k], lam, row_dot)
        assert row @ v_a[k] == pytest.approx(h_dot_fd[k - 1], abs=1e-5 * np.abs(h_dot_fd).max())
        assert r["h_dot"][k] == pytest.approx(row @ v_a[k], rel=1e-12)
        h_ddot = row_dot @ v_a[k] + row @ v_a_dot[k - 1]
        assert h_ddot == pytest.approx(h_ddot_fd[k - 1], abs=1e-3 * np.abs(h_ddot_fd).max())
        checked += 1
    assert checked > 20


def test_printed_64_sign_is_wrong(run_level_deck):
    """The paper prints '+(u^2+n^2) z_dot' in the third entry of L_dot; that form disagrees with
    the finite difference, the fixed one agrees (docs/paper-corrections.md §9)."""
    r = run_level_deck
    dt, lam = r.config.simulation.dt_s, r.config.camera.focal_length_m
    h, worst = r["h"], r["worst_point"].astype(int)
    u, n, depth, v_a = r["image_u"], r["image_n"], r["feature"][:, 2], r["v_a"]
    k = _worst_point_windows(worst)[15000]
    i = worst[k]
    row, row_dot = np.empty(3), np.empty(3)
    barrier_gradient_into(u[k, i], n[k, i], depth[k], lam, row)
    barrier_gradient_rate_into(u[k, i], n[k, i], depth[k], v_a[k], lam, row_dot)
    ud, nd = image_point_velocity(u[k, i], n[k, i], depth[k], v_a[k], lam)
    zd = -v_a[k, 2]
    r2 = u[k, i] ** 2 + n[k, i] ** 2
    printed = row_dot.copy()
    printed[2] = -2 * (2 * (u[k, i] * ud + n[k, i] * nd) * depth[k] + r2 * zd) / depth[k] ** 2
    v_dot = (v_a[k + 1] - v_a[k - 1]) / (2 * dt)
    fd = (h[k + 1] - 2 * h[k] + h[k - 1]) / dt**2
    fixed_err = abs(row_dot @ v_a[k] + row @ v_dot - fd)
    printed_err = abs(printed @ v_a[k] + row @ v_dot - fd)
    assert printed_err > 10 * fixed_err
