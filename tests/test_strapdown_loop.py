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


@pytest.mark.parametrize("scenario,t0", [("A", 95.0), ("B", 130.0)])
def test_improved_profile_lands_with_the_body_fixed_camera(scenario, t0):
    """It lands in both scenarios. The real image does not stay inside the circle (A: 13.4 mm
    for 0.33 s, B: 8.1 mm for 0.09 s): the filter acts on U while the image moves with the
    attitude, and the hard thrust and tilt limits relax it; the bound here is what holds."""
    r = simulate(scenario, overrides={"simulation.t0_s": t0, "simulation.profile": "improved",
                                      "camera.model": "strapdown"})
    assert r.metrics["status"] == "landed"
    assert r.metrics["contact"]["position_error_m"] <= 0.05
    assert r.metrics["worst_image_radius_m"] <= r.config.camera.fov_radius_m + 7e-3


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
