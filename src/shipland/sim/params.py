"""Flat, typed parameters of the compiled closed loop, built once from a validated scenario."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shipland.config.schema import ScenarioConfig
from shipland.control.limits import inner_ball, thrust_tilt_rows_into
from shipland.control.observer import filtered_observer_gains
from shipland.ship.motion import sinusoid_tables, square_corners
from shipland.sim.integrator import sampler_capacity
from shipland.vision.camera import desired_area
from shipland.vision.strapdown import camera_tilt_rotation


class LoopParams(NamedTuple):
    """Every number the closed loop uses, with units in the names where they have one."""

    t0_s: float
    mass_kg: float
    inertia: np.ndarray  # (3,) kg m^2
    gravity: float
    thrust_max_n: float
    torque_max_nm: float
    focal_length_m: float
    fov_radius_m: float
    desired_depth_m: float
    desired_area_m2: float
    q_d: np.ndarray  # (3,) m
    corners_ship_m: np.ndarray  # (4, 3) m
    ship_drift_mps: np.ndarray  # (3,)
    ship_amps: np.ndarray  # (5, K)
    ship_freqs: np.ndarray  # (5, K)
    ship_phases: np.ndarray  # (5, K)
    ship_yaw_bearing: bool
    force_scale: float  # 1 (acceleration) or 1/m (newton), times disturbance.scale
    force_sin_amp: np.ndarray
    force_sin_freq: np.ndarray
    force_cos_amp: np.ndarray
    force_cos_freq: np.ndarray
    torque_bias_nm: np.ndarray
    torque_sin_amp: np.ndarray
    torque_sin_freq: np.ndarray
    torque_cos_amp: np.ndarray
    torque_cos_freq: np.ndarray
    torque_scale: float
    alpha: float
    k_alpha: float
    k_beta: float
    k_m: float
    k_n: float
    k_gamma: float
    command_compensation: bool
    l1: float
    l2: float
    chi: float
    sigma: float
    theta_d: np.ndarray  # (3,) m/s^2
    freeze_rule: bool
    filter_damping: float
    filter_frequency_radps: float
    beta: float
    gamma: float
    k_s: float
    k_d: float
    varpi: float
    lambda1: float
    lambda2: float
    observer_filtered_features: bool
    observer_measured_thrust: bool
    observer_models_filter: bool  # filter-aware observer (needs feature_filter_tau_s > 0)
    observer_gains: np.ndarray  # (3,) l_f (1/s), l_q (1/s), l_v (1/s^2) of that observer
    safety_enabled: bool
    k1: float
    k2: float
    safety_margin_m: float
    strapdown: bool
    r_bc: np.ndarray  # (3, 3) camera to body
    r_c_m: np.ndarray  # (3,) camera position in body axes
    fov_rectangle: bool
    fov_half_widths_m: np.ndarray  # (2,)
    feature_filter_tau_s: float
    zeta1_scale: float
    zeta2_scale: float
    bounded_inputs: bool
    track_filtered_command: bool
    limit_command: bool
    max_tilt_tan: float
    every_point: bool  # safety.rows == "every_point": the QP with a row per point
    slack_weight: float
    per_row_slack: bool
    limit_rows: np.ndarray  # (K, 3) polyhedral thrust and tilt rows, K = 0 without limits
    limit_bounds: np.ndarray  # (K,) m/s^2
    limit_ball: np.ndarray  # (4,) ball inside those rows (control.limits.inner_ball): rebuild
    # it with them
    descent_enabled: bool
    descent_gate_min_m: float
    descent_gate_slope: float
    descent_rate_min_mps: float
    descent_rate_max_mps: float
    descent_rate_gain: float
    descent_overshoot_m: float
    descent_feed_forward: bool
    stop_when_target_lost: bool
    camera_sampled: bool  # camera.frame_rate_hz set: frames held between captures
    frame_period_s: float  # 1 / camera.frame_rate_hz (0 when not sampled)
    camera_latency_s: float
    frame_queue_size: int  # frames that can wait for their release at once
    divergence_distance_m: float
    divergence_rate_radps: float


def _vec(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).copy()


def polyhedral_limits(cfg: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    """Hard rows ``A U <= b`` (m/s^2) of the QP filter: a polyhedron inside the thrust ball
    ``||U|| <= T_max / m`` and the tilt cone of ``limits.max_tilt_deg``
    (:func:`shipland.control.limits.thrust_tilt_rows_into`); no rows unless the QP filter
    (``safety.rows = "every_point"``) and ``limits.limit_command`` are both on."""
    limits = cfg.controller.limits
    if not (limits.limit_command and cfg.controller.safety.rows == "every_point"):
        return np.zeros((0, 3)), np.zeros(0)
    count = limits.polytope_azimuths * (1 + limits.polytope_elevations)
    rows, bounds = np.zeros((count, 3)), np.zeros(count)
    thrust_tilt_rows_into(cfg.helicopter.thrust_max_n / cfg.helicopter.mass_kg,
                          math.tan(math.radians(limits.max_tilt_deg)), limits.polytope_azimuths,
                          limits.polytope_elevations, rows, bounds, 0)
    return rows, bounds


def build_params(cfg: ScenarioConfig, t0_s: float) -> LoopParams:
    """Flatten a validated :class:`ScenarioConfig` for the compiled loop.

    Parameters
    ----------
    cfg : ScenarioConfig
    t0_s : float
        Switching time of the landing phase (s): roll and pitch use ``t0 + tau``.
    """
    heli, cam, dist, ctl = cfg.helicopter, cfg.camera, cfg.disturbance, cfg.controller
    frame_period_s = 0.0 if cam.frame_rate_hz is None else 1.0 / cam.frame_rate_hz
    amps, freqs, phases = sinusoid_tables(cfg.ship)
    force_scale = dist.scale * (1.0 / heli.mass_kg if dist.force_units == "newton" else 1.0)
    limit_rows, limit_bounds = polyhedral_limits(cfg)
    tau_s = cam.feature_filter_time_constant_s
    models_filter = (ctl.observer.models_feature_filter and tau_s > 0.0
                     and ctl.observer.filtered_features)
    return LoopParams(
        t0_s=float(t0_s),
        mass_kg=heli.mass_kg,
        inertia=_vec(heli.inertia_kgm2),
        gravity=heli.gravity_mps2,
        thrust_max_n=heli.thrust_max_n,
        torque_max_nm=heli.torque_max_nm,
        focal_length_m=cam.focal_length_m,
        fov_radius_m=cam.fov_radius_m,
        desired_depth_m=cam.desired_depth_m,
        desired_area_m2=desired_area(cfg.target.half_side_m, cam.focal_length_m,
                                     cam.desired_depth_m),
        q_d=np.array([0.0, 0.0, cam.desired_depth_m]),
        corners_ship_m=square_corners(cfg.target.half_side_m),
        ship_drift_mps=_vec(cfg.ship.drift_mps),
        ship_amps=amps,
        ship_freqs=freqs,
        ship_phases=phases,
        ship_yaw_bearing=cfg.ship.yaw == "bearing",
        force_scale=force_scale,
        force_sin_amp=_vec(dist.force_sin_amplitude),
        force_sin_freq=_vec(dist.force_sin_frequency_radps),
        force_cos_amp=_vec(dist.force_cos_amplitude),
        force_cos_freq=_vec(dist.force_cos_frequency_radps),
        torque_bias_nm=_vec(dist.torque_bias_nm),
        torque_sin_amp=_vec(dist.torque_sin_amplitude_nm),
        torque_sin_freq=_vec(dist.torque_sin_frequency_radps),
        torque_cos_amp=_vec(dist.torque_cos_amplitude_nm),
        torque_cos_freq=_vec(dist.torque_cos_frequency_radps),
        torque_scale=dist.scale,
        alpha=ctl.translational.alpha,
        k_alpha=ctl.translational.k_alpha,
        k_beta=ctl.translational.k_beta,
        k_m=ctl.translational.k_m,
        k_n=ctl.translational.k_n,
        k_gamma=ctl.translational.k_gamma,
        command_compensation=ctl.translational.command_compensation,
        l1=ctl.translational.l1,
        l2=ctl.translational.l2,
        chi=ctl.estimator.chi,
        sigma=ctl.estimator.sigma,
        theta_d=_vec(ctl.estimator.theta_d),
        freeze_rule=ctl.estimator.freeze_rule,
        filter_damping=ctl.attitude.filter_damping,
        filter_frequency_radps=ctl.attitude.filter_frequency_radps,
        beta=ctl.attitude.beta,
        gamma=ctl.attitude.gamma,
        k_s=ctl.attitude.k_s,
        k_d=ctl.attitude.k_d,
        varpi=ctl.attitude.varpi,
        lambda1=ctl.observer.lambda1,
        lambda2=ctl.observer.lambda2,
        observer_filtered_features=ctl.observer.filtered_features,
        observer_measured_thrust=ctl.observer.measured_thrust_direction,
        observer_models_filter=models_filter,
        observer_gains=np.array(filtered_observer_gains(ctl.observer.lambda1, tau_s)
                                if models_filter else (0.0, 0.0, 0.0)),
        safety_enabled=ctl.safety.enabled,
        k1=ctl.safety.k1,
        k2=ctl.safety.k2,
        safety_margin_m=ctl.safety.margin_m,
        strapdown=cam.model == "strapdown",
        r_bc=camera_tilt_rotation(math.radians(cam.tilt_deg)),
        r_c_m=_vec(cam.mount_offset_m),
        fov_rectangle=cam.fov_shape == "rectangle",
        fov_half_widths_m=_vec(cam.fov_half_widths_m),
        feature_filter_tau_s=cam.feature_filter_time_constant_s,
        zeta1_scale=ctl.estimator.zeta1_scale_m,
        zeta2_scale=ctl.estimator.zeta2_scale_m,
        bounded_inputs=ctl.estimator.bounded_inputs,
        track_filtered_command=ctl.attitude.track_filtered_command,
        limit_command=ctl.limits.limit_command,
        max_tilt_tan=math.tan(math.radians(ctl.limits.max_tilt_deg)),
        every_point=ctl.safety.rows == "every_point",
        slack_weight=ctl.safety.slack_weight,
        per_row_slack=ctl.safety.slack == "per_row",
        limit_rows=limit_rows,
        limit_bounds=limit_bounds,
        limit_ball=inner_ball(limit_rows, limit_bounds),
        descent_enabled=ctl.descent.enabled,
        descent_gate_min_m=ctl.descent.gate_min_m,
        descent_gate_slope=ctl.descent.gate_slope,
        descent_rate_min_mps=ctl.descent.rate_min_mps,
        descent_rate_max_mps=ctl.descent.rate_max_mps,
        descent_rate_gain=ctl.descent.rate_gain,
        descent_overshoot_m=ctl.descent.overshoot_m,
        descent_feed_forward=ctl.descent.feed_forward,
        stop_when_target_lost=cam.stop_when_target_lost,
        camera_sampled=cam.frame_rate_hz is not None,
        frame_period_s=frame_period_s,
        camera_latency_s=cam.latency_s,
        frame_queue_size=sampler_capacity(frame_period_s or 1.0, cam.latency_s),
        divergence_distance_m=cfg.simulation.divergence_distance_m,
        divergence_rate_radps=cfg.simulation.divergence_rate_radps,
    )
