"""The camera block: the image of the target and its features (12), (14), and the measured
attitude, at every evaluation or from the frames of a camera sampled at its own rate.

Variants, by ``camera.model`` and ``camera.frame_rate_hz``:

- ``gimbal``: the virtual-plane camera of the paper (axes held parallel to the inertial ones);
- ``strapdown``: a camera fixed to the body (Remark 6): the real image through its mounting
  (:mod:`shipland.vision.strapdown`), the features made of its points derotated onto the virtual
  plane with the measured attitude;
- ``... frames``: either, sampled at ``camera.frame_rate_hz`` with ``camera.latency_s``: a
  frame is captured at the first step at or after each sample time (a discrete update of the
  block at its period), released one latency later and held in between; the measured features
  and the image points the filter sees are the held frame's. A frame without a detection (a
  rendered camera's, :mod:`shipland.perception`) gives the observer's estimate ``q_hat``
  instead (dead reckoning). A sampled camera is taken to have been running before the landing
  phase: the frame captured at the first step is also the one held until the first release.
- ``... rendered``: the frame's update is finished in Python (the loop pauses at each capture:
  the deck and marker are rendered as the camera sees them and the detector runs).

=================  ==========================================================================
reads              ``position``, ``quaternion`` (the helicopter's state), ``corners`` (ship),
                   the step's held noise; sampled: ``q_hat`` (the observer's state)
writes             ``q_true`` (logged ``feature``), ``q_meas`` (logged ``feature_measured``),
                   ``q_meas_att`` (4, logged ``quaternion_measured``), ``image_u/n`` (the
                   virtual-plane image; logged for the gimbal), ``seen_u/n`` (the image points
                   the filter sees), ``points_v`` (4, 3), ``min_depth`` (m, logged); strapdown:
                   ``cam_u/n`` (the real image, logged as ``image_u/n``), ``cam_points``,
                   ``r_true``, ``r_meas`` (3, 3), ``virt_u/n``; sampled: ``wave_off``,
                   ``blind`` (1: the held frame asks for a wave-off; has no detection)
keeps              sampled: the frame queue and the held frame
=================  ==========================================================================
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shipland.frames.quaternion import (
    euler_zyx_angles,
    quat_from_euler_zyx_into,
    rotation_matrix_into,
)
from shipland.framework.block import Block, Check, Output, RunContext, Update
from shipland.framework.runtime import (
    RUN_COMPLETED,
    RUN_TARGET_BEHIND,
    queue_capacity,
    queue_push,
    queue_release_into,
)
from shipland.jit import inline_kernel, kernel
from shipland.numerics.arrays import put
from shipland.vision.camera import (
    CAMERA_FRAME_SIZE,
    FRAME_BLIND,
    FRAME_WAVE_OFF,
    HELD_ATTITUDE_NOISE,
    HELD_FEATURE_NOISE,
    desired_area,
    image_features_into,
    project_points_into,
)
from shipland.vision.strapdown import (
    CameraMount,
    camera_tilt_rotation,
    derotate_into,
    project_strapdown_into,
)

#: A target point at or nearer than this depth (m) is at or behind the camera: the run ends.
MIN_DEPTH_M = 1e-3


class CameraParams(NamedTuple):
    """``camera`` for the loop: projection (12), features (14), mounting and frames."""

    focal_length_m: float
    desired_depth_m: float  # z*
    desired_area_m2: float  # a* of the features at z* (14)
    mount: CameraMount  # R_bc, r_c (m), focal length (m)
    frame_period_s: float  # 1 / camera.frame_rate_hz (0: every evaluation)
    latency_s: float
    frame_queue_size: int  # frames that can wait for their release at once


class CameraWork(NamedTuple):
    """The block's outputs and, for a sampled camera, its frames (module docstring)."""

    points_v: np.ndarray  # (4, 3) target points in the virtual frame (m)
    image_u: np.ndarray  # (4,) virtual-plane image (m)
    image_n: np.ndarray
    q_true: np.ndarray  # (3,) true features (m)
    q_meas: np.ndarray  # (3,) measured features (m)
    q_meas_att: np.ndarray  # (4,) measured attitude
    seen_u: np.ndarray  # (4,) the image points the filter sees
    seen_n: np.ndarray
    min_depth: np.ndarray  # (1,) smallest depth of the target points (m)
    cam_points: np.ndarray  # (4, 3) target points in camera axes (strapdown)
    cam_u: np.ndarray  # (4,) real image (strapdown)
    cam_n: np.ndarray
    virt_u: np.ndarray  # (4,) real-image points derotated onto the virtual plane
    virt_n: np.ndarray
    r_true: np.ndarray  # (3, 3) R(Q)
    r_meas: np.ndarray  # (3, 3) R(Q measured)
    frame: np.ndarray  # (CAMERA_FRAME_SIZE,) the frame of the last capture
    frame_held: np.ndarray  # the frame in use
    frame_queue: np.ndarray  # (Q, CAMERA_FRAME_SIZE) frames waiting for their release
    frame_release: np.ndarray  # (Q,) their release times (s)
    frame_state: np.ndarray  # (2,) the queue's head and count
    wave_off: np.ndarray  # (1,)
    blind: np.ndarray  # (1,)


def camera_params(cfg, context: RunContext) -> CameraParams:
    cam = cfg.camera
    period = 0.0 if cam.frame_rate_hz is None else 1.0 / cam.frame_rate_hz
    return CameraParams(
        focal_length_m=cam.focal_length_m,
        desired_depth_m=cam.desired_depth_m,
        desired_area_m2=desired_area(cfg.target.half_side_m, cam.focal_length_m,
                                     cam.desired_depth_m),
        mount=camera_mount(cfg),
        frame_period_s=period,
        latency_s=cam.latency_s,
        frame_queue_size=queue_capacity(period or 1.0, cam.latency_s),
    )


def camera_mount(cfg) -> CameraMount:
    """The camera's mounting (``camera.tilt_deg``, ``camera.mount_offset_m``) and focal
    length."""
    cam = cfg.camera
    return CameraMount(camera_tilt_rotation(math.radians(cam.tilt_deg)),
                       np.asarray(cam.mount_offset_m, dtype=np.float64).copy(),
                       float(cam.focal_length_m))


def camera_work(params: CameraParams, out) -> CameraWork:
    q = params.frame_queue_size
    return CameraWork(
        out("points_v", (4, 3)), out("image_u", 4), out("image_n", 4), out("q_true", 3),
        out("q_meas", 3), out("q_meas_att", 4), out("seen_u", 4), out("seen_n", 4),
        out("min_depth", 1), out("cam_points", (4, 3)), out("cam_u", 4), out("cam_n", 4),
        out("virt_u", 4), out("virt_n", 4), out("r_true", (3, 3)), out("r_meas", (3, 3)),
        np.zeros(CAMERA_FRAME_SIZE), np.zeros(CAMERA_FRAME_SIZE),
        np.zeros((q, CAMERA_FRAME_SIZE)), np.zeros(q), np.zeros(2), out("wave_off", 1),
        out("blind", 1))


@inline_kernel
def _truth_and_attitude(position, quaternion, corners, held, params, work) -> None:
    """The true virtual-plane image and features, the smallest depth and the measured
    attitude (noise on roll, pitch, yaw)."""
    for i in range(4):  # virtual frame: inertial axes, origin at the camera
        for j in range(3):
            work.points_v[i, j] = corners[i, j] - position[j]
    project_points_into(work.points_v, params.focal_length_m, work.image_u, work.image_n)
    image_features_into(work.image_u, work.image_n, params.focal_length_m,
                        params.desired_depth_m, params.desired_area_m2, work.q_true)
    yaw, pitch, roll = euler_zyx_angles(quaternion)
    quat_from_euler_zyx_into(yaw + held[HELD_ATTITUDE_NOISE + 2],
                             pitch + held[HELD_ATTITUDE_NOISE + 1],
                             roll + held[HELD_ATTITUDE_NOISE], work.q_meas_att)
    p = work.points_v
    work.min_depth[0] = min(p[0, 2], p[1, 2], p[2, 2], p[3, 2])


@inline_kernel
def _measure_gimbal(position, quaternion, corners, held, params, work) -> None:
    """(12), (14) on the virtual plane; the features measured with their noise."""
    _truth_and_attitude(position, quaternion, corners, held, params, work)
    for i in range(3):
        work.q_meas[i] = work.q_true[i]
    put(work.seen_u, 0, work.image_u)
    put(work.seen_n, 0, work.image_n)
    work.q_meas[0] += held[HELD_FEATURE_NOISE]
    work.q_meas[1] += held[HELD_FEATURE_NOISE + 1]


@inline_kernel
def _measure_strapdown(position, quaternion, corners, held, params, work) -> None:
    """The real image of the body-fixed camera; the features are made of its points derotated
    onto the virtual plane with the measured attitude, with their noise."""
    _truth_and_attitude(position, quaternion, corners, held, params, work)
    rotation_matrix_into(quaternion, work.r_true)
    rotation_matrix_into(work.q_meas_att, work.r_meas)
    project_strapdown_into(corners, position, work.r_true, params.mount, work.cam_points,
                           work.cam_u, work.cam_n)
    derotate_into(work.cam_u, work.cam_n, work.r_meas, params.mount, work.virt_u, work.virt_n)
    image_features_into(work.virt_u, work.virt_n, params.focal_length_m, params.desired_depth_m,
                        params.desired_area_m2, work.q_meas)
    put(work.seen_u, 0, work.cam_u)
    put(work.seen_n, 0, work.cam_n)
    work.q_meas[0] += held[HELD_FEATURE_NOISE]
    work.q_meas[1] += held[HELD_FEATURE_NOISE + 1]


@inline_kernel
def _hold_frame(q_hat, work) -> None:
    """What the camera delivered last replaces the measurement of now; a frame without a
    detection gives the observer's estimate ``q_hat`` (dead reckoning on the observer's model,
    with no innovation to pull it toward stale features)."""
    frame = work.frame_held
    if frame[FRAME_BLIND] > 0.0:
        for i in range(3):
            work.q_meas[i] = q_hat[i]
    else:
        for i in range(3):
            work.q_meas[i] = frame[i]
    for i in range(4):
        work.seen_u[i] = frame[3 + i]
        work.seen_n[i] = frame[7 + i]
    work.wave_off[0] = frame[FRAME_WAVE_OFF]
    work.blind[0] = frame[FRAME_BLIND]


@inline_kernel
def gimbal_camera_output(position, quaternion, corners, held, params, work) -> None:
    _measure_gimbal(position, quaternion, corners, held, params, work)


@inline_kernel
def strapdown_camera_output(position, quaternion, corners, held, params, work) -> None:
    _measure_strapdown(position, quaternion, corners, held, params, work)


@inline_kernel
def sampled_gimbal_camera_output(position, quaternion, corners, held, q_hat, params,
                                 work) -> None:
    _measure_gimbal(position, quaternion, corners, held, params, work)
    _hold_frame(q_hat, work)


@inline_kernel
def sampled_strapdown_camera_output(position, quaternion, corners, held, q_hat, params,
                                    work) -> None:
    _measure_strapdown(position, quaternion, corners, held, params, work)
    _hold_frame(q_hat, work)


@inline_kernel
def _frame_from_measurement(work) -> None:
    """The frame of this instant: ``q`` measured, then the image points it sees."""
    put(work.frame, 0, work.q_meas)
    put(work.frame, 3, work.seen_u)
    put(work.frame, 7, work.seen_n)
    work.frame[FRAME_WAVE_OFF] = 0.0
    work.frame[FRAME_BLIND] = 0.0


@kernel
def queue_frame_into(work, frame, step, dt, latency_s) -> None:
    """Queue the frame captured at step ``step`` for its release one latency later; the frame
    of the first step is also held at once (the camera ran before the landing phase began)."""
    if step == 0:
        for i in range(frame.shape[0]):
            work.frame_held[i] = frame[i]
    queue_push(work.frame_state, work.frame_queue, work.frame_release, frame, step * dt,
               latency_s)


@inline_kernel
def gimbal_capture(tau, step, dt, position, quaternion, corners, held, pause, params,
                   work) -> None:
    """The frame captured at ``tau``: the ideal camera's, queued; with ``pause`` (a rendered
    camera in a run that pauses) left in ``work.frame`` for Python to render and queue."""
    _measure_gimbal(position, quaternion, corners, held, params, work)
    _frame_from_measurement(work)
    if not pause:
        queue_frame_into(work, work.frame, step, dt, params.latency_s)


@inline_kernel
def strapdown_capture(tau, step, dt, position, quaternion, corners, held, pause, params,
                      work) -> None:
    """:func:`gimbal_capture` for the body-fixed camera."""
    _measure_strapdown(position, quaternion, corners, held, params, work)
    _frame_from_measurement(work)
    if not pause:
        queue_frame_into(work, work.frame, step, dt, params.latency_s)


@inline_kernel
def release_frames(tau, dt, work) -> None:
    """Every step: the frames whose release time has come are held (the newest wins)."""
    queue_release_into(work.frame_state, work.frame_queue, work.frame_release, tau, 1e-6 * dt,
                       work.frame_held)


@inline_kernel
def target_behind(min_depth) -> int:
    """A target point at or behind the camera (depth <= :data:`MIN_DEPTH_M`) ends the run;
    a state that is not finite with such a point is put down to it (a feature divides by its
    depth)."""
    return RUN_TARGET_BEHIND if min_depth[0] <= MIN_DEPTH_M else RUN_COMPLETED


_COMMON = (Output("q_true", 3, log="feature"), Output("q_meas", 3, log="feature_measured"),
           Output("q_meas_att", 4, log="quaternion_measured"), Output("seen_u", 4),
           Output("seen_n", 4), Output("points_v", 12), Output("min_depth", 1, log="min_depth"))
_GIMBAL = _COMMON + (Output("image_u", 4, log="image_u"), Output("image_n", 4, log="image_n"))
_STRAPDOWN = _COMMON + (Output("image_u", 4), Output("image_n", 4),
                        Output("cam_u", 4, log="image_u"), Output("cam_n", 4, log="image_n"),
                        Output("cam_points", 12), Output("r_true", 9), Output("r_meas", 9),
                        Output("virt_u", 4), Output("virt_n", 4))
_SAMPLED = (Output("wave_off", 1), Output("blind", 1))
_CHECKS = (Check(target_behind, order=0, nonfinite=True), Check(target_behind, order=3))


def _block(strapdown: bool, sampled: bool, rendered: bool) -> Block:
    model = "strapdown" if strapdown else "gimbal"
    if sampled:
        capture = strapdown_capture if strapdown else gimbal_capture
        output = sampled_strapdown_camera_output if strapdown else sampled_gimbal_camera_output
        updates = (Update(capture, when="step_start", period_field="frame_period_s",
                          pauses=rendered),
                   Update(release_frames, when="step_start"))
        variant = f"{model}, rendered frames" if rendered else f"{model}, frames"
    else:
        output = strapdown_camera_output if strapdown else gimbal_camera_output
        updates = ()
        variant = model
    summary = ("real image of a body-fixed camera, features derotated (12)-(14), Remark 6"
               if strapdown else "virtual-plane image and features (12), (14)")
    return Block(
        name="camera", variant=variant, summary=summary, make_params=camera_params,
        make_work=camera_work,
        outputs=(_STRAPDOWN if strapdown else _GIMBAL) + (_SAMPLED if sampled else ()),
        output=output, updates=updates, checks=_CHECKS,
        discrete=("frame_queue", "frame_held") if sampled else ())


CAMERA_BLOCKS = {(s, f, r): _block(s, f, r) for s in (False, True) for f in (False, True)
                 for r in (False, True) if f or not r}


def camera_block(cfg) -> Block:
    """The camera block of a scenario (``camera.model``, ``frame_rate_hz``, ``perception``)."""
    cam = cfg.camera
    sampled = cam.frame_rate_hz is not None
    return CAMERA_BLOCKS[(cam.model == "strapdown", sampled,
                          sampled and cam.perception == "rendered")]
