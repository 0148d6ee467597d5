"""Ship roll and pitch for the predictor from the camera (``prediction.attitude_source =
"image"``): the deck attitude estimated from rendered frames (Remark 2) instead of the ship's
motion sensor.

Model of the phase before the landing
-------------------------------------
The predictor needs roll and pitch samples at ``t = j Ts`` (``prediction.sample_period_s``) from
``t = 0``, long before the landing phase starts at ``t0``. In that phase the helicopter is taken
to hold station over the deck at the landing phase's start offset, level and on the deck's
heading, so that the camera sees the deck from one place relative to it while the deck rolls and
pitches under it:

* **Station.** The camera's centre of mass sits at ``helicopter.initial_position_m`` relative to
  the deck centre at the landing phase's start (for the sinusoids of Section V the deck centre at
  ``tau = 0``, which is where ``simulate`` places the start; for a spectral or recorded ship the
  deck's mean position, as its oscillation at ``t0`` is not known before ``t0``). The deck's
  translation (heave, surge, sway) is held: the helicopter follows it.
* **Attitude.** The body is level on the deck's heading. The gimbal camera looks straight down
  with the virtual plane's axes (as in the loop); a body-fixed camera has its mounting
  (``camera.tilt_deg``, ``camera.mount_offset_m``) on the level body. The body's attitude is
  taken as known (no attitude-sensor noise): the image attitude is turned into inertial axes
  through it as the rendered loop does through the measured one.
* **Deck.** At each sample the deck has the scenario's true roll and pitch and zero yaw: a yaw
  turns deck and helicopter together and leaves the ZYX roll and pitch unchanged.
* **Frames.** One rendered frame per sample (:class:`~shipland.perception.render.FrameRenderer`,
  the sensor of ``camera.rendered`` with its pixel noise), without motion blur: a deck corner
  moves by about ``h * omega * exposure`` (0.14 m x 0.05 rad/s x 4 ms = 30 um, 0.003 px from
  4 m) during an exposure. The marker is found by
  :class:`~shipland.perception.detect.MarkerDetector` (the region of interest of the last
  detection, its gates), the pose by :func:`~shipland.perception.detect.deck_attitude_from_corners`
  (``solvePnP`` with ``IPPE_SQUARE``) and the roll and pitch by the rendered loop's own
  convention (:func:`shipland.perception.perception._euler_of_deck`).
* **Missing detections.** A frame without a detection holds the last detected roll and pitch
  (a level deck, 0 rad, before the first one), so no sample uses a later frame; the missing
  frames are counted in :meth:`ImageAttitude.summary` and so in the prediction's result.

The pixel noise comes from the run's image-attitude stream (:func:`image_attitude_stream`, a
seventh child of its seed), so the same seed gives the same samples and the noise, sea, wind
and landing-phase vision streams are unchanged.

Seen straight down, a square has two poses that are hard to tell apart (IPPE's pair,
:func:`~shipland.perception.detect.deck_attitude_from_corners`): from a start above the deck centre
the image attitude errs by degrees, as large as the ship's roll in a calm sea; seen obliquely
(the line of sight at an angle to the deck's normal: a station to the side of the deck) it is
found to a fraction of a degree. Tilting the camera does not help from above the deck: a
rotation about the camera's centre changes no ray, so the square is as ambiguous as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from shipland.config.loader import ConfigError
from shipland.config.schema import ScenarioConfig
from shipland.frames.quaternion import quat_from_euler_zyx
from shipland.perception.perception import (
    _euler_of_deck,
    board_from_config,
    camera_pose,
    sensor_from_config,
)
from shipland.ship.motion import (
    deck_points_into,
    deck_rotation_into,
    ship_translation,
    sinusoid_tables,
    square_corners,
)
from shipland.streams import run_stream
from shipland.vision.strapdown import camera_tilt_rotation

#: What needs OpenCV, as the user asks for it.
PURPOSE = 'prediction.attitude_source = "image"'


def image_attitude_stream(seed: int) -> np.random.Generator:
    """The generator of the pixel noise of the predictor's frames: a seventh child of the run's
    seed, beside the noise, sea, wind and vision streams, which it leaves unchanged."""
    return run_stream(seed, "image_attitude")


class _Mount(NamedTuple):
    """The camera mounting :func:`shipland.perception.perception.camera_pose` reads."""

    strapdown: bool
    r_bc: np.ndarray
    r_c_m: np.ndarray


@dataclass(frozen=True)
class ImageAttitude:
    """Deck roll and pitch from the image at the predictor's samples.

    Attributes
    ----------
    roll_rad, pitch_rad : ndarray, shape (S,)
        The samples the predictor fits (rad): the image estimate, held over missing detections.
    detected : ndarray of bool, shape (S,)
        Whether the frame of each sample had a detection.
    roll_true_rad, pitch_true_rad : ndarray, shape (S,)
        The true deck roll and pitch (rad) at the same samples.
    station_m : ndarray, shape (3,)
        The helicopter's position relative to the deck centre (m, NED) during the samples.
    view_angle_deg : float
        Angle between the line of sight to the deck centre and the level deck's normal (deg):
        near 0 the deck is seen face-on, where its attitude is ambiguous.
    """

    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    detected: np.ndarray
    roll_true_rad: np.ndarray
    pitch_true_rad: np.ndarray
    station_m: np.ndarray
    view_angle_deg: float

    @property
    def missing(self) -> int:
        """Samples without a detection (filled)."""
        return int(self.detected.size - np.count_nonzero(self.detected))

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable summary (``WindowResult.attitude``): ``source``, ``frames``,
        ``missing``, ``view_angle_deg``; ``error_rms_deg``, the RMS over the detected frames of
        the roll and pitch errors together, ``sqrt(mean(d_roll^2 + d_pitch^2))`` (deg, as the
        rendered loop's ``deck_attitude_error_rms_deg``); ``roll_error_rms_deg`` and
        ``pitch_error_rms_deg`` over every sample the predictor fits, filled ones included
        (deg)."""
        d_roll = np.degrees(self.roll_rad - self.roll_true_rad)
        d_pitch = np.degrees(self.pitch_rad - self.pitch_true_rad)
        seen = self.detected
        return {
            "source": "image",
            "frames": int(self.detected.size),
            "missing": self.missing,
            "view_angle_deg": self.view_angle_deg,
            "error_rms_deg": (float(np.sqrt(np.mean(d_roll[seen] ** 2 + d_pitch[seen] ** 2)))
                              if seen.any() else None),
            "roll_error_rms_deg": float(np.sqrt(np.mean(d_roll ** 2))),
            "pitch_error_rms_deg": float(np.sqrt(np.mean(d_pitch ** 2))),
        }


def station_offset_m(cfg: ScenarioConfig) -> np.ndarray:
    """The helicopter's position relative to the deck centre (m, NED) before the landing phase:
    ``helicopter.initial_position_m`` less the deck centre at ``tau = 0`` (sinusoids), or less
    the deck's mean position (a spectral or recorded ship; module docstring)."""
    start = np.asarray(cfg.helicopter.initial_position_m, dtype=np.float64)
    if cfg.ship.model != "sinusoids":
        return start.copy()
    amps, freqs, phases = sinusoid_tables(cfg.ship)
    deck = np.empty(9)
    ship_translation(0.0, np.asarray(cfg.ship.drift_mps, dtype=np.float64), amps, freqs, phases,
                     deck)
    return start - deck[0:3]


def _camera(cfg: ScenarioConfig, station_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera axes to inertial ``R_ic`` and the camera's position (m, relative to the deck
    centre) of a level body at ``station_m`` on the deck's heading."""
    cam = cfg.camera
    mount = _Mount(strapdown=cam.model == "strapdown",
                   r_bc=camera_tilt_rotation(math.radians(cam.tilt_deg)),
                   r_c_m=np.asarray(cam.mount_offset_m, dtype=np.float64))
    return camera_pose(mount, station_m, quat_from_euler_zyx(0.0, 0.0, 0.0))


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two vectors (deg)."""
    cos = float(a @ b) / float(np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def _check_in_view(cfg: ScenarioConfig, sensor, r_ic: np.ndarray, position: np.ndarray,
                   corners: np.ndarray, station_m: np.ndarray) -> None:
    """ConfigError, one line, when the level deck's target is not wholly in the frame."""
    from shipland.perception.render import true_corners_px

    px = true_corners_px(sensor, r_ic, position, corners)
    if not sensor.in_view(px, cfg.camera.rendered.edge_margin_px):
        where = ", ".join(f"{v:g}" for v in np.round(station_m, 3))
        off_axis_deg = _angle_deg(-position, r_ic[:, 2])
        w, h = sensor.size
        half = min(0.5 * w, 0.5 * h, sensor.circle_radius_px or math.inf)
        sees_deg = math.degrees(math.atan(half / sensor.f_px))
        raise ConfigError(
            f"{PURPOSE}: the camera at helicopter.initial_position_m (station [{where}] m from "
            f"the deck centre) does not see the whole target: it is {off_axis_deg:.0f} deg off "
            f"the camera's axis, its image (camera.rendered) sees {sees_deg:.0f} deg from the "
            "axis on its shorter side; start closer to above the deck, e.g. --set "
            "\"helicopter.initial_position_m=[-1, 1, -4]\"")


def image_deck_attitude(cfg: ScenarioConfig, roll_true_rad: np.ndarray,
                        pitch_true_rad: np.ndarray) -> ImageAttitude:
    """Deck roll and pitch estimated from one rendered frame per sample (module docstring).

    Parameters
    ----------
    cfg : ScenarioConfig
        The scenario: ``camera`` (mount, ``camera.rendered`` sensor and detector gates),
        ``target.half_side_m``, ``helicopter.initial_position_m``, ``simulation.seed``.
    roll_true_rad, pitch_true_rad : ndarray, shape (S,)
        The true ship roll and pitch (rad) at the predictor's samples.

    Returns
    -------
    ImageAttitude

    Raises
    ------
    shipland.metadata.MissingExtraError
        OpenCV is not installed (the ``vision`` extra).
    ConfigError
        The target is not wholly in view from the station, or no frame had a detection.
    """
    from shipland.metadata import require

    require("cv2", "vision", PURPOSE)
    from shipland.perception.detect import MarkerDetector, deck_attitude_from_corners
    from shipland.perception.render import FrameRenderer

    rc = cfg.camera.rendered
    sensor = sensor_from_config(cfg.camera)
    board = board_from_config(cfg)
    renderer = FrameRenderer(sensor, board)
    detector = MarkerDetector(sensor, board, edge_margin_px=rc.edge_margin_px,
                              max_jump_px=rc.max_jump_px)
    rng = image_attitude_stream(cfg.simulation.seed)
    station = station_offset_m(cfg)
    r_ic, position = _camera(cfg, station)
    view_angle = _angle_deg(-position, np.array([0.0, 0.0, 1.0]))  # to the centre, the origin
    corners_ship = square_corners(cfg.target.half_side_m)
    centre = np.zeros(3)
    r_id = np.empty((3, 3))
    corners = np.empty((4, 3))
    deck_rotation_into(0.0, 0.0, 0.0, r_id)
    deck_points_into(centre, r_id, corners_ship, corners)
    _check_in_view(cfg, sensor, r_ic, position, corners, station)

    roll_true = np.asarray(roll_true_rad, dtype=np.float64)
    pitch_true = np.asarray(pitch_true_rad, dtype=np.float64)
    n = roll_true.size
    roll = np.empty(n)
    pitch = np.empty(n)
    detected = np.zeros(n, dtype=bool)
    last = (0.0, 0.0)  # a level deck until the first detection
    previous = None
    for j in range(n):
        deck_rotation_into(float(roll_true[j]), float(pitch_true[j]), 0.0, r_id)
        deck_points_into(centre, r_id, corners_ship, corners)
        image = renderer.render(r_ic, position, corners, rng=rng)
        detection = detector.detect(image, previous=previous)
        previous = detection  # after a miss, the next frame is searched whole
        if detection is not None:
            r_cd, _ = deck_attitude_from_corners(sensor, detection.corners_px,
                                                 cfg.target.half_side_m)
            last = _euler_of_deck(r_ic @ r_cd)
            detected[j] = True
        roll[j], pitch[j] = last
    if n and not detected.any():
        raise ConfigError(f"{PURPOSE}: no frame of the {n} from the station had a detection of "
                          "the target")
    return ImageAttitude(roll_rad=roll, pitch_rad=pitch, detected=detected,
                         roll_true_rad=roll_true, pitch_true_rad=pitch_true, station_m=station,
                         view_angle_deg=view_angle)
