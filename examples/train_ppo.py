"""A policy trained with stable-baselines3's PPO on ``shipland/ShipLanding-v0`` (the ``rl``
extra), then flown as a controller of one's own and judged by the campaign's metrics.

    python examples/train_ppo.py [--steps 4000] [--episodes 3] [--seed 0]

A few thousand steps teach it little (the landing takes millions); the point is the path: the
environment, the training, and the trained policy flown through ``simulate`` like any
controller, its runs flattened as a campaign's rows are.
"""

from __future__ import annotations

import argparse

import numpy as np

from shipland.envs.landing import ShipLandingEnv

SCENARIO = {"simulation.t0_s": 95.0, "simulation.duration_s": 5.0}


class PolicyController:
    """A trained policy as a controller of one's own: the environment's observation and action
    scaling, the policy's deterministic action."""

    command = "thrust_attitude"

    def __init__(self, model, env: ShipLandingEnv) -> None:
        self.model, self.env, self.rate_hz = model, env, env.rate_hz

    def reset(self, config, seed):
        return None

    def __call__(self, obs):
        action, _ = self.model.predict(self.env._observation(obs.vector), deterministic=True)
        return self.env.command_of(action)


def main() -> None:
    from stable_baselines3 import PPO

    from shipland.analysis.catalog import flatten_metrics
    from shipland.sim.simulate import simulate

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=4000, help="training steps (actions)")
    parser.add_argument("--episodes", type=int, default=3, help="evaluation runs")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = ShipLandingEnv(overrides=SCENARIO)
    model = PPO("MlpPolicy", env, n_steps=512, batch_size=128, seed=args.seed, verbose=0,
                device="cpu")
    model.learn(total_timesteps=args.steps)
    policy = PolicyController(model, env)
    rows = [flatten_metrics(simulate("A", overrides={**SCENARIO, "simulation.seed": seed},
                                     controller=policy).metrics)
            for seed in range(args.episodes)]
    print(f"PPO, {args.steps} steps, {args.episodes} runs of A ({SCENARIO})")
    print("| run | status | final error (m) | min h (m^2) | peak thrust (N) | contact |")
    print("|---|---|---|---|---|---|")
    for seed, row in enumerate(rows):
        print(f"| {seed} | {row['status']} | {row['final_error_m']:.3f} | "
              f"{row['min_h_m2']:.3g} | {row['peak_thrust_demand_n']:.1f} | "
              f"{'yes' if row.get('contact') else 'no'} |")
    errors = np.array([row["final_error_m"] for row in rows])
    print(f"mean final error {errors.mean():.3f} m")


if __name__ == "__main__":
    main()
