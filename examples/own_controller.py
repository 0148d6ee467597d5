"""A controller of one's own, flown through the same world and judged by the same metrics as the
paper's and the improved controllers: ``shipland compare`` on Scenario A and sea state 4.

    python examples/own_controller.py [--scenarios A,SS4] [--out results/own-controller]

The controller (the class below) is a PD on the image features with a thrust-and-attitude
command, sampled at 50 Hz: the features obey q_ddot = U - g e3 + D, so it commands
U = g e3 - kp (q - q_d) - kd q_dot, with q_dot from the features' low-passed differences, and
brings q_d down at 0.3 m/s to a little below z*, where the gear meets the deck. It knows
nothing of the estimator, the observer or the visibility filter of the built-in designs. The
same file is what ``--controller examples/own_controller.py`` loads.
"""

from __future__ import annotations

import math

import numpy as np


class FeaturePD:
    """A PD on the image features (module docstring)."""

    rate_hz = 50.0
    command = "thrust_attitude"  # thrust (N), roll, pitch, yaw (rad)

    def reset(self, config, seed):
        self.m, self.g = config.helicopter.mass_kg, config.helicopter.gravity_mps2
        self.z_end = config.camera.desired_depth_m - 0.1  # q_d z at the end: the gear on deck
        self.previous, self.rate, self.q_d = None, np.zeros(3), None

    def __call__(self, obs):
        q = obs.features  # measured, m
        if self.q_d is None:  # the set-point comes down from where the target was first seen
            self.q_d = np.array([0.0, 0.0, q[2]])
        self.q_d[2] = max(self.z_end, self.q_d[2] - 0.3 / self.rate_hz)  # at 0.3 m/s
        if self.previous is not None:  # q_dot, low-passed (m/s)
            self.rate += 0.3 * ((q - self.previous) * self.rate_hz - self.rate)
        self.previous = q.copy()
        u = np.array([0.0, 0.0, self.g]) - 2.0 * (q - self.q_d) - 2.4 * self.rate
        d = u / np.linalg.norm(u)  # the body z axis along U
        return [self.m * np.linalg.norm(u), -math.asin(d[1]), math.atan2(d[0], d[2]), 0.0]


def main() -> None:
    import argparse
    from pathlib import Path

    from shipland.cli import main as shipland

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenarios", default="A,SS4", help="comma-separated (default A,SS4)")
    parser.add_argument("--out", type=Path, default=Path("results/own-controller"))
    args = parser.parse_args()
    for scenario in args.scenarios.split(","):
        code = shipland(["compare", scenario, "--controller", f"{__file__}:FeaturePD",
                         "--out", str(args.out / scenario), "--no-report"])
        if code:
            raise SystemExit(code)


if __name__ == "__main__":
    main()
