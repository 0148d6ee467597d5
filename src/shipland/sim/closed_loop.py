"""The closed loop of the paper's Fig. 2 as one vector field: wiring only.

``closed_loop_rates`` calls one block of :mod:`shipland.sim.blocks` per box of the figure, in
its order: ship -> camera and features -> translational controller with the Chebyshev estimator
-> velocity observer -> visibility safety filter -> attitude extraction, command filter and
attitude controller -> actuator limits and helicopter; then the derivatives of the controller
states, and one row of logged signals (``sim.layout``). The observer's output (its state and
the features alone) is formed before the controller, so that a camera's latency can be
compensated from it (``latency_block``) before the controller reads the features.
:mod:`shipland.sim.integrator` integrates it (RK4, events, the camera's frame rate).
"""

from __future__ import annotations

from shipland.dynamics.contact import gear_height
from shipland.jit import inline_kernel
from shipland.numerics.arrays import put
from shipland.sim.blocks import (
    attitude_block,
    attitude_rates_block,
    camera_into,
    exogenous_into,
    feature_filter_block,
    hold_frame,
    latency_block,
    observer_block,
    observer_rates_block,
    plant_block,
    set_point_block,
    translational_block,
    translational_rates_block,
    visibility_block,
    wind_block,
)
from shipland.sim.layout import (
    LOG_FROM_STATE,
    X_POSITION,
    X_QUATERNION,
    Y_D_TRUE,
    Y_FEATURE_ERROR,
    Y_FROZEN_ROWS,
    Y_GEAR_HEIGHT,
    Y_IMAGE_N,
    Y_IMAGE_U,
    Y_MIN_DEPTH,
    Y_TIME,
)


@inline_kernel
def closed_loop_rates(tau, x, held, frozen, w_hold, w_offset, p, s, xdot, log_now,
                      torque_held, frame) -> None:
    """Derivative of the packed closed-loop state at landing time ``tau`` (s).

    Parameters
    ----------
    tau : float
        Landing-phase time (s); roll and pitch use ``t0 + tau``.
    x : ndarray, shape (STATE_SIZE,)
        Packed state (``sim.layout.STATE_FIELDS``).
    held : ndarray, shape (HELD_SIZE,)
        Noise samples of this step (feature m, attitude rad).
    frozen : ndarray, shape (3,)
        1.0 for rows of ``W_hat`` frozen by the literal rule of (30), else 0.0.
    w_hold, w_offset : ndarray, shape (3, 19)
        Frozen rows' values; offsets that keep ``W_hat`` continuous on release.
    p : LoopParams
    s : Scratch
        Work arrays; after the call they hold this evaluation's intermediate values
        (``s.w_hat`` is ``W_hat``), and ``s.row`` the signals the blocks log.
    xdot : ndarray, shape (STATE_SIZE,)
        Output: the derivative.
    log_now : bool
        Complete ``s.row`` with the signals that are not a block's own output (the state, the
        derived ones), so that it is the logged row of this state.
    torque_held : ndarray, shape (3,)
        Applied torque of the previous step (N m), for the strapdown filter's model-based
        angular acceleration (nothing measures it; the torque of this evaluation depends on the
        filter's output).
    frame : ndarray, shape (CAMERA_FRAME_SIZE,)
        The last frame of a sampled camera (``camera.frame_rate_hz``), used instead of the
        measurement at ``x``; ignored when the camera is evaluated at every stage.
    """
    if tau != s.exo_time[0]:  # ship, deck, disturbances: time alone; RK4 stages share times
        exogenous_into(tau, p, s)
    camera_into(x, held, p, s)  # camera and features (12), (14); the measured attitude
    if p.camera.sampled:
        hold_frame(frame, x, s)
    feature_filter_block(x, xdot, p, s)
    observer_block(x, p, s)  # (65): its output depends on its state and the features alone
    latency_block(p, s)  # features and velocity carried over the camera's latency
    set_point_accel = set_point_block(x, xdot, p, s)
    translational_block(x, p, s, frozen, w_hold, w_offset, set_point_accel)  # (22)-(33)
    visibility_block(x, p, s, torque_held)  # (60)-(66), limits
    attitude_block(x, p, s)  # (46)-(52)
    wind_block(tau, x, p, s)  # the air's d_t, d_tau (disturbance.model = wind)
    plant_block(x, xdot, p, s)  # actuators, (11)
    translational_rates_block(x, xdot, p, s, frozen)  # (23), (24), (30)
    attitude_rates_block(x, xdot, p, s)  # (49), (53)
    observer_rates_block(x, xdot, p, s)  # (65)
    if log_now:
        log_signals_into(tau, x, p, s, frozen)


@inline_kernel
def log_signals_into(tau, x, p, s, frozen) -> None:
    """Complete the row of signals ``s.row`` (``sim.layout.SIGNAL_FIELDS``): the blocks have
    written their own outputs into it; add the state's slices (``SIGNALS_OF_STATE``) and the
    signals derived from several blocks."""
    y = s.row
    for k in range(LOG_FROM_STATE.shape[0]):
        dst, src, size = LOG_FROM_STATE[k, 0], LOG_FROM_STATE[k, 1], LOG_FROM_STATE[k, 2]
        for i in range(size):
            y[dst + i] = x[src + i]
    y[Y_TIME] = tau
    for i in range(3):
        y[Y_FEATURE_ERROR + i] = s.q_true[i] - p.target.q_d[i]  # against the final q_d = [0, 0, z*]
        y[Y_D_TRUE + i] = s.ship[6 + i] - s.d_t[i]
    put(y, Y_IMAGE_U, s.cam_u if p.camera.strapdown else s.image_u)
    put(y, Y_IMAGE_N, s.cam_n if p.camera.strapdown else s.image_n)
    y[Y_GEAR_HEIGHT] = gear_height(x[X_POSITION:X_POSITION + 3],
                                   x[X_QUATERNION:X_QUATERNION + 4], p.camera.desired_depth_m,
                                   s.r_ship, s.ship[0:3])
    y[Y_MIN_DEPTH] = min(s.points_v[0, 2], s.points_v[1, 2], s.points_v[2, 2], s.points_v[3, 2])
    y[Y_FROZEN_ROWS] = frozen[0] + frozen[1] + frozen[2]
