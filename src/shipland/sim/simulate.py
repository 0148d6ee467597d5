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
from shipland.framework.runtime import (
    RUN_DIVERGED,
    RUN_NO_SAFE_WINDOW,
    RUN_PAUSED,
    RUN_RAN_AWAY,
    RUN_SPUN_UP,
    RUN_TARGET_BEHIND,
    RUN_TARGET_LOST,
)
from shipland.jit import compile_notice
from shipland.jsonio import finite_or_none
from shipland.metadata import __version__, git_state
from shipland.sim.layout import SIGNAL_FIELDS, SIGNAL_SIZE, SIGNAL_SLICES
from shipland.sim.noise import step_noise
from shipland.sim.result import RunStatus, SimResult
from shipland.sim.wiring import Loop, build_loop
from shipland.vision.camera import HELD_SIZE
from shipland.vision.camera_block import MIN_DEPTH_M, queue_frame_into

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
    RUN_NO_SAFE_WINDOW: (RunStatus.NO_SAFE_WINDOW, "the recovery manager found no safe "
                                                   "descent within recovery.max_wait_s"),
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


def run_memory_bytes(n_steps: int, log_every: int) -> int:
    """Bytes a run of ``n_steps`` steps, logging every ``log_every``-th, allocates for its log
    and its noise samples (what grows with the run)."""
    log_rows = n_steps // log_every + 2
    return 8 * (log_rows * SIGNAL_SIZE + (n_steps + 1) * HELD_SIZE)


def check_run_size(n_steps: int, log_every: int, available: int | None) -> None:
    """Refuse, before anything is allocated, a run whose log and noise arrays would not fit.

    Raises
    ------
    ConfigError
        With the estimate and the way out (a log stride, a longer step, a shorter run).
    """
    need = run_memory_bytes(n_steps, log_every)
    if available is None or need <= MEMORY_SHARE * available:
        return
    hint = ("raise simulation.log_period_s (e.g. 0.01 logs every 10 ms), "
            if log_every * 10 <= n_steps else "")
    raise ConfigError(
        f"simulation: {n_steps} steps need {_gib(need)} for the log and the noise samples, more "
        f"than the {_gib(MEMORY_SHARE * available)} this machine can give; {hint}raise "
        "simulation.dt_s or shorten simulation.duration_s")


def initial_state(cfg: ScenarioConfig, loop: Loop, first_noise: np.ndarray) -> np.ndarray:
    """Packed initial state (docs/paper-corrections.md §3 and §6-§8), in the loop's layout.

    Helicopter from the scenario; ``zeta1(0) = q(0) - q_d`` (measured), ``zeta1_dot = zeta2 =
    rho = 0``, ``M = N = 0``; command filter ``X1(0) = Q_c(0)``, ``X2(0) = 0``;
    ``d_tau_hat(0) = 0``; observer ``q_hat(0) = q_f_hat(0) = q(0)``, ``v_o(0) = 0``.
    """
    heli = cfg.helicopter
    at = loop.state_slice
    x = np.zeros(loop.diagram.state_size)
    x[at("position")] = heli.initial_position_m
    x[at("velocity")] = heli.initial_velocity_mps
    yaw, pitch, roll = np.radians(heli.initial_euler_zyx_deg)
    x[at("quaternion")] = quat_from_euler_zyx(yaw, pitch, roll)
    x[at("omega")] = heli.initial_angular_velocity_radps
    # the camera block at tau = 0 (a sampled camera's first frame): q(0), measured
    q0 = first_evaluation(x, first_noise, loop, cfg.simulation.dt_s).camera.q_meas.copy()
    x[at("feature_filtered")] = q0
    q_d0 = np.array([0.0, 0.0, cfg.camera.desired_depth_m])
    if cfg.controller.descent.enabled:  # the height set-point starts at the initial height
        q_d0[2] = q0[2]
        x[at("descent_ref")] = q0[2]
    x[at("zeta1")] = q0 - q_d0
    x[at("q_hat")] = q0
    x[at("q_f_hat")] = q0
    # The command filter starts at the attitude command Q_c(0) that the extraction (46) of one
    # evaluation of the loop gives on this state: the blocks before it do not read the filter's
    # own state (a unit quaternion here until it is replaced).
    x[at("filter_x1")] = (1.0, 0.0, 0.0, 0.0)
    x[at("filter_x1")] = first_evaluation(x, first_noise, loop, cfg.simulation.dt_s).attitude.q_c
    return x


def first_evaluation(x: np.ndarray, first_noise: np.ndarray, loop: Loop, dt_s: float):
    """The blocks' work records after the loop's first evaluation on ``x`` at tau = 0 (with a
    sampled camera's first frame), ``x`` left as it is: a run of no steps."""
    carry = loop.new_carry(x)
    log = np.empty((2, SIGNAL_SIZE))
    loop.integrate(carry, np.ascontiguousarray(first_noise[None, :]), dt_s, 0, log, 1, False)
    return carry.work


def warm_loop(scenario: str | Path | ScenarioConfig) -> None:
    """Compile the closed loop of a scenario's blocks, or load it from numba's cache: an
    evaluation of no steps (the switching time and the duration do not change which blocks the
    loop has). Campaigns call it before their runs, so that every worker finds the loop in the
    cache."""
    cfg = load_scenario(scenario, {"simulation.t0_s": 0.0, "simulation.duration_s": 0.004})
    loop = build_loop(cfg, 0.0, False)
    noise = np.zeros((1, HELD_SIZE))
    with compile_notice((loop.module.integrate_from,)):
        initial_state(cfg, loop, noise[0])


def resolve_t0(cfg: ScenarioConfig, *, full_prediction: bool = True):
    """Switching time: ``simulation.t0_s`` if set (``fixed``); with the recovery manager the
    helicopter's arrival, at ``prediction.first_prediction_s`` (``arrival``: the manager
    forecasts the deck itself from then on); else from the ship-motion predictor
    (``predicted``; ``full_prediction=False`` skips the pitch fits that cannot change ``t0``).
    Returns ``(t0_s or None, source, prediction or None)``."""
    if cfg.simulation.t0_s is not None:
        return cfg.simulation.t0_s, "fixed", None
    if cfg.recovery.enabled:
        return cfg.prediction.first_prediction_s, "arrival", None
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
    cfg = with_recovery_schedule(load_scenario(scenario, overrides))
    sim = cfg.simulation
    if cfg.camera.perception == "rendered":  # named before anything is computed
        from shipland.metadata import require

        require("cv2", "vision", "camera.perception = \"rendered\"")
    t0_s, t0_source, prediction = resolve_t0(cfg, full_prediction=full_prediction)
    if t0_s is None:
        return _no_window_result(cfg, prediction, wall_start)
    cfg = cfg.model_copy(update={"simulation": sim.model_copy(update={"t0_s": float(t0_s)})})
    if stop_at_contact is None:
        stop_at_contact = (sim.stop_at_contact if sim.stop_at_contact is not None
                           else sim.profile == "improved")
    n_steps = int(round(sim.duration_s / sim.dt_s))
    log_every = sim.log_every_steps
    check_run_size(n_steps, log_every, available_memory_bytes())
    noise = step_noise(sim.seed, sim.noise, n_steps + 1, cfg.noise.feature_amplitude_m,
                       cfg.noise.attitude_amplitude_rad)
    # one row every log_every steps and the last step's; rows past the last logged are dropped
    log = np.empty((n_steps // log_every + 2, SIGNAL_SIZE))
    loop = build_loop(cfg, t0_s, stop_at_contact)
    with compile_notice((loop.module.integrate_from,)):  # the first call compiles (or loads)
        x0 = initial_state(cfg, loop, noise[0])
    carry = loop.new_carry(x0)
    camera, n_logged, code = _integrate(cfg, loop, carry, t0_s, noise, n_steps, keep_frames,
                                        log, log_every)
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
                              max_tilt_deg=cfg.controller.limits.max_tilt_deg)
    from shipland.sim.metrics import touchdown_verdict

    if metrics["contact"] is not None:
        metrics["contact"].update(touchdown_verdict(metrics["contact"], cfg.touchdown))
    if code in END_REASONS:
        status, message = END_REASONS[code]
        message = f"{message} at tau = {signals['time'][-1]:.3f} s"
    elif metrics["contact"] is not None:
        c = metrics["contact"]
        where = (f"gear met the deck at tau = {c['time_s']:.3f} s, "
                 f"{100 * c['position_error_m']:.1f} cm from the centre, "
                 f"{c['relative_vertical_speed_mps']:.2f} m/s into it")
        if c["safe"]:
            status, message = RunStatus.LANDED, where
        else:
            status = RunStatus.UNSAFE_TOUCHDOWN
            message = f"{where}: beyond the touchdown limits ({c['limits_broken']})"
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
        **_made_by(),
    }
    if prediction is not None:
        metrics["prediction"] = prediction.to_dict()
    if cfg.recovery.enabled:
        metrics["recovery"] = recovery_record(loop.work(carry, "recovery"), metrics["contact"],
                                              signals)
    if camera is not None:
        height = signals["ship_position"][:, 2] - signals["position"][:, 2]
        metrics["perception"] = camera.metrics(signals["time"], height)
    metrics["wall_time_s"] = _time.perf_counter() - wall_start
    metrics = finite_or_none(metrics)  # what a failed run could not give is None (JSON null)
    result = SimResult(cfg, status, message, metrics, signals, prediction)
    if camera is not None:
        result.perception = camera.log.as_arrays()
        result.frames = camera.sheet
        result.video_frames = camera.video or None
    return result


def with_recovery_schedule(cfg: ScenarioConfig) -> ScenarioConfig:
    """A scenario with the recovery manager as its run is made: the landing phase lasts
    ``recovery.max_wait_s + recovery.final_s``, and it is logged every
    ``recovery.log_period_s`` where ``simulation.log_period_s`` is unset; without the manager,
    the scenario as it is."""
    rec, sim = cfg.recovery, cfg.simulation
    if not rec.enabled:
        return cfg
    update: dict[str, Any] = {"duration_s": rec.max_wait_s + rec.final_s}
    if sim.log_period_s is None and rec.log_period_s is not None:
        update["log_period_s"] = rec.log_period_s
    return cfg.model_copy(update={"simulation": sim.model_copy(update=update)})


def _integrate(cfg: ScenarioConfig, loop: Loop, carry, t0_s: float, noise: np.ndarray,
               n_steps: int, keep_frames: bool, log: np.ndarray, log_every: int):
    """The run from ``carry``. The compiled loop pauses for Python at a rendered camera's
    capture (:class:`shipland.perception.perception.RenderedCamera` renders and detects the
    frame, queued for its release) and at the recovery manager's forecasts
    (:class:`shipland.prediction.forecaster.DeckForecaster` writes the deck's forecast into
    its work), and goes on. Returns ``(camera or None, n_logged, code)``."""
    camera = forecaster = grid_source = None
    if cfg.camera.perception == "rendered":
        from shipland.perception.perception import RenderedCamera, perception_params

        camera = RenderedCamera(cfg, perception_params(cfg), keep_frames=keep_frames)
    if cfg.recovery.enabled:
        from shipland.prediction.forecaster import DeckForecaster

        forecaster = DeckForecaster(cfg, t0_s, cfg.simulation.duration_s)
    dt = cfg.simulation.dt_s
    latency_s = cfg.camera.latency_s
    pause = camera is not None or forecaster is not None or any(
        u.pauses for b in loop.diagram.blocks for u in b.updates)
    while True:
        n_logged, code = loop.integrate(carry, noise, dt, n_steps, log, log_every, pause)
        if code != RUN_PAUSED:
            return camera, n_logged, code
        k = int(carry.cursor[0])
        block, _ = loop.paused_update(carry)
        if block == "camera":
            work = carry.work.camera
            frame = camera.capture(k * dt, camera_instant(loop, carry), work.frame)
            queue_frame_into(work, np.ascontiguousarray(frame, dtype=np.float64), k, dt,
                             latency_s)
        elif block == "recovery":
            forecaster.fill(carry.work.recovery, k * dt)
        elif block == "ship":  # the deck grid's next chunk, before the loop reads it
            from shipland.ship.deck import GRID_CHUNK_S, DeckGridSource

            if grid_source is None:
                grid_source = DeckGridSource(cfg, t0_s)
            grid_source.fill(loop.params.ship.grid, int(round(k * dt / GRID_CHUNK_S)) + 1)
        else:  # pragma: no cover - a block that pauses without a Python side here
            raise RuntimeError(f"the loop paused at block {block!r}, which simulate does not "
                               "finish")


def recovery_record(work, contact: dict | None, signals: dict[str, np.ndarray]) -> dict:
    """``metrics.json``'s ``recovery`` record from the manager's work at the run's end: the
    wave-offs and their reasons, the descents, the times of its phases (s, from arrival at
    tau = 0), the time to land (the touchdown's, from arrival; None without one) and the time
    spent in each phase (s, from the logged phase)."""
    from shipland.control.recovery_block import ABORT_REASONS, PHASE_NAMES, STATS

    stats = dict(zip(STATS, (float(v) for v in work.stats), strict=True))
    phase = signals["recovery_phase"]
    step = float(signals["time"][1] - signals["time"][0]) if phase.size > 1 else 0.0
    time_in = {f"time_{PHASE_NAMES[p].replace('-', '_')}_s": float(np.count_nonzero(
        phase[:-1] == p) * step) for p in sorted(PHASE_NAMES) if p}
    wave_offs = int(stats["wave_offs"])
    return {
        "wave_offs": wave_offs,
        **{f"wave_offs_{reason}": int(v) for reason, v in zip(ABORT_REASONS, work.aborts,
                                                             strict=True)},
        "descents": int(stats["descents"]),
        "forecasts": int(stats["forecasts"]),
        "time_to_station_s": stats["first_station_s"],
        "time_to_wait_s": stats["first_wait_s"],
        "last_descent_s": stats["last_descent_s"],
        "time_to_land_s": None if contact is None else contact["time_s"],
        "first_try": bool(contact is not None and wave_offs == 0),
        "judged_touchdown_s": float(work.judged[0]),
        "judged_speed_mps": float(work.judged[1]),
        "judged_inclination_deg": float(work.judged[2]),
        **time_in,
    }


def camera_instant(loop: Loop, carry):
    """What the rendered camera reads of the paused loop (``perception.CameraInstant``): the
    state and the blocks' outputs of the instant of its frame."""
    from shipland.perception.perception import CameraInstant

    x, w = carry.x, carry.work
    at = loop.state_slice
    return CameraInstant(
        position_m=x[at("position")], quaternion=x[at("quaternion")],
        velocity_mps=x[at("velocity")], omega_radps=x[at("omega")], q_hat_m=x[at("q_hat")],
        corners_m=w.ship.corners, deck_velocity_mps=w.ship.deck_motion[3:6],
        deck_euler_rad=w.ship.ship_euler, r_measured=w.camera.r_meas)


def _made_by() -> dict[str, Any]:
    """The metrics that say which shipland made a run: its version and git commit
    (:func:`shipland.metadata.git_state`)."""
    commit, modified = git_state()
    return {"shipland_version": __version__, "git_commit": commit, "git_tree_modified": modified}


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
        **_made_by(),
    }
    empty = {f.name: np.zeros((0, f.size)) if f.size > 1 else np.zeros(0) for f in SIGNAL_FIELDS}
    return SimResult(cfg, RunStatus.NO_WINDOW, message, metrics, empty, prediction)
