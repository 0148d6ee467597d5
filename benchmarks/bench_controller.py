"""A controller of one's own: controller calls per second of a trivial controller in Python at
50 Hz (the world at its 1 ms step), the cost of a step of the loop with a compiled (numba)
controller against the built-in controller's (in the same run), and the Gymnasium
environment's steps per second, single and vectorised.

    python benchmarks/bench_controller.py [--repeat 3] [--seconds 10]

Timings are medians over repeats, after a first run that compiles or loads each loop.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba
import numpy as np

from shipland.control.observation import OBS

OVER = {"simulation.t0_s": 95.0}


class Level:
    """The trivial controller: the hover thrust, level (thrust and attitude)."""

    rate_hz = 50.0
    command = "thrust_attitude"

    def reset(self, config, seed):
        self.hover = [config.helicopter.mass_kg * config.helicopter.gravity_mps2, 0.0, 0.0, 0.0]

    def __call__(self, obs):
        return self.hover


@numba.njit(cache=True)
def damping_control(observation, memory, command):
    command[0] = memory[0] * (1.0 + 0.1 * (observation[OBS.features + 2] - 1.0))
    for i in range(3):
        command[1 + i] = -0.8 * observation[OBS.body_rates + i]


class CompiledDamping:
    """A compiled controller at the loop's rate (1 kHz): hover thrust, damped body rates."""

    rate_hz = 1000.0
    command = "thrust_torque"
    control = damping_control
    memory_size = 1

    def reset(self, config, seed):
        return np.array([config.helicopter.mass_kg * config.helicopter.gravity_mps2])


def _median(fn, repeat: int) -> float:
    fn()  # compiles or loads
    return statistics.median(_timed(fn) for _ in range(repeat))


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def python_calls(seconds: float, repeat: int) -> None:
    from shipland.control.interface import checked_command
    from shipland.sim.world import World

    controller = Level()
    world = World("A", overrides={**OVER, "simulation.duration_s": seconds},
                  command=controller.command, rate_hz=controller.rate_hz)
    calls = [0]

    def episode():
        obs = world.reset()
        controller.reset(world.config, 0)
        command = np.empty(4)
        calls[0] = 0
        while not world.done:
            checked_command(controller, obs, command, "Level")
            obs = world.step(command)
            calls[0] += 1

    wall = _median(episode, repeat)
    steps = int(round(world.time_s / world.config.simulation.dt_s))
    print(f"python controller   {calls[0]} calls at 50 Hz over {world.time_s:.1f} s "
          f"({steps} steps of 1 ms) in {wall:.3f} s: {calls[0] / wall:,.0f} calls/s, "
          f"{wall / steps * 1e6:.2f} us per step of the world")


def compiled_ratio(seconds: float, repeat: int) -> None:
    from shipland.config import load_scenario
    from shipland.control.interface import load_controller, plan_of
    from shipland.sim.noise import step_noise
    from shipland.sim.simulate import initial_state
    from shipland.sim.wiring import build_loop

    cfg = load_scenario("A", {**OVER, "simulation.duration_s": seconds})
    n = int(round(seconds / cfg.simulation.dt_s))
    noise = step_noise(0, "paper", n + 1, 0.01, 0.01)
    plans = {"built-in (paper)": None,
             "compiled controller": plan_of(load_controller(f"{__file__}:CompiledDamping"), cfg)}
    loops = {}
    for name, plan in plans.items():
        loop = build_loop(cfg, 95.0, False, plan)
        loops[name] = (loop, initial_state(cfg, loop, noise[0]),
                       np.empty((n + 2, loop.diagram.row_size)))

    def run(name):
        loop, x0, log = loops[name]
        rows, code = loop.integrate(loop.new_carry(x0), noise, cfg.simulation.dt_s, n, log, 1)
        return rows

    times = {name: [] for name in loops}
    for name in loops:
        run(name)
    for _ in range(repeat):  # alternating, so that both see the same machine
        for name in loops:
            start = time.perf_counter()
            rows = run(name)
            times[name].append((time.perf_counter() - start) / rows)
    base = statistics.median(times["built-in (paper)"])
    for name, values in times.items():
        step = statistics.median(values)
        print(f"{name:<19} {step * 1e6:6.2f} us per step ({step / base:.3f} x the built-in)")


def env_steps(seconds: float, repeat: int) -> None:
    import gymnasium as gym

    from shipland.envs.landing import ShipLandingEnv

    over = {**OVER, "simulation.duration_s": seconds}

    def make():
        return ShipLandingEnv(overrides=over, lost_when_out_of_view=False)

    single = make()
    hover = np.array([2.0 * 7.4 * 9.81 / 85.0 - 1.0, 0.0, 0.0, 0.0], dtype=np.float32)

    def episode_single():
        single.reset(seed=0)
        count = 0
        done = False
        while not done:
            _, _, term, trunc, _ = single.step(hover)
            done = term or trunc
            count += 1
        return count

    count = episode_single()
    wall = _median(episode_single, repeat)
    print(f"environment         {count / wall:,.0f} steps/s single ({count} steps an episode)")
    for label, cls, n_envs in (("sync", gym.vector.SyncVectorEnv, 4),
                               ("async", gym.vector.AsyncVectorEnv, os.cpu_count() or 2)):
        envs = cls([make] * n_envs)
        envs.reset(seed=list(range(n_envs)))
        actions = np.stack([hover] * n_envs)
        steps = 500

        def burst(envs=envs, actions=actions, steps=steps):
            for _ in range(steps):
                envs.step(actions)

        wall = _median(burst, repeat)
        print(f"environment         {steps * n_envs / wall:,.0f} steps/s, {label} vector of "
              f"{n_envs}")
        envs.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds a run")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    print(f"machine load {load:.2f} on {os.cpu_count()} cores")
    python_calls(args.seconds, args.repeat)
    compiled_ratio(args.seconds, args.repeat)
    env_steps(args.seconds, args.repeat)


if __name__ == "__main__":
    main()
