"""``simulate``: one landing from a scenario, the Python face of ``shipland run``."""

from __future__ import annotations

import os
import time as _time
from pathlib import Path
from typing import Any

import numpy as np

from shipland.config.loader import ConfigError, load_scenario
from shipland.config.schema import ScenarioConfig
from shipland.frames.quaternion import quat_from_euler_zyx
from shipland.jit import compile_notice
from shipland.jsonio import finite_or_none
from shipland.metadata import __version__
from shipland.sim.blocks import Scratch
from shipland.sim.integrator import (
    MIN_DEPTH_M,
    RUN_DIVERGED,
    RUN_FRAME_DUE,
    RUN_RAN_AWAY,
    RUN_SPUN_UP,
    RUN_TARGET_BEHIND,
    RUN_TARGET_LOST,
    integrate,
    integrate_from,
    make_carry,
    queue_frame,
)
from shipland.sim.layout import (
    HELD_SIZE,
    SIGNAL_FIELDS,
    SIGNAL_SIZE,
    SIGNAL_SLICES,
    STATE_SIZE,
    STATE_SLICES,
)
from shipland.sim.noise import step_noise
from shipland.sim.params import LoopParams, build_params
from shipland.sim.result import RunStatus, SimResult

#: How a failed run ended, by the compiled loop's code: its status and the reason given.
END_REASONS = {
    RUN_DIVERGED: (RunStatus.DIVERGED, "the state became non-finite"),
    RUN_RAN_AWAY: (RunStatus.DIVERGED, "the helicopter ran away from the deck "
                                       "(simulation.divergence_distance_m)"),
    RUN_SPUN_UP: (RunStatus.DIVERGED, "a body rate exceeded simulation.divergence_rate_radps"),
    RUN_TARGET_LOST: (RunStatus.TARGET_LOST, "a target point left the camera's view"),
    RUN_TARGET_BEHIND: (RunStatus.TARGET_LOST,
                        f"a target point is at or behind the camera (depth <= "
                        f"{MIN_DEPTH_M * 1e3:g} mm)"),
}
#: Share of the available memory a run may plan to use for its log and noise arrays.
MEMORY_SHARE = 0.8


def available_memory_bytes() -> int | None:
    """Memory this machine can still give (``MemAvailable`` of /proc/meminfo), or None."""
    try:
        with open("/proc/meminfo") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _gib(n_bytes: float) -> str:
    return f"{n_bytes / 2**30:.3g} GiB"


def check_run_size(n_steps: int, log_every: int, available: int | None) -> None:
    """Refuse, before anything is allocated, a run whose log and noise arrays would not fit.

    Raises
    ------
    ConfigError
        With the estimate and the way out (a log stride, a longer step, a shorter run).
    """
    log_rows = n_steps // log_every + 2
    need = 8 * (log_rows * SIGNAL_SIZE + (n_steps + 1) * HELD_SIZE)
    if available is None or need <= MEMORY_SHARE * available:
        return
    hint = ("raise simulation.log_period_s (e.g. 0.01 logs every 10 ms), "
            if log_every * 10 <= n_steps else "")
    raise ConfigError(
        f"simulation: {n_steps} steps need {_gib(need)} for the log and the noise samples, more "
        f"than the {_gib(MEMORY_SHARE * available)} this machine can give; {hint}raise "
        "simulation.dt_s or shorten simulation.duration_s")


def initial_state(cfg: ScenarioConfig, params: LoopParams, first_noise: np.ndarray) -> np.ndarray:
    """Packed initial state (docs/paper-corrections.md §3 and §6-§8).

    Helicopter from the scenario; ``zeta1(0) = q(0) - q_d`` (measured), ``zeta1_dot = zeta2 =
    rho = 0``, ``M = N = 0``; command filter ``X1(0) = Q_c(0)``, ``X2(0) = 0``;
    ``d_tau_hat(0) = 0``; observer ``q_hat(0) = q_f_hat(0) = q(0)``, ``v_o(0) = 0``.
    """
    heli = cfg.helicopter
    x = np.zeros(STATE_SIZE)
    x[STATE_SLICES["position"]] = heli.initial_position_m
    x[STATE_SLICES["velocity"]] = heli.initial_velocity_mps
    yaw, pitch, roll = np.radians(heli.initial_euler_zyx_deg)
    x[STATE_SLICES["quaternion"]] = quat_from_euler_zyx(yaw, pitch, roll)
    x[STATE_SLICES["omega"]] = heli.initial_angular_velocity_radps
    # the camera block at tau = 0 (a sampled camera's first frame): q(0), measured
    q0 = first_evaluation(x, first_noise, params, cfg.simulation.dt_s).q_meas.copy()
    x[STATE_SLICES["feature_filtered"]] = q0
    q_d0 = params.target.q_d.copy()
    if params.descent.enabled:  # the height set-point starts at the initial height
        q_d0[2] = q0[2]
        x[STATE_SLICES["descent_ref"]] = q0[2]
    x[STATE_SLICES["zeta1"]] = q0 - q_d0
    x[STATE_SLICES["q_hat"]] = q0
    x[STATE_SLICES["q_f_hat"]] = q0
    # The command filter starts at the attitude command Q_c(0) that the extraction (46) of one
    # evaluation of the loop gives on this state: the blocks before it do not read the filter's
    # own state (a unit quaternion here until it is replaced).
    x[STATE_SLICES["filter_x1"]] = (1.0, 0.0, 0.0, 0.0)
    x[STATE_SLICES["filter_x1"]] = first_evaluation(x, first_noise, params,
                                                    cfg.simulation.dt_s).q_c
    return x


def first_evaluation(x: np.ndarray, first_noise: np.ndarray, params: LoopParams,
                     dt_s: float) -> Scratch:
    """The work arrays after the integrator's first evaluation of the closed loop on ``x`` at
    tau = 0 (with a sampled camera's first frame), ``x`` left as it is: a run of no steps.

    Going through the integrator keeps the closed loop a compiled-only function (no Python
    entry point to compile for its tuples of parameters and work arrays)."""
    carry = make_carry(x, params)
    log = np.empty((2, SIGNAL_SIZE))
    integrate_from(carry, np.ascontiguousarray(first_noise[None, :]), params, dt_s, 0, False,
                   log, 1, False)
    return carry.s


def resolve_t0(cfg: ScenarioConfig, *, full_prediction: bool = True):
    """Switching time: ``simulation.t0_s`` if set (``fixed``), else from the ship-motion
    predictor (``predicted``; ``full_prediction=False`` skips the pitch fits that cannot change
    ``t0``). Returns ``(t0_s or None, source, prediction or None)``."""
    if cfg.simulation.t0_s is not None:
        return cfg.simulation.t0_s, "fixed", None
    from shipland.prediction.schedule import predict_landing_window

    prediction = predict_landing_window(cfg, decision_only=not full_prediction)
    return prediction.t0_s, "predicted", prediction


def simulate(
    scenario: str | Path | ScenarioConfig = "A",
    *,
    overrides: dict[str, Any] | None = None,
    stop_at_contact: bool | None = None,
    full_prediction: bool = True,
    keep_frames: bool = False,
) -> SimResult:
    """Simulate one landing phase of a scenario.

    Parameters
    ----------
    scenario : str, Path or ScenarioConfig
        ``"A"``, ``"B"``, a TOML file, or a validated configuration.
    overrides : dict, optional
        Dotted field names to values (as ``--set``), e.g. ``{"simulation.t0_s": 95.0}``.
    stop_at_contact : bool, optional
        End the run when the gear meets the deck. Default: the profile's rule (``paper``
        regulates for the whole duration and records the first contact, docs/paper-corrections.md
        §12).
    full_prediction : bool
        With a predicted ``t0``, fit and forecast both roll and pitch in every cycle (the
        forecasts that ``shipland run`` writes and plots). False fits pitch only where the roll
        window passes, as (21) needs both: the same ``t0`` and landing for about half the
        predictor's work (campaigns); the skipped cycles have no pitch fields.
    keep_frames : bool
        With a rendered camera, keep every frame at half size (``SimResult.video_frames``, for
        the video of ``shipland run``); otherwise only the contact sheet's twelve.

    Returns
    -------
    SimResult
    """
    wall_start = _time.perf_counter()
    cfg = load_scenario(scenario, overrides)
    sim = cfg.simulation
    if cfg.camera.perception == "rendered":  # named before anything is computed
        from shipland.metadata import require

        require("cv2", "vision", "camera.perception = \"rendered\"")
    t0_s, t0_source, prediction = resolve_t0(cfg, full_prediction=full_prediction)
    if t0_s is None:
        return _no_window_result(cfg, prediction, wall_start)
    cfg = cfg.model_copy(update={"simulation": sim.model_copy(update={"t0_s": float(t0_s)})})
    params = build_params(cfg, t0_s)
    n_steps = int(round(sim.duration_s / sim.dt_s))
    log_every = sim.log_every_steps
    check_run_size(n_steps, log_every, available_memory_bytes())
    noise = step_noise(sim.seed, sim.noise, n_steps + 1, cfg.noise.feature_amplitude_m,
                       cfg.noise.attitude_amplitude_rad)
    # one row every log_every steps and the last step's; rows past the last logged are dropped
    log = np.empty((n_steps // log_every + 2, SIGNAL_SIZE))
    if stop_at_contact is None:
        stop_at_contact = (sim.stop_at_contact if sim.stop_at_contact is not None
                           else sim.profile == "improved")
    camera = None
    start_moved_m = 0.0
    with compile_notice((integrate_from,)):
        if cfg.camera.perception == "rendered":
            cfg, start_moved_m = _start_in_view(cfg, params, noise[0])
        x0 = initial_state(cfg, params, noise[0])
        if cfg.camera.perception == "rendered":
            camera, n_logged, code = _integrate_rendered(cfg, params, x0, noise, n_steps,
                                                         keep_frames,
                                                         stop_at_contact, log, log_every)
        else:
            n_logged, code, _ = integrate(x0, noise, params, sim.dt_s, n_steps,
                                          stop_at_contact, log, log_every)
    log = log[:n_logged]
    # named views into the one log array (no copies)
    signals = {f.name: (log[:, SIGNAL_SLICES[f.name]] if f.size > 1
                        else log[:, SIGNAL_SLICES[f.name].start])
               for f in SIGNAL_FIELDS}
    from shipland.sim.metrics import CONVERGED_RADIUS_M, landing_metrics

    metrics = landing_metrics(signals, sim.dt_s * log_every, cfg.camera.fov_radius_m,
                              cfg.camera.desired_depth_m, cfg.controller.safety.k1,
                              cfg.camera.focal_length_m if cfg.camera.model == "gimbal" else None,
                              thrust_max_n=cfg.helicopter.thrust_max_n,
                              max_tilt_deg=cfg.controller.limits.max_tilt_deg,
                              deck_bounds_m=cfg.ship.flight_deck.bounds_from_spot_m())
    if code in END_REASONS:
        status, message = END_REASONS[code]
        message = f"{message} at tau = {signals['time'][-1]:.3f} s"
    elif metrics["contact"] is not None and metrics["contact"]["on_deck"]:
        status = RunStatus.LANDED
        c = metrics["contact"]
        message = (f"gear met the deck at tau = {c['time_s']:.3f} s, "
                   f"{100 * c['position_error_m']:.1f} cm from the centre")
    elif metrics["contact"] is not None:
        status = RunStatus.MISSED_DECK
        c = metrics["contact"]
        message = (f"gear crossed the deck's plane off the flight deck at tau = "
                   f"{c['time_s']:.3f} s, {c['deck_x_m']:.2f} m forward and {c['deck_y_m']:.2f} m "
                   f"to starboard of the spot (ship.flight_deck)")
    elif metrics["final_error_m"] < CONVERGED_RADIUS_M:
        status = RunStatus.CONVERGED
        message = f"within {metrics['final_error_m'] * 100:.1f} cm of q_d at the end"
    else:
        status = RunStatus.TIMEOUT
        message = f"{metrics['final_error_m']:.3f} m from q_d when the time ran out"
    metrics = {
        "status": str(status),
        "message": message,
        "scenario": cfg.name,
        "t0_s": float(t0_s),
        "t0_source": t0_source,
        **metrics,
        "seed": sim.seed,
        "profile": sim.profile,
        "visibility": cfg.controller.safety.enabled,
        "noise": sim.noise,
        "dt_s": sim.dt_s,
        "duration_s": sim.duration_s,
        "log_period_s": sim.dt_s * log_every,
        "shipland_version": __version__,
    }
    if prediction is not None:
        metrics["prediction"] = prediction.to_dict()
    if camera is not None:
        height = signals["ship_position"][:, 2] - signals["position"][:, 2]
        metrics["perception"] = {**camera.metrics(signals["time"], height),
                                 "start_moved_m": start_moved_m}
    metrics["wall_time_s"] = _time.perf_counter() - wall_start
    metrics = finite_or_none(metrics)  # what a failed run could not give is None (JSON null)
    result = SimResult(cfg, status, message, metrics, signals, prediction)
    if camera is not None:
        result.perception = camera.log.as_arrays()
        result.frames = camera.sheet
        result.video_frames = camera.video or None
    return result


def _start_in_view(cfg: ScenarioConfig, params: LoopParams,
                   first_noise: np.ndarray) -> tuple[ScenarioConfig, float]:
    """The scenario with the start from which the rendered camera sees the target
    (:func:`shipland.perception.perception.start_in_view`; the target's corners where the
    loop's first evaluation puts them at tau = 0), and how far the start moved (m, 0 when it
    did not)."""
    from shipland.perception.perception import start_in_view

    heli = cfg.helicopter
    x = np.zeros(STATE_SIZE)
    x[STATE_SLICES["position"]] = heli.initial_position_m
    yaw, pitch, roll = np.radians(heli.initial_euler_zyx_deg)
    x[STATE_SLICES["quaternion"]] = quat_from_euler_zyx(yaw, pitch, roll)
    x[STATE_SLICES["filter_x1"]] = (1.0, 0.0, 0.0, 0.0)
    corners = first_evaluation(x, first_noise, params, cfg.simulation.dt_s).corners.copy()
    moved = start_in_view(cfg, params.camera, corners)
    if moved is None:
        return cfg, 0.0
    distance = float(np.linalg.norm(moved - np.asarray(heli.initial_position_m)))
    heli = heli.model_copy(update={"initial_position_m": [float(v) for v in moved]})
    return cfg.model_copy(update={"helicopter": heli}), distance


def _integrate_rendered(cfg: ScenarioConfig, params: LoopParams, x0: np.ndarray,
                        noise: np.ndarray, n_steps: int, keep_frames: bool,
                        stop_at_contact: bool, log: np.ndarray,
                        log_every: int):
    """The run with a rendered camera: the compiled loop pauses at every frame, which
    :class:`shipland.perception.perception.RenderedCamera` renders and detects, and goes on with it
    queued for its release. Returns ``(camera, n_logged, code)``."""
    from shipland.perception.perception import RenderedCamera

    camera = RenderedCamera(cfg, params, keep_frames=keep_frames)
    carry = make_carry(x0, params)
    dt = cfg.simulation.dt_s
    while True:
        n_logged, code = integrate_from(carry, noise, params, dt, n_steps, stop_at_contact, log,
                                        log_every, True)
        if code != RUN_FRAME_DUE:
            return camera, n_logged, code
        k = int(carry.cursor[0])
        queue_frame(carry, camera.capture(k * dt, camera_instant(carry), carry.frame), k, dt,
                    params)


def camera_instant(carry):
    """What the rendered camera reads of the paused loop (``perception.CameraInstant``): the
    state and the work arrays of the instant of its frame."""
    from shipland.perception.perception import CameraInstant

    x, s = carry.x, carry.s
    return CameraInstant(
        position_m=x[STATE_SLICES["position"]], quaternion=x[STATE_SLICES["quaternion"]],
        velocity_mps=x[STATE_SLICES["velocity"]], omega_radps=x[STATE_SLICES["omega"]],
        q_hat_m=x[STATE_SLICES["q_hat"]], corners_m=s.corners, deck_velocity_mps=s.ship[3:6],
        deck_euler_rad=s.ship_euler, r_measured=s.r_meas)


def _no_window_result(cfg: ScenarioConfig, prediction, wall_start: float) -> SimResult:
    limit = cfg.prediction.search_limit_s
    message = f"no landing window predicted before t = {limit:g} s"
    metrics = {
        "status": str(RunStatus.NO_WINDOW),
        "message": message,
        "scenario": cfg.name,
        "t0_s": None,
        "t0_source": "predicted",
        "seed": cfg.simulation.seed,
        "profile": cfg.simulation.profile,
        "visibility": cfg.controller.safety.enabled,
        "prediction": prediction.to_dict(),
        "wall_time_s": _time.perf_counter() - wall_start,
        "shipland_version": __version__,
    }
    empty = {f.name: np.zeros((0, f.size)) if f.size > 1 else np.zeros(0) for f in SIGNAL_FIELDS}
    return SimResult(cfg, RunStatus.NO_WINDOW, message, metrics, empty, prediction)
