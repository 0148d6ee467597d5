"""The logged row is written whole by one evaluation: every signal of ``SIGNAL_FIELDS`` comes
from a block's output, the state or the logger, never from what the row held before."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.sim.integrator import integrate_from, make_carry
from shipland.sim.layout import LOG_FROM_STATE, SIGNAL_SIZE, SIGNAL_SLICES
from shipland.sim.params import build_params
from shipland.sim.simulate import initial_state

CASES = {
    "paper": {},
    "improved": {"simulation.profile": "improved"},
    "improved strapdown": {"simulation.profile": "improved", "camera.model": "strapdown"},
    "strapdown rectangle": {"camera.model": "strapdown", "camera.fov_shape": "rectangle"},
    "filter off, frozen rows": {"controller.safety.enabled": False,
                                "controller.estimator.freeze_rule": True},
    "sampled camera": {"camera.frame_rate_hz": 30.0, "camera.latency_s": 0.03},
}


def _row_after_evaluation(overrides, fill):
    """The row of the first step of a run of no steps, from a row that held ``fill``."""
    cfg = load_scenario("A", {"simulation.t0_s": 95.0, **overrides})
    params = build_params(cfg, 95.0)
    noise = np.full((1, 5), 1e-3)
    x = initial_state(cfg, params, noise[0])
    carry = make_carry(x, params)
    carry.s.row[:] = fill
    log = np.empty((2, SIGNAL_SIZE))
    integrate_from(carry, noise, params, cfg.simulation.dt_s, 0, False, log, 1, False)
    return log[0].copy(), x


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_signal_is_written_by_the_evaluation(case):
    first, x = _row_after_evaluation(CASES[case], np.nan)
    second, _ = _row_after_evaluation(CASES[case], 12345.0)
    left = [name for name, where in SIGNAL_SLICES.items()
            if not np.array_equal(first[where], second[where], equal_nan=True)]
    assert not left, f"signals not written by the evaluation: {left}"
    for dst, src, size in LOG_FROM_STATE:  # the state's slices are logged as they are
        np.testing.assert_array_equal(first[dst:dst + size], x[src:src + size])
    assert first.shape == (SIGNAL_SIZE,)
