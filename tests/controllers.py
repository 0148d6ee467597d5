"""Controllers of one's own for the tests of the controller interface (``test_controller.py``):
the same damping law in Python and compiled with numba, a feature PD with an attitude command,
and controllers that fail in each of the ways a run must name."""

from __future__ import annotations

import math

import numba
import numpy as np

from shipland.control.observation import OBS

GAIN = 0.8  # N m per rad/s


class Damping:
    """Hover thrust and torques that damp the body rates, in Python."""

    rate_hz = 50.0
    command = "thrust_torque"

    def reset(self, config, seed):
        self.hover = config.helicopter.mass_kg * config.helicopter.gravity_mps2
        self.calls = 0

    def __call__(self, obs):
        self.calls += 1
        w = obs.body_rates
        return (self.hover * (1.0 + 0.1 * (obs.features[2] - 1.0)), -GAIN * w[0],
                -GAIN * w[1], -GAIN * w[2])


@numba.njit(cache=True)
def damping_control(observation, memory, command):
    command[0] = memory[0] * (1.0 + 0.1 * (observation[OBS.features + 2] - 1.0))
    for i in range(3):
        command[1 + i] = -GAIN * observation[OBS.body_rates + i]
    memory[1] += 1.0


class CompiledDamping:
    """:class:`Damping` compiled into the loop; ``memory`` holds the hover thrust and the
    calls."""

    rate_hz = 50.0
    command = "thrust_torque"
    control = damping_control
    memory_size = 2

    def reset(self, config, seed):
        return np.array([config.helicopter.mass_kg * config.helicopter.gravity_mps2, 0.0])


class FeaturePD:
    """A PD on the image features with a thrust-and-attitude command: U = g e3 + kp (q_d - q)
    - kd q_dot (q_ddot = U - g e3 + D), the features' rate from their low-passed differences."""

    rate_hz = 50.0
    command = "thrust_attitude"

    def reset(self, config, seed):
        self.m, self.g = config.helicopter.mass_kg, config.helicopter.gravity_mps2
        self.q_d = np.array([0.0, 0.0, config.camera.desired_depth_m - 0.1])
        self.previous = None
        self.rate = np.zeros(3)

    def __call__(self, obs):
        q = obs.features
        if self.previous is not None:
            self.rate += 0.3 * ((q - self.previous) * self.rate_hz - self.rate)
        self.previous = q.copy()
        u = np.array([0.0, 0.0, self.g]) - 1.0 * (q - self.q_d) - 1.6 * self.rate
        d = u / np.linalg.norm(u)
        return [self.m * np.linalg.norm(u), -math.asin(d[1]), math.atan2(d[0], d[2]), 0.0]


class Raises(Damping):
    def __call__(self, obs):
        if obs.time > 0.05:
            raise ZeroDivisionError("no gain left")
        return super().__call__(obs)


class ReturnsNaN(Damping):
    def __call__(self, obs):
        return [float("nan"), 0.0, 0.0, 0.0] if obs.time > 0.05 else super().__call__(obs)


class WrongShape(Damping):
    def __call__(self, obs):
        return [1.0, 2.0, 3.0]


@numba.njit(cache=True)
def nan_control(observation, memory, command):
    command[0] = np.nan if observation[OBS.time] > 0.05 else 72.0


class CompiledNaN:
    rate_hz = 50.0
    command = "thrust_torque"
    control = nan_control

    def reset(self, config, seed):
        return None
