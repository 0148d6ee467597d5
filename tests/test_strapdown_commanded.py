"""The body-fixed camera's rows at the commanded attitude (``safety.rows = "commanded_attitude"``,
vision/strapdown.py (C1)-(C3)) and the bounded command filter (issue #15): the kernels against
the projection they stand for, and single campaign runs of a tuning seed that the worst-point
rows lost."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.control.attitude import clip_into, command_attitude
from shipland.frames.quaternion import rotation_matrix
from shipland.vision.strapdown import (
    CameraMount,
    camera_tilt_rotation,
    commanded_view_barriers,
    commanded_view_rows_into,
    project_strapdown,
)

LAMBDA = 3.2e-3
IDENTITY_MOUNT = CameraMount(np.eye(3), np.zeros(3), LAMBDA)


def _draws(count: int):
    rng = np.random.default_rng(0)  # a fixed draw of commands and points (no tuning involved)
    for _ in range(count):
        u = np.array([rng.normal() * 2.0, rng.normal() * 2.0, 9.8 + rng.normal()])
        p = np.array([rng.normal(), rng.normal(), 3.0 + 0.3 * rng.normal()])
        yield u, p


@pytest.mark.parametrize("tilt_deg, offset", [(0.0, (0.0, 0.0, 0.0)), (10.0, (0.1, -0.05, 0.08))])
def test_barriers_are_the_image_at_the_commanded_attitude(tilt_deg, offset):
    """(C1)-(C2): the angles of the image the camera has at R(Q_c(U)) of (46), circle and
    rectangle, with a mounting tilt and offset."""
    r_bc, r_c = camera_tilt_rotation(np.radians(tilt_deg)), np.array(offset)
    mount = CameraMount(r_bc, r_c, LAMBDA)
    for u, p in _draws(20):
        rot = rotation_matrix(command_attitude(u))
        _, cu, cn = project_strapdown(p[None, :], np.zeros(3), rot, mount)
        hu, hn = commanded_view_barriers(p, u[0], u[1], u[2], mount, True, 0.5, 0.4, 0.0)
        assert hu == pytest.approx(0.5 - abs(np.arctan(cu[0] / LAMBDA)), abs=1e-12)
        assert hn == pytest.approx(0.4 - abs(np.arctan(cn[0] / LAMBDA)), abs=1e-12)
        hc, _ = commanded_view_barriers(p, u[0], u[1], u[2], mount, False, 0.9, 0.9, 0.0)
        radius = np.hypot(cu[0], cn[0])
        assert hc == pytest.approx(0.9 - np.arctan(radius / LAMBDA), abs=1e-12)


def test_circle_barrier_is_the_cone_about_the_line_of_sight():
    """For R_bc = I and r_c = 0 the circle's barrier is theta_max less the angle between U (the
    commanded optical axis) and the line of sight: yaw-free, as (46) has zero yaw."""
    for u, p in _draws(20):
        h, _ = commanded_view_barriers(p, u[0], u[1], u[2], IDENTITY_MOUNT, False, 1.0,
                                       1.0, 0.0)
        angle = np.arccos(u @ p / np.linalg.norm(u) / np.linalg.norm(p))
        assert h == pytest.approx(1.0 - angle, abs=1e-12)


def test_rows_are_the_barrier_linearised_at_the_command():
    """(C3): unit rows whose margin E - F U is h(U) / ||grad h|| at the linearisation point and
    follows h to first order around it."""
    rows, bounds = np.zeros((2, 3)), np.zeros(2)
    for u, p in _draws(10):
        count = commanded_view_rows_into(p, u, IDENTITY_MOUNT, True, 0.9, 0.7, 0.2,
                                         rows, bounds, 0)
        assert count == 2
        np.testing.assert_allclose(np.linalg.norm(rows, axis=1), 1.0, rtol=1e-12)
        h0 = commanded_view_barriers(p, u[0], u[1], u[2], IDENTITY_MOUNT, True, 0.9, 0.7,
                                     0.2)
        for k in range(2):
            step = 1e-3 * rows[k]  # along -grad h: h falls by 1e-3 ||grad h||
            h1 = commanded_view_barriers(p, *(u + step), IDENTITY_MOUNT, True, 0.9,
                                         0.7, 0.2)[k]
            grad_norm = (h0[k] - h1) / 1e-3
            assert bounds[k] - rows[k] @ u == pytest.approx(h0[k] / grad_norm, rel=1e-4)


def test_yawed_command_keeps_the_thrust_axis_and_turns_the_image():
    """``attitude.yaw_command = "align_sensor"``: Q_c (x) q_z(psi) has the same thrust axis as
    (46), and the barriers with ``yaw`` are the image at that attitude."""
    from shipland.control.attitude import yaw_command_into

    r_bc, r_c = camera_tilt_rotation(np.radians(5.0)), np.array([0.1, 0.0, 0.05])
    mount = CameraMount(r_bc, r_c, LAMBDA)
    for (u, p), psi in zip(_draws(10), np.linspace(-0.7, 0.7, 10), strict=True):
        q = command_attitude(u)
        yaw_command_into(q, psi)
        rot = rotation_matrix(q)
        np.testing.assert_allclose(rot[:, 2], u / np.linalg.norm(u), atol=1e-12)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-12)
        _, cu, cn = project_strapdown(p[None, :], np.zeros(3), rot, mount)
        hu, hn = commanded_view_barriers(p, u[0], u[1], u[2], mount, True, 0.5, 0.4, psi)
        assert hu == pytest.approx(0.5 - abs(np.arctan(cu[0] / LAMBDA)), abs=1e-12)
        assert hn == pytest.approx(0.4 - abs(np.arctan(cn[0] / LAMBDA)), abs=1e-12)


@pytest.mark.parametrize("psi_deg", [-44.0, -18.0, 0.0, 12.0, 44.0, 63.0])
def test_target_yaw_of_the_square_modulo_90_deg(psi_deg):
    from shipland.control.attitude import target_yaw

    psi = np.radians(psi_deg)
    corners = np.array([[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]])
    rot = np.array([[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]])
    pts = corners @ rot.T + np.array([0.03, -0.02])
    expected = (psi + np.pi / 4) % (np.pi / 2) - np.pi / 4
    assert target_yaw(pts[:, 0].copy(), pts[:, 1].copy()) == pytest.approx(expected, abs=1e-12)


def test_yaw_is_aligned_only_near_the_deck():
    from shipland.config import ConfigError
    from shipland.control.attitude import yaw_align_weight

    assert yaw_align_weight(4.0, 1.0, 0.5) == 0.0
    assert yaw_align_weight(0.75, 1.0, 0.5) == pytest.approx(0.5)
    assert yaw_align_weight(0.1, 1.0, 0.5) == 1.0
    with pytest.raises(ConfigError, match="yaw_align_depths_m"):
        load_scenario("A", {"controller.attitude.yaw_align_depths_m": [0.5, 1.0]})


def test_nominal_length_keeps_the_direction_at_the_closest_length():
    """``safety.nominal_length``: U_con along its own direction at k = U . U_con / ||U_con||^2
    (the point of that ray closest to U), k at most 1, and U_con = U or k <= 0 left alone; the
    barriers at the commanded attitude are the same for every k > 0."""
    from shipland.control.visibility import nominal_length_into

    rng = np.random.default_rng(1)
    for u, p in _draws(10):
        u_con = u + np.cross(u, rng.normal(size=3))  # turned by the filter: normal to U
        out = u_con.copy()
        nominal_length_into(u, out)
        k = u @ u_con / (u_con @ u_con)
        assert 0.0 < k < 1.0  # the turn made the QP's U_con longer than the closest point
        np.testing.assert_allclose(out, k * u_con, rtol=1e-14)
        # no closer point on the ray; the image at the commanded attitude does not change
        assert np.linalg.norm(out - u) <= np.linalg.norm(u_con - u)
        for scale in (0.9, 1.1):
            assert np.linalg.norm(out - u) <= np.linalg.norm(scale * out - u)
        before = commanded_view_barriers(p, *u_con, IDENTITY_MOUNT, True, 0.5, 0.4, 0.1)
        after = commanded_view_barriers(p, *out, IDENTITY_MOUNT, True, 0.5, 0.4, 0.1)
        np.testing.assert_allclose(after, before, atol=1e-12)
    u = np.array([0.3, -0.2, 9.8])
    same = u.copy()
    nominal_length_into(u, same)
    assert same.tobytes() == u.tobytes()
    shorter = 0.5 * u  # shortened (a thrust limit): never lengthened
    nominal_length_into(u, shorter)
    np.testing.assert_array_equal(shorter, 0.5 * u)
    away = -u  # pointing away from U: the closest length, 0, would pass on no thrust
    nominal_length_into(u, away)
    np.testing.assert_array_equal(away, -u)  # the QP's own answer is kept
    across = np.array([9.8, 0.0, -0.3])  # turned by a little more than 90 deg: the same
    before = across.copy()
    nominal_length_into(np.array([0.0, 0.0, 9.8]), across)
    np.testing.assert_array_equal(across, before)


def test_clip_into_bounds_each_entry():
    values = np.array([3.0, -30.0, 0.5, -0.5])
    clip_into(values, 2.0)
    np.testing.assert_array_equal(values, [2.0, -2.0, 0.5, -0.5])


def test_commanded_attitude_rows_need_a_body_fixed_camera():
    from shipland.config import ConfigError

    with pytest.raises(ConfigError, match="commanded_attitude needs a body-fixed camera"):
        load_scenario("A", {"controller.safety.rows": "commanded_attitude"})


def test_preset_of_the_body_fixed_camera():
    cfg = load_scenario("A", {"simulation.profile": "improved", "camera.model": "strapdown"})
    assert cfg.controller.safety.rows == "commanded_attitude"
    assert cfg.controller.attitude.filter_acceleration_limit == 20.0
    assert cfg.controller.attitude.track_filtered_command
    assert cfg.controller.attitude.yaw_command == "align_sensor"
    gimbal = load_scenario("A", {"simulation.profile": "improved"})
    assert gimbal.controller.safety.rows == "every_point"
    assert gimbal.controller.attitude.filter_acceleration_limit is None


# Runs of campaign master seed 0 (a tuning seed) that the worst-point rows lost: run 1 landed
# with h_c < 0 for 3.4 s (chatter of the filter and the limits from the start, torque demand
# 73 N m), run 4 diverged.
@pytest.mark.parametrize("index", [1, 4])
def test_body_fixed_camera_holds_the_view_where_the_worst_point_rows_lost_it(index):
    from shipland.campaign import sample_run
    from shipland.sim.simulate import simulate

    over = {"simulation.profile": "improved", "camera.model": "strapdown",
            "simulation.t0_s": 95.0}
    base = load_scenario("A", over)
    r = simulate("A", overrides={**over, **sample_run(index, 0, base)})
    assert (r["h"] >= 0.0).all()
    assert r.metrics["status"] == "landed"
    assert r.metrics["contact"]["position_error_m"] <= 0.05
    assert r.metrics["contact"]["time_s"] <= 15.0
    assert np.abs(r["torque_demand"]).max() <= 20.0
    u = r["u_applied"]
    cfg = r.config
    scale = 1e-9
    assert (np.linalg.norm(u, axis=1) * cfg.helicopter.mass_kg
            <= cfg.helicopter.thrust_max_n * (1 + scale)).all()
    tilt = np.degrees(np.arctan2(np.hypot(u[:, 0], u[:, 1]), u[:, 2]))
    assert tilt.max() <= cfg.controller.limits.max_tilt_deg + scale
