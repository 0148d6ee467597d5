"""The logged row is written whole by one evaluation: every signal of ``SIGNAL_FIELDS`` comes
from a block's output, the state or its default, never from what the row held before; a held
output (a block's discrete state, written by its updates) is in the row from the block's
``make_work`` on."""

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
    "recovery manager": {"scenario": "SS3", "simulation.profile": "improved"},
}


def _held_signals(loop) -> list[str]:
    """The logged signals that are held outputs of the loop's blocks."""
    return [o.log for b in loop.diagram.blocks for o in b.outputs
            if o.log is not None and o.name in b.held_outputs]


def _row_after_evaluation(overrides, fill):
    """The row of the first step of a run of no steps, from a row that held ``fill`` (held
    outputs left as their blocks' ``make_work`` wrote them)."""
    overrides = dict(overrides)
    cfg = load_scenario(overrides.pop("scenario", "A"), {"simulation.t0_s": 95.0, **overrides})
    loop = build_loop(cfg, 95.0, False)
    noise = np.full((1, 5), 1e-3)
    x = initial_state(cfg, loop, noise[0])
    carry = loop.new_carry(x)
    held = {name: carry.row[SIGNAL_SLICES[name]].copy() for name in _held_signals(loop)}
    carry.row[:] = fill
    for name, values in held.items():
        carry.row[SIGNAL_SLICES[name]] = values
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


def test_a_held_output_that_is_logged_is_in_the_row_from_make_work_on():
    cfg = load_scenario("SS3", {"simulation.t0_s": 95.0, "simulation.profile": "improved"})
    loop = build_loop(cfg, 95.0, False)
    held = _held_signals(loop)
    assert held == ["recovery_phase"]
    x = initial_state(cfg, loop, np.zeros(5))
    row = loop.new_carry(x).row  # before any evaluation
    assert np.all(np.isfinite(row[SIGNAL_SLICES["recovery_phase"]]))
    assert row[SIGNAL_SLICES["recovery_phase"]][0] == 1.0  # the approach
