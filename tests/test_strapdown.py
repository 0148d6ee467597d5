"""Strapdown camera (Remark 6, (67)-(69), docs/paper-corrections.md §10): projection against the
virtual plane, every derivative against finite differences along random smooth trajectories,
the constraint row ``F U <= E`` against (62) evaluated independently, and the two-row QP against
quadprog."""

from __future__ import annotations

import numpy as np
import pytest
import quadprog
from qp_oracles import loop_filter_qp, project_two_halfspaces_into

from shipland.control.safety import (
    barrier_bound,
    barrier_gradient_into,
    barrier_gradient_rate_into,
    barrier_value,
)
from shipland.dynamics.helicopter import rigid_body_rates_into
from shipland.frames.quaternion import quat_kinematics_matrix, rotation_matrix
from shipland.vision.camera import project_points_into
from shipland.vision.strapdown import (
    BarrierGains,
    CameraMount,
    angular_acceleration_estimate_into,
    camera_point_from_image_into,
    camera_point_from_ray_into,
    camera_point_into,
    camera_tilt_rotation,
    fov_circle_constraint,
    fov_circle_constraint_into,
    fov_rectangle_constraint_into,
    image_barrier_terms_into,
    interaction_matrix_into,
    project_strapdown,
    strapdown_image_acceleration,
    strapdown_image_velocity,
    worst_point_axis,
)

LAM = 3.2e-3
G = 9.81
E3 = np.array([0.0, 0.0, 1.0])
# (offset r_c in m, tilt in rad): the paper's mounting, an offset camera, a tilted one, both
MOUNTINGS = [(0.0, 0.0), (0.3, 0.0), (0.0, 0.4), (0.3, -0.5)]


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _random_quaternion(rng, max_angle=0.6):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    ang = rng.uniform(0.0, max_angle)
    return np.r_[np.cos(ang / 2), np.sin(ang / 2) * axis]


class Trajectory:
    """Random smooth motion of the helicopter and of one point, with analytic derivatives.

    ``xi(t)``, ``P(t)``: quadratic plus sinusoid (analytic V, V_dot, V_P, A_P). ``Omega(t)``:
    linear plus sinusoid (analytic Omega_dot); ``Q(t)`` integrates ``Q_dot = G(Q) Omega(t)`` from
    ``Q(0)`` by RK4 in steps of at most 2 us (local error ~1e-27: exact for the differences).
    The point is placed in the field of view at ``t = 0``.
    """

    def __init__(self, rng, offset_m=0.0, tilt_rad=0.0):
        self.r_bc = camera_tilt_rotation(tilt_rad)
        if tilt_rad != 0.0:  # a general mounting: tilt, then a turn about the optical axis
            c, s = np.cos(0.7 * tilt_rad), np.sin(0.7 * tilt_rad)
            self.r_bc = self.r_bc @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.r_c = offset_m * rng.uniform(-1.0, 1.0, 3)
        self.xi = [rng.normal(size=3) * 2, rng.normal(size=3), rng.normal(size=3)]
        self.xi_sin = [rng.normal(size=3) * 0.5, rng.uniform(0.5, 2.0, 3), rng.uniform(0, 6, 3)]
        self.om = [rng.normal(size=3) * 0.6, rng.normal(size=3) * 0.6]
        self.om_sin = [rng.normal(size=3) * 0.6, rng.uniform(0.5, 3.0, 3), rng.uniform(0, 6, 3)]
        self.q0 = _random_quaternion(rng)
        r0 = rotation_matrix(self.q0)
        z = rng.uniform(1.5, 6.0)
        u, n = rng.uniform(-5e-3, 5e-3, 2)
        p_c0 = np.array([u * z / LAM, n * z / LAM, z])
        p0 = self.xi[0] + r0 @ (self.r_c + self.r_bc @ p_c0)
        self.p = [p0, rng.normal(size=3), rng.normal(size=3)]
        self.p_sin = [rng.normal(size=3) * 0.3, rng.uniform(0.5, 2.0, 3), rng.uniform(0, 6, 3)]

    @staticmethod
    def _poly_sin(c, s, t):
        a, w, ph = s
        x = c[0] + c[1] * t + 0.5 * c[2] * t * t + a * np.sin(w * t + ph)
        v = c[1] + c[2] * t + a * w * np.cos(w * t + ph)
        acc = c[2] - a * w * w * np.sin(w * t + ph)
        return x, v, acc

    def omega(self, t):
        a, w, ph = self.om_sin
        return (self.om[0] + self.om[1] * t + a * np.sin(w * t + ph),
                self.om[1] + a * w * np.cos(w * t + ph))

    def quaternion(self, t):
        steps = max(1, int(np.ceil(abs(t) / 2e-6)))
        h = t / steps
        q = self.q0.copy()
        tk = 0.0

        def f(tt, qq):
            return quat_kinematics_matrix(qq) @ self.omega(tt)[0]

        for _ in range(steps):
            k1 = f(tk, q)
            k2 = f(tk + h / 2, q + h / 2 * k1)
            k3 = f(tk + h / 2, q + h / 2 * k2)
            k4 = f(tk + h, q + h * k3)
            q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            tk += h
        return q / np.linalg.norm(q)

    def state(self, t):
        """Everything at time t: a dict of the quantities the functions take."""
        xi, v, v_dot = self._poly_sin(self.xi, self.xi_sin, t)
        p, v_p, a_p = self._poly_sin(self.p, self.p_sin, t)
        om, om_dot = self.omega(t)
        r = rotation_matrix(self.quaternion(t))
        p_c = np.empty(3)
        camera_point_into(p, xi, r, CameraMount(self.r_bc, self.r_c, LAM), p_c)
        return dict(p_c=p_c, r=r, om=om, om_dot=om_dot, v_a=v - v_p, v_a_dot=v_dot - a_p,
                    u=LAM * p_c[0] / p_c[2], n=LAM * p_c[1] / p_c[2])

    def args(self, s):
        return s["p_c"], s["r"], CameraMount(self.r_bc, self.r_c, LAM), s["om"]


def _central(f, dt):
    return (f(dt) - f(-dt)) / (2 * dt)


def _second(f, dt):
    return (f(dt) - 2 * f(0.0) + f(-dt)) / (dt * dt)


def _trajectories(seed, n=6):
    rng = np.random.default_rng(seed)
    return [Trajectory(rng, off, tilt) for off, tilt in MOUNTINGS for _ in range(n)]


# --- projection ------------------------------------------------------------------------------


def test_level_identity_mounting_equals_virtual_plane():
    rng = np.random.default_rng(1)
    for _ in range(20):
        position = rng.normal(size=3) * 3
        pts = position + np.c_[rng.normal(size=(4, 2)), rng.uniform(0.5, 8.0, 4)]
        pc, u, n = project_strapdown(pts, position, np.eye(3),
                                     CameraMount(np.eye(3), np.zeros(3), LAM))
        uv, nv = np.empty(4), np.empty(4)
        project_points_into(pts - position, LAM, uv, nv)
        np.testing.assert_allclose(u, uv, rtol=1e-14, atol=0)
        np.testing.assert_allclose(n, nv, rtol=1e-14, atol=0)
        np.testing.assert_allclose(pc, pts - position, rtol=1e-14)
    # and a rotated or offset camera does not see the virtual image
    pc, u, n = project_strapdown(pts, position, rotation_matrix(_random_quaternion(rng)),
                                 CameraMount(np.eye(3), np.zeros(3), LAM))
    assert np.abs(u - uv).max() > 1e-4


def test_projection_definition_with_mounting():
    rng = np.random.default_rng(2)
    r = rotation_matrix(_random_quaternion(rng))
    r_bc = camera_tilt_rotation(0.3)
    r_c = np.array([0.2, -0.1, 0.05])
    position = rng.normal(size=3)
    pts = rng.normal(size=(5, 3)) + position + r @ np.array([0, 0, 4.0])
    pc, u, n = project_strapdown(pts, position, r, CameraMount(r_bc, r_c, LAM))
    # camera position xi + R r_c, camera axes R R_bc
    expected = (pts - (position + r @ r_c)) @ (r @ r_bc)
    np.testing.assert_allclose(pc, expected, rtol=1e-13)
    np.testing.assert_allclose(u, LAM * expected[:, 0] / expected[:, 2], rtol=1e-13)


def test_tilt_rotation():
    r_bc = camera_tilt_rotation(0.25)
    np.testing.assert_allclose(r_bc @ r_bc.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(r_bc) == pytest.approx(1.0)
    np.testing.assert_allclose(r_bc @ E3, [np.sin(0.25), 0.0, np.cos(0.25)], atol=1e-15)
    np.testing.assert_array_equal(camera_tilt_rotation(0.0), np.eye(3))


def test_camera_point_from_ray_and_image():
    rng = np.random.default_rng(3)
    for _ in range(20):
        r = rotation_matrix(_random_quaternion(rng, 0.5))
        r_bc = camera_tilt_rotation(rng.uniform(-0.3, 0.3))
        r_c = rng.normal(size=3) * 0.2
        xi = rng.normal(size=3)
        depth = rng.uniform(1.0, 6.0)
        p = np.array([xi[0] + rng.normal(), xi[1] + rng.normal(), xi[2] + depth])
        pc = np.empty(3)
        camera_point_into(p, xi, r, CameraMount(r_bc, r_c, LAM), pc)
        u, n = LAM * pc[0] / pc[2], LAM * pc[1] / pc[2]
        out = np.empty(3)
        z_c = camera_point_from_ray_into(u, n, depth, r, CameraMount(r_bc, r_c, LAM), out)
        np.testing.assert_allclose(out, pc, rtol=1e-12)
        assert z_c == pytest.approx(pc[2], rel=1e-12)
        camera_point_from_image_into(u, n, pc[2], LAM, out)
        np.testing.assert_allclose(out, pc, rtol=1e-13)


# --- image kinematics --------------------------------------------------------------------------


def test_image_velocity_is_13():
    """Zero offset, identity mounting: (13) literally; any mounting: (13) with the camera's
    velocity ``R_bc^T (R^T V_a + Omega x r_c)`` and rate ``R_bc^T Omega``."""
    for traj in _trajectories(4, 3):
        s = traj.state(0.0)
        lm = np.empty((2, 6))
        interaction_matrix_into(s["u"], s["n"], s["p_c"][2], LAM, lm)
        v_c = traj.r_bc.T @ (s["r"].T @ s["v_a"] + np.cross(s["om"], traj.r_c))
        expected = lm @ np.r_[v_c, traj.r_bc.T @ s["om"]]
        got = strapdown_image_velocity(*traj.args(s), s["v_a"])
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
        if not traj.r_c.any() and (traj.r_bc == np.eye(3)).all():
            literal = lm @ np.r_[s["r"].T @ s["v_a"], s["om"]]
            np.testing.assert_allclose(got, literal, rtol=1e-12, atol=1e-15)


def _image(traj, t):
    s = traj.state(t)
    return np.array([s["u"], s["n"]])


def _image_rate(traj, t):
    s = traj.state(t)
    return np.array(strapdown_image_velocity(*traj.args(s), s["v_a"]))


@pytest.mark.parametrize("seed", [5, 6])
def test_image_velocity_finite_differences(seed):
    dt = 1e-5
    for traj in _trajectories(seed):
        s = traj.state(0.0)
        got = np.array(strapdown_image_velocity(*traj.args(s), s["v_a"]))
        fd = _central(lambda t, tr=traj: _image(tr, t), dt)
        scale = np.abs(fd).max()
        assert np.abs(got - fd).max() < 1e-8 * scale
        # the Omega terms matter: without them the error is of the size of the signal
        no_omega = np.array(strapdown_image_velocity(s["p_c"], s["r"],
                                                     CameraMount(traj.r_bc, traj.r_c, LAM),
                                                     np.zeros(3), s["v_a"]))
        assert np.abs(no_omega - fd).max() > 1e-2 * scale


@pytest.mark.parametrize("seed", [7, 8])
def test_image_acceleration_finite_differences(seed):
    for traj in _trajectories(seed):
        s = traj.state(0.0)
        got = np.array(strapdown_image_acceleration(*traj.args(s), s["om_dot"], s["v_a"],
                                                    s["v_a_dot"]))
        fd1 = _central(lambda t, tr=traj: _image_rate(tr, t), 1e-5)  # of the checked velocity
        fd2 = _second(lambda t, tr=traj: _image(tr, t), 1e-4)
        scale = np.abs(fd1).max()
        err = np.abs(got - fd1).max()
        assert err < 1e-7 * scale
        assert np.abs(got - fd2).max() < 1e-5 * scale
        # dropping Omega_dot gives an error many orders above the check's accuracy
        no_om_dot = np.array(strapdown_image_acceleration(*traj.args(s), np.zeros(3), s["v_a"],
                                                          s["v_a_dot"]))
        assert np.abs(no_om_dot - fd1).max() > 1e-3 * scale
        assert np.abs(no_om_dot - fd1).max() > 1e3 * max(err, 1e-9 * scale)


def _eq69(s, lam, printed):
    """(69) for R_bc = I, r_c = 0, as printed or corrected, with z_dot the camera depth rate."""
    u, n, z = s["u"], s["n"], s["p_c"][2]
    ra = s["r"].T @ s["v_a"]
    om = s["om"]
    lm = np.empty((2, 6))
    interaction_matrix_into(u, n, z, lam, lm)
    lv, lw = lm[:, :3], lm[:, 3:]
    ud, nd = lv @ ra + lw @ om
    zd = -ra[2] - (om[0] * n - om[1] * u) * z / lam
    lv_dot = np.array([[lam * zd / z**2, 0, (ud * z - zd * u) / z**2],
                       [0, lam * zd / z**2, (nd * z - zd * n) / z**2]])
    if printed:
        lw_dot = np.array([[(ud * n + u * nd) / lam, -1 - 2 * u * ud / lam, nd],
                           [1 + lam * nd * n / lam, -(ud * n + u * nd) / lam, ud]])
    else:
        lw_dot = np.array([[(ud * n + u * nd) / lam, -2 * u * ud / lam, nd],
                           [2 * n * nd / lam, -(ud * n + u * nd) / lam, -ud]])
    acc = (lv @ (s["r"].T @ s["v_a_dot"] - _skew(om) @ ra) + lv_dot @ ra + lw @ s["om_dot"]
           + lw_dot @ om)
    return acc, np.array([ud, nd])


def test_printed_69_is_wrong_and_corrected_69_agrees():
    rng = np.random.default_rng(9)
    for _ in range(12):
        traj = Trajectory(rng)
        s = traj.state(0.0)
        got = np.array(strapdown_image_acceleration(*traj.args(s), s["om_dot"], s["v_a"],
                                                    s["v_a_dot"]))
        corrected, _ = _eq69(s, LAM, printed=False)
        np.testing.assert_allclose(corrected, got, rtol=1e-10, atol=1e-12 * np.abs(got).max())
        printed, _ = _eq69(s, LAM, printed=True)
        fd = _central(lambda t, tr=traj: _image_rate(tr, t), 1e-5)
        err = np.abs(got - fd).max()
        assert np.abs(printed - fd).max() > 1e3 * max(err, 1e-9 * np.abs(fd).max())
        assert np.abs(printed - fd).max() > 0.1 * np.linalg.norm(s["om"][:2])  # ~ 1 * Omega


# --- barriers ----------------------------------------------------------------------------------

BARRIERS = {"circle": (7e-3**2, 1.0, 1.0), "rect_u": (6e-3**2, 1.0, 0.0),
            "rect_n": (4e-3**2, 0.0, 1.0)}


def _terms(traj, s, c0, alpha, beta, d, omega_dot=None):
    row = np.empty(3)
    om_dot = s["om_dot"] if omega_dot is None else omega_dot
    h, h_dot, b = image_barrier_terms_into(*traj.args(s), om_dot, s["v_a"], d, G, c0, alpha,
                                           beta, row)
    return h, h_dot, b, row


def _lumped(rng, s):
    """A random input U and the lumped D that reproduce the trajectory's V_a_dot in (15)."""
    u_in = rng.normal(size=3) * 3 + G * E3
    return u_in, -u_in + G * E3 - s["v_a_dot"]


@pytest.mark.parametrize("kind", list(BARRIERS))
def test_barrier_derivatives_finite_differences(kind):
    c0, alpha, beta = BARRIERS[kind]
    rng = np.random.default_rng(10)
    for traj in _trajectories(11, 4):
        s = traj.state(0.0)
        u_in, d = _lumped(rng, s)
        h, h_dot, b, row = _terms(traj, s, c0, alpha, beta, d)
        h_ddot = row @ u_in + b

        def h_of(t, tr=traj):
            st = tr.state(t)
            return c0 - alpha * st["u"] ** 2 - beta * st["n"] ** 2

        def h_dot_of(t, tr=traj):  # checked just above against differences of h
            st = tr.state(t)
            return _terms(tr, st, c0, alpha, beta, np.zeros(3))[1]

        assert h == pytest.approx(h_of(0.0), rel=1e-14)
        # scales: the sums of the absolute terms of (67) and (68), so that a cancelling
        # h_dot or h_ddot near zero does not make the check vacuous or impossible
        vel = _image_rate(traj, 0.0)
        acc = np.array(strapdown_image_acceleration(*traj.args(s), s["om_dot"], s["v_a"],
                                                    s["v_a_dot"]))
        uv = np.abs([s["u"], s["n"]])
        scale1 = 2 * uv @ np.abs(vel)
        scale2 = 2 * uv @ np.abs(acc) + 2 * vel @ vel
        fd_h = _central(h_of, 1e-5)
        assert abs(h_dot - fd_h) < 1e-8 * scale1
        fd1 = _central(h_dot_of, 1e-5)
        fd2 = _second(h_of, 1e-4)
        err = abs(h_ddot - fd1)
        assert err < 1e-7 * scale2
        assert abs(h_ddot - fd2) < 1e-5 * scale2
        # dropping Omega_dot: clearly worse
        _, _, b0, row0 = _terms(traj, s, c0, alpha, beta, d, omega_dot=np.zeros(3))
        assert abs(row0 @ u_in + b0 - fd1) > 1e3 * max(err, 1e-10 * scale2)


def test_barrier_with_printed_69_is_wrong():
    """h_c_ddot from (68) with the printed (69): far off the finite difference of h_c_dot."""
    rng = np.random.default_rng(12)
    for _ in range(10):
        traj = Trajectory(rng)
        s = traj.state(0.0)
        u_in, d = _lumped(rng, s)
        h, h_dot, b, row = _terms(traj, s, *BARRIERS["circle"], d)
        acc, vel = _eq69(s, LAM, printed=True)
        printed = -2 * (s["u"] * acc[0] + s["n"] * acc[1]) - 2 * vel @ vel  # (68)
        # (67) literally
        z = s["p_c"][2]
        u, n = s["u"], s["n"]
        h_dot_67 = (-2 * np.array([-LAM * u / z, -LAM * n / z, (u * u + n * n) / z])
                    @ s["r"].T @ s["v_a"]
                    - 2 * np.array([(u * u * n + n**3) / LAM + n * LAM,
                                    -(u * n * n + u**3) / LAM - u * LAM, 0.0]) @ s["om"])
        assert h_dot_67 == pytest.approx(h_dot, rel=1e-10)

        def h_dot_of(t, tr=traj):
            return _terms(tr, tr.state(t), *BARRIERS["circle"], np.zeros(3))[1]

        fd1 = _central(h_dot_of, 1e-5)
        err = abs(row @ u_in + b - fd1)
        assert abs(printed - fd1) > 1e3 * max(err, 1e-9 * abs(fd1))


def test_virtual_limit_equals_safety_row():
    """R = R_bc = I, r_c = 0, Omega = Omega_dot = 0: the row and bound of safety.py (66)."""
    rng = np.random.default_rng(13)
    for _ in range(20):
        p_c = np.array([*rng.normal(size=2), rng.uniform(0.5, 6.0)])
        u, n, z = LAM * p_c[0] / p_c[2], LAM * p_c[1] / p_c[2], p_c[2]
        v_a, d = rng.normal(size=3), rng.normal(size=3)
        f, e, h, h_dot = fov_circle_constraint(p_c, np.eye(3),
                                               CameraMount(np.eye(3), np.zeros(3), LAM),
                                               np.zeros(3), np.zeros(3), v_a, d, G, 7e-3,
                                               BarrierGains(10.0, 10.0))
        lrow, ldot = np.empty(3), np.empty(3)
        barrier_gradient_into(u, n, z, LAM, lrow)
        barrier_gradient_rate_into(u, n, z, v_a, LAM, ldot)
        hv = barrier_value(u, n, 7e-3)
        ev = barrier_bound(hv, lrow, ldot, v_a, d, G, BarrierGains(10.0, 10.0))
        np.testing.assert_allclose(f, lrow, rtol=1e-12)
        assert e == pytest.approx(ev, rel=1e-10, abs=1e-14 * abs(lrow[2]) * G)
        assert h == pytest.approx(hv, rel=1e-14)
        assert h_dot == pytest.approx(lrow @ v_a, rel=1e-10, abs=1e-20)


def _cbf_independent(traj, s, u_in, d, c0, alpha, beta, k1, k2):
    """(62) from the image acceleration (S5) and (68), not from the row."""
    v_a_dot = -u_in + G * E3 - d
    ud, nd = strapdown_image_velocity(*traj.args(s), s["v_a"])
    udd, ndd = strapdown_image_acceleration(*traj.args(s), s["om_dot"], s["v_a"], v_a_dot)
    u, n = s["u"], s["n"]
    h = c0 - alpha * u * u - beta * n * n
    h_dot = -2 * (alpha * u * ud + beta * n * nd)
    h_ddot = -2 * (alpha * u * udd + beta * n * ndd) - 2 * (alpha * ud * ud + beta * nd * nd)
    return h_ddot + (k1 + k2) * h_dot + k1 * k2 * h


@pytest.mark.parametrize("kind", list(BARRIERS))
def test_constraint_row_equivalent_to_62(kind):
    c0, alpha, beta = BARRIERS[kind]
    k1, k2 = 10.0, 7.0
    rng = np.random.default_rng(14)
    for traj in _trajectories(15, 2):
        s = traj.state(0.0)
        d = rng.normal(size=3)
        f = np.empty(3)
        if kind == "circle":
            e, h, h_dot = fov_circle_constraint_into(*traj.args(s), s["om_dot"], s["v_a"], d, G,
                                                     np.sqrt(c0), BarrierGains(k1, k2), f)
        else:
            axis = 0 if kind == "rect_u" else 1
            e, h, h_dot = fov_rectangle_constraint_into(*traj.args(s), s["om_dot"], s["v_a"], d,
                                                        G, axis, np.sqrt(c0),
                                                        BarrierGains(k1, k2), f)
        assert h == pytest.approx(c0 - alpha * s["u"] ** 2 - beta * s["n"] ** 2, rel=1e-14)
        # U around the boundary F U = E: both sides sampled
        u0 = rng.normal(size=3) * 3 + G * E3
        u0 += (e - f @ u0) / (f @ f) * f
        sides = {True: 0, False: 0}
        for _ in range(40):
            u_in = u0 + rng.normal(size=3) * 2
            cbf = _cbf_independent(traj, s, u_in, d, c0, alpha, beta, k1, k2)
            slack = e - f @ u_in
            scale = np.abs(f).max() * 10
            assert cbf == pytest.approx(slack, rel=1e-8, abs=1e-9 * scale)
            if abs(slack) > 1e-6 * scale:
                assert (cbf >= 0) == (f @ u_in <= e)
                sides[bool(f @ u_in <= e)] += 1
        assert sides[True] > 5 and sides[False] > 5


def test_rectangle_rows_and_worst_axis():
    rng = np.random.default_rng(16)
    traj = Trajectory(rng, 0.2, 0.3)
    s = traj.state(0.0)
    d = rng.normal(size=3)
    f_u, f_n, f_c = np.empty(3), np.empty(3), np.empty(3)
    gains = BarrierGains(3.0, 4.0)
    e_u, _, _ = fov_rectangle_constraint_into(*traj.args(s), s["om_dot"], s["v_a"], d, G, 0,
                                              5e-3, gains, f_u)
    e_n, _, _ = fov_rectangle_constraint_into(*traj.args(s), s["om_dot"], s["v_a"], d, G, 1,
                                              5e-3, gains, f_n)
    e_c, _, _ = fov_circle_constraint_into(*traj.args(s), s["om_dot"], s["v_a"], d, G, 5e-3,
                                           gains, f_c)
    # h_c = h_u + h_n - a^2: every term is additive
    np.testing.assert_allclose(f_u + f_n, f_c, rtol=1e-12)
    assert e_u + e_n - 3.0 * 4.0 * 25e-6 == pytest.approx(e_c, rel=1e-10)
    z = s["p_c"][2]
    expected = s["r"] @ traj.r_bc @ (2 / z * np.array([LAM * s["u"], 0, -s["u"] ** 2]))
    np.testing.assert_allclose(f_u, expected, rtol=1e-12)
    assert worst_point_axis(np.array([1e-3, -4e-3, 3e-3, 2e-3])) == 1


def test_angular_acceleration_is_the_model():
    rng = np.random.default_rng(17)
    inertia = np.array([0.16, 0.3, 0.31])
    omega, torque, d_tau = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    out = np.empty(3)
    angular_acceleration_estimate_into(omega, torque, d_tau, inertia, out)
    outs = [np.empty(3), np.empty(3), np.empty(4), np.empty(3)]
    rigid_body_rates_into(np.zeros(3), np.array([1.0, 0, 0, 0]), omega, 50.0, torque,
                          np.zeros(3), d_tau, 7.4, inertia, G, *outs)
    np.testing.assert_allclose(out, outs[3], rtol=1e-14)
    j = np.diag(inertia)
    np.testing.assert_allclose(out, np.linalg.solve(j, torque + d_tau - np.cross(omega, j @ omega)))


# --- two-row QP --------------------------------------------------------------------------------


@pytest.mark.parametrize("trial", range(200))
def test_loop_qp_of_two_rows_equals_projection_and_quadprog(trial):
    """The rectangular sensor's two rows of the worst points, solved in the loop by the dense
    solver, against the exact active-set enumeration and quadprog."""
    rng = np.random.default_rng(1000 + trial)
    rows = rng.normal(size=(2, 3)) * 1e-5
    if trial % 10 == 0:  # nearly parallel rows
        rows[1] = rows[0] * rng.uniform(0.5, 2.0) + rng.normal(size=3) * 1e-9
    u_nom = rng.normal(size=3) * 2 + G * E3
    bounds = rows @ u_nom + rng.normal(size=2) * np.abs(rows).max(axis=1) * 3
    oracle = np.empty(3)
    mask = project_two_halfspaces_into(u_nom, rows, bounds, oracle)
    assert mask >= 0
    out, active, solved = loop_filter_qp(u_nom, rows, bounds)
    assert solved
    np.testing.assert_allclose(out, oracle, atol=1e-8)
    if mask == 0:
        assert not active
    scale = np.linalg.norm(rows, axis=1)
    sol = quadprog.solve_qp(np.eye(3), u_nom, -(rows / scale[:, None]).T, -bounds / scale)[0]
    np.testing.assert_allclose(out, sol, atol=1e-8)
    assert np.all(rows @ out <= bounds + 1e-10 * scale * np.abs(out).sum())
    if mask == 0:
        np.testing.assert_array_equal(out, u_nom)
