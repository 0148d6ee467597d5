"""Long runs with the recovery manager stay cheap in memory: the wait is logged at
``recovery.log_period_s`` and the deck grid is made chunk by chunk, so that a 10-minute wait at
the loop's 1 ms step stays within 500 MB.

The default test measures the peak of a short wait with ``tracemalloc`` against the run's
planned arrays and checks that the plan of a 10-minute wait is within the budget only with the
log stride (every step it would not be). The slow test runs the 10-minute wait in a fresh
process and reads its peak resident memory from the kernel."""

from __future__ import annotations

import json
import subprocess
import sys
import tracemalloc

import pytest

from shipland.config import load_scenario
from shipland.sim.simulate import run_memory_bytes, simulate, with_recovery_schedule

#: The goal of issue 27 for a 10-minute run (bytes).
BUDGET = 500e6
#: Station-keeping only (the manager never descends), in SS5 with its 25 kn and the RMAX lift
#: ratio, which can hover there: the longest run the manager makes.
HOLD = {"simulation.profile": "improved", "recovery.rule": "hold",
        "helicopter.airframe": "rmax_lift"}


def _steps(cfg) -> tuple[int, int]:
    sim = cfg.simulation
    return int(round(sim.duration_s / sim.dt_s)), sim.log_every_steps


def test_a_ten_minute_wait_is_planned_within_the_budget_only_with_the_log_stride():
    cfg = with_recovery_schedule(load_scenario("SS5", HOLD))
    assert cfg.simulation.duration_s == pytest.approx(660.0)  # 600 s wait and 60 s after
    n_steps, log_every = _steps(cfg)
    assert log_every == 10  # recovery.log_period_s = 0.01 at the 1 ms step
    assert run_memory_bytes(n_steps, log_every) < 0.25 * BUDGET
    assert run_memory_bytes(n_steps, 1) > BUDGET  # every step logged would not fit


def test_the_peak_of_a_wait_is_its_planned_arrays_and_a_fixed_part():
    """What a run allocates beyond its log and noise arrays does not grow with the wait: the
    traced peaks of a 20 s and a 60 s wait differ by about the planned arrays' difference."""
    over = {**HOLD, "recovery.final_s": 1.0}
    simulate("SS5", overrides={**over, "recovery.max_wait_s": 2.0})  # the loop, compiled first
    peaks, planned = [], []
    for wait in (20.0, 60.0):
        o = {**over, "recovery.max_wait_s": wait}
        planned.append(run_memory_bytes(*_steps(with_recovery_schedule(load_scenario("SS5", o)))))
        tracemalloc.start()
        try:
            result = simulate("SS5", overrides=o)
            peaks.append(tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
        assert result.status == "no_safe_window", result.message
    growth, planned_growth = peaks[1] - peaks[0], planned[1] - planned[0]
    assert growth < 1.5 * planned_growth + 4e6, (peaks, planned)
    # extrapolated to the 10-minute wait, within the budget
    per_s = growth / 40.0
    assert peaks[1] + per_s * (660.0 - 61.0) < BUDGET, (peaks, per_s)


_CHILD = r"""
import json, resource, sys
from shipland.sim.simulate import simulate
overrides = json.loads(sys.argv[1])
result = simulate("SS5", overrides=overrides)
print(json.dumps({"peak_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "simulated_s": float(result.signals["time"][-1]),
                  "status": str(result.status)}))
"""


@pytest.mark.slow
def test_a_ten_minute_wait_peaks_within_500_mb():
    child = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(HOLD)],
                           capture_output=True, text=True, check=True, timeout=1800)
    out = json.loads(child.stdout.strip().splitlines()[-1])
    assert out["status"] == "no_safe_window" and out["simulated_s"] > 595.0
    assert out["peak_kib"] * 1024 < BUDGET, out
