"""The logged row is written whole by one evaluation: every signal of ``SIGNAL_FIELDS`` comes
from a block's output, the state or the logger, never from what the row held before."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.sim.blocks import CAMERA_FRAME_SIZE, camera_frame_into, make_scratch
from shipland.sim.closed_loop import closed_loop_rates
from shipland.sim.layout import LOG_FROM_STATE, SIGNAL_SIZE, SIGNAL_SLICES, STATE_SIZE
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
    cfg = load_scenario("A", {"simulation.t0_s": 95.0, **overrides})
    params = build_params(cfg, 95.0)
    noise = np.full(5, 1e-3)
    x = initial_state(cfg, params, noise)
    s = make_scratch()
    frame = np.empty(CAMERA_FRAME_SIZE)
    camera_frame_into(0.0, x, noise, params, s, frame)
    s.row[:] = fill
    s.exo_time[0] = np.nan  # the exogenous signals are computed afresh, as at a new time
    closed_loop_rates(0.0, x, noise, np.zeros(3), np.zeros((3, 19)), np.zeros((3, 19)), params,
                      s, np.empty(STATE_SIZE), True, np.zeros(3), frame)
    return s.row.copy(), x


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
