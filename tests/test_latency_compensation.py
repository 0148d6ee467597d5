"""Latency compensation (``camera.latency_compensation``, ``shipland/control/latency.py``): the
input ring and the prediction over the latency against closed forms, the default unchanged, and
a 30 Hz camera with 50 and 70 ms latency landing close to the camera without latency, where the
uncompensated loop rings."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config.loader import load_scenario
from shipland.control.latency import (
    latency_window_into,
    make_input_ring,
    predict_over_latency_into,
    record_input,
)
from shipland.control.latency_block import latency_params
from shipland.control.observer_block import compensates_latency
from shipland.framework.block import RunContext
from shipland.framework.runtime import steps_of
from shipland.sim.simulate import simulate
from shipland.sim.wiring import loop_blocks

G = 9.81


def _window(ring, step, dt):
    u, d, dq, dv = (np.empty(3) for _ in range(4))
    latency_window_into(ring, step, dt, G, u, d, dq, dv)
    return u, d, dq, dv


def test_the_window_gives_the_inputs_of_one_latency_ago_and_hover_before_the_start():
    ring = make_input_ring(5, G)
    u, d, dq, dv = _window(ring, 0, 1e-3)
    np.testing.assert_array_equal(u, [0.0, 0.0, G])  # hover with the deck before tau = 0
    np.testing.assert_array_equal(d, 0.0)
    np.testing.assert_array_equal(dq, 0.0)
    np.testing.assert_array_equal(dv, 0.0)
    for k in range(12):
        record_input(ring, k, np.array([k, 0.0, G]), np.array([0.0, -k, 0.0]))
        u, d, _, _ = _window(ring, k + 1, 1e-3)
        oldest = k + 1 - 5
        expected = float(oldest) if oldest >= 0 else 0.0
        assert u[0] == expected and d[1] == -expected


def test_the_prediction_integrates_a_constant_and_a_ramp_acceleration_exactly():
    """``a = -U + g e3 - D_hat``: a constant ``a`` over the latency ``d`` moves the velocity by
    ``a d`` and the features by ``-a d^2 / 2`` (``q_dot = -V_a``); a ramp in steps (piecewise
    constant) by the sums of its steps, which the midpoint weights give exactly."""
    steps, dt = 50, 1e-3
    ring = make_input_ring(steps, G)
    accel = np.array([0.3, -1.2, 0.5])
    for k in range(200):
        record_input(ring, k, -accel + np.array([0.0, 0.0, G]), np.zeros(3))
    _, _, dq, dv = _window(ring, 200, dt)
    d = steps * dt
    np.testing.assert_allclose(dv, accel * d, rtol=1e-12)
    np.testing.assert_allclose(dq, accel * d * d / 2.0, rtol=1e-12)
    q_now, v_now = np.empty(3), np.empty(3)
    q_then, v_then = np.array([0.1, -0.2, 3.0]), np.array([0.5, 0.0, -0.4])
    predict_over_latency_into(q_then, v_then, d, dq, dv, q_now, v_now)
    np.testing.assert_allclose(v_now, v_then + accel * d, rtol=1e-12)
    np.testing.assert_allclose(q_now, q_then - v_then * d - accel * d * d / 2.0, rtol=1e-12)
    # a ramp a_j = c j: V moves by dt sum a_j; q by the exact integral of the step function
    for k in range(200):
        record_input(ring, k, np.array([-0.01 * k, 0.0, G]), np.zeros(3))
    _, _, dq, dv = _window(ring, 200, dt)
    a = 0.01 * np.arange(150, 200)
    assert dv[0] == pytest.approx(dt * a.sum(), rel=1e-12)
    # displacement of V over the window: V(s) - V(t - d) integrated, step by step
    v_rel = np.concatenate([[0.0], np.cumsum(a * dt)])
    exact = np.sum(0.5 * (v_rel[:-1] + v_rel[1:]) * dt)
    assert dq[0] == pytest.approx(exact, rel=1e-12)


def test_the_latency_in_steps_is_the_release_rule():
    assert steps_of(0.05, 1e-3) == 50
    assert steps_of(0.0505, 1e-3) == 51
    assert steps_of(0.0, 1e-3) == 0
    cfg = load_scenario("A", {"camera.frame_rate_hz": 30.0, "camera.latency_s": 0.05,
                              "simulation.profile": "improved"})
    assert compensates_latency(cfg)
    assert latency_params(cfg, RunContext(95.0, 1e-3, 20.0, False)).latency_steps == 50
    assert "latency" in [b.name for b in loop_blocks(cfg)]  # the diagram has the block
    plain = load_scenario("A", {"simulation.profile": "improved"})
    assert not compensates_latency(plain)  # no latency: nothing to do
    assert "latency" not in [b.name for b in loop_blocks(plain)]
    assert not compensates_latency(load_scenario("A", {"camera.frame_rate_hz": 30.0,
                                                      "camera.latency_s": 0.05}))  # paper: off


SAMPLED = {"simulation.profile": "improved", "helicopter.initial_position_m": [-1.0, 1.0, -4.0],
           "simulation.duration_s": 16.0}


def _lateral_rms_cm(result) -> float:
    e, t = result["feature_error"], result.time
    late = (t > 5.0) & (t < t[-1] - 0.5)
    return 100.0 * float(np.sqrt(np.mean(e[late, 0] ** 2 + e[late, 1] ** 2)))


@pytest.fixture(scope="module")
def latency_runs():
    runs = {}
    for scenario, t0 in (("A", 95.0), ("B", 130.0)):
        base = {**SAMPLED, "simulation.t0_s": t0}
        runs[scenario, "none"] = simulate(scenario, overrides=base)
        for latency in (0.05, 0.07):
            camera = {**base, "camera.frame_rate_hz": 30.0, "camera.latency_s": latency}
            runs[scenario, latency] = simulate(scenario, overrides=camera)
            runs[scenario, latency, "off"] = simulate(
                scenario, overrides={**camera, "camera.latency_compensation": False})
    return runs


@pytest.mark.parametrize("scenario", ["A", "B"])
@pytest.mark.parametrize("latency", [0.05, 0.07])
def test_with_compensation_a_late_camera_lands_close_to_one_without_latency(latency_runs,
                                                                            scenario, latency):
    ideal = latency_runs[scenario, "none"]
    late = latency_runs[scenario, latency]
    uncompensated = latency_runs[scenario, latency, "off"]
    assert late.status == "landed", late.message
    contact = late.metrics["contact"]
    assert contact["position_error_m"] < 0.05 and abs(contact["vertical_speed_mps"]) < 0.5
    assert abs(contact["time_s"] - ideal.metrics["contact"]["time_s"]) < 1.5
    assert late.metrics["min_h_m2"] >= 0.0
    # the lateral loop stays within a few cm of the camera without latency (A: 1.2 cm without
    # latency, 2.2 and 2.9 cm at 50 and 70 ms); uncompensated, it rings at two to six times
    # that (A: 6.5 and 18 cm)
    assert _lateral_rms_cm(late) < _lateral_rms_cm(ideal) + 2.5
    assert _lateral_rms_cm(uncompensated) > 1.8 * _lateral_rms_cm(late)


def test_the_dead_reckoning_runs_on_d_hat_low_passed_over_the_frames_seen():
    """``camera.rendered.blind_disturbance_time_constant_s``: at each step with a detection the
    kept ``D_hat`` moves by ``dt / T`` of its distance to ``D_hat`` (of the frames' time where
    the latency is compensated): a constant ``D`` is reached as ``1 - (1 - dt/T)^n``; a blind
    step keeps it; without the option the loop's observer is the one that keeps the last."""
    from shipland.control.observer_block import (
        OBSERVER,
        OBSERVER_LOW_PASS,
        keep_seen_disturbance,
        observer_block,
        observer_params,
        observer_work,
    )

    over = {"camera.perception": "rendered", "camera.frame_rate_hz": 30.0,
            "camera.rendered.blind_disturbance_time_constant_s": 0.5}
    cfg = load_scenario("A", over)
    assert observer_block(cfg) is OBSERVER_LOW_PASS
    assert observer_block(load_scenario("A", {**over, "camera.rendered."
                                              "blind_disturbance_time_constant_s": 0.0})) \
        is OBSERVER
    assert observer_block(load_scenario("A")) is OBSERVER
    params = observer_params(cfg, RunContext(0.0, 1e-3, 10.0, False))
    assert params.seen_gain == pytest.approx(1e-3 / 0.5, rel=1e-15)
    work = observer_work(params, lambda name, size: np.zeros(size))
    d_hat, d_delayed = np.array([1.0, -2.0, 3.0]), np.array([9.0, 9.0, 9.0])
    seen, blind = np.zeros(1), np.ones(1)
    for _ in range(500):
        keep_seen_disturbance(d_hat, seen, d_delayed, params, work)
    np.testing.assert_allclose(work.d_seen, d_hat * (1.0 - (1.0 - 2e-3) ** 500), rtol=1e-12)
    kept = work.d_seen.copy()
    keep_seen_disturbance(-d_hat, blind, d_delayed, params, work)
    np.testing.assert_array_equal(work.d_seen, kept)
    delayed = params._replace(compensate_latency=True)
    keep_seen_disturbance(d_hat, seen, d_delayed, delayed, work)
    np.testing.assert_allclose(work.d_seen, kept + 2e-3 * (d_delayed - kept), rtol=1e-15)

