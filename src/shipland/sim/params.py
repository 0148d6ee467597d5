"""Typed parameters of the compiled closed loop, built once from a validated scenario.

:class:`LoopParams` is nested like the scenario schema: ``p.safety.k1`` is
``controller.safety.k1``, ``p.helicopter.mass_kg`` is ``helicopter.mass_kg``; a few entries are
derived once here (the desired image area, the rows of the thrust and tilt polyhedron, the
observer's gains, the camera's mounting rotation). Each group is read by the blocks of its name
(``sim/blocks.py``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shipland.config.schema import ScenarioConfig
from shipland.control.limits import inner_ball, thrust_tilt_rows_into
from shipland.control.observer import filtered_observer_gains
from shipland.ship.deck import GRID_COLUMNS, deck_grid
from shipland.ship.motion import sinusoid_tables, square_corners
from shipland.sim.integrator import latency_in_steps, sampler_capacity
from shipland.vision.camera import desired_area
from shipland.vision.strapdown import camera_tilt_rotation
from shipland.wind.field import WindParams, wind_params


class SimulationParams(NamedTuple):
    """``simulation``: the landing phase's time origin and the divergence limits."""

    t0_s: float  # switching time: roll and pitch use t0 + tau
    divergence_distance_m: float
    divergence_rate_radps: float


class HelicopterParams(NamedTuple):
    """``helicopter``: the rigid body (11) and its actuator limits."""

    mass_kg: float
    inertia: np.ndarray  # (3,) diagonal of J, kg m^2
    gravity: float  # m/s^2
    thrust_max_n: float
    torque_max_nm: float


class CameraParams(NamedTuple):
    """``camera``: projection (12), features (14), mounting, field of view, frames."""

    focal_length_m: float
    fov_radius_m: float
    desired_depth_m: float  # z*
    desired_area_m2: float  # a* of the features at z* (14)
    strapdown: bool  # a camera fixed to the body
    r_bc: np.ndarray  # (3, 3) camera to body
    r_c_m: np.ndarray  # (3,) camera position in body axes
    fov_rectangle: bool
    fov_half_widths_m: np.ndarray  # (2,)
    feature_filter_tau_s: float  # 0: no low-pass
    stop_when_target_lost: bool
    sampled: bool  # camera.frame_rate_hz set: frames held between captures
    frame_period_s: float  # 1 / camera.frame_rate_hz (0 when not sampled)
    latency_s: float
    frame_queue_size: int  # frames that can wait for their release at once
    compensate_latency: bool  # camera.latency_compensation with a latency of a step or more
    latency_steps: int  # the latency in steps: a frame is used this many steps after capture
    compensated_latency_s: float  # latency_steps * dt (s)
    wave_off_height_m: float  # feature height q_d z of a wave-off (rendered perception)
    wave_off_climb_mps: float  # rate of its set-point's climb (m/s)


class TargetParams(NamedTuple):
    """``target``: the square of points on the deck and the set-point of the features."""

    q_d: np.ndarray  # (3,) m, [0, 0, z*]
    corners_ship_m: np.ndarray  # (4, 3) in deck axes


class ShipParams(NamedTuple):
    """``ship``: drift and sums of sines of Section V, as tables (see ship.motion); or, for a
    spectral or recorded ship, the landing phase's deck motion on a grid (``ship.deck``)."""

    drift_mps: np.ndarray  # (3,)
    amps: np.ndarray  # (5, K)
    freqs: np.ndarray  # (5, K)
    phases: np.ndarray  # (5, K)
    yaw_bearing: bool
    gridded: bool  # the deck moves as grid says (ship.model = "spectral" or "recorded")
    grid: np.ndarray  # (n, 15) ship.deck.GRID_COLUMNS at tau = j grid_dt
    grid_dt: float  # s


class DisturbanceParams(NamedTuple):
    """``disturbance``: d_t (m/s^2 after force_scale) and d_tau (N m) of Section V."""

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


class TranslationalParams(NamedTuple):
    """``controller.translational``: auxiliary systems (23)-(24) and control (28)."""

    alpha: float
    k_alpha: float
    k_beta: float
    k_m: float
    k_n: float
    k_gamma: float
    command_compensation: bool
    l1: float
    l2: float


class EstimatorParams(NamedTuple):
    """``controller.estimator``: the Chebyshev network (29)-(33)."""

    chi: float
    sigma: float
    theta_d: np.ndarray  # (3,) m/s^2
    freeze_rule: bool
    zeta1_scale: float  # m
    zeta2_scale: float  # m
    bounded_inputs: bool


class AttitudeParams(NamedTuple):
    """``controller.attitude``: command filter (49), control (52), adaptive law (53)."""

    filter_damping: float
    filter_frequency_radps: float
    beta: float
    gamma: float
    k_s: float
    k_d: float
    varpi: float
    track_filtered_command: bool
    filter_acceleration_limit: float  # bound on |X2_dot| of (49), 1/s^2 (inf: none)
    align_yaw: bool  # yaw_command "align_sensor" with a rectangular body-fixed sensor
    yaw_align_depths_m: np.ndarray  # (2,) q_z where the yaw command starts and ends turning


class ObserverParams(NamedTuple):
    """``controller.observer``: the velocity observer (65) or its filter-aware model."""

    lambda1: float
    lambda2: float
    filtered_features: bool
    measured_thrust: bool  # model input along the measured body axis
    models_filter: bool  # filter-aware observer (needs the feature low-pass)
    gains: np.ndarray  # (3,) l_f (1/s), l_q (1/s), l_v (1/s^2) of that observer


class SafetyParams(NamedTuple):
    """``controller.safety``: the visibility filter (60)-(66)."""

    enabled: bool
    k1: float
    k2: float
    margin_m: float
    every_point: bool  # safety.rows "every_point" or "commanded_attitude": the QP with a row
    # per point
    commanded_attitude: bool  # safety.rows == "commanded_attitude": rows at R_c(U)
    angle_margin_rad: float
    preview_s: float
    slack_weight: float
    per_row_slack: bool
    nominal_length: bool  # commanded_attitude: U_con at the length closest to U


class LimitsParams(NamedTuple):
    """``controller.limits``: thrust and tilt of the passed-on command."""

    limit_command: bool
    max_tilt_tan: float
    rows: np.ndarray  # (K, 3) polyhedral thrust and tilt rows, K = 0 without limits
    bounds: np.ndarray  # (K,) m/s^2
    ball: np.ndarray  # (4,) ball inside those rows (control.limits.inner_ball): rebuild it
    # with them


class DescentParams(NamedTuple):
    """``controller.descent``: the gated descent of the height set-point."""

    enabled: bool
    gate_min_m: float
    gate_slope: float
    rate_min_mps: float
    rate_max_mps: float
    rate_gain: float
    overshoot_m: float
    commit_height_m: float
    feed_forward: bool


class LoopParams(NamedTuple):
    """Every number the closed loop uses, grouped as the scenario schema is."""

    simulation: SimulationParams
    helicopter: HelicopterParams
    camera: CameraParams
    target: TargetParams
    ship: ShipParams
    disturbance: DisturbanceParams
    wind: WindParams
    translational: TranslationalParams
    estimator: EstimatorParams
    attitude: AttitudeParams
    observer: ObserverParams
    safety: SafetyParams
    limits: LimitsParams
    descent: DescentParams


def _vec(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).copy()


def _same_names(group: type[NamedTuple], section, **derived):
    """A parameter group whose fields are the schema section's fields of the same names, except
    those given in ``derived``."""
    return group(**{name: derived[name] if name in derived else getattr(section, name)
                    for name in group._fields})


def solves_qp(rows: str) -> bool:
    """Whether the visibility filter's row set (``controller.safety.rows``) is solved by the QP
    with a row per point (``every_point``, ``commanded_attitude``) rather than projected onto
    the worst point's row."""
    return rows in ("every_point", "commanded_attitude")


def polyhedral_limits(cfg: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    """Hard rows ``A U <= b`` (m/s^2) of the QP filter: a polyhedron inside the thrust ball
    ``||U|| <= T_max / m`` and the tilt cone of ``limits.max_tilt_deg``
    (:func:`shipland.control.limits.thrust_tilt_rows_into`); no rows unless the QP filter
    (``safety.rows = "every_point"`` or ``"commanded_attitude"``) and ``limits.limit_command``
    are both on."""
    limits = cfg.controller.limits
    if not (limits.limit_command
            and solves_qp(cfg.controller.safety.rows)):
        return np.zeros((0, 3)), np.zeros(0)
    count = limits.polytope_azimuths * (1 + limits.polytope_elevations)
    rows, bounds = np.zeros((count, 3)), np.zeros(count)
    thrust_tilt_rows_into(cfg.helicopter.thrust_max_n / cfg.helicopter.mass_kg,
                          math.tan(math.radians(limits.max_tilt_deg)), limits.polytope_azimuths,
                          limits.polytope_elevations, rows, bounds, 0)
    return rows, bounds


def build_params(cfg: ScenarioConfig, t0_s: float) -> LoopParams:
    """The parameters of the compiled loop for a validated :class:`ScenarioConfig`.

    Parameters
    ----------
    cfg : ScenarioConfig
    t0_s : float
        Switching time of the landing phase (s): roll and pitch use ``t0 + tau``.
    """
    heli, cam, dist, ctl = cfg.helicopter, cfg.camera, cfg.disturbance, cfg.controller
    frame_period_s = 0.0 if cam.frame_rate_hz is None else 1.0 / cam.frame_rate_hz
    latency_steps = latency_in_steps(cam.latency_s, cfg.simulation.dt_s)
    amps, freqs, phases = sinusoid_tables(cfg.ship)
    gridded = cfg.ship.model in ("spectral", "recorded")
    if gridded:
        grid, grid_dt = deck_grid(cfg, float(t0_s), cfg.simulation.duration_s)
    else:
        grid, grid_dt = np.zeros((2, GRID_COLUMNS)), 1.0
    force_scale = dist.scale * (1.0 / heli.mass_kg if dist.force_units == "newton" else 1.0)
    limit_rows, limit_bounds = polyhedral_limits(cfg)
    tau_s = cam.feature_filter_time_constant_s
    models_filter = (ctl.observer.models_feature_filter and tau_s > 0.0
                     and ctl.observer.filtered_features)
    return LoopParams(
        simulation=_same_names(SimulationParams, cfg.simulation, t0_s=float(t0_s)),
        helicopter=HelicopterParams(
            mass_kg=heli.mass_kg,
            inertia=_vec(heli.inertia_kgm2),
            gravity=heli.gravity_mps2,
            thrust_max_n=heli.thrust_max_n,
            torque_max_nm=heli.torque_max_nm,
        ),
        camera=CameraParams(
            focal_length_m=cam.focal_length_m,
            fov_radius_m=cam.fov_radius_m,
            desired_depth_m=cam.desired_depth_m,
            desired_area_m2=desired_area(cfg.target.half_side_m, cam.focal_length_m,
                                         cam.desired_depth_m),
            strapdown=cam.model == "strapdown",
            r_bc=camera_tilt_rotation(math.radians(cam.tilt_deg)),
            r_c_m=_vec(cam.mount_offset_m),
            fov_rectangle=cam.fov_shape == "rectangle",
            fov_half_widths_m=_vec(cam.fov_half_widths_m),
            feature_filter_tau_s=cam.feature_filter_time_constant_s,
            stop_when_target_lost=cam.stop_when_target_lost,
            sampled=cam.frame_rate_hz is not None,
            frame_period_s=frame_period_s,
            latency_s=cam.latency_s,
            frame_queue_size=sampler_capacity(frame_period_s or 1.0, cam.latency_s),
            compensate_latency=cam.latency_compensation and latency_steps > 0,
            latency_steps=latency_steps,
            compensated_latency_s=latency_steps * cfg.simulation.dt_s,
            wave_off_height_m=cam.rendered.wave_off_height_m,
            wave_off_climb_mps=cam.rendered.wave_off_climb_rate_mps,
        ),
        target=TargetParams(
            q_d=np.array([0.0, 0.0, cam.desired_depth_m]),
            corners_ship_m=square_corners(cfg.target.half_side_m),
        ),
        ship=ShipParams(
            drift_mps=_vec(cfg.ship.drift_mps),
            amps=amps,
            freqs=freqs,
            phases=phases,
            yaw_bearing=cfg.ship.yaw == "bearing",
            gridded=gridded,
            grid=grid,
            grid_dt=grid_dt,
        ),
        disturbance=DisturbanceParams(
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
        ),
        wind=wind_params(cfg, cfg.simulation.duration_s),
        translational=_same_names(TranslationalParams, ctl.translational),
        estimator=EstimatorParams(
            chi=ctl.estimator.chi,
            sigma=ctl.estimator.sigma,
            theta_d=_vec(ctl.estimator.theta_d),
            freeze_rule=ctl.estimator.freeze_rule,
            zeta1_scale=ctl.estimator.zeta1_scale_m,
            zeta2_scale=ctl.estimator.zeta2_scale_m,
            bounded_inputs=ctl.estimator.bounded_inputs,
        ),
        attitude=_same_names(
            AttitudeParams, ctl.attitude,
            filter_acceleration_limit=(math.inf if ctl.attitude.filter_acceleration_limit is None
                                       else ctl.attitude.filter_acceleration_limit),
            align_yaw=(ctl.attitude.yaw_command == "align_sensor" and cam.model == "strapdown"
                       and cam.fov_shape == "rectangle"),
            yaw_align_depths_m=_vec(ctl.attitude.yaw_align_depths_m)),
        observer=ObserverParams(
            lambda1=ctl.observer.lambda1,
            lambda2=ctl.observer.lambda2,
            filtered_features=ctl.observer.filtered_features,
            measured_thrust=ctl.observer.measured_thrust_direction,
            models_filter=models_filter,
            gains=np.array(filtered_observer_gains(ctl.observer.lambda1, tau_s)
                           if models_filter else (0.0, 0.0, 0.0)),
        ),
        safety=_same_names(SafetyParams, ctl.safety,
                           every_point=solves_qp(ctl.safety.rows),
                           commanded_attitude=ctl.safety.rows == "commanded_attitude",
                           angle_margin_rad=math.radians(ctl.safety.angle_margin_deg),
                           per_row_slack=ctl.safety.slack == "per_row"),
        limits=LimitsParams(
            limit_command=ctl.limits.limit_command,
            max_tilt_tan=math.tan(math.radians(ctl.limits.max_tilt_deg)),
            rows=limit_rows,
            bounds=limit_bounds,
            ball=inner_ball(limit_rows, limit_bounds),
        ),
        descent=_same_names(DescentParams, ctl.descent),
    )
