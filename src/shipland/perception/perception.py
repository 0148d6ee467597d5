"""Rendered perception in the loop (``camera.perception = "rendered"``): at each frame of the
sampled camera the deck is rendered as the camera sees it, the marker detector finds the
target's corners, and the frame the controller and the visibility filter receive is made of
what it found.

The compiled loop pauses at each capture (the camera block's update,
:mod:`shipland.vision.camera_block`); :meth:`RenderedCamera.capture` then

1. computes the truth of that instant (the deck corners, the measured attitude) with the loop's
   own camera block, and the camera's pose: the gimbal camera looks straight down with the
   virtual plane's axes, a body-fixed one has the body's attitude and mounting;
2. renders the frame (:class:`shipland.perception.render.FrameRenderer`: the textured deck, the
   AprilTag and its nested marker, lens distortion, motion blur of the camera's and the deck's
   motion over the exposure, pixel noise from the run's own ``vision`` stream) unless the camera
   is blacked out;
3. detects the marker (:class:`shipland.perception.detect.MarkerDetector`, gated against the image
   edge, jumps from the last detection, small and blurred markers), undistorts the corners and
   puts them on the metric image plane, ``u = lambda x_n``;
4. forms the features: on the virtual plane directly (gimbal), or derotated through the measured
   attitude (body-fixed, Remark 6), as the ideal camera does.

**Losing the target.** A frame without a detection is a normal output: it is marked blind
(``vision.camera.FRAME_BLIND``), and while it is held the loop measures the observer's own estimate
``q_hat`` (dead reckoning: the observer's model (65), driven by the applied thrust and
``D_hat``, with no innovation to pull it toward stale features); the visibility filter keeps
the image points of the last detection. After
``camera.rendered.wave_off_after_s`` without a detection the frame asks for a wave-off: the
set-point climbs to ``camera.rendered.wave_off_height_m`` instead of descending blind, until
``reacquire_frames`` consecutive detections end it. Found again, the target is where it is, not
where the dead reckoning put it: the frames hand over from the one to the other over
``camera.rendered.reacquire_blend_s`` (the difference at the first detection, fading linearly),
so that the controller and its estimator see a ramp instead of a jump of the features (a jump of
0.4-0.6 m after 2 s saturates ``D_hat`` and loses B's target again). The initial state of a
run is made from the ideal measurement (the camera is taken to have tracked the target before
the landing phase); without a detection in the first frames the loss timer runs from tau = 0.

**Deck attitude from the image** (Remark 2): the homography of the square, solved by
``solvePnP`` with ``IPPE_SQUARE`` and turned into inertial axes through the measured attitude,
logged per frame beside the true deck roll and pitch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from shipland.frames.quaternion import rotation_matrix_into
from shipland.streams import run_stream
from shipland.vision.camera import (
    CAMERA_FRAME_SIZE,
    FRAME_BLIND,
    FRAME_PIXELS,
    FRAME_WAVE_OFF,
    image_features_into,
)
from shipland.vision.strapdown import CameraMount, derotate_into

#: Frames of the descent kept for the contact sheet of a rendered run.
CONTACT_SHEET_FRAMES = 12


def vision_stream(seed: int) -> np.random.Generator:
    """The run's generator of its pixel noise: a sixth child of its seed, beside the noise, sea
    and wind streams, which it leaves unchanged."""
    return run_stream(seed, "vision")


@dataclass
class PerceptionLog:
    """One row per frame of a rendered camera (arrays once :meth:`as_arrays` is called)."""

    time_s: list[float] = field(default_factory=list)
    detected: list[bool] = field(default_factory=list)
    nested: list[bool] = field(default_factory=list)  # measured on the nested marker
    blackout: list[bool] = field(default_factory=list)
    wave_off: list[bool] = field(default_factory=list)
    corner_error_px: list[float] = field(default_factory=list)  # RMS of the four, NaN if none
    deck_roll_image_rad: list[float] = field(default_factory=list)
    deck_pitch_image_rad: list[float] = field(default_factory=list)
    deck_roll_true_rad: list[float] = field(default_factory=list)
    deck_pitch_true_rad: list[float] = field(default_factory=list)

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {name: np.asarray(values) for name, values in self.__dict__.items()}


def sensor_from_config(rendered, exposure_s: float | None = None):
    """The :class:`~shipland.perception.sensor.SensorModel` of ``camera.rendered`` (its exposure
    replaced by ``exposure_s`` when given)."""
    from shipland.perception.sensor import SensorModel

    return SensorModel(width_px=rendered.width_px, height_px=rendered.height_px,
                       hfov_deg=rendered.horizontal_fov_deg, k1=rendered.k1, k2=rendered.k2,
                       exposure_s=rendered.exposure_s if exposure_s is None else exposure_s,
                       noise_std=rendered.pixel_noise)


class CameraGeometry(NamedTuple):
    """The camera as the rendered camera needs it: its model, mounting, focal length and the
    features' set-point (``camera``)."""

    strapdown: bool  # camera.model == "strapdown"
    r_bc: np.ndarray  # (3, 3) camera to body axes
    r_c_m: np.ndarray  # (3,) camera position from the centre of mass, body axes
    focal_length_m: float
    desired_depth_m: float  # z*
    desired_area_m2: float  # a* of (14)


class TargetGeometry(NamedTuple):
    corners_ship_m: np.ndarray  # (4, 3) the target's corners in deck axes


class PerceptionParams(NamedTuple):
    """What the rendered camera reads of a scenario (:func:`perception_params`)."""

    camera: CameraGeometry
    target: TargetGeometry


def perception_params(cfg) -> PerceptionParams:
    """The camera's geometry and the target of a validated scenario."""
    from shipland.ship.motion import square_corners
    from shipland.vision.camera import desired_area
    from shipland.vision.strapdown import camera_tilt_rotation

    cam = cfg.camera
    return PerceptionParams(
        CameraGeometry(cam.model == "strapdown", camera_tilt_rotation(math.radians(cam.tilt_deg)),
                       np.asarray(cam.mount_offset_m, dtype=np.float64).copy(),
                       float(cam.focal_length_m), cam.desired_depth_m,
                       desired_area(cfg.target.half_side_m, cam.focal_length_m,
                                    cam.desired_depth_m)),
        TargetGeometry(square_corners(cfg.target.half_side_m)))


class CameraInstant(NamedTuple):
    """What the rendered camera needs of the loop at a capture: the helicopter's state, the
    observer's estimate, the deck's corners and motion, and the measured attitude."""

    position_m: np.ndarray  # (3,) centre of mass, inertial NED
    quaternion: np.ndarray  # (4,) true attitude Q
    velocity_mps: np.ndarray  # (3,) inertial
    omega_radps: np.ndarray  # (3,) body axes
    q_hat_m: np.ndarray  # (3,) the observer's features estimate
    corners_m: np.ndarray  # (4, 3) the target's corners, inertial
    deck_velocity_mps: np.ndarray  # (3,) the deck centre's velocity
    deck_euler_rad: np.ndarray  # (3,) the ship's roll, pitch, yaw
    r_measured: np.ndarray  # (3, 3) R(Q measured), body to inertial


def camera_pose(camera, position_m: np.ndarray,
                quaternion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera axes to inertial ``R_ic`` and the camera's position (m) for the helicopter at
    ``position_m`` with attitude ``quaternion`` (``camera``: :class:`CameraGeometry`; the gimbal
    holds the
    virtual plane's axes at the centre of mass; a body-fixed camera has the body's attitude and
    its mounting)."""
    position = np.asarray(position_m, dtype=np.float64)
    if not camera.strapdown:
        return np.eye(3), position.copy()
    r_body = np.empty((3, 3))
    rotation_matrix_into(np.ascontiguousarray(quaternion, dtype=np.float64), r_body)
    return r_body @ camera.r_bc, position + r_body @ camera.r_c_m


def corner_error_px(detected_px: np.ndarray, truth_px: np.ndarray) -> float:
    """RMS (px) over the four corners of the distance of the detected ones from the truth."""
    return float(np.sqrt(np.mean(np.sum((detected_px - truth_px) ** 2, axis=1))))


def _euler_of_deck(r_id: np.ndarray) -> tuple[float, float]:
    """Roll and pitch (rad) of a deck whose axes are the columns of ``r_id`` (ZYX angles)."""
    return (math.atan2(r_id[2, 1], r_id[2, 2]),
            -math.asin(max(-1.0, min(1.0, r_id[2, 0]))))


class RenderedCamera:
    """The rendered camera of one run (module docstring)."""

    def __init__(self, cfg, params, *, keep_frames: bool = False) -> None:
        from shipland.perception.detect import MarkerDetector
        from shipland.perception.render import FrameRenderer, MarkerBoard

        rc = cfg.camera.rendered
        self.params = params
        self.sensor = sensor_from_config(rc)
        self.board = MarkerBoard.create(cfg.target.half_side_m)
        self.renderer = FrameRenderer(self.sensor, self.board)
        self.detector = MarkerDetector(self.sensor, self.board, edge_margin_px=rc.edge_margin_px,
                                       max_jump_px=rc.max_jump_px)
        self.rng = vision_stream(cfg.simulation.seed)
        self.wave_off_after_s = rc.wave_off_after_s
        self.reacquire_frames = rc.reacquire_frames
        self.blend_s = rc.reacquire_blend_s
        self.blackout = rc.blackout
        self.log = PerceptionLog()
        self.previous = None
        self.last_detection_s = 0.0
        self.consecutive = 0
        self.waving_off = False
        self.wave_offs = 0
        self.loss_episodes = 0
        self.seen = np.zeros(8)  # image points of the last detection (u then n, m)
        self.seen_px = np.full(8, np.nan)  # its corners in pixels (columns, then rows)
        self.last_q = np.zeros(3)  # features of the last detection (m)
        self.blend_offset = np.zeros(3)
        self.blend_start_s = -math.inf
        self.sheet: list[tuple[float, np.ndarray, np.ndarray | None]] = []
        self.keep_frames = keep_frames
        self.video: list[tuple[float, np.ndarray, np.ndarray | None]] = []
        self.sheet_times = np.linspace(0.0, cfg.simulation.duration_s, CONTACT_SHEET_FRAMES,
                                       endpoint=False)

    def capture(self, tau: float, now: CameraInstant, ideal: np.ndarray) -> np.ndarray:
        """The frame (``vision.camera.CAMERA_FRAME_SIZE``) captured at ``tau`` (s) of the loop
        as ``now`` is; ``ideal`` is the ideal camera's frame of that instant, which the paused
        integrator has made."""
        from shipland.perception.detect import deck_attitude_from_corners, undistort_corners
        from shipland.perception.render import blur_displacement_px, true_corners_px

        p = self.params
        if not self.log.time_s:  # the initial state was made from the ideal measurement
            self.last_q = ideal[0:3].copy()
        corners = now.corners_m.copy()
        r_ic, position = camera_pose(p.camera, now.position_m, now.quaternion)
        velocity = now.velocity_mps.copy()
        # a gimbal holds the virtual plane's axes; a body-fixed camera turns with the body
        omega = (p.camera.r_bc.T @ now.omega_radps if p.camera.strapdown
                 else np.zeros(3))
        dark = self.blackout is not None and self.blackout[0] <= tau < self.blackout[1]
        detection = None
        image = None
        if not dark:
            blur = blur_displacement_px(self.sensor, r_ic, position, corners,
                                        camera_velocity_mps=velocity, camera_omega_radps=omega,
                                        corners_velocity_mps=now.deck_velocity_mps.copy())
            image = self.renderer.render(r_ic, position, corners, rng=self.rng,
                                         blur_displacement_px=blur)
            detection = self.detector.detect(image, previous=self.previous)
        lam = p.camera.focal_length_m
        frame = np.empty(CAMERA_FRAME_SIZE)
        roll_img = pitch_img = math.nan
        error = math.nan
        if detection is not None:
            normalised = undistort_corners(self.sensor, detection.corners_px)
            u = np.ascontiguousarray(lam * normalised[:, 0])
            n = np.ascontiguousarray(lam * normalised[:, 1])
            q = np.empty(3)
            if p.camera.strapdown:
                virt_u, virt_n = np.empty(4), np.empty(4)
                derotate_into(u, n, now.r_measured, CameraMount(p.camera.r_bc, p.camera.r_c_m, lam),
                              virt_u, virt_n)
                image_features_into(virt_u, virt_n, lam, p.camera.desired_depth_m,
                                    p.camera.desired_area_m2, q)
            else:
                image_features_into(u, n, lam, p.camera.desired_depth_m,
                                    p.camera.desired_area_m2, q)
            self.seen[:4], self.seen[4:] = u, n
            self.seen_px[:4] = detection.corners_px[:, 0]
            self.seen_px[4:] = detection.corners_px[:, 1]
            if self.consecutive == 0 and self.log.time_s and self.blend_s > 0.0:
                # found again after blind frames: what the loop dead-reckoned less what it sees
                self.blend_offset = now.q_hat_m - q
                self.blend_start_s = tau
            weight = (max(0.0, 1.0 - (tau - self.blend_start_s) / self.blend_s)
                      if self.blend_s > 0.0 else 0.0)
            frame[0:3] = q + weight * self.blend_offset
            frame[FRAME_BLIND] = 0.0
            self.last_q = q
            truth = true_corners_px(self.sensor, r_ic, position, corners)
            error = corner_error_px(detection.corners_px, truth)
            r_cd, _ = deck_attitude_from_corners(self.sensor, detection.corners_px,
                                                 p.target.corners_ship_m[0, 0])
            if p.camera.strapdown:
                r_meas_ic = now.r_measured @ p.camera.r_bc
            else:
                r_meas_ic = np.eye(3)
            roll_img, pitch_img = _euler_of_deck(r_meas_ic @ r_cd)
            self.last_detection_s = tau
            self.consecutive += 1
            if self.waving_off and self.consecutive >= self.reacquire_frames:
                self.waving_off = False
        else:
            # blind: the loop dead-reckons on the observer while this frame is held; the
            # features of the last detection stand in the frame for the record only
            frame[0:3] = self.last_q
            frame[FRAME_BLIND] = 1.0
            if self.consecutive > 0 or not self.log.time_s:
                self.loss_episodes += 1
            self.consecutive = 0
            if not self.waving_off and tau - self.last_detection_s >= self.wave_off_after_s:
                self.waving_off = True
                self.wave_offs += 1
        if detection is None and not self.log.time_s:  # nothing seen yet: the initial state's
            self.seen[:4], self.seen[4:] = ideal[3:7], ideal[7:11]
        frame[3:11] = self.seen
        frame[FRAME_PIXELS:FRAME_PIXELS + 8] = self.seen_px
        frame[FRAME_WAVE_OFF] = 1.0 if self.waving_off else 0.0
        self.previous = detection  # after a miss, the next frame is searched whole
        self._record(tau, detection, dark, error, roll_img, pitch_img, now)
        if self.keep_frames and image is not None:
            self.video.append((tau, image[::2, ::2].copy(), None if detection is None
                               else 0.5 * detection.corners_px))
        if image is not None and len(self.sheet) < CONTACT_SHEET_FRAMES and (
                tau >= self.sheet_times[len(self.sheet)]):
            self.sheet.append((tau, image, None if detection is None
                               else detection.corners_px.copy()))
        return frame

    def _record(self, tau, detection, dark, error, roll_img, pitch_img, now) -> None:
        log = self.log
        log.time_s.append(tau)
        log.detected.append(detection is not None)
        log.nested.append(detection is not None and detection.marker == "nested")
        log.blackout.append(dark)
        log.wave_off.append(self.waving_off)
        log.corner_error_px.append(error)
        log.deck_roll_image_rad.append(roll_img)
        log.deck_pitch_image_rad.append(pitch_img)
        log.deck_roll_true_rad.append(float(now.deck_euler_rad[0]))
        log.deck_pitch_true_rad.append(float(now.deck_euler_rad[1]))

    def metrics(self, time_s: np.ndarray, height_m: np.ndarray) -> dict:
        """``perception`` metrics of the run: frames, detected fraction, corner error RMS (px,
        against the true projection), loss episodes, wave-offs, and the largest height lost
        while waving off (m; ``time_s``, ``height_m``: the logged time and the height above
        the deck)."""
        arrays = self.log.as_arrays()
        errors = arrays["corner_error_px"][arrays["detected"]] if arrays["detected"].size else []
        blind = 0.0
        times, waving = arrays["time_s"], arrays["wave_off"]
        for start, end in _intervals(times, waving):
            inside = (time_s >= start) & (time_s <= end)
            if inside.any():
                h = height_m[inside]
                blind = max(blind, float(h[0] - h.min()))
        roll_err = arrays["deck_roll_image_rad"] - arrays["deck_roll_true_rad"]
        pitch_err = arrays["deck_pitch_image_rad"] - arrays["deck_pitch_true_rad"]
        finite = np.isfinite(roll_err)
        return {
            "frames": int(times.size),
            "detected_fraction": float(np.mean(arrays["detected"])) if times.size else None,
            "corner_error_rms_px": (float(np.sqrt(np.mean(np.square(errors))))
                                    if len(errors) else None),
            "loss_episodes": self.loss_episodes,
            "wave_offs": self.wave_offs,
            "blind_descent_m": blind,
            "nested_fraction": float(np.mean(arrays["nested"])) if times.size else None,
            "deck_attitude_error_rms_deg": (
                float(np.degrees(np.sqrt(np.mean(roll_err[finite] ** 2 + pitch_err[finite] ** 2))))
                if finite.any() else None),
        }


def _intervals(times: np.ndarray, flags: np.ndarray) -> list[tuple[float, float]]:
    """``(start, end)`` times of the runs of ``True`` in ``flags`` (the end: the next frame's
    time, or the last)."""
    out = []
    start = None
    for t, f in zip(times, flags, strict=True):
        if f and start is None:
            start = t
        elif not f and start is not None:
            out.append((start, t))
            start = None
    if start is not None:
        out.append((start, float(times[-1]) if times.size else start))
    return out
