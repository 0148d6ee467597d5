"""``shipland/ShipLanding-v0``: the landing as a Gymnasium environment, on the World of
:mod:`shipland.sim.world` (the same compiled loop as ``simulate``).

**Observation**: the measured part of the controller's observation
(:data:`~shipland.control.observation.OBSERVATION_FIELDS`, ``MEASURED_SIZE`` values: features,
image points, the detection flag, the IMU, the thrust, the predicted window and deck forecast,
the time), with ``include_truth=True`` the ground truth after it; a value that is NaN (no
prediction with t0 fixed) is given as 0.

**Action**: four numbers in [-1, 1]: the thrust, from 0 to ``helicopter.thrust_max_n``, then
with ``command="thrust_attitude"`` (default) roll and pitch within
``controller.limits.max_tilt_deg`` and yaw within +-180 deg, tracked by the built-in attitude
loop; with ``"thrust_torque"`` the body torques within ``helicopter.torque_max_nm``. The action
is held for one sample, ``1 / rate_hz``.

**Reward** (:class:`Reward`): per sample, minus the feature error to the deck (m, ``q - q_d``
with ``q_d = [0, 0, z*]``) times ``error_weight`` and minus the squared action times
``action_weight``; on termination ``touchdown`` (within ``touchdown_error_m`` of the deck
centre at most ``touchdown_speed_mps`` into the deck), or the penalties of an unsafe touchdown,
a lost target or divergence.

**Terminations**: ``touchdown``, ``unsafe_touchdown``, ``target_lost`` (a point out of view, h <
0, with ``lost_when_out_of_view``, or behind the camera), ``diverged``; **truncation**: the
scenario's duration (``simulation.duration_s``). ``info`` holds the outcome, the time, ``h``
and the constraints in the manner of safe-control-gym: ``constraint_values`` (``h`` (m^2, >=
0: the target in view), the thrust demand's margin to its limit (N), the tilt's margin (deg))
and ``constraint_violation`` (how many are negative).

**Seeding**: ``reset(seed=s)`` seeds the environment's generator, from which the run's noise
seed is drawn: the same seed, the same episode, bit for bit. Options of ``reset``: ``scenario``
(``"A"``, ``"B"``, ``"SS3"``-``"SS6"``, a TOML file), ``overrides`` (dotted keys, as ``--set``).

**Render**: ``render_mode="rgb_array"`` gives the rendered camera's view of the current instant
(the ``vision`` extra, OpenCV), as an (H, W, 3) uint8 array.

**Baselines**: :class:`BaselinePolicy` flies the built-in paper or improved controller (the
reference implementations of :mod:`shipland.control.reference`) as a policy of the environment,
made with ``command="thrust_torque"`` and one action a step (``rate_hz = 1 /
simulation.dt_s``, 1000 by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from shipland.control.observation import (
    MEASURED_SIZE,
    OBS,
    OBSERVATION_SIZE,
    THRUST_ATTITUDE,
    THRUST_TORQUE,
)

#: Outcomes of an episode, as ``info["outcome"]`` gives them.
OUTCOMES = ("running", "touchdown", "unsafe_touchdown", "target_lost", "diverged", "time_limit")


@dataclass(frozen=True)
class Reward:
    """The reward's terms (module docstring): weights per sample and terminal values."""

    error_weight: float = 1.0  # 1/m, times the feature error to the deck
    action_weight: float = 0.01  # times the squared normalised action
    touchdown: float = 100.0
    unsafe_touchdown: float = -50.0
    target_lost: float = -100.0
    diverged: float = -100.0
    touchdown_error_m: float = 0.05
    touchdown_speed_mps: float = 0.5


class ShipLandingEnv(gym.Env):
    """The landing as a Gymnasium environment (module docstring).

    Parameters
    ----------
    scenario : str
        ``"A"``, ``"B"``, ``"SS3"``-``"SS6"`` or a scenario TOML file.
    overrides : dict, optional
        Dotted keys of the scenario (as ``--set``); default none: the scenario's own settings,
        t0 from the predictor at each reset (give ``simulation.t0_s``, e.g. 95 s for A, to
        skip it) and its 20 s of landing phase.
    command : str
        ``"thrust_attitude"`` or ``"thrust_torque"``.
    rate_hz : float
        Actions per second of simulated time (Hz).
    reward : Reward
        The reward's terms.
    include_truth : bool
        Append the ground truth to the observation.
    lost_when_out_of_view : bool
        End the episode once a target point leaves the view (h < 0).
    render_mode : str, optional
        ``"rgb_array"``: the rendered camera's view.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, scenario: str = "A", *, overrides: dict[str, Any] | None = None,
                 command: str = THRUST_ATTITUDE, rate_hz: float = 50.0,
                 reward: Reward | None = None, include_truth: bool = False,
                 lost_when_out_of_view: bool = True, render_mode: str | None = None) -> None:
        from shipland.config import load_scenario

        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: {render_mode!r} (allowed: None, 'rgb_array')")
        self.scenario = scenario
        self.overrides = dict(overrides if overrides is not None else {})
        self.command = command
        self.rate_hz = float(rate_hz)
        self.reward_terms = reward or Reward()
        self.include_truth = include_truth
        self.lost_when_out_of_view = lost_when_out_of_view
        self.render_mode = render_mode
        self._configure(load_scenario(scenario, self.overrides))
        size = OBSERVATION_SIZE if include_truth else MEASURED_SIZE
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.world = None
        self._renderer = None

    def _configure(self, cfg) -> None:
        heli = cfg.helicopter
        self.config = cfg
        self.thrust_max_n = heli.thrust_max_n
        if self.command == THRUST_TORQUE:
            self.scale = np.array([heli.torque_max_nm] * 3)
        elif self.command == THRUST_ATTITUDE:
            tilt = math.radians(cfg.controller.limits.max_tilt_deg)
            self.scale = np.array([tilt, tilt, math.pi])
        else:
            raise ValueError(f"command: {self.command!r} (allowed: {THRUST_ATTITUDE}, "
                             f"{THRUST_TORQUE})")
        self.q_d = np.array([0.0, 0.0, cfg.camera.desired_depth_m])

    # ------------------------------------------------------------------------------ reset

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        from shipland.sim.world import World

        super().reset(seed=seed)
        options = dict(options or {})
        scenario = options.pop("scenario", self.scenario)
        overrides = {**self.overrides, **options.pop("overrides", {})}
        if options:
            raise ValueError(f"reset options: {sorted(options)} (allowed: scenario, overrides)")
        from shipland.config import load_scenario

        if scenario != self.scenario or overrides != self.overrides:
            self._configure(load_scenario(scenario, overrides))
        run_seed = int(self.np_random.integers(0, 2**31 - 1))
        self.world = World(scenario, run_seed, overrides=overrides, command=self.command,
                           rate_hz=self.rate_hz, stop_at_contact=True, name="the policy")
        observation = self.world.reset()
        self.outcome = "running"
        return self._observation(observation.vector), self._info()

    def _observation(self, vector: np.ndarray) -> np.ndarray:
        part = vector if self.include_truth else vector[:MEASURED_SIZE]
        return np.nan_to_num(part, nan=0.0, posinf=0.0, neginf=0.0)

    # ------------------------------------------------------------------------------- step

    def command_of(self, action: np.ndarray) -> np.ndarray:
        """The command (thrust N, then torques N m or roll, pitch, yaw rad) of an action in
        [-1, 1]^4 (clipped to it)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return np.concatenate(([0.5 * (a[0] + 1.0) * self.thrust_max_n], a[1:] * self.scale))

    def action_of(self, command: np.ndarray) -> np.ndarray:
        """The action (float64, in [-1, 1]^4) of a command, :meth:`command_of` inverted; a
        command beyond the limits is clipped to them, as the plant clips it."""
        c = np.asarray(command, dtype=np.float64)
        a = np.concatenate(([2.0 * c[0] / self.thrust_max_n - 1.0], c[1:] / self.scale))
        return np.clip(a, -1.0, 1.0)

    def step(self, action):
        if self.world is None or self.world.done:
            raise RuntimeError("ShipLandingEnv.step: call reset() first (the episode ended)")
        observation = self.world.step(self.command_of(action))
        row = self.world.last_row()
        terms = self.reward_terms
        error = float(np.linalg.norm(observation.truth_features - self.q_d))
        a = np.asarray(action, dtype=np.float64)
        reward = -terms.error_weight * error - terms.action_weight * float(a @ a)
        h = float(row["h"][0])
        terminated = False
        truncated = False
        if self.world.done:
            self.outcome = self._outcome()
            terminated = self.outcome != "time_limit"
            truncated = not terminated
            reward += {"touchdown": terms.touchdown, "unsafe_touchdown": terms.unsafe_touchdown,
                       "target_lost": terms.target_lost, "diverged": terms.diverged}.get(
                           self.outcome, 0.0)
        elif self.lost_when_out_of_view and h < 0.0:
            self.outcome = "target_lost"
            terminated = True
            reward += terms.target_lost
            self.world.done = True
        return (self._observation(observation.vector), float(reward), terminated, truncated,
                self._info(row))

    def _outcome(self) -> str:
        from shipland.framework.runtime import RUN_COMPLETED, RUN_LANDED, RUN_TARGET_BEHIND
        from shipland.framework.runtime import RUN_TARGET_LOST as LOST

        code = self.world.code
        if code == RUN_LANDED:
            metrics = self.world.result().metrics
            contact = metrics.get("contact") or {}
            terms = self.reward_terms
            safe = (contact.get("position_error_m", math.inf) <= terms.touchdown_error_m
                    and abs(contact.get("vertical_speed_mps", math.inf))
                    <= terms.touchdown_speed_mps)
            return "touchdown" if safe else "unsafe_touchdown"
        if code in (LOST, RUN_TARGET_BEHIND):
            return "target_lost"
        if code == RUN_COMPLETED:
            return "time_limit"
        return "diverged"

    def _info(self, row: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
        row = row if row is not None else self.world.last_row()
        h = float(row["h"][0])
        thrust_margin = self.thrust_max_n - float(row["thrust_demand"][0])
        u = row["u_applied"]
        norm = float(np.linalg.norm(u))
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, u[2] / norm)))) if norm > 0 else 0.0
        tilt_margin = self.config.controller.limits.max_tilt_deg - tilt
        values = np.array([h, thrust_margin, tilt_margin])
        values = np.nan_to_num(values, nan=0.0)
        return {"outcome": self.outcome, "time_s": self.world.time_s, "h_m2": h,
                "constraint_values": values,
                "constraint_violation": int(np.count_nonzero(values < 0.0))}

    # ----------------------------------------------------------------------------- render

    def render(self):
        if self.render_mode != "rgb_array" or self.world is None:
            return None
        from shipland.perception.perception import camera_pose, perception_params
        from shipland.perception.render import FrameRenderer
        from shipland.sim.world import camera_instant

        if self._renderer is None:
            from shipland.perception.perception import board_from_config, sensor_from_config

            cfg = self.world.config
            params = perception_params(cfg)
            board = board_from_config(cfg)  # the target on the flight deck, as the camera sees it
            self._renderer = (FrameRenderer(sensor_from_config(cfg.camera), board),
                              params, np.random.default_rng(0))
        renderer, params, rng = self._renderer
        now = camera_instant(self.world.loop, self.world.carry)
        r_ic, position = camera_pose(params.camera, now.position_m, now.quaternion)
        image = renderer.render(r_ic, position, now.corners_m.copy(), rng=rng)
        return np.repeat(image[:, :, None], 3, axis=2)

    def close(self) -> None:
        self.world = None
        self._renderer = None


class BaselinePolicy:
    """The built-in controller of a profile as a policy of :class:`ShipLandingEnv`: its reference
    implementation (:class:`~shipland.control.reference.BuiltinController`) given the
    environment's observation, its command returned as an action
    (:meth:`ShipLandingEnv.action_of`).

    The environment must take torques, one action a step: ``command="thrust_torque"``,
    ``rate_hz = 1 / simulation.dt_s``. The policy is reset at the first observation of each
    episode, for the episode's scenario. It reads the measured observation only: without
    ``include_truth`` the ground truth it is given is zero, the true features the measured ones
    (the controller's blocks read the true features and velocities only for diagnostics they
    do not pass on), and a NaN made 0 (the window and forecast, with t0 fixed) is not read.

    Parameters
    ----------
    env : gymnasium.Env
        The environment (wrapped or not).
    profile : str
        ``"paper"`` or ``"improved"``.

    Raises
    ------
    ValueError
        The environment takes attitudes, or its rate is not one action a step.
    """

    def __init__(self, env, profile: str = "improved") -> None:
        from shipland.control.interface import Observation
        from shipland.control.reference import reference_controller

        if profile not in ("paper", "improved"):
            raise ValueError(f"BaselinePolicy: profile {profile!r} (allowed: paper, improved)")
        self.env = env.unwrapped
        dt = self.env.config.simulation.dt_s
        if self.env.command != THRUST_TORQUE or abs(self.env.rate_hz * dt - 1.0) > 1e-9:
            raise ValueError(f"BaselinePolicy: make the environment with command="
                             f"\"{THRUST_TORQUE}\" and rate_hz={1.0 / dt:g} (one action a step "
                             f"of simulation.dt_s = {dt:g} s; it has command={self.env.command!r},"
                             f" rate_hz={self.env.rate_hz:g})")
        self.profile = profile
        self.controller = reference_controller(profile)
        self.observation = Observation(np.zeros(OBSERVATION_SIZE))
        self._world = None

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action for the environment's ``observation``."""
        world = self.env.world
        if world is not self._world:  # a new episode
            self.controller.reset(world.config, world.config.simulation.seed)
            self._world = world
        vector = self.observation.vector
        vector[:] = 0.0
        vector[:observation.shape[0]] = observation
        if observation.shape[0] < OBSERVATION_SIZE:  # the depth of those diagnostics: measured
            vector[OBS.truth_features:OBS.truth_features + 3] = vector[OBS.features:
                                                                       OBS.features + 3]
        return self.env.action_of(self.controller(self.observation))
