"""The closed loop of the paper's Fig. 2 as one vector field, and its RK4 integration.

``closed_loop_rates`` wires, in the order of the figure: ship -> camera and features -> translational
controller with the Chebyshev estimator -> velocity observer -> visibility safety filter ->
attitude extraction, command filter and attitude controller -> actuator limits -> helicopter.
It fills the derivative of the packed state (``sim.layout``) and one row of logged signals.
``integrate`` runs classical RK4 over the whole closed loop, noise held over each step
(SPEC.md 2), and stops on contact (optional), divergence or loss of the target.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from shipland.control.attitude import (
    adaptive_bound_rate,
    attitude_error,
    attitude_torque,
    command_attitude,
    command_filter_rate,
    desired_rates,
)
from shipland.control.chebyshev import (
    N_BASIS,
    chebyshev_basis,
    chebyshev_basis_rate,
    disturbance_estimate,
    weight_estimate,
    weight_integral_rate,
)
from shipland.control.observer import observer_rates, velocity_estimate
from shipland.control.safety import (
    barrier_bound,
    barrier_gradient,
    barrier_gradient_rate,
    barrier_value,
    project_halfspace,
    worst_point,
)
from shipland.control.translational import (
    control_input,
    error_variable,
    rho_rate,
    thrust_from_input,
    zeta1_acceleration,
    zeta2_rate,
)
from shipland.dynamics.helicopter import rigid_body_rates, saturate_actuators
from shipland.frames.quaternion import (
    euler_zyx_from_quat,
    quat_from_euler_zyx,
    rotation_matrix,
)
from shipland.ship.motion import deck_points, deck_rotation, ship_attitude, ship_translation
from shipland.sim.layout import (
    H_ATTITUDE_NOISE,
    H_FEATURE_NOISE,
    SIGNAL_SIZE,
    X_D_TAU_HAT,
    X_FILTER_X1,
    X_FILTER_X2,
    X_OMEGA,
    X_POSITION,
    X_Q_HAT,
    X_QUATERNION,
    X_RHO,
    X_V_O,
    X_VELOCITY,
    X_W_M,
    X_W_N,
    X_ZETA1,
    X_ZETA1_DOT,
    X_ZETA2,
    Y_BARRIER_BOUND,
    Y_BARRIER_LHS,
    Y_D_HAT,
    Y_D_HAT_RAW,
    Y_D_T,
    Y_D_TAU,
    Y_D_TAU_HAT,
    Y_D_TRUE,
    Y_DELTA1,
    Y_FEATURE,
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
from shipland.vision.camera import image_features, project_points

# How a run ended (codes of the compiled loop; the Python side maps them to RunStatus).
RUN_COMPLETED = 0
RUN_LANDED = 1
RUN_DIVERGED = 2
RUN_TARGET_LOST = 3


@njit(cache=True)
def disturbances(tau: float, p):
    """``d_t`` (m/s^2) and ``d_tau`` (N m) of Section V at landing time ``tau`` (s)."""
    d_t = p.force_scale * (
        p.force_sin_amp * np.sin(p.force_sin_freq * tau)
        + p.force_cos_amp * np.cos(p.force_cos_freq * tau)
    )
    d_tau = p.torque_scale * (
        p.torque_bias_nm
        + p.torque_sin_amp * np.sin(p.torque_sin_freq * tau)
        + p.torque_cos_amp * np.cos(p.torque_cos_freq * tau)
    )
    return d_t, d_tau


@njit(cache=True)
def closed_loop_rates(tau, x, held, frozen, w_hold, w_offset, p, xdot, y, w_now):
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
    xdot : ndarray, shape (STATE_SIZE,)
        Output: the derivative.
    y : ndarray, shape (SIGNAL_SIZE,)
        Output: the logged signals at this state.
    w_now : ndarray, shape (3, 19)
        Output: ``W_hat`` at this state.
    """
    # --- state -----------------------------------------------------------------------------
    position = x[X_POSITION:X_POSITION + 3]
    velocity = x[X_VELOCITY:X_VELOCITY + 3]
    quaternion = x[X_QUATERNION:X_QUATERNION + 4]
    omega = x[X_OMEGA:X_OMEGA + 3]
    zeta1 = x[X_ZETA1:X_ZETA1 + 3]
    zeta1_dot = x[X_ZETA1_DOT:X_ZETA1_DOT + 3]
    zeta2 = x[X_ZETA2:X_ZETA2 + 3]
    rho = x[X_RHO:X_RHO + 3]
    w_m = x[X_W_M:X_W_M + 3 * N_BASIS].reshape((3, N_BASIS))
    w_n = x[X_W_N:X_W_N + 3 * N_BASIS].reshape((3, N_BASIS))
    filter_x1 = x[X_FILTER_X1:X_FILTER_X1 + 4]
    filter_x2 = x[X_FILTER_X2:X_FILTER_X2 + 4]
    d_tau_hat = x[X_D_TAU_HAT:X_D_TAU_HAT + 3]
    q_hat = x[X_Q_HAT:X_Q_HAT + 3]
    v_o = x[X_V_O:X_V_O + 3]

    # --- ship and deck (Section V) --------------------------------------------------------
    ship = np.empty(9)
    ship_translation(tau, p.ship_drift_mps, p.ship_amps, p.ship_freqs, p.ship_phases, ship)
    ship_pos = ship[0:3]
    ship_vel = ship[3:6]
    ship_acc = ship[6:9]
    roll_s, pitch_s, yaw_s = ship_attitude(
        p.t0_s + tau, ship_pos[0], ship_pos[1], p.ship_yaw_bearing,
        p.ship_amps, p.ship_freqs, p.ship_phases,
    )
    r_ship = deck_rotation(roll_s, pitch_s, yaw_s)
    corners = deck_points(ship_pos, r_ship, p.corners_ship_m)

    # --- camera and features (virtual plane, (12), (14)) ----------------------------------
    points_v = corners - position  # virtual frame: inertial axes, origin at the camera
    image_u, image_n = project_points(points_v, p.focal_length_m)
    q_true = image_features(image_u, image_n, p.focal_length_m, p.desired_depth_m,
                            p.desired_area_m2)
    q_meas = q_true.copy()
    q_meas[0] += held[H_FEATURE_NOISE]
    q_meas[1] += held[H_FEATURE_NOISE + 1]

    # --- translational controller (23)-(28) and estimator (29)-(33) -----------------------
    delta1 = error_variable(q_meas, p.q_d, zeta1, zeta2)
    zeta2_dot = zeta2_rate(rho, delta1, p.k_gamma)
    phi = chebyshev_basis(zeta1, zeta2)
    dphi = chebyshev_basis_rate(zeta1, zeta1_dot, zeta2, zeta2_dot)
    w_hat = weight_estimate(w_m, w_n, zeta2_dot, phi, p.chi, p.k_gamma, p.sigma) + w_offset
    for r in range(3):
        if frozen[r] > 0.0:
            w_hat[r, :] = w_hold[r, :]
    w_now[:, :] = w_hat
    d_hat, d_hat_raw = disturbance_estimate(w_hat, phi, p.theta_d)
    u_nominal = control_input(zeta1, zeta1_dot, d_hat, p.gravity, p.k_alpha, p.k_beta,
                              p.k_m, p.k_n)

    # --- velocity observer (65) -----------------------------------------------------------
    v_a_hat, q_tilde = velocity_estimate(q_meas, q_hat, v_o, p.lambda1)

    # --- visibility safety filter (60)-(66) -----------------------------------------------
    worst = worst_point(image_u, image_n)
    u_w = image_u[worst]
    n_w = image_n[worst]
    depth = q_meas[2]
    h = barrier_value(u_w, n_w, p.fov_radius_m)
    l_row = barrier_gradient(u_w, n_w, depth, p.focal_length_m)
    v_a = velocity - ship_vel
    if p.safety_enabled:
        l_dot_row = barrier_gradient_rate(u_w, n_w, depth, v_a_hat, p.focal_length_m)
        bound = barrier_bound(h, l_row, l_dot_row, v_a_hat, d_hat, p.gravity, p.k1, p.k2)
        u_applied, qp_active = project_halfspace(u_nominal, l_row, bound)
        lhs = l_row @ u_applied
    else:
        bound = np.nan
        lhs = np.nan
        u_applied = u_nominal.copy()
        qp_active = False
    thrust_demand = thrust_from_input(u_applied, p.mass_kg)

    # --- attitude: extraction (46), filter (49), rates (47)-(48), torque (52), law (53) ----
    q_c = command_attitude(u_applied)
    q_c_ddot = command_filter_rate(filter_x1, filter_x2, q_c, p.filter_damping,
                                   p.filter_frequency_radps)
    omega_c, omega_c_dot = desired_rates(q_c, filter_x2, q_c_ddot)
    euler = euler_zyx_from_quat(quaternion)
    q_meas_att = quat_from_euler_zyx(
        euler[0] + held[H_ATTITUDE_NOISE + 2],
        euler[1] + held[H_ATTITUDE_NOISE + 1],
        euler[2] + held[H_ATTITUDE_NOISE],
    )
    q_e, r_e = attitude_error(q_c, q_meas_att)
    torque_demand, s2 = attitude_torque(q_e, r_e, omega, omega_c, omega_c_dot, d_tau_hat,
                                        p.inertia, p.beta, p.k_s, p.varpi)

    # --- actuators and plant (11) ---------------------------------------------------------
    thrust, torque, saturated = saturate_actuators(thrust_demand, torque_demand,
                                                   p.thrust_max_n, p.torque_max_nm)
    d_t, d_tau = disturbances(tau, p)
    pos_dot, vel_dot, quat_dot, omega_dot = rigid_body_rates(
        velocity, quaternion, omega, thrust, torque, d_t, d_tau, p.mass_kg, p.inertia, p.gravity
    )

    # --- derivative ------------------------------------------------------------------------
    xdot[X_POSITION:X_POSITION + 3] = pos_dot
    xdot[X_VELOCITY:X_VELOCITY + 3] = vel_dot
    xdot[X_QUATERNION:X_QUATERNION + 4] = quat_dot
    xdot[X_OMEGA:X_OMEGA + 3] = omega_dot
    xdot[X_ZETA1:X_ZETA1 + 3] = zeta1_dot
    xdot[X_ZETA1_DOT:X_ZETA1_DOT + 3] = zeta1_acceleration(
        zeta1, zeta1_dot, zeta2, zeta2_dot, p.k_alpha, p.k_beta, p.k_m, p.k_n, p.l1, p.l2
    )
    xdot[X_ZETA2:X_ZETA2 + 3] = zeta2_dot
    xdot[X_RHO:X_RHO + 3] = rho_rate(delta1, zeta2, zeta2_dot, p.alpha, p.k_gamma, p.l1, p.l2)
    m_dot = weight_integral_rate(zeta2, zeta2_dot, delta1, phi, dphi, p.alpha, p.l1, p.l2)
    n_dot = w_hat.copy()
    for r in range(3):
        if frozen[r] > 0.0:
            m_dot[r, :] = 0.0
            n_dot[r, :] = 0.0
    xdot[X_W_M:X_W_M + 3 * N_BASIS] = m_dot.ravel()
    xdot[X_W_N:X_W_N + 3 * N_BASIS] = n_dot.ravel()
    xdot[X_FILTER_X1:X_FILTER_X1 + 4] = filter_x2
    xdot[X_FILTER_X2:X_FILTER_X2 + 4] = q_c_ddot
    xdot[X_D_TAU_HAT:X_D_TAU_HAT + 3] = adaptive_bound_rate(s2, d_tau_hat, p.gamma, p.beta,
                                                            p.k_d, p.varpi)
    q_hat_dot, v_o_dot = observer_rates(q_tilde, v_a_hat, u_applied, d_hat, p.gravity,
                                        p.lambda1, p.lambda2)
    xdot[X_Q_HAT:X_Q_HAT + 3] = q_hat_dot
    xdot[X_V_O:X_V_O + 3] = v_o_dot

    # --- logged signals ------------------------------------------------------------------
    y[Y_TIME] = tau
    y[Y_POSITION:Y_POSITION + 3] = position
    y[Y_VELOCITY:Y_VELOCITY + 3] = velocity
    y[Y_QUATERNION:Y_QUATERNION + 4] = quaternion
    y[Y_OMEGA:Y_OMEGA + 3] = omega
    y[Y_SHIP_POSITION:Y_SHIP_POSITION + 3] = ship_pos
    y[Y_SHIP_VELOCITY:Y_SHIP_VELOCITY + 3] = ship_vel
    y[Y_SHIP_ACCELERATION:Y_SHIP_ACCELERATION + 3] = ship_acc
    y[Y_SHIP_EULER] = roll_s
    y[Y_SHIP_EULER + 1] = pitch_s
    y[Y_SHIP_EULER + 2] = yaw_s
    y[Y_FEATURE:Y_FEATURE + 3] = q_true
    y[Y_FEATURE_MEASURED:Y_FEATURE_MEASURED + 3] = q_meas
    y[Y_FEATURE_ERROR:Y_FEATURE_ERROR + 3] = q_true - p.q_d
    y[Y_ZETA1:Y_ZETA1 + 3] = zeta1
    y[Y_ZETA1_DOT:Y_ZETA1_DOT + 3] = zeta1_dot
    y[Y_ZETA2:Y_ZETA2 + 3] = zeta2
    y[Y_ZETA2_DOT:Y_ZETA2_DOT + 3] = zeta2_dot
    y[Y_DELTA1:Y_DELTA1 + 3] = delta1
    y[Y_D_HAT:Y_D_HAT + 3] = d_hat
    y[Y_D_HAT_RAW:Y_D_HAT_RAW + 3] = d_hat_raw
    y[Y_D_TRUE:Y_D_TRUE + 3] = ship_acc - d_t
    y[Y_V_A:Y_V_A + 3] = v_a
    y[Y_V_A_HAT:Y_V_A_HAT + 3] = v_a_hat
    y[Y_U_NOMINAL:Y_U_NOMINAL + 3] = u_nominal
    y[Y_U_APPLIED:Y_U_APPLIED + 3] = u_applied
    y[Y_THRUST_DEMAND] = thrust_demand
    y[Y_THRUST] = thrust
    y[Y_TORQUE_DEMAND:Y_TORQUE_DEMAND + 3] = torque_demand
    y[Y_TORQUE:Y_TORQUE + 3] = torque
    y[Y_QUATERNION_CMD:Y_QUATERNION_CMD + 4] = q_c
    y[Y_QUATERNION_FILTERED:Y_QUATERNION_FILTERED + 4] = filter_x1
    y[Y_QUATERNION_MEASURED:Y_QUATERNION_MEASURED + 4] = q_meas_att
    y[Y_OMEGA_CMD:Y_OMEGA_CMD + 3] = omega_c
    y[Y_D_TAU_HAT:Y_D_TAU_HAT + 3] = d_tau_hat
    y[Y_D_T:Y_D_T + 3] = d_t
    y[Y_D_TAU:Y_D_TAU + 3] = d_tau
    y[Y_IMAGE_U:Y_IMAGE_U + 4] = image_u
    y[Y_IMAGE_N:Y_IMAGE_N + 4] = image_n
    y[Y_H] = h
    y[Y_H_DOT] = l_row @ v_a
    y[Y_WORST_POINT] = worst
    y[Y_BARRIER_BOUND] = bound
    y[Y_BARRIER_LHS] = lhs
    y[Y_QP_ACTIVE] = 1.0 if qp_active else 0.0
    y[Y_SATURATED] = 1.0 if saturated else 0.0
    gear = position + p.desired_depth_m * rotation_matrix(quaternion)[:, 2]
    deck_normal = r_ship[:, 2]
    y[Y_GEAR_HEIGHT] = -(deck_normal @ (gear - ship_pos))
    y[Y_MIN_DEPTH] = points_v[:, 2].min()
    y[Y_FROZEN_ROWS] = frozen.sum()


@njit(cache=True)
def _update_freeze(frozen, w_hold, w_offset, w_now, d_hat_raw, theta_d) -> bool:
    """Literal freeze branch of (30): freeze row i while ``|(W_hat Phi)_i| >= Theta_i``; on
    release, offset the realisation so that ``W_hat`` stays continuous. Returns True on a change."""
    changed = False
    for r in range(3):
        if frozen[r] == 0.0 and abs(d_hat_raw[r]) >= theta_d[r]:
            frozen[r] = 1.0
            w_hold[r, :] = w_now[r, :]
            changed = True
        elif frozen[r] > 0.0 and abs(d_hat_raw[r]) < theta_d[r]:
            frozen[r] = 0.0
            changed = True
    return changed


@njit(cache=True)
def _release_offsets(frozen_before, frozen, w_hold, w_offset, w_now_unfrozen):
    for r in range(3):
        if frozen_before[r] > 0.0 and frozen[r] == 0.0:
            w_offset[r, :] += w_hold[r, :] - w_now_unfrozen[r, :]


@njit(cache=True)
def _finite(v: np.ndarray) -> bool:
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            return False
    return True


@njit(cache=True)
def integrate(x0, noise, p, dt, n_steps, stop_at_contact, log):
    """Classical RK4 over the whole closed loop with noise held over each step.

    Parameters
    ----------
    x0 : ndarray, shape (STATE_SIZE,)
        Initial packed state.
    noise : ndarray, shape (n_steps + 1, HELD_SIZE)
        Per-step noise samples.
    p : LoopParams
    dt : float
        Step (s).
    n_steps : int
    stop_at_contact : bool
        End the run when the gear meets the deck.
    log : ndarray, shape (n_steps + 1, SIGNAL_SIZE)
        Output: one row of signals per step (rows past the last logged one are left as given).

    Returns
    -------
    n_logged : int
        Rows of ``log`` filled.
    code : int
        RUN_COMPLETED, RUN_LANDED, RUN_DIVERGED or RUN_TARGET_LOST.
    x : ndarray
        Final state.
    """
    n_x = x0.shape[0]
    x = x0.copy()
    k1 = np.empty(n_x)
    k2 = np.empty(n_x)
    k3 = np.empty(n_x)
    k4 = np.empty(n_x)
    stage = np.empty(n_x)
    y = np.empty(SIGNAL_SIZE)
    y_scratch = np.empty(SIGNAL_SIZE)
    frozen = np.zeros(3)
    frozen_before = np.zeros(3)
    w_hold = np.zeros((3, N_BASIS))
    w_offset = np.zeros((3, N_BASIS))
    w_now = np.zeros((3, N_BASIS))
    w_scratch = np.zeros((3, N_BASIS))
    no_freeze = np.zeros(3)
    code = RUN_COMPLETED
    gear_prev = np.inf
    for k in range(n_steps + 1):
        tau = k * dt
        held = noise[k]
        closed_loop_rates(tau, x, held, frozen, w_hold, w_offset, p, k1, y, w_now)
        if p.freeze_rule:
            frozen_before[:] = frozen
            if _update_freeze(frozen, w_hold, w_offset, w_now, y[Y_D_HAT_RAW:Y_D_HAT_RAW + 3],
                              p.theta_d):
                closed_loop_rates(tau, x, held, no_freeze, w_hold, w_offset, p, k2, y_scratch,
                                  w_scratch)
                _release_offsets(frozen_before, frozen, w_hold, w_offset, w_scratch)
                closed_loop_rates(tau, x, held, frozen, w_hold, w_offset, p, k1, y, w_now)
        log[k, :] = y
        # outcomes, judged on the state just logged
        if not (_finite(x) and _finite(k1)):
            code = RUN_DIVERGED
            return k + 1, code, x
        rel = y[Y_POSITION:Y_POSITION + 3] - y[Y_SHIP_POSITION:Y_SHIP_POSITION + 3]
        if np.sqrt(rel @ rel) > p.divergence_distance_m or np.max(
                np.abs(x[X_OMEGA:X_OMEGA + 3])) > p.divergence_rate_radps:
            code = RUN_DIVERGED
            return k + 1, code, x
        if y[Y_MIN_DEPTH] <= 1e-3 or (p.stop_when_target_lost and y[Y_H] < 0.0):
            code = RUN_TARGET_LOST
            return k + 1, code, x
        gear = y[Y_GEAR_HEIGHT]
        if stop_at_contact and gear <= 0.0 < gear_prev:
            code = RUN_LANDED
            return k + 1, code, x
        gear_prev = gear
        if k == n_steps:
            break
        # RK4 stages, noise and discrete logic held
        for i in range(n_x):
            stage[i] = x[i] + 0.5 * dt * k1[i]
        closed_loop_rates(tau + 0.5 * dt, stage, held, frozen, w_hold, w_offset, p, k2,
                          y_scratch, w_scratch)
        for i in range(n_x):
            stage[i] = x[i] + 0.5 * dt * k2[i]
        closed_loop_rates(tau + 0.5 * dt, stage, held, frozen, w_hold, w_offset, p, k3,
                          y_scratch, w_scratch)
        for i in range(n_x):
            stage[i] = x[i] + dt * k3[i]
        closed_loop_rates(tau + dt, stage, held, frozen, w_hold, w_offset, p, k4,
                          y_scratch, w_scratch)
        for i in range(n_x):
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        qn = np.sqrt(x[X_QUATERNION] ** 2 + x[X_QUATERNION + 1] ** 2
                     + x[X_QUATERNION + 2] ** 2 + x[X_QUATERNION + 3] ** 2)
        for i in range(4):
            x[X_QUATERNION + i] /= qn
    return n_steps + 1, code, x
