"""The block of a controller of one's own (:mod:`shipland.control.interface`): it takes the place
of the built-in translational controller, visibility filter and attitude loop (a command of
thrust and torques) or of the first two (thrust and attitude, tracked by the built-in attitude
loop), and is sampled at the controller's own rate, its command held in between (zero-order
hold).

At each sample time (the first step at or after ``j / rate_hz``), after the step's first
evaluation, the block writes the observation (:mod:`shipland.control.observation`) into its
work. Then either

- *in Python*: the loop pauses; Python calls the controller with the observation, checks the
  command and writes it into the block's held outputs (:func:`apply_command_into`), and the loop
  evaluates the step again and goes on (:class:`shipland.sim.world.World`); or
- *compiled*: the controller's own numba function ``control(observation, memory, command)``
  runs in the loop (its parameters are ports: the block's ``observation``, its ``memory`` and its
  ``command``), then :func:`apply_update` holds the command, and the step is evaluated again.

The plant's limits (``helicopter.thrust_max_n``, ``torque_max_nm``) apply to the held command as
to the built-in one: a thrust below 0 is 0.

=================  ==========================================================================
reads              at its samples: ``q_meas``, ``seen_u/n``, ``q_meas_att``, ``q_true``
                   (camera), ``blind`` (a sampled camera), ``omega``, ``quaternion``,
                   ``position``, ``velocity`` (the helicopter's state), ``thrust`` (plant),
                   ``d_t`` (the disturbances), ``deck_motion``, ``ship_euler`` (ship)
writes             held: ``u_applied`` (3, m/s^2; logged: the thrust along the commanded body
                   axis), thrust and torque: ``torque_demand`` (3, N m; logged); thrust and
                   attitude: ``target_yaw`` (1, rad, the yaw the attitude loop turns to);
                   ``q_hat`` (3, m: the features of the last sample, which a rendered camera's
                   blind frame holds); ``observation``, ``memory``, ``command``
keeps              its held outputs (discrete)
=================  ==========================================================================
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from shipland.control.observation import COMMAND_SIZE, OBS, OBSERVATION_SIZE
from shipland.frames.quaternion import body_z_axis, quat_from_euler_zyx_into, rotation_matrix_into
from shipland.framework.block import Block, Check, Output, RunContext, Update
from shipland.framework.runtime import RUN_COMPLETED, RUN_DIVERGED
from shipland.jit import inline_kernel, kernel


class UserControllerParams(NamedTuple):
    """The controller's period (s, ``1 / rate_hz``), its command, the helicopter's mass (kg)
    and gravity (m/s^2), the initial memory of a compiled controller and the size of the deck
    forecast it is given."""

    period_s: float
    torque_command: bool  # thrust and torques; else thrust and attitude
    mass_kg: float
    gravity_mps2: float
    initial_memory: np.ndarray
    forecast_samples: int


class UserControllerWork(NamedTuple):
    u_applied: np.ndarray  # (3,) m/s^2, held
    torque_demand: np.ndarray  # (3,) N m, held (thrust and torques)
    target_yaw: np.ndarray  # (1,) rad, held (thrust and attitude)
    q_hat: np.ndarray  # (3,) m: the features of the last sample
    observation: np.ndarray  # (OBSERVATION_SIZE,)
    memory: np.ndarray  # a compiled controller's own state
    command: np.ndarray  # (4,)
    fault: np.ndarray  # (1,) 1 when a compiled controller gave a non-finite command
    rotation: np.ndarray  # (3, 3) scratch: R(Q)
    quaternion: np.ndarray  # (4,) scratch: the commanded attitude
    forecast_time: np.ndarray  # (K,) s, landing-phase time of the deck forecast (NaN: none)
    forecast: np.ndarray  # (2, K) rad, its roll and pitch
    window: np.ndarray  # (2,) s, the predicted window in landing-phase time (NaN: none)
    blind: np.ndarray  # (1,) no blind frames without a rendered camera


def forecast_samples(cfg) -> int:
    """Samples of the predictor's forecast over its horizon (``prediction.horizon_s`` at
    ``prediction.sample_period_s``, both ends)."""
    p = cfg.prediction
    return int(round(p.horizon_s / p.sample_period_s)) + 1


def user_params(cfg, context: RunContext, memory: np.ndarray | None = None,
                rate_hz: float = 50.0, torque: bool = True) -> UserControllerParams:
    heli = cfg.helicopter
    return UserControllerParams(
        period_s=1.0 / rate_hz, torque_command=torque, mass_kg=heli.mass_kg,
        gravity_mps2=heli.gravity_mps2,
        initial_memory=(np.zeros(0) if memory is None
                        else np.ascontiguousarray(memory, dtype=np.float64).copy()),
        forecast_samples=forecast_samples(cfg))


def user_work(params: UserControllerParams, out) -> UserControllerWork:
    k = params.forecast_samples
    work = UserControllerWork(
        out("u_applied", 3), out("torque_demand", 3) if params.torque_command else np.zeros(3),
        np.zeros(1), np.zeros(3), np.zeros(OBSERVATION_SIZE), params.initial_memory.copy(),
        np.zeros(COMMAND_SIZE), np.zeros(1), np.zeros((3, 3)), np.zeros(4), np.full(k, np.nan),
        np.full((2, k), np.nan), np.full(2, np.nan), np.zeros(1))
    # held before the first sample (only the step-0 evaluation before it sees them): hover
    work.u_applied[:] = (0.0, 0.0, params.gravity_mps2)
    work.torque_demand[:] = 0.0
    work.command[:] = (params.mass_kg * params.gravity_mps2, 0.0, 0.0, 0.0)
    return work


@kernel
def _interpolate(times: np.ndarray, values: np.ndarray, t: float) -> float:
    """``values`` at ``t`` by straight lines between ``times`` (ascending); NaN outside them."""
    n = times.shape[0]
    if n == 0 or not (times[0] <= t <= times[n - 1]):
        return np.nan
    for i in range(n - 1):
        if t <= times[i + 1]:
            span = times[i + 1] - times[i]
            w = (t - times[i]) / span if span > 0.0 else 0.0
            return values[i] + w * (values[i + 1] - values[i])
    return values[n - 1]


@kernel
def observe_into(obs, tau, q_meas, seen_u, seen_n, blind, q_meas_att, omega, thrust, mass_kg,
                 d_t, quaternion, position, velocity, deck_motion, ship_euler, q_true, rotation,
                 forecast_time, forecast, window) -> None:
    """The observation (:data:`shipland.control.observation.OBSERVATION_FIELDS`) into ``obs``
    from the loop's signals at ``tau`` (s); ``rotation`` (3, 3) is scratch. The accelerometer's
    specific force is ``-(T / m) e3 + R^T d_t`` in body axes (thrust and the aerodynamic
    force per unit mass, noise-free)."""
    obs[OBS.time] = tau
    for i in range(3):
        obs[OBS.features + i] = q_meas[i]
        obs[OBS.body_rates + i] = omega[i]
        obs[OBS.truth_position + i] = position[i]
        obs[OBS.truth_velocity + i] = velocity[i]
        obs[OBS.truth_deck_position + i] = deck_motion[i]
        obs[OBS.truth_deck_velocity + i] = deck_motion[3 + i]
        obs[OBS.truth_deck_euler + i] = ship_euler[i]
        obs[OBS.truth_features + i] = q_true[i]
    for i in range(4):
        obs[OBS.image_u + i] = seen_u[i]
        obs[OBS.image_n + i] = seen_n[i]
        obs[OBS.attitude + i] = q_meas_att[i]
        obs[OBS.truth_attitude + i] = quaternion[i]
    obs[OBS.detected] = 0.0 if blind[0] > 0.0 else 1.0
    rotation_matrix_into(quaternion, rotation)
    for i in range(3):  # R^T d_t
        obs[OBS.specific_force + i] = (rotation[0, i] * d_t[0] + rotation[1, i] * d_t[1]
                                       + rotation[2, i] * d_t[2])
    obs[OBS.specific_force + 2] -= thrust[0] / mass_kg
    obs[OBS.thrust] = thrust[0]
    obs[OBS.window] = window[0]
    obs[OBS.window + 1] = window[1]
    obs[OBS.deck_forecast] = _interpolate(forecast_time, forecast[0], tau)
    obs[OBS.deck_forecast + 1] = _interpolate(forecast_time, forecast[1], tau)


@kernel
def apply_command_into(params, work) -> bool:
    """Hold ``work.command`` (module docstring): the thrust as ``u_applied`` along the body axis
    it is to act on (the measured attitude's for a torque command, the commanded attitude's
    otherwise), the torques or the commanded yaw. A command that is not finite is not held and
    sets ``work.fault``; returns whether it was held."""
    c = work.command
    for i in range(COMMAND_SIZE):
        if not math.isfinite(c[i]):
            work.fault[0] = 1.0
            return False
    obs = work.observation
    if params.torque_command:
        for i in range(4):
            work.quaternion[i] = obs[OBS.attitude + i]
        for i in range(3):
            work.torque_demand[i] = c[1 + i]
    else:  # thrust and attitude: (46) and the yaw turn about the thrust axis give it back
        quat_from_euler_zyx_into(c[3], c[2], c[1], work.quaternion)
        if work.quaternion[0] < 0.0:
            for i in range(4):
                work.quaternion[i] = -work.quaternion[i]
        work.target_yaw[0] = 2.0 * math.atan2(work.quaternion[3], work.quaternion[0])
    bx, by, bz = body_z_axis(work.quaternion)
    norm = math.sqrt(bx * bx + by * by + bz * bz)
    # a thrust below 0 is 0 (the plant's limit); a direction is kept for the attitude loop
    a = max(c[0], 1e-9 * params.mass_kg) / params.mass_kg / norm
    work.u_applied[0] = a * bx
    work.u_applied[1] = a * by
    work.u_applied[2] = a * bz
    return True


@inline_kernel
def observe_update(tau, q_meas, seen_u, seen_n, blind, q_meas_att, omega, thrust, d_t,
                   quaternion, position, velocity, deck_motion, ship_euler, q_true, pause,
                   params, work) -> bool:
    """At a sample: the observation into ``work.observation`` (and, with ``pause``, the loop
    stops here for the controller in Python)."""
    observe_into(work.observation, tau, q_meas, seen_u, seen_n, blind, q_meas_att, omega,
                 thrust, params.mass_kg, d_t, quaternion, position, velocity, deck_motion,
                 ship_euler, q_true, work.rotation, work.forecast_time, work.forecast,
                 work.window)
    for i in range(3):
        work.q_hat[i] = q_meas[i]
    return False


@inline_kernel
def apply_update(params, work) -> bool:
    """After a compiled controller's ``control``: its command held; the step is evaluated
    again."""
    apply_command_into(params, work)
    return True


@inline_kernel
def controller_fault(params, work) -> int:
    """A compiled controller's command that is not finite ends the run (the simulation names
    the controller)."""
    return RUN_DIVERGED if work.fault[0] > 0.0 else RUN_COMPLETED


_TORQUE_OUTPUTS = (Output("u_applied", 3, log="u_applied"),
                   Output("torque_demand", 3, log="torque_demand"))
_ATTITUDE_OUTPUTS = (Output("u_applied", 3, log="u_applied"), Output("target_yaw", 1))
_COMMON_OUTPUTS = (Output("q_hat", 3), Output("observation", OBSERVATION_SIZE),
                   Output("memory", 0), Output("command", COMMAND_SIZE))


@lru_cache(maxsize=32)
def user_controller_block(torque: bool, control=None, label: str = "in Python",
                          tag: str = "") -> Block:
    """The controller block: thrust and torques (``torque``) or thrust and attitude; ``control``
    the controller's compiled ``control(observation, memory, command)`` (None: the controller
    runs in Python, the loop pauses at each sample). ``tag`` (a digest of the controller's
    source) enters the generated loop's source, so that an edited controller compiles anew."""
    outputs = (_TORQUE_OUTPUTS if torque else _ATTITUDE_OUTPUTS) + _COMMON_OUTPUTS
    command = "thrust and torque" if torque else "thrust and attitude"
    if control is None:
        updates = (Update(observe_update, when="step_outputs", period_field="period_s",
                          reevaluate=True, pauses=True),)
    else:
        updates = (Update(observe_update, when="step_outputs", period_field="period_s",
                          reevaluate=True),
                   Update(control, when="step_outputs", period_field="period_s",
                          reevaluate=True),
                   Update(apply_update, when="step_outputs", period_field="period_s",
                          reevaluate=True))
    return Block(
        name="controller", variant=f"{label}, {command}",
        summary=f"a controller of one's own, sampled at its rate{f' [{tag}]' if tag else ''}",
        make_params=user_params, make_work=user_work, outputs=outputs, updates=updates,
        checks=(Check(controller_fault, order=-1),),
        held_outputs=tuple(o.name for o in outputs), discrete=("memory",),
        optional=("blind",))


# --------------------------------------------------------------------------------------------
# The world's clock: a pause at a period, for Python to look at the loop (the World with the
# built-in controller)
# --------------------------------------------------------------------------------------------


class ClockParams(NamedTuple):
    period_s: float


def clock_params(cfg, context: RunContext, rate_hz: float = 50.0) -> ClockParams:
    return ClockParams(1.0 / rate_hz)


def clock_work(params: ClockParams, out) -> tuple:
    return ()


@inline_kernel
def clock_sample(pause) -> bool:
    """Nothing but the pause: the step is evaluated again, which changes nothing."""
    return False


CLOCK = Block(
    name="clock", variant="a pause at a period", summary="the World's samples of the loop",
    make_params=clock_params, make_work=clock_work,
    updates=(Update(clock_sample, when="step_outputs", period_field="period_s",
                    reevaluate=True, pauses=True),))


class ControllerPlan(NamedTuple):
    """How a loop flies a controller of one's own (:func:`shipland.control.interface.plan_of`):
    its command (``torque``: thrust and torques), its rate (Hz), its compiled ``control``
    function (None: in Python), the digest of its source (``tag``), the initial ``memory`` of a
    compiled controller and the name the loop's blocks and errors give it."""

    torque: bool
    rate_hz: float
    control: object = None
    tag: str = ""
    memory: object = None
    name: str = "controller"

    def block(self) -> Block:
        label = "in Python" if self.control is None else "compiled"
        return user_controller_block(self.torque, self.control, label, self.tag)
