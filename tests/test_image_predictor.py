"""The predictor on the deck attitude from the image (``prediction.attitude_source = "image"``,
Remark 2; :mod:`shipland.perception.deck_attitude`): the samples track the true deck at an oblique
view and err by degrees seen straight down, the same seed gives the same samples, missing
detections are held and counted, and the default stays the ship's sensor."""

from __future__ import annotations

import importlib.util
import math
import sys

import numpy as np
import pytest

from shipland.config.loader import ConfigError, load_scenario
from shipland.prediction.schedule import (
    attitude_samples,
    predict_landing_window,
    ship_measurement_noise,
)
from shipland.ship.deck import scenario_roll_pitch

needs_cv2 = pytest.mark.skipif(importlib.util.find_spec("cv2") is None,
                               reason="needs OpenCV (the vision extra)")

#: The start of the rendered results (docs/results.md): 1.4 m to the side at 4 m, the target
#: 19 deg off a downward camera's axis; and one straight above the deck centre.
OBLIQUE = [-1.0, 1.0, -4.0]
ABOVE = [0.0, 0.0, -4.0]
#: A short search: one prediction at 20 s, a 2 s window (221 frames).
SHORT = {"prediction.first_prediction_s": 20.0, "prediction.search_limit_s": 20.0,
         "prediction.horizon_s": 2.0}


def _image(scenario: str, start, seed: int, n: int, t_from_s: float = 80.0, **more):
    from shipland.perception.deck_attitude import image_deck_attitude

    cfg = load_scenario(scenario, {"simulation.seed": seed, "helicopter.initial_position_m": start,
                                   "prediction.attitude_source": "image", **more})
    time_s = t_from_s + 0.1 * np.arange(n)
    roll, pitch = scenario_roll_pitch(cfg, time_s)
    return image_deck_attitude(cfg, roll, pitch)


def _rms_deg(image) -> tuple[float, float]:
    return (math.degrees(np.sqrt(np.mean((image.roll_rad - image.roll_true_rad) ** 2))),
            math.degrees(np.sqrt(np.mean((image.pitch_rad - image.pitch_true_rad) ** 2))))


@needs_cv2
@pytest.mark.parametrize("scenario", ["A", "B"])
def test_image_attitude_tracks_the_true_deck_at_an_oblique_view(scenario):
    """From the rendered results' start (19.5 deg from the deck's normal), 40 frames from 80 s:
    roll and pitch RMS error under 0.35 deg (measured on these frames, seeds 101-103:
    0.15-0.25 deg; on all 1601 samples, seeds 101-105: 0.14-0.18 deg in A, 0.25-0.28 deg in
    B), every frame detected."""
    image = _image(scenario, OBLIQUE, 101, 40)
    roll_err, pitch_err = _rms_deg(image)
    assert image.missing == 0
    assert image.view_angle_deg == pytest.approx(math.degrees(math.atan(math.sqrt(2) / 4)))
    assert roll_err < 0.35 and pitch_err < 0.35, (roll_err, pitch_err)


@needs_cv2
def test_seen_straight_down_the_image_attitude_errs_by_degrees():
    """Straight above the deck centre the two poses of a square seen face-on are hard to tell
    apart: the error is several times the oblique view's (measured on these frames, seeds
    101-103: 1.3-2.0 deg RMS against 0.15-0.24 deg; on all 1601 samples, seeds 101-105:
    1.9-2.1 deg against 0.14-0.18 deg)."""
    down = _image("A", ABOVE, 101, 40)
    oblique = _image("A", OBLIQUE, 101, 40)
    assert down.view_angle_deg == 0.0
    assert max(_rms_deg(down)) > 3.0 * max(_rms_deg(oblique))


@needs_cv2
def test_a_tilted_camera_above_the_deck_is_as_ambiguous():
    """A body-fixed camera tilted 15 deg straight above the deck: the target is 15 deg off its
    axis, but the line of sight is still along the deck's normal (a rotation about the camera's
    centre changes no ray), and the error stays that of the face-on view (measured: 1.2 and
    1.6 deg RMS on these frames)."""
    oblique = _image("A", OBLIQUE, 101, 40)
    tilted = _image("A", ABOVE, 101, 40, **{"camera.model": "strapdown", "camera.tilt_deg": 15.0})
    assert tilted.view_angle_deg == 0.0
    assert max(_rms_deg(tilted)) > 3.0 * max(_rms_deg(oblique))


@needs_cv2
def test_same_seed_same_samples_and_other_streams_unchanged():
    first = _image("A", OBLIQUE, 102, 20)
    again = _image("A", OBLIQUE, 102, 20)
    other = _image("A", OBLIQUE, 103, 20)
    assert np.array_equal(first.roll_rad, again.roll_rad)
    assert np.array_equal(first.pitch_rad, again.pitch_rad)
    assert not np.array_equal(first.roll_rad, other.roll_rad)  # the pixel noise is the seed's
    # the sensor's samples of the same seed are those of the default
    cfg = load_scenario("A", {"simulation.seed": 102})
    _, roll, pitch, roll_m, pitch_m, source = attitude_samples(cfg, 10.0)
    noise, _ = ship_measurement_noise(cfg, roll.size)
    assert source is None
    assert np.array_equal(roll_m, roll + noise[0]) and np.array_equal(pitch_m, pitch + noise[1])


@needs_cv2
def test_the_predictor_fits_the_image_samples_and_reports_them():
    overrides = {"helicopter.initial_position_m": OBLIQUE, "simulation.seed": 101, **SHORT}
    sensor = predict_landing_window(load_scenario("A", overrides))
    cfg = load_scenario("A", {**overrides, "prediction.attitude_source": "image"})
    image = predict_landing_window(cfg)
    assert sensor.attitude is None and "attitude" not in sensor.to_dict()
    info = image.to_dict()["attitude"]
    assert image.summary()["attitude"] == info
    assert info["source"] == "image" and info["frames"] == 221 and info["missing"] == 0
    assert info["error_rms_deg"] < 0.5
    time_s, _, _, roll_m, pitch_m, _ = attitude_samples(cfg, 22.0)
    assert time_s.size == 221
    # the fit is of the image samples: the same search on them gives the same cycle
    from shipland.prediction.window import find_landing_window

    again = find_landing_window(time_s, roll_m, pitch_m, first_prediction_s=20.0,
                                search_limit_s=20.0, horizon_s=2.0,
                                roll_threshold_rad=math.radians(1.0),
                                pitch_threshold_rad=math.radians(1.0))
    assert np.array_equal(again.predictions[0].roll_forecast_rad,
                          image.predictions[0].roll_forecast_rad)


@needs_cv2
def test_missing_detections_are_held_and_counted(monkeypatch):
    from shipland.perception import detect

    real = detect.MarkerDetector.detect
    calls = {"n": 0}

    def every_third_missing(self, image, **kwargs):
        calls["n"] += 1
        return None if calls["n"] % 3 == 0 or calls["n"] <= 2 else real(self, image, **kwargs)

    monkeypatch.setattr(detect.MarkerDetector, "detect", every_third_missing)
    image = _image("A", OBLIQUE, 101, 30)
    missed = ~image.detected
    assert image.missing == int(missed.sum()) == 12  # frames 1, 2 and every third of 30
    assert image.summary()["missing"] == image.missing
    assert np.all(image.roll_rad[:2] == 0.0)  # a level deck before the first detection
    held = np.flatnonzero(missed)[2:]
    assert np.array_equal(image.roll_rad[held], image.roll_rad[held - 1])
    assert np.array_equal(image.pitch_rad[held], image.pitch_rad[held - 1])


def test_an_unknown_attitude_source_is_named():
    with pytest.raises(ConfigError, match="prediction.attitude_source"):
        load_scenario("A", {"prediction.attitude_source": "camera"})


@needs_cv2
def test_a_start_outside_the_lens_is_named():
    """Scenario A's own start is 47 deg off a downward camera's axis, outside the 70 deg lens."""
    cfg = load_scenario("A", {"prediction.attitude_source": "image", **SHORT})
    with pytest.raises(ConfigError, match=r"helicopter\.initial_position_m.* 47 deg off"):
        predict_landing_window(cfg)


def test_without_opencv_the_image_source_names_the_extra(monkeypatch):
    from shipland.metadata import MissingExtraError

    monkeypatch.setitem(sys.modules, "cv2", None)
    cfg = load_scenario("A", {"prediction.attitude_source": "image",
                              "helicopter.initial_position_m": OBLIQUE, **SHORT})
    with pytest.raises(MissingExtraError, match=r"shipland\[vision\].*attitude_source|"
                                                r"attitude_source.*shipland\[vision\]"):
        predict_landing_window(cfg)
