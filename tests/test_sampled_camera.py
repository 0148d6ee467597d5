"""Blocks at their own rate: the schedule of periodic updates and the release queue of
``framework.runtime``, and the camera at a frame rate with a latency (``camera.frame_rate_hz``,
``camera.latency_s``)."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config import ConfigError, load_scenario
from shipland.framework.runtime import (
    queue_capacity,
    queue_push,
    queue_release_into,
    schedule_advance,
    schedule_due,
)
from shipland.sim.simulate import simulate


def _run_sampler(dt, n_steps, period, latency):
    """Feed the step index as the captured value; return what is held at each step."""
    capacity = queue_capacity(period, latency)
    clock = np.zeros(2)  # [time cache, next sample index]
    state = np.zeros(2)
    queue = np.zeros((capacity, 1))
    release = np.zeros(capacity)
    held = np.array([-1.0])
    tol = 1e-6 * dt
    out = []
    for k in range(n_steps):
        tau = k * dt
        if schedule_due(clock, 1, tau, period, tol):
            schedule_advance(clock, 1, tau, period, tol)
            queue_push(state, queue, release, np.array([float(k)]), tau, latency)
        queue_release_into(state, queue, release, tau, tol, held)
        out.append(held[0])
    return np.array(out)


def _expected(dt, n_steps, period, latency):
    """Capture at the first step at or after j * period; release at the first step at or after
    capture + latency; hold the newest released."""
    captures = sorted({int(np.ceil(j * period / dt - 1e-6)) for j in range(n_steps)
                       if j * period <= (n_steps - 1) * dt})
    out = []
    for k in range(n_steps):
        ready = [c for c in captures if c * dt + latency <= k * dt + 1e-6 * dt]
        out.append(float(ready[-1]) if ready else -1.0)
    return np.array(out)


@pytest.mark.parametrize("period, latency", [(1 / 30, 0.03), (1 / 30, 0.0), (0.01, 0.025),
                                             (0.004, 0.0), (1 / 60, 0.1)])
def test_sampler_captures_releases_and_holds(period, latency):
    dt, n = 1e-3, 400
    np.testing.assert_array_equal(_run_sampler(dt, n, period, latency),
                                  _expected(dt, n, period, latency))


def test_features_are_the_frame_captured_one_latency_earlier():
    """Without noise the measured features at every step are exactly the true features of the
    step of the frame's capture, the newest whose latency has passed (the first frame held
    from the start)."""
    result = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.noise": "none",
                                      "simulation.duration_s": 1.0, "camera.frame_rate_hz": 30.0,
                                      "camera.latency_s": 0.03})
    truth, measured = result["feature"], result["feature_measured"]
    dt = 1e-3
    captures = [int(np.ceil(j / 30 / dt - 1e-6)) for j in range(31)]
    for k in range(truth.shape[0]):
        ready = [c for c in captures if c + 30 <= k] or [0]
        np.testing.assert_array_equal(measured[k], truth[ready[-1]], err_msg=f"step {k}")


def test_a_camera_at_the_step_rate_differs_from_the_continuous_one_by_order_dt():
    """Holding the frame over a step delays it by about dt / 2: on the smooth loop (a weak
    estimator, no switching) the difference from the camera evaluated at every stage shrinks
    in proportion to the step."""
    gaps = []
    for dt in (2e-3, 1e-3):
        base = {"simulation.t0_s": 95.0, "simulation.noise": "none", "simulation.dt_s": dt,
                "simulation.duration_s": 6.0, "controller.estimator.chi": 1e-3}
        continuous = simulate("A", overrides=base)
        sampled = simulate("A", overrides={**base, "camera.frame_rate_hz": 1.0 / dt})
        gaps.append(np.max(np.abs(sampled["position"] - continuous["position"])))
    assert 0.0 < gaps[1] < 2e-3
    assert gaps[1] / gaps[0] == pytest.approx(0.5, abs=0.05)


@pytest.mark.parametrize("camera", ["gimbal", "strapdown"])
def test_sampled_camera_lands_the_improved_profile(camera):
    result = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.profile": "improved",
                                      "camera.model": camera, "camera.frame_rate_hz": 30.0,
                                      "camera.latency_s": 0.03})
    assert result.status == "landed", result.message
    assert result.metrics["contact"]["position_error_m"] < 0.05


@pytest.mark.parametrize("overrides, field", [
    ({"camera.latency_s": 0.03}, "camera.latency_s"),
    ({"camera.frame_rate_hz": 2000.0}, "camera.frame_rate_hz"),
    ({"camera.frame_rate_hz": 30.0, "camera.latency_s": 25.0}, "camera.latency_s"),
    ({"camera.frame_rate_hz": 0.0}, "camera.frame_rate_hz"),
])
def test_frame_rate_and_latency_are_checked(overrides, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        load_scenario("A", overrides)
