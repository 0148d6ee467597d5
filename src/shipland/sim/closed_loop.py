"""The closed loop of the paper's Fig. 2 as one vector field: wiring only.

``closed_loop_rates`` calls one block of :mod:`shipland.sim.blocks` per box of the figure, in
its order: ship -> camera and features -> translational controller with the Chebyshev estimator
-> velocity observer -> visibility safety filter -> attitude extraction, command filter and
attitude controller -> actuator limits and helicopter; then the derivatives of the controller
states, and one row of logged signals (``sim.layout``). :mod:`shipland.sim.integrator`
integrates it (RK4, events, the camera's frame rate).
"""

from __future__ import annotations

from shipland.dynamics.contact import gear_height
from shipland.jit import kernel
from shipland.numerics.arrays import put
from shipland.sim.blocks import (
    FILTER_ACTED,
    FILTER_BOUND,
    FILTER_H,
    FILTER_H_DOT,
    FILTER_LHS,
    FILTER_LIMITED,
    FILTER_RELAXED,
    FILTER_SLACK,
    FILTER_WORST,
    PLANT_SATURATED,
    PLANT_THRUST,
    PLANT_THRUST_DEMAND,
    attitude_block,
    attitude_rates_block,
    camera_into,
    exogenous_into,
    feature_filter_block,
    hold_frame,
    observer_block,
    observer_rates_block,
    plant_block,
    set_point_block,
    translational_block,
    translational_rates_block,
    visibility_block,
)
from shipland.sim.layout import (
    X_D_TAU_HAT,
    X_FILTER_X1,
    X_OMEGA,
    X_POSITION,
    X_QUATERNION,
    X_VELOCITY,
    X_ZETA1,
    X_ZETA1_DOT,
    X_ZETA2,
    Y_BARRIER_BOUND,
    Y_BARRIER_LHS,
    Y_BARRIER_RELAXED,
    Y_BARRIER_SLACK,
    Y_COMMAND_LIMITED,
    Y_D_HAT,
    Y_D_HAT_RAW,
    Y_D_T,
    Y_D_TAU,
    Y_D_TAU_HAT,
    Y_D_TRUE,
    Y_DELTA1,
    Y_FEATURE,
    Y_FEATURE_CONTROL,
    Y_FEATURE_ERROR,
    Y_FEATURE_MEASURED,
    Y_FROZEN_ROWS,
    Y_GEAR_HEIGHT,
    Y_H,
    Y_H_DOT,
    Y_IMAGE_N,
    Y_IMAGE_U,
    Y_MIN_DEPTH,
    Y_OMEGA,
    Y_OMEGA_CMD,
    Y_POSITION,
    Y_Q_D,
    Y_QP_ACTIVE,
    Y_QUATERNION,
    Y_QUATERNION_CMD,
    Y_QUATERNION_FILTERED,
    Y_QUATERNION_MEASURED,
    Y_SATURATED,
    Y_SHIP_ACCELERATION,
    Y_SHIP_EULER,
    Y_SHIP_POSITION,
    Y_SHIP_VELOCITY,
    Y_THRUST,
    Y_THRUST_DEMAND,
    Y_TIME,
    Y_TORQUE,
    Y_TORQUE_DEMAND,
    Y_U_APPLIED,
    Y_U_NOMINAL,
    Y_V_A,
    Y_V_A_HAT,
    Y_VELOCITY,
    Y_WORST_POINT,
    Y_ZETA1,
    Y_ZETA1_DOT,
    Y_ZETA2,
    Y_ZETA2_DOT,
)


@kernel
def closed_loop_rates(tau, x, held, frozen, w_hold, w_offset, p, s, xdot, y,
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
        (``s.w_hat`` is ``W_hat``).
    xdot : ndarray, shape (STATE_SIZE,)
        Output: the derivative.
    y : ndarray, shape (SIGNAL_SIZE,) or (0,)
        Output: the logged signals at this state (nothing when empty).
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
    if p.camera_sampled:
        hold_frame(frame, s)
    feature_filter_block(x, xdot, p, s)
    set_point_accel = set_point_block(x, xdot, p, s)
    translational_block(x, p, s, frozen, w_hold, w_offset, set_point_accel)  # (22)-(33)
    observer_block(x, p, s)  # (65)
    visibility_block(x, p, s, torque_held)  # (60)-(66), limits
    attitude_block(x, p, s)  # (46)-(52)
    plant_block(x, xdot, p, s)  # actuators, (11)
    translational_rates_block(x, xdot, p, s, frozen)  # (23), (24), (30)
    attitude_rates_block(x, xdot, p, s)  # (49), (53)
    observer_rates_block(x, xdot, p, s)  # (65)
    if y.shape[0] != 0:
        log_signals_into(tau, x, p, s, frozen, y)


@kernel
def log_signals_into(tau, x, p, s, frozen, y) -> None:
    """One row of the signals of ``sim.layout.SIGNAL_FIELDS`` after an evaluation."""
    position = x[X_POSITION:X_POSITION + 3]
    quaternion = x[X_QUATERNION:X_QUATERNION + 4]
    ship_pos = s.ship[0:3]
    ship_acc = s.ship[6:9]
    y[Y_TIME] = tau
    put(y, Y_POSITION, position)
    put(y, Y_VELOCITY, x[X_VELOCITY:X_VELOCITY + 3])
    put(y, Y_QUATERNION, quaternion)
    put(y, Y_OMEGA, x[X_OMEGA:X_OMEGA + 3])
    put(y, Y_SHIP_POSITION, ship_pos)
    put(y, Y_SHIP_VELOCITY, s.ship[3:6])
    put(y, Y_SHIP_ACCELERATION, ship_acc)
    put(y, Y_SHIP_EULER, s.ship_euler)
    put(y, Y_FEATURE, s.q_true)
    put(y, Y_FEATURE_MEASURED, s.q_meas)
    for i in range(3):
        y[Y_FEATURE_ERROR + i] = s.q_true[i] - p.q_d[i]  # against the final q_d = [0, 0, z*]
        y[Y_D_TRUE + i] = ship_acc[i] - s.d_t[i]
    put(y, Y_ZETA1, x[X_ZETA1:X_ZETA1 + 3])
    put(y, Y_ZETA1_DOT, x[X_ZETA1_DOT:X_ZETA1_DOT + 3])
    put(y, Y_ZETA2, x[X_ZETA2:X_ZETA2 + 3])
    put(y, Y_ZETA2_DOT, s.zeta2_dot)
    put(y, Y_DELTA1, s.delta1)
    put(y, Y_D_HAT, s.d_hat)
    put(y, Y_D_HAT_RAW, s.d_hat_raw)
    put(y, Y_V_A, s.v_a)
    put(y, Y_V_A_HAT, s.v_a_hat)
    put(y, Y_U_NOMINAL, s.u_nominal)
    put(y, Y_U_APPLIED, s.u_applied)
    y[Y_THRUST_DEMAND] = s.plant_out[PLANT_THRUST_DEMAND]
    y[Y_THRUST] = s.plant_out[PLANT_THRUST]
    put(y, Y_TORQUE_DEMAND, s.torque_demand)
    put(y, Y_TORQUE, s.torque)
    put(y, Y_QUATERNION_CMD, s.q_c)
    put(y, Y_QUATERNION_FILTERED, x[X_FILTER_X1:X_FILTER_X1 + 4])
    put(y, Y_QUATERNION_MEASURED, s.q_meas_att)
    put(y, Y_OMEGA_CMD, s.omega_c)
    put(y, Y_D_TAU_HAT, x[X_D_TAU_HAT:X_D_TAU_HAT + 3])
    put(y, Y_D_T, s.d_t)
    put(y, Y_D_TAU, s.d_tau)
    put(y, Y_IMAGE_U, s.cam_u if p.strapdown else s.image_u)
    put(y, Y_IMAGE_N, s.cam_n if p.strapdown else s.image_n)
    out = s.filter_out
    y[Y_H] = out[FILTER_H]
    y[Y_H_DOT] = out[FILTER_H_DOT]
    y[Y_WORST_POINT] = out[FILTER_WORST]
    y[Y_BARRIER_BOUND] = out[FILTER_BOUND]
    y[Y_BARRIER_LHS] = out[FILTER_LHS]
    y[Y_QP_ACTIVE] = out[FILTER_ACTED]
    y[Y_SATURATED] = s.plant_out[PLANT_SATURATED]
    y[Y_GEAR_HEIGHT] = gear_height(position, quaternion, p.desired_depth_m, s.r_ship, ship_pos)
    y[Y_MIN_DEPTH] = min(s.points_v[0, 2], s.points_v[1, 2], s.points_v[2, 2], s.points_v[3, 2])
    y[Y_FROZEN_ROWS] = frozen[0] + frozen[1] + frozen[2]
    put(y, Y_FEATURE_CONTROL, s.q_ctrl)
    put(y, Y_Q_D, s.q_d_now)
    y[Y_COMMAND_LIMITED] = out[FILTER_LIMITED]
    y[Y_BARRIER_RELAXED] = out[FILTER_RELAXED]
    y[Y_BARRIER_SLACK] = out[FILTER_SLACK]
