"""The logged row is written whole by one evaluation: every signal of ``SIGNAL_FIELDS`` comes
from a block's output, the state or its default, never from what the row held before."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.sim.layout import SIGNAL_SIZE, SIGNAL_SLICES
from shipland.sim.simulate import initial_state
from shipland.sim.wiring import STATE_LOG, build_loop

CASES = {
    "paper": {},
    "improved": {"simulation.profile": "improved"},
    "improved strapdown": {"simulation.profile": "improved", "camera.model": "strapdown"},
    "strapdown rectangle": {"camera.model": "strapdown", "camera.fov_shape": "rectangle"},
    "filter off, frozen rows": {"controller.safety.enabled": False,
                                "controller.estimator.freeze_rule": True},
    "sampled camera": {"camera.frame_rate_hz": 30.0, "camera.latency_s": 0.03},
    "compensated latency": {"simulation.profile": "improved", "camera.frame_rate_hz": 30.0,
                            "camera.latency_s": 0.05},
}


def _row_after_evaluation(overrides, fill):
    """The row of the first step of a run of no steps, from a row that held ``fill``."""
    cfg = load_scenario("A", {"simulation.t0_s": 95.0, **overrides})
    loop = build_loop(cfg, 95.0, False)
    noise = np.full((1, 5), 1e-3)
    x = initial_state(cfg, loop, noise[0])
    carry = loop.new_carry(x)
    carry.row[:] = fill
    log = np.empty((2, SIGNAL_SIZE))
    loop.integrate(carry, noise, cfg.simulation.dt_s, 0, log, 1)
    return log[0].copy(), x, loop


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_signal_is_written_by_the_evaluation(case):
    first, x, loop = _row_after_evaluation(CASES[case], np.nan)
    second, _, _ = _row_after_evaluation(CASES[case], 12345.0)
    left = [name for name, where in SIGNAL_SLICES.items()
            if not np.array_equal(first[where], second[where], equal_nan=True)]
    assert not left, f"signals not written by the evaluation: {left}"
    for signal, where in STATE_LOG.items():  # the state's fields are logged as they are
        a, b = loop.diagram.state_fields[where]
        np.testing.assert_array_equal(first[SIGNAL_SLICES[signal]], x[a:b])
    assert first.shape == (SIGNAL_SIZE,)
