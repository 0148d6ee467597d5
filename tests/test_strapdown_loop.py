"""The body-fixed camera in the closed loop (Remark 6): the gimbal path unchanged, derotated
features, the real-image visibility filter, a mounting offset and a rectangular sensor."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.sim.simulate import simulate


@pytest.fixture(scope="module")
def strapdown_clean():
    return simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.noise": "none",
                                    "simulation.duration_s": 3.0, "camera.model": "strapdown"})


def test_gimbal_with_zero_offset_is_the_virtual_plane_model():
    """The default camera is the gimbal: naming it explicitly changes no number."""
    over = {"simulation.t0_s": 95.0, "simulation.duration_s": 3.0}
    a = simulate("A", overrides=over)
    b = simulate("A", overrides={**over, "camera.model": "gimbal",
                                 "camera.mount_offset_m": [0.0, 0.0, 0.0], "camera.tilt_deg": 0})
    for name in a.signals:
        np.testing.assert_array_equal(a[name], b[name])


def test_derotated_features_equal_the_virtual_ones_without_noise(strapdown_clean):
    """With exact attitude the real image derotated onto the virtual plane gives the features of
    the gimbal model (14)."""
    np.testing.assert_allclose(strapdown_clean["feature_measured"], strapdown_clean["feature"],
                               rtol=1e-10, atol=1e-12)


def test_logged_image_is_the_real_image(strapdown_clean):
    """The strapdown camera rotates with the body: its image differs from the virtual plane
    (the helicopter starts 10 deg pitched and yawed)."""
    r = strapdown_clean
    assert r.config.camera.model == "strapdown"
    radius = np.hypot(r["image_u"][0], r["image_n"][0])
    iota = r.config.camera.fov_radius_m
    np.testing.assert_allclose(r["h"][0], iota**2 - radius.max() ** 2, rtol=1e-12)


@pytest.mark.parametrize("scenario,t0,seed", [("A", 95.0, 0), ("B", 130.0, 0), ("A", 95.0, 3),
                                             ("B", 130.0, 3), ("A", None, 0)])
def test_improved_profile_keeps_the_real_image_in_view(scenario, t0, seed):
    """h_c >= 0 at every step with the body-fixed camera, and the landing on the spot."""
    over = {"simulation.profile": "improved", "camera.model": "strapdown", "simulation.seed": seed}
    if t0 is not None:
        over["simulation.t0_s"] = t0
    r = simulate(scenario, overrides=over)
    assert (r["h"] >= 0.0).all()
    assert r.metrics["status"] == "landed"
    assert r.metrics["contact"]["position_error_m"] <= 0.05
    assert r.config.controller.limits.max_tilt_deg == 20.0  # the strapdown preset


def test_strapdown_preset_only_with_the_body_fixed_camera():
    from shipland.config import load_scenario

    assert load_scenario("A", {"simulation.profile": "improved"}).controller.limits.max_tilt_deg \
        == 35.0
    assert load_scenario("A", {"simulation.profile": "improved", "camera.model": "strapdown",
                               "controller.limits.max_tilt_deg": 30.0}
                         ).controller.limits.max_tilt_deg == 30.0


def test_real_image_rates_match_the_simulated_signals():
    """Image velocity (13) with the Omega terms and h_c_dot, from the logged state, against
    finite differences of the logged real image and h_c (level deck that does not turn, smooth
    loop, 0.1 ms sampling), with a mounting offset and tilt."""
    from conftest import LEVEL_DECK, SMOOTH_LOOP

    from shipland.frames.quaternion import rotation_matrix
    from shipland.vision.strapdown import (
        CameraMount,
        camera_point_into,
        camera_tilt_rotation,
        strapdown_image_velocity,
    )

    r = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.noise": "none",
                                 "simulation.duration_s": 1.5, "simulation.dt_s": 1e-4,
                                 "camera.model": "strapdown", "camera.tilt_deg": 5.0,
                                 "camera.mount_offset_m": [0.1, -0.05, 0.08],
                                 **LEVEL_DECK, **SMOOTH_LOOP})
    dt, lam = r.config.simulation.dt_s, r.config.camera.focal_length_m
    r_bc = camera_tilt_rotation(np.radians(5.0))
    r_c = np.array([0.1, -0.05, 0.08])
    corners = r["ship_position"][:, None, :] + np.array(
        [[0.1, 0.1, 0.0], [-0.1, 0.1, 0.0], [-0.1, -0.1, 0.0], [0.1, -0.1, 0.0]])[None]
    du = (r["image_u"][2:] - r["image_u"][:-2]) / (2 * dt)
    dn = (r["image_n"][2:] - r["image_n"][:-2]) / (2 * dt)
    dh = (r["h"][2:] - r["h"][:-2]) / (2 * dt)
    scale = np.abs(du).max()
    checked = 0
    p_c = np.empty(3)
    worst = r["worst_point"].astype(int)
    for k in range(500, len(r["time"]) - 1, 397):
        rot = rotation_matrix(r["quaternion"][k])
        v_a = r["v_a"][k]
        for i in range(4):
            mount = CameraMount(r_bc, r_c, lam)
            camera_point_into(corners[k, i], r["position"][k], rot, mount, p_c)
            ud, nd = strapdown_image_velocity(p_c, rot, mount, r["omega"][k], v_a)
            assert ud == pytest.approx(du[k - 1, i], abs=2e-5 * scale)
            assert nd == pytest.approx(dn[k - 1, i], abs=2e-5 * scale)
        if worst[k - 1] == worst[k] == worst[k + 1]:
            assert r["h_dot"][k] == pytest.approx(dh[k - 1], abs=2e-5 * np.abs(dh).max())
            checked += 1
    assert checked > 5


def test_filter_reduces_the_excursion_for_the_paper_profile():
    over = {"simulation.t0_s": 95.0, "camera.model": "strapdown"}
    off = simulate("A", overrides={**over, "controller.safety.enabled": False}).metrics
    on = simulate("A", overrides=over).metrics
    assert on["worst_image_radius_m"] < 0.5 * off["worst_image_radius_m"]


def test_offset_tilt_and_rectangle_run():
    r = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 3.0,
                                 "camera.model": "strapdown",
                                 "camera.mount_offset_m": [0.2, 0.0, 0.1],
                                 "camera.tilt_deg": 5.0, "camera.fov_shape": "rectangle"})
    assert r.metrics["status"] in {"timeout", "converged", "landed"}
    a, b = r.config.camera.fov_half_widths_m
    u, n = r["image_u"], r["image_n"]
    expected = np.minimum(a * a - (u**2).max(axis=1), b * b - (n**2).max(axis=1))
    np.testing.assert_allclose(r["h"], expected, rtol=1e-12, atol=1e-15)


def test_rectangular_sensor_logs_the_binding_row():
    """With two rows (the u and n sides), the logged E and F U_con are those of the row with
    the least margin: wherever the filter acted, that row is at equality."""
    run = simulate("B", overrides={"simulation.t0_s": 130.0, "camera.model": "strapdown",
                                   "camera.fov_shape": "rectangle",
                                   "simulation.duration_s": 8.0})
    acted = run["qp_active"] > 0
    assert acted.sum() > 10
    bound, lhs = run["barrier_bound"][acted], run["barrier_lhs"][acted]
    np.testing.assert_allclose(lhs, bound, rtol=1e-9, atol=1e-15)
