"""``World``: the compiled world of a scenario (sea, wind, camera, plant, contact) that one steps
from Python: ``reset``, ``step``, ``observe``, on the same loop as :func:`~shipland.sim.simulate.
simulate`.

Two ways to hold it:

- ``World(config, seed, command="thrust_torque" | "thrust_attitude", rate_hz=50)``: a controller
  of one's own flies it. :meth:`World.step` holds the command given (four numbers,
  :mod:`shipland.control.observation`) and runs the world to the next sample time, the first
  step at or after ``j / rate_hz``, where it returns the observation. The loop is the one a
  controller in Python flies in ``simulate(..., controller=...)``: the same numbers.
- ``World(config, seed)``: the built-in controller of the scenario's profile flies it;
  :meth:`World.step` takes no command and runs to the next sample time, where one can look at
  it. Its signals are ``simulate``'s, bit for bit (its clock block pauses the loop and changes
  nothing).

With the rendered camera, the frames are rendered and detected in Python as ``simulate`` does.
:meth:`World.result` gives the run's :class:`~shipland.sim.result.SimResult`, with the same
metrics, once the run has ended (or the part run so far).
"""

from __future__ import annotations

import functools
import math
import time as _time
from pathlib import Path
from typing import Any

import numpy as np

from shipland.config.loader import ConfigError, load_scenario
from shipland.config.schema import ScenarioConfig
from shipland.control.interface import Observation
from shipland.control.observation import COMMAND_KINDS, OBSERVATION_SIZE, THRUST_TORQUE
from shipland.control.user_block import ControllerPlan, apply_command_into, observe_into
from shipland.frames.quaternion import quat_from_euler_zyx
from shipland.framework.runtime import (
    RUN_COMPLETED,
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
from shipland.numerics.threads import in_one_blas_thread
from shipland.sim.layout import SIGNAL_FIELDS, SIGNAL_SIZE, SIGNAL_SLICES
from shipland.sim.noise import step_noise
from shipland.sim.result import RunStatus, SimResult
from shipland.sim.wiring import Loop, build_loop
from shipland.vision.camera_block import MIN_DEPTH_M


class World:
    """The compiled world of one scenario, stepped from Python (module docstring).

    Parameters
    ----------
    scenario : str, Path or ScenarioConfig
        ``"A"``, ``"B"``, ``"SS4"``, a TOML file or a validated configuration.
    seed : int, optional
        The run's noise seed (``simulation.seed``; default the scenario's).
    overrides : dict, optional
        Dotted field names to values (as ``--set``).
    command : str, optional
        ``"thrust_torque"`` or ``"thrust_attitude"``: the command :meth:`step` takes. None:
        the built-in controller flies.
    rate_hz : float
        Samples per second (Hz): where :meth:`step` returns.
    stop_at_contact : bool, optional
        End the run when the gear meets the deck (default: the profile's rule, as
        ``simulate``).
    keep_frames : bool
        With the rendered camera, keep every frame (for a video, :meth:`render`).
    full_prediction : bool
        With a predicted t0, fit both roll and pitch in every cycle (as ``simulate``'s
        default; the same t0); False fits what the decision needs, as campaigns do.
    name : str
        How errors name the controller that gives the commands.
    """

    def __init__(self, scenario: str | Path | ScenarioConfig = "A", seed: int | None = None, *,
                 overrides: dict[str, Any] | None = None, command: str | None = None,
                 rate_hz: float = 50.0, stop_at_contact: bool | None = None,
                 keep_frames: bool = False, full_prediction: bool = False,
                 name: str = "the World's caller") -> None:
        if command is not None and command not in COMMAND_KINDS:
            raise ConfigError(f"World: command must be one of {', '.join(COMMAND_KINDS)} "
                              f"(got {command!r})")
        if not (isinstance(rate_hz, int | float) and math.isfinite(rate_hz) and rate_hz > 0):
            raise ConfigError(f"World: rate_hz must be a positive number of Hz (got {rate_hz!r})")
        self.scenario = scenario
        self.overrides = dict(overrides or {})
        self.command_kind = command
        self.rate_hz = float(rate_hz)
        self.stop_at_contact = stop_at_contact
        self.keep_frames = keep_frames
        self.full_prediction = full_prediction
        self.name = name
        self.seed = seed
        self.observation = Observation(np.full(OBSERVATION_SIZE, np.nan))
        self.done = True
        self.code: int | None = None
        self.loop: Loop | None = None
        self.start_moved_m = 0.0  # how far a rendered camera's start was moved (reset)

    # ------------------------------------------------------------------------------ reset

    @in_one_blas_thread  # the same bits in any process (shipland.numerics.threads)
    def reset(self, seed: int | None = None) -> Observation:
        """Start a run (with noise seed ``seed``, else the World's) at tau = 0 and return its
        first observation.

        Raises
        ------
        ConfigError
            A bad scenario or override; no landing window predicted.
        """
        self.wall_start = _time.perf_counter()
        if seed is not None:
            self.seed = seed
        over = dict(self.overrides)
        if self.seed is not None:
            over["simulation.seed"] = int(self.seed)
        cfg = load_scenario(self.scenario, over)
        cfg = with_recovery_schedule(cfg if self.command_kind is None else without_manager(cfg))
        if cfg.camera.perception == "rendered":
            from shipland.metadata import require

            require("cv2", "vision", "camera.perception = \"rendered\"")
        resolved = self.__dict__.pop("_resolved", None)  # simulate's, already made
        t0_s, self.t0_source, self.prediction = resolved or resolve_t0(
            cfg, full_prediction=self.full_prediction)
        if t0_s is None:
            raise ConfigError(f"World: no landing window predicted before t = "
                              f"{cfg.prediction.search_limit_s:g} s (give simulation.t0_s)")
        sim = cfg.simulation
        self.config = cfg = cfg.model_copy(update={"simulation": sim.model_copy(
            update={"t0_s": float(t0_s)})})
        self.t0_s = float(t0_s)
        stop = run_rule(cfg, self.stop_at_contact)
        self.n_steps = int(round(sim.duration_s / sim.dt_s))
        self.log_every = sim.log_every_steps
        self.noise = step_noise(sim.seed, sim.noise, self.n_steps + 1,
                                cfg.noise.feature_amplitude_m, cfg.noise.attitude_amplitude_rad)
        self.log = np.empty((self.n_steps // self.log_every + 2, SIGNAL_SIZE))
        plan = None
        if self.command_kind is not None:
            plan = ControllerPlan(self.command_kind == THRUST_TORQUE, self.rate_hz,
                                  name=self.name)
        self.plan = plan
        self.loop = loop = build_loop(cfg, t0_s, stop, plan,
                                      None if plan is not None else self.rate_hz)
        self.start_moved_m = 0.0
        with compile_notice((loop.module.integrate_from,)):
            if cfg.camera.perception == "rendered":
                cfg, self.start_moved_m = start_in_view(cfg, loop, self.noise[0])
                self.config = cfg
            x0 = initial_state(cfg, loop, self.noise[0])
        self.carry = loop.new_carry(x0)
        self.forecast_time, self.forecast, self.window = _forecast(cfg, self.prediction,
                                                                   self.t0_s)
        if plan is not None:
            work = self.carry.work.controller
            self._work = work
            self._params = self.loop.params.controller
            k = min(work.forecast_time.size, self.forecast_time.size)
            work.forecast_time[:k] = self.forecast_time[:k]
            work.forecast[:, :k] = self.forecast[:, :k]
            work.window[:] = self.window
            self.observation = Observation(work.observation)
        else:
            self.observation = Observation(np.full(OBSERVATION_SIZE, np.nan))
        self.pauses = PauseServer(cfg, loop, self.t0_s, self.keep_frames)
        self.camera = self.pauses.camera
        self.n_logged = 0
        self.code = None
        self.done = False
        self.first = True
        self._advance()
        return self.observation

    # ------------------------------------------------------------------------------- step

    @in_one_blas_thread
    def step(self, command: Any = None) -> Observation:
        """Hold ``command`` (with a controller of one's own: four numbers, checked) and run the
        world to the next sample time; returns the observation there (the last one once the
        run has ended: :attr:`done`).

        Raises
        ------
        ControllerError
            The command is not four finite numbers.
        RuntimeError
            The run has ended, or :meth:`reset` was not called.
        """
        if self.done:
            raise RuntimeError("World.step: the run has ended (or was never started): call "
                               "reset()")
        if self.plan is not None:
            from shipland.control.interface import ControllerError

            if command is None:
                raise ControllerError(f"World.step: {self.name} gave no command (four numbers "
                                      f"of {self.command_kind})")
            value = np.asarray(command, dtype=np.float64)
            if value.shape != (4,) or not np.isfinite(value).all():
                raise ControllerError(
                    f"controller {self.name} returned a command of shape {value.shape}, not "
                    f"four finite numbers, at tau = {self.observation.vector[0]:.3f} s"
                    if value.shape != (4,) else
                    f"controller {self.name} returned a command that is not finite "
                    f"({np.array2string(value, precision=4)}) at tau = "
                    f"{self.observation.vector[0]:.3f} s")
            self._hold(value)
        self._advance()
        return self.observation

    def _hold(self, value: np.ndarray) -> None:
        """The command into the controller block's held outputs (checked already)."""
        work = self._work
        work.command[:] = value
        apply_command_into(self._params, work)
        if self.first and not self.plan.torque:
            # the command filter (49) starts at the first command's attitude, as the built-in
            # loop's starts at its Q_c(0)
            from shipland.control.attitude import command_attitude_into, yaw_command_into

            q_c = np.empty(4)
            command_attitude_into(work.u_applied, q_c)
            yaw_command_into(q_c, work.target_yaw[0])
            self.carry.x[self.loop.state_slice("filter_x1")] = q_c
        self.first = False

    def _advance(self) -> None:
        """Run the loop to its next pause for the controller (or the clock), or to its end."""
        loop, carry, dt = self.loop, self.carry, self.config.simulation.dt_s
        while True:
            n_logged, code = loop.integrate(carry, self.noise, dt, self.n_steps, self.log,
                                            self.log_every, True)
            self.n_logged = n_logged
            if code != RUN_PAUSED:
                self.code = code
                self.done = True
                break
            if self.pauses.serve(carry):  # a rendered frame, a forecast, a grid chunk: on
                continue
            break
        if self.plan is None:
            self._observe_builtin()

    def _observe_builtin(self) -> None:
        """The observation of the built-in loop, from its records at the pause (the same
        function as the controller block's)."""
        x, w, at = self.carry.x, self.carry.work, self.loop.state_slice
        disturbance = w.wind if hasattr(w, "wind") else w.disturbance
        k = int(self.carry.cursor[0]) - (1 if self.done else 0)  # the step last evaluated
        observe_into(self.observation.vector, k * self.config.simulation.dt_s, w.camera.q_meas,
                     w.camera.seen_u, w.camera.seen_n, w.camera.blind, w.camera.seen_px,
                     w.camera.q_meas_att,
                     np.ascontiguousarray(x[at("omega")]), w.plant.thrust,
                     self.config.helicopter.mass_kg, disturbance.d_t,
                     np.ascontiguousarray(x[at("quaternion")]),
                     np.ascontiguousarray(x[at("position")]),
                     np.ascontiguousarray(x[at("velocity")]), w.ship.deck_motion,
                     w.ship.ship_euler, w.camera.q_true, np.empty((3, 3)), self.forecast_time,
                     self.forecast, self.window)

    # --------------------------------------------------------------------------- observe

    def observe(self) -> Observation:
        """The observation at the current sample time (refilled in place by each step)."""
        return self.observation

    @property
    def time_s(self) -> float:
        """The landing-phase time of the current sample (s)."""
        return float(self.observation.vector[0])

    def signals(self) -> dict[str, np.ndarray]:
        """The logged signals so far, by name (views into the log)."""
        from shipland.sim.layout import SIGNAL_FIELDS, SIGNAL_SLICES

        log = self.log[:self.n_logged]
        return {f.name: (log[:, SIGNAL_SLICES[f.name]] if f.size > 1
                         else log[:, SIGNAL_SLICES[f.name].start]) for f in SIGNAL_FIELDS}

    def last_row(self) -> dict[str, np.ndarray]:
        """The signals of the last logged row (the loop's logged row of the current step)."""
        from shipland.sim.layout import SIGNAL_FIELDS, SIGNAL_SLICES

        row = self.carry.row
        return {f.name: row[SIGNAL_SLICES[f.name]] for f in SIGNAL_FIELDS}

    def result(self, controller: str | None = None):
        """The run's :class:`~shipland.sim.result.SimResult` (status, metrics, signals) as far
        as it has run; ``controller`` names the controller in its metrics."""
        code = self.code if self.code is not None else RUN_COMPLETED
        work = self.carry.work
        return finish_run(self.config, self.t0_s, self.t0_source, self.prediction,
                          self.log.copy(), self.n_logged, code, self.camera, self.wall_start,
                          controller or (self.name if self.plan is not None else None),
                          work.recovery if hasattr(work, "recovery") else None,
                          self.start_moved_m)


def _forecast(cfg, prediction, t0_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The deck forecast of the predictor's cycle that chose t0 (landing-phase time (s), roll
    and pitch (rad)) and its window (s), NaN without one."""
    from shipland.control.user_block import forecast_samples

    k = forecast_samples(cfg)
    times, values, window = np.full(k, np.nan), np.full((2, k), np.nan), np.full(2, np.nan)
    cycles = [] if prediction is None else [c for c in prediction.predictions if c.passed]
    if cycles and prediction.t0_s is not None:
        chosen = cycles[-1]
        n = min(k, chosen.forecast_time_s.size, chosen.roll_forecast_rad.size)
        times[:n] = chosen.forecast_time_s[:n] - t0_s
        values[0, :n] = chosen.roll_forecast_rad[:n]
        if chosen.pitch_forecast_rad.size >= n:
            values[1, :n] = chosen.pitch_forecast_rad[:n]
        window[:] = (chosen.forecast_time_s[0] - t0_s, chosen.forecast_time_s[-1] - t0_s)
    return times, values, window


# --------------------------------------------------------------------------------------------
# The pieces of a run that simulate and the World share
# --------------------------------------------------------------------------------------------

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
    if "controller" in loop.diagram.index:  # a controller of one's own: its attitude loop's
        if "attitude" in loop.diagram.index:  # filter starts at the first command's Q_c (for
            # a controller in Python, at the command the World is given at tau = 0)
            x[at("filter_x1")] = (1.0, 0.0, 0.0, 0.0)
            x[at("filter_x1")] = first_evaluation(x, first_noise, loop,
                                                  cfg.simulation.dt_s).attitude.q_c
        return x
    # the camera block at tau = 0 (a sampled camera's first frame): q(0), measured
    from shipland.control.reference import start_from_features

    q0 = first_evaluation(x, first_noise, loop, cfg.simulation.dt_s).camera.q_meas.copy()
    start_from_features(x, at, q0, cfg)
    # The command filter starts at the attitude command Q_c(0) that the extraction (46) of one
    # evaluation of the loop gives on this state: the blocks before it do not read the filter's
    # own state (a unit quaternion until it is replaced).
    x[at("filter_x1")] = first_evaluation(x, first_noise, loop, cfg.simulation.dt_s).attitude.q_c
    return x


def start_in_view(cfg: ScenarioConfig, loop: Loop,
                  first_noise: np.ndarray) -> tuple[ScenarioConfig, float]:
    """The scenario with the start from which the rendered camera sees the target
    (:func:`shipland.perception.perception.start_in_view`; the target's corners where the
    loop's first evaluation puts them at tau = 0), and how far the start moved (m, 0 when it
    did not)."""
    from shipland.perception.perception import perception_params
    from shipland.perception.perception import start_in_view as moved_start

    heli = cfg.helicopter
    at = loop.state_slice
    x = np.zeros(loop.diagram.state_size)
    x[at("position")] = heli.initial_position_m
    yaw, pitch, roll = np.radians(heli.initial_euler_zyx_deg)
    x[at("quaternion")] = quat_from_euler_zyx(yaw, pitch, roll)
    if "attitude" in loop.diagram.index:  # a unit quaternion until the first command's Q_c
        x[at("filter_x1")] = (1.0, 0.0, 0.0, 0.0)
    corners = first_evaluation(x, first_noise, loop, cfg.simulation.dt_s).ship.corners.copy()
    moved = moved_start(cfg, perception_params(cfg).camera, corners)
    if moved is None:
        return cfg, 0.0
    distance = float(np.linalg.norm(moved - np.asarray(heli.initial_position_m)))
    heli = heli.model_copy(update={"initial_position_m": [float(v) for v in moved]})
    return cfg.model_copy(update={"helicopter": heli}), distance


def first_evaluation(x: np.ndarray, first_noise: np.ndarray, loop: Loop, dt_s: float):
    """The blocks' work records after the loop's first evaluation on ``x`` at tau = 0 (with a
    sampled camera's first frame), ``x`` left as it is: a run of no steps."""
    carry = loop.new_carry(x)
    log = np.empty((2, SIGNAL_SIZE))
    loop.integrate(carry, np.ascontiguousarray(first_noise[None, :]), dt_s, 0, log, 1, False)
    return carry.work


@functools.cache
def _blas_pools():
    """The process's BLAS thread pools (a ``threadpoolctl.ThreadpoolController``), found once,
    after the predictor has loaded LAPACK: limiting them through it costs about 0.03 ms a run,
    against about 1.2 ms for ``threadpool_limits``, which looks for them at every call."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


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

    # one BLAS thread: the fits' factorizations are a few hundred wide, where more threads
    # only contend (with each other, and with a compile of the loop in the background)
    with _blas_pools().limit(limits=1, user_api="blas"):
        prediction = predict_landing_window(cfg, decision_only=not full_prediction)
    return prediction.t0_s, "predicted", prediction


def run_rule(cfg: ScenarioConfig, stop_at_contact: bool | None) -> bool:
    """Whether a run ends at contact: ``stop_at_contact``, else ``simulation.stop_at_contact``,
    else the profile's rule (``improved`` stops)."""
    sim = cfg.simulation
    if stop_at_contact is not None:
        return bool(stop_at_contact)
    return sim.stop_at_contact if sim.stop_at_contact is not None else sim.profile == "improved"


def finish_run(cfg: ScenarioConfig, t0_s: float, t0_source: str, prediction, log: np.ndarray,
               n_logged: int, code: int, camera, wall_start: float,
               controller: str | None = None, recovery_work=None,
               start_moved_m: float = 0.0) -> SimResult:
    """The :class:`SimResult` of a run from its log (``n_logged`` rows) and end code: status,
    message and metrics; ``controller`` names a controller of one's own, ``recovery_work`` is
    the recovery manager's work record at the run's end (its ``recovery`` metrics),
    ``start_moved_m`` how far a rendered camera's start was moved (:func:`start_in_view`)."""
    sim = cfg.simulation
    log_every = sim.log_every_steps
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
    from shipland.sim.metrics import touchdown_verdict

    if metrics["contact"] is not None:
        metrics["contact"].update(touchdown_verdict(metrics["contact"], cfg.touchdown)
                                  if cfg.touchdown.enabled
                                  else {"safe": None, "limits_broken": None})
    if code in END_REASONS:
        status, message = END_REASONS[code]
        message = f"{message} at tau = {signals['time'][-1]:.3f} s"
    elif metrics["contact"] is not None and not metrics["contact"]["on_deck"]:
        status = RunStatus.MISSED_DECK
        c = metrics["contact"]
        message = (f"gear crossed the deck's plane off the flight deck at tau = "
                   f"{c['time_s']:.3f} s, {c['deck_x_m']:.2f} m forward and {c['deck_y_m']:.2f} m "
                   f"to starboard of the spot (ship.flight_deck)")
    elif metrics["contact"] is not None:
        c = metrics["contact"]
        where = (f"gear met the deck at tau = {c['time_s']:.3f} s, "
                 f"{100 * c['position_error_m']:.1f} cm from the centre, "
                 f"{c['relative_vertical_speed_mps']:.2f} m/s into it")
        if c["safe"] is not False:  # within the limits, or none judged (touchdown.enabled)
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
        "controller": controller or "built-in",
        "visibility": cfg.controller.safety.enabled,
        "noise": sim.noise,
        "dt_s": sim.dt_s,
        "duration_s": sim.duration_s,
        "log_period_s": sim.dt_s * log_every,
        **_made_by(),
    }
    if prediction is not None:
        metrics["prediction"] = prediction.to_dict()
    if recovery_work is not None:
        metrics["recovery"] = recovery_record(recovery_work, metrics["contact"], signals,
                                                cfg.helicopter.thrust_max_n,
                                                cfg.controller.limits.max_tilt_deg)
        if status == RunStatus.LANDED:
            metrics["securing"] = securing_after(cfg, t0_s, metrics["contact"]["time_s"])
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


def camera_instant(loop: Loop, carry):
    """What the rendered camera reads of the paused loop (``perception.CameraInstant``): the
    state and the blocks' outputs of the instant of its frame."""
    from shipland.perception.perception import CameraInstant

    x, w = carry.x, carry.work
    at = loop.state_slice
    # the observer's estimate, or with a controller of one's own the features it saw last
    q_hat = w.controller.q_hat if "controller" in loop.diagram.index else x[at("q_hat")]
    return CameraInstant(
        position_m=x[at("position")], quaternion=x[at("quaternion")],
        velocity_mps=x[at("velocity")], omega_radps=x[at("omega")], q_hat_m=q_hat,
        corners_m=w.ship.corners, deck_velocity_mps=w.ship.deck_motion[3:6],
        deck_euler_rad=w.ship.ship_euler, r_measured=w.camera.r_meas)


def _made_by() -> dict[str, Any]:
    """The metrics that say which shipland made a run: its version and git commit
    (:func:`shipland.metadata.git_state`)."""
    commit, modified = git_state()
    return {"shipland_version": __version__, "git_commit": commit, "git_tree_modified": modified}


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


def without_manager(cfg: ScenarioConfig) -> ScenarioConfig:
    """A scenario flown by a controller of one's own: the controller makes the recovery
    manager's decisions itself, so ``recovery.enabled`` is set false (the landing as without
    the manager)."""
    if not cfg.recovery.enabled:
        return cfg
    return cfg.model_copy(update={"recovery": cfg.recovery.model_copy(update={"enabled": False})})


class PauseServer:
    """The Python side of the loop's pauses: a rendered camera's capture (:class:`shipland.
    perception.perception.RenderedCamera` renders and detects the frame, queued for its
    release), the recovery manager's forecasts (:class:`shipland.prediction.forecaster.
    DeckForecaster` writes the deck's forecast into its work) and the deck grid's next chunk of
    a long run (:class:`shipland.ship.deck.DeckGridSource`). ``serve`` answers one pause and
    returns False for a pause it has no side for (the World's clock, a controller's sample)."""

    def __init__(self, cfg: ScenarioConfig, loop: Loop, t0_s: float, keep_frames: bool = False):
        self.cfg, self.loop, self.t0_s = cfg, loop, float(t0_s)
        self.camera = self.forecaster = self.grid_source = None
        if cfg.camera.perception == "rendered":
            from shipland.perception.perception import RenderedCamera, perception_params

            self.camera = RenderedCamera(cfg, perception_params(cfg), keep_frames=keep_frames)
        if "recovery" in loop.diagram.index:
            from shipland.prediction.forecaster import DeckForecaster

            self.forecaster = DeckForecaster(cfg, self.t0_s, cfg.simulation.duration_s)

    @property
    def needed(self) -> bool:
        """Whether the loop must run with its pauses (some block pauses for Python)."""
        return self.camera is not None or self.forecaster is not None or any(
            u.pauses for b in self.loop.diagram.blocks for u in b.updates)

    def serve(self, carry) -> bool:
        """Answer the pause the loop is at; False where it is not one of these."""
        from shipland.vision.camera_block import queue_frame_into

        loop, cfg = self.loop, self.cfg
        dt = cfg.simulation.dt_s
        k = int(carry.cursor[0])
        block, _ = loop.paused_update(carry)
        if block == "camera" and self.camera is not None:
            work = carry.work.camera
            frame = self.camera.capture(k * dt, camera_instant(loop, carry), work.frame)
            queue_frame_into(work, np.ascontiguousarray(frame, dtype=np.float64), k, dt,
                             cfg.camera.latency_s)
        elif block == "recovery" and self.forecaster is not None:
            self.forecaster.fill(carry.work.recovery, k * dt)
        elif block == "ship":  # the deck grid's next chunk, before the loop reads it
            from shipland.ship.deck import GRID_CHUNK_S, DeckGridSource

            if self.grid_source is None:
                self.grid_source = DeckGridSource(cfg, self.t0_s)
            self.grid_source.fill(loop.params.ship.grid, int(round(k * dt / GRID_CHUNK_S)) + 1)
        else:
            return False
        return True


def securing_after(cfg: ScenarioConfig, t0_s: float, contact_tau_s: float) -> dict:
    """The ``securing`` record of a landing at ``contact_tau_s`` (s of the landing phase that
    starts at ``t0_s``): the loads on the deck over ``recovery.securing.window_s``
    (:mod:`shipland.dynamics.securing`)."""
    from shipland.dynamics.securing import on_deck_loads, securing_record
    from shipland.ship.deck import scenario_motion
    from shipland.ship.motion import deck_rotation_into

    securing = cfg.recovery.securing
    samples = max(2, int(math.ceil(securing.window_s * securing.sample_rate_hz)) + 1)
    # the manager's ship is spectral or recorded (its validation): evaluated where the loop ends
    deck = scenario_motion(cfg, t0_s + contact_tau_s + np.linspace(0.0, securing.window_s,
                                                                     samples))
    rotation = np.empty((samples, 3, 3))
    for j, (roll, pitch, yaw) in enumerate(deck.euler_rad):
        deck_rotation_into(roll, pitch, yaw, rotation[j])
    loads = on_deck_loads(deck.acceleration_mps2, rotation, cfg.helicopter.mass_kg,
                          cfg.helicopter.gravity_mps2)
    return securing_record(loads, securing)


def recovery_record(work, contact: dict | None, signals: dict[str, np.ndarray],
                    thrust_max_n: float | None = None,
                    max_tilt_deg: float | None = None) -> dict:
    """``metrics.json``'s ``recovery`` record from the manager's work at the run's end: the
    wave-offs and their reasons, the descents, the times of its phases (s, from arrival at
    tau = 0), the time to land (the touchdown's, from arrival; None without one), the time
    spent in each phase (s, from the logged phase), and the margins along the hover (station
    and wait): ``hover_thrust_margin`` (``1 - peak demand / thrust_max_n``) and
    ``hover_tilt_margin_deg`` (``max_tilt_deg`` less the largest tilt of the passed-on
    command), None without a hover or a limit."""
    from shipland.control.recovery_block import ABORT_REASONS, PHASE_NAMES, STATION, STATS, WAIT
    from shipland.sim.metrics import command_tilt_deg

    stats = dict(zip(STATS, (float(v) for v in work.stats), strict=True))
    phase = signals["recovery_phase"]
    step = float(signals["time"][1] - signals["time"][0]) if phase.size > 1 else 0.0
    time_in = {f"time_{PHASE_NAMES[p].replace('-', '_')}_s": float(np.count_nonzero(
        phase[:-1] == p) * step) for p in sorted(PHASE_NAMES) if p}
    wave_offs = int(stats["wave_offs"])
    hover = (phase == STATION) | (phase == WAIT)
    thrust_margin = tilt_margin = None
    if hover.any() and thrust_max_n is not None:
        thrust_margin = 1.0 - float(signals["thrust_demand"][hover].max()) / thrust_max_n
    if hover.any() and max_tilt_deg is not None:
        tilt_margin = max_tilt_deg - command_tilt_deg(signals["u_applied"][hover])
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
        "hover_thrust_margin": thrust_margin,
        "hover_tilt_margin_deg": tilt_margin,
        **time_in,
    }
