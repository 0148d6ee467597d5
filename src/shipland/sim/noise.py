"""Measurement-noise samples of Section V, drawn once per run from its own stream
(docs/paper-corrections.md §4).

``paper``: U(0, A) as printed (mean +A/2); ``centered``: U(-A/2, A/2); ``none``: zeros.
Feature noise (m) is added to ``q_x, q_y``; attitude noise (rad) to the roll, pitch and yaw of the
measured attitude. Samples are fresh every control step and held over its RK4 stages.
"""

from __future__ import annotations

import numpy as np

from shipland.sim.layout import H_ATTITUDE_NOISE, H_FEATURE_NOISE, HELD_SIZE
from shipland.streams import run_stream


def uniform_noise(rng: np.random.Generator, mode: str, amplitude: float, shape) -> np.ndarray:
    """Samples of the noise model ``mode`` with width ``amplitude``."""
    if mode == "none" or amplitude == 0.0:
        return np.zeros(shape)
    samples = rng.uniform(0.0, amplitude, size=shape)
    if mode == "centered":
        samples -= 0.5 * amplitude
    elif mode != "paper":
        raise ValueError(f"simulation.noise: unknown mode {mode!r} (paper, centered, none)")
    return samples


def step_noise(seed: int, mode: str, n_rows: int, feature_amplitude_m: float,
               attitude_amplitude_rad: float) -> np.ndarray:
    """Held per-step noise of the landing phase, shape (n_rows, HELD_SIZE)."""
    held = np.zeros((n_rows, HELD_SIZE))
    held[:, H_FEATURE_NOISE:H_FEATURE_NOISE + 2] = uniform_noise(
        run_stream(seed, "feature"), mode, feature_amplitude_m, (n_rows, 2))
    held[:, H_ATTITUDE_NOISE:H_ATTITUDE_NOISE + 3] = uniform_noise(
        run_stream(seed, "attitude"), mode, attitude_amplitude_rad, (n_rows, 3))
    return held
