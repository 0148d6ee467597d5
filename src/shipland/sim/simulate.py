"""``simulate``: one landing from a scenario, the Python face of ``shipland run``."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import time as _time
from pathlib import Path
from typing import Any

import numpy as np

from shipland.config.loader import ConfigError, load_scenario
from shipland.config.schema import ScenarioConfig
from shipland.framework.runtime import (
    RUN_PAUSED,
)
from shipland.jit import compile_notice
from shipland.numerics.threads import in_one_blas_thread
from shipland.sim.layout import SIGNAL_FIELDS, SIGNAL_SIZE, SIGNAL_SLICES
from shipland.sim.noise import step_noise
from shipland.sim.result import RunStatus, SimResult
from shipland.sim.wiring import build_loop
from shipland.sim.world import (  # noqa: F401  (the run's pieces, shared with the World)
    END_REASONS,
    PauseServer,
    _made_by,
    camera_instant,
    finish_run,
    first_evaluation,
    initial_state,
    recovery_record,
    resolve_t0,
    run_rule,
    start_in_view,
    with_recovery_schedule,
    without_manager,
)
from shipland.vision.camera import HELD_SIZE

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


def warm_loop(scenario: str | Path | ScenarioConfig) -> None:
    """Compile the closed loop of a scenario's blocks, or load it from numba's cache: an
    evaluation of no steps (the switching time and the duration do not change which blocks the
    loop has). Campaigns call it before their runs, so that every worker finds the loop in the
    cache."""
    cfg = load_scenario(scenario, {"simulation.t0_s": 0.0})
    # a short duration that still outlasts the camera's latency (which must be shorter)
    cfg = load_scenario(cfg, {"simulation.duration_s": 0.004 + cfg.camera.latency_s})
    plan = None
    if cfg.simulation.controller is not None:  # the loop a controller of one's own flies
        from shipland.control.interface import load_controller, plan_of

        plan = plan_of(load_controller(cfg.simulation.controller), cfg)
        cfg = without_manager(cfg)
    loop = build_loop(cfg, 0.0, False, plan)
    noise = np.zeros((1, HELD_SIZE))
    with compile_notice((loop.module.integrate_from,)):
        initial_state(cfg, loop, noise[0])


class LoopCompile:
    """A child process compiling a loop into numba's on-disk cache
    (:func:`warm_loop_in_background`); :meth:`join` waits for it. Its errors are left for the
    run's own build to raise."""

    def __init__(self, process: Any) -> None:
        self.process = process

    def join(self) -> None:
        if isinstance(self.process, subprocess.Popen):
            self.process.wait()
        else:
            self.process.join()


#: The spawned child's program (where a process cannot fork): the configuration arrives
#: pickled on its stdin.
_CHILD = ("import pickle, sys; from shipland.sim.simulate import _warm_quietly; "
          "_warm_quietly(pickle.load(sys.stdin.buffer))")


def needs_compile(dispatcher: Any) -> bool:
    """Whether this process has not loaded ``dispatcher`` yet and numba's on-disk cache has no
    index for it (an index compiled by an earlier process for other types is taken as found:
    the run then compiles the loop itself, as without a child)."""
    if len(dispatcher.overloads):
        return False
    cache = getattr(dispatcher, "_cache", None)
    index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
    return index is not None and not os.path.exists(index)


def _warm_quietly(cfg: ScenarioConfig) -> None:
    try:
        warm_loop(cfg)
    except Exception:  # noqa: BLE001 - the run's own build raises it, with its context
        pass


def _start_child(cfg: ScenarioConfig) -> Any:
    """A forked child running :func:`warm_loop` (Linux: it has this process's imports
    already), else a spawned interpreter; None if neither starts."""
    if sys.platform == "linux":
        import multiprocessing

        child = multiprocessing.get_context("fork").Process(
            target=_warm_quietly, args=(cfg,), name="shipland-compile-loop", daemon=True)
        child.start()
        return child
    try:
        child = subprocess.Popen([sys.executable, "-c", _CHILD], stdin=subprocess.PIPE,
                                 stdout=subprocess.DEVNULL)
        with child.stdin:
            child.stdin.write(pickle.dumps(cfg))
    except (OSError, pickle.PicklingError):
        return None
    return child


def warm_loop_in_background(cfg: ScenarioConfig) -> LoopCompile | None:
    """Compile the loop of ``cfg``'s blocks in a child process, while this one goes on (the
    predictor's fits and its own kernels): on a fresh machine the loop's compile is most of the
    first run, and a process of its own compiles it on the second core, where a thread would
    share this interpreter (numba types in Python, and compiles one function at a time). Only
    when this process has not loaded the loop and numba's cache has none on disk; returns the
    child (to :meth:`LoopCompile.join` before the loop is built), or None."""
    from shipland.sim.wiring import loop_diagram

    if not needs_compile(loop_diagram(cfg, None, False).compile().integrate_from):
        return None
    child = _start_child(cfg)
    return None if child is None else LoopCompile(child)


@in_one_blas_thread  # the same bits in any process (shipland.numerics.threads)
def simulate(
    scenario: str | Path | ScenarioConfig = "A",
    *,
    overrides: dict[str, Any] | None = None,
    stop_at_contact: bool | None = None,
    full_prediction: bool = True,
    keep_frames: bool = False,
    controller: Any = None,
    until_s: float | None = None,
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
    until_s : float, optional
        End the landing phase at this time (s), before its duration where that is longer: with
        the recovery manager the phase lasts ``recovery.max_wait_s + recovery.final_s`` and
        ``simulation.duration_s`` is not used (``shipland render --time``).
    controller : object or str, optional
        A controller of one's own (:mod:`shipland.control.interface`), or its ``module:Class``
        or ``.py`` file; default ``simulation.controller`` (none: the profile's built-in
        controller). In Python it runs between the steps of the compiled world
        (:class:`~shipland.sim.world.World`); compiled, inside the loop.

    Returns
    -------
    SimResult

    Raises
    ------
    ControllerError
        The controller could not be loaded, raised, or gave a command that is not four
        finite numbers (one line naming it).
    """
    wall_start = _time.perf_counter()
    cfg = load_scenario(scenario, overrides)
    if controller is not None or cfg.simulation.controller is not None:
        cfg = without_manager(cfg)  # a controller of one's own decides for itself
    cfg = with_recovery_schedule(cfg)
    if until_s is not None and until_s < cfg.simulation.duration_s:
        cfg = cfg.model_copy(update={"simulation": cfg.simulation.model_copy(
            update={"duration_s": float(until_s)})})
    sim = cfg.simulation
    if cfg.camera.perception == "rendered":  # named before anything is computed
        from shipland.metadata import require

        require("cv2", "vision", "camera.perception = \"rendered\"")
    plan = None
    if controller is None and sim.controller is not None:
        controller = sim.controller
    if controller is not None:  # named (loaded, checked, reset) before anything is computed
        from shipland.control.interface import (
            compiled_control,
            controller_name,
            load_controller,
            plan_of,
        )

        if isinstance(controller, str):
            controller = load_controller(controller)
        if compiled_control(controller) is None:
            return _simulate_python(cfg, controller, stop_at_contact, full_prediction,
                                    keep_frames, wall_start)
        plan = plan_of(controller, cfg)
        name = controller_name(controller)
    # a predicted t0: the loop compiles (or loads) while the predictor fits
    predicted = sim.t0_s is None and not cfg.recovery.enabled
    warming = warm_loop_in_background(cfg) if plan is None and predicted else None
    t0_s, t0_source, prediction = resolve_t0(cfg, full_prediction=full_prediction)
    if warming is not None:
        warming.join()
    if t0_s is None:
        return _no_window_result(cfg, prediction, wall_start, None if plan is None else name)
    cfg = cfg.model_copy(update={"simulation": sim.model_copy(update={"t0_s": float(t0_s)})})
    stop_at_contact = run_rule(cfg, stop_at_contact)
    n_steps = int(round(sim.duration_s / sim.dt_s))
    log_every = sim.log_every_steps
    check_run_size(n_steps, log_every, available_memory_bytes())
    noise = step_noise(sim.seed, sim.noise, n_steps + 1, cfg.noise.feature_amplitude_m,
                       cfg.noise.attitude_amplitude_rad)
    # one row every log_every steps and the last step's; rows past the last logged are dropped
    log = np.empty((n_steps // log_every + 2, SIGNAL_SIZE))
    camera = None
    loop = build_loop(cfg, t0_s, stop_at_contact, plan)
    start_moved_m = 0.0
    with compile_notice((loop.module.integrate_from,)):  # the first call compiles (or loads)
        if cfg.camera.perception == "rendered":
            cfg, start_moved_m = start_in_view(cfg, loop, noise[0])
        x0 = initial_state(cfg, loop, noise[0])
    carry = loop.new_carry(x0)
    if plan is not None:
        from shipland.sim.world import _forecast

        _fill_forecast(carry.work.controller, *_forecast(cfg, prediction, float(t0_s)))
    pauses = PauseServer(cfg, loop, float(t0_s), keep_frames)
    if pauses.needed:
        n_logged, code = _integrate_paused(pauses, carry, noise, n_steps, log, log_every)
    else:
        n_logged, code = loop.integrate(carry, noise, sim.dt_s, n_steps, log, log_every)
    camera = pauses.camera
    if plan is not None and carry.work.controller.fault[0] > 0.0:
        from shipland.control.interface import ControllerError

        tau = float(log[n_logged - 1, SIGNAL_SLICES["time"].start]) if n_logged else 0.0
        raise ControllerError(f"controller {name} gave a command that is not finite "
                              f"({np.array2string(carry.work.controller.command, precision=4)})"
                              f" at tau = {tau:.3f} s")
    return finish_run(cfg, float(t0_s), t0_source, prediction, log, n_logged, code, camera,
                      wall_start, None if plan is None else name,
                      carry.work.recovery if pauses.forecaster is not None else None,
                      start_moved_m)


def _fill_forecast(work, times: np.ndarray, values: np.ndarray, window: np.ndarray) -> None:
    k = min(work.forecast_time.size, times.size)
    work.forecast_time[:k] = times[:k]
    work.forecast[:, :k] = values[:, :k]
    work.window[:] = window


def _simulate_python(cfg: ScenarioConfig, controller: Any, stop_at_contact: bool | None,
                     full_prediction: bool, keep_frames: bool, wall_start: float) -> SimResult:
    """A controller in Python flies the World: a call at each of its samples, its command held
    in between."""
    from shipland.control.interface import checked_command, controller_name, plan_of
    from shipland.sim.world import World

    name = controller_name(controller)
    plan = plan_of(controller, cfg)  # checked and reset, before anything is computed
    world = World(cfg, command="thrust_torque" if plan.torque else "thrust_attitude",
                  rate_hz=plan.rate_hz, stop_at_contact=stop_at_contact,
                  keep_frames=keep_frames, full_prediction=full_prediction, name=name)
    resolved = resolve_t0(cfg, full_prediction=full_prediction)
    if resolved[0] is None:
        return _no_window_result(cfg, resolved[2], wall_start, name)
    world._resolved = resolved
    observation = world.reset()
    command = np.empty(4)
    while not world.done:
        checked_command(controller, observation, command, name)
        observation = world.step(command)
    result = world.result(name)
    result.metrics["wall_time_s"] = _time.perf_counter() - wall_start
    return result


def _integrate_paused(pauses: PauseServer, carry, noise: np.ndarray, n_steps: int,
                     log: np.ndarray, log_every: int) -> tuple[int, int]:
    """The run (from ``carry``) with its pauses for Python: the compiled loop pauses at a
    rendered camera's capture, the recovery manager's forecasts and a long run's deck-grid
    chunks, :class:`~shipland.sim.world.PauseServer` answers each, and the loop goes on.
    Returns ``(n_logged, code)``."""
    loop, dt = pauses.loop, pauses.cfg.simulation.dt_s
    while True:
        n_logged, code = loop.integrate(carry, noise, dt, n_steps, log, log_every, True)
        if code != RUN_PAUSED:
            return n_logged, code
        if not pauses.serve(carry):  # pragma: no cover - a pause without a Python side here
            block, _ = loop.paused_update(carry)
            raise RuntimeError(f"the loop paused at block {block!r}, which simulate does not "
                               "finish")


def _no_window_result(cfg: ScenarioConfig, prediction, wall_start: float,
                      controller: str | None = None) -> SimResult:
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
        "controller": controller or "built-in",
        "visibility": cfg.controller.safety.enabled,
        "prediction": prediction.to_dict(),
        "wall_time_s": _time.perf_counter() - wall_start,
        **_made_by(),
    }
    empty = {f.name: np.zeros((0, f.size)) if f.size > 1 else np.zeros(0) for f in SIGNAL_FIELDS}
    return SimResult(cfg, RunStatus.NO_WINDOW, message, metrics, empty, prediction)
