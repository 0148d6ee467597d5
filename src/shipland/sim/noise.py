"""Measurement-noise samples of the landing phase, drawn once per run from its own stream
(docs/paper-corrections.md §4), with the models of :mod:`shipland.numerics.noise`.

Feature noise (m) is added to ``q_x, q_y``; attitude noise (rad) to the roll, pitch and yaw of the
measured attitude. Samples are fresh every control step and held over its RK4 stages.
"""

from __future__ import annotations

import numpy as np

from shipland.numerics.noise import uniform_noise
from shipland.streams import run_stream
from shipland.vision.camera import HELD_ATTITUDE_NOISE, HELD_FEATURE_NOISE, HELD_SIZE


def step_noise(seed: int, mode: str, n_rows: int, feature_amplitude_m: float,
               attitude_amplitude_rad: float) -> np.ndarray:
    """Held per-step noise of the landing phase, shape (n_rows, HELD_SIZE)."""
    held = np.zeros((n_rows, HELD_SIZE))
    held[:, HELD_FEATURE_NOISE:HELD_FEATURE_NOISE + 2] = uniform_noise(
        run_stream(seed, "feature"), mode, feature_amplitude_m, (n_rows, 2))
    held[:, HELD_ATTITUDE_NOISE:HELD_ATTITUDE_NOISE + 3] = uniform_noise(
        run_stream(seed, "attitude"), mode, attitude_amplitude_rad, (n_rows, 3))
    return held
