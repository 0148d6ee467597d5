"""Every combination of the camera's mount (gimbal, body-fixed), its sensor's shape (circle,
rectangle) and its perception (ideal, rendered) lands: a short landing of the improved profile
with a 30 Hz camera and 30 ms of latency, on the deck within the touchdown goals (issue #32:
each of these options worked alone, the body-fixed camera with the rendered image did not)."""

from __future__ import annotations

import pytest

from shipland.sim.result import RunStatus
from shipland.sim.simulate import simulate

#: Scenario A's improved profile from 2 m above the deck, 1.4 m to the side of the spot.
SHORT = {"simulation.t0_s": 95.0, "simulation.profile": "improved",
         "helicopter.initial_position_m": [-1.0, 1.0, -2.0], "simulation.duration_s": 10.0,
         "camera.frame_rate_hz": 30.0, "camera.latency_s": 0.03}


@pytest.mark.parametrize("perception", ["ideal", "rendered"])
@pytest.mark.parametrize("shape", ["circle", "rectangle"])
@pytest.mark.parametrize("camera", ["gimbal", "strapdown"])
def test_every_camera_sensor_and_perception_lands_on_the_deck(camera, shape, perception):
    if perception == "rendered":
        pytest.importorskip("cv2")
    result = simulate("A", overrides={**SHORT, "camera.model": camera,
                                      "camera.fov_shape": shape,
                                      "camera.perception": perception})
    assert result.status == RunStatus.LANDED, result.message
    contact = result.metrics["contact"]
    assert contact["on_deck"] is True
    assert contact["position_error_m"] <= 0.05
    assert abs(contact["vertical_speed_mps"]) <= 0.5
    assert contact["time_s"] <= 15.0
    if perception == "rendered":
        m = result.metrics["perception"]
        assert m["detected_fraction"] >= 0.95 and m["wave_offs"] == 0
