"""The closed loop as a whole: integrator order, step-size independence, determinism, the
paper's outcomes (and where they do not reproduce), and how runs end."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SMOOTH_LOOP

from shipland.config import load_scenario
from shipland.framework.block import RunContext
from shipland.sim.layout import SIGNAL_SIZE
from shipland.sim.simulate import initial_state, simulate
from shipland.sim.wiring import build_loop
from shipland.vision.camera import desired_area


def test_desired_area_matches_paper():
    assert desired_area(0.1, 3.2e-3, 0.1) == pytest.approx(8.192e-5, rel=1e-12)


def test_quaternion_stays_unit(run_a_clean):
    norms = np.linalg.norm(run_a_clean["quaternion"], axis=1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-12)


def _final_state(cfg, dt, duration):
    loop = build_loop(cfg, cfg.simulation.t0_s, False)
    n = int(round(duration / dt))
    noise = np.zeros((n + 1, 5))
    x0 = initial_state(cfg, loop, noise[0])
    carry = loop.new_carry(x0)
    loop.integrate(carry, noise, dt, n, np.empty((n + 2, SIGNAL_SIZE)), 1)
    return carry.x


def test_rk4_is_fourth_order_on_the_closed_loop():
    """Halving dt divides the error of the whole closed-loop state by ~16.

    Run on a smooth loop: no noise, the deck's bearing yaw off (atan2(0, 0) = 0 makes the
    target jump at tau = 0+) and a weak estimator that stays inside its saturation (the paper's
    saturates and switches, see test_paper_estimator_saturates_at_once)."""
    cfg = load_scenario("A", {"simulation.t0_s": 95.0, "simulation.noise": "none",
                              "ship.yaw": "zero", **SMOOTH_LOOP})
    ref = _final_state(cfg, 2.5e-4, 1.0)
    errors = [np.abs(_final_state(cfg, dt, 1.0) - ref).max() for dt in (4e-3, 2e-3, 1e-3)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(12.0 < r < 24.0 for r in ratios), (errors, ratios)


def test_paper_estimator_saturates_at_once(run_a_clean):
    """docs/paper-corrections.md §6 (finding): zeta1, zeta2 enter Phi unscaled, W_hat Phi is huge
    from the first steps and D_hat sits on +-Theta_D."""
    raw = np.abs(run_a_clean["d_hat_raw"])
    theta = run_a_clean.config.controller.estimator.theta_d[0]
    assert raw[1:20].min() > theta
    assert raw.max() > 1e3 * theta


STEP_METRICS = ("time_to_5cm_s", "error_at_10s_m", "max_error_after_10s_m", "min_h_m2",
                "worst_image_radius_m", "time_h_negative_s", "final_error_m")


@pytest.mark.parametrize("scenario,t0", [("A", 95.0), ("B", 130.0)])
def test_step_size_does_not_change_metrics(scenario, t0):
    """dt = 0.5, 1 and 2 ms give the same outcome metrics to 3 significant figures (noise off:
    the noise is sampled per step, so its realisation depends on dt)."""
    runs = [simulate(scenario, overrides={"simulation.t0_s": t0, "simulation.noise": "none",
                                          "simulation.dt_s": dt}).metrics
            for dt in (5e-4, 1e-3, 2e-3)]
    for key in STEP_METRICS:
        ref = runs[1][key]
        for m in (runs[0], runs[2]):
            assert m[key] == pytest.approx(ref, rel=5e-3), key
    if scenario == "A":
        # Peaks of a demand that jumps each time D_hat switches sign are sampled values of a
        # discontinuous signal: within 4 % in A; in B the torque peak moves by up to 12 %.
        for key in ("peak_thrust_demand_n", "peak_torque_demand_nm"):
            for m in (runs[0], runs[2]):
                assert m[key] == pytest.approx(runs[1][key], rel=0.04), key


def test_same_seed_same_numbers_bit_for_bit():
    over = {"simulation.t0_s": 95.0, "simulation.duration_s": 3.0, "simulation.seed": 11}
    a, b = simulate("A", overrides=over), simulate("A", overrides=over)
    ma = {k: v for k, v in a.metrics.items() if k != "wall_time_s"}
    mb = {k: v for k, v in b.metrics.items() if k != "wall_time_s"}
    assert ma == mb
    for name in a.signals:
        np.testing.assert_array_equal(a[name], b[name])
    c = simulate("A", overrides={**over, "simulation.seed": 12})
    assert not np.array_equal(a["feature_measured"], c["feature_measured"])


def test_scenario_a_converges_within_about_10_s(run_a_clean):
    m = run_a_clean.metrics
    assert m["time_to_5cm_s"] is not None and m["time_to_5cm_s"] <= 10.5
    assert m["error_at_10s_m"] < 0.05


def test_position_error_grows_again_after_10_s(run_a_clean):
    """docs/paper-corrections.md §6 (finding): without noise D_hat follows D with a gain of about
    0.7-0.8 (least squares after 3 s), zeta1 absorbs the rest."""
    m = run_a_clean.metrics
    assert m["max_error_after_10s_m"] > 2 * m["error_at_10s_m"]


def test_without_filter_h_goes_negative_after_10_s(run_a_clean_nofilter):
    """Fig. 12: without the visibility constraint the target leaves the field of view."""
    r = run_a_clean_nofilter
    negative = r["time"][r["h"] < 0]
    assert negative.size and 9.0 < negative[0] < 12.0
    assert r.metrics["worst_image_radius_m"] > 1.5 * r.config.camera.fov_radius_m


def test_filter_keeps_points_near_the_circle(run_a_clean, run_a_clean_nofilter, run_b_clean):
    """With the filter the worst radius stays within ~1 mm (A) and ~2 mm (B) of iota = 7 mm;
    it still leaks (docs/paper-corrections.md §9, finding: estimated V_a and D, attitude lag)."""
    iota = run_a_clean.config.camera.fov_radius_m
    assert run_a_clean.metrics["worst_image_radius_m"] <= iota + 1e-3
    assert run_b_clean.metrics["worst_image_radius_m"] <= iota + 2e-3
    assert run_a_clean.metrics["min_h_m2"] < 0  # the leak is real
    assert run_a_clean.metrics["time_qp_active_s"] > 0
    assert run_a_clean_nofilter.metrics["time_qp_active_s"] == 0
    assert (run_a_clean.metrics["worst_image_radius_m"]
            < 0.6 * run_a_clean_nofilter.metrics["worst_image_radius_m"])


def test_observer_tracks_velocity(run_a_clean):
    rmse = run_a_clean.metrics["v_hat_rmse_after_1s_mps"]
    assert max(rmse) < 0.05


def test_paper_noise_swamps_the_estimator():
    """docs/paper-corrections.md §6 (finding): at the paper's noise level D_hat chatters between the
    bounds: its horizontal RMSE exceeds the RMS of D itself."""
    m = simulate("A", overrides={"simulation.t0_s": 95.0}).metrics
    assert m["d_hat_rmse_after_3s_mps2"][0] > m["d_rms_after_3s_mps2"][0]
    assert m["d_hat_rmse_after_3s_mps2"][1] > m["d_rms_after_3s_mps2"][1]


def test_runaway_run_ends_as_diverged_and_keeps_its_signals():
    r = simulate("A", overrides={"simulation.t0_s": 95.0,
                                 "disturbance.force_sin_amplitude_mps2": [50.0, 0.0, 0.0]})
    assert r.metrics["status"] == "diverged"
    assert 1 < len(r["time"]) < 20001
    assert np.isfinite(r["position"]).all()
    # it ended because it ran away: the last row is past the divergence distance
    distance = np.linalg.norm(r["position"][-1] - r["ship_position"][-1])
    assert distance > r.config.simulation.divergence_distance_m


def test_falling_onto_the_deck_ends_as_target_lost():
    """Too little thrust: the helicopter falls until the camera reaches the target's plane."""
    r = simulate("A", overrides={"simulation.t0_s": 95.0, "helicopter.thrust_max_n": 5.0})
    assert r.metrics["status"] == "target_lost"
    assert r["time"][-1] < 2.0
    assert r["min_depth"][-1] <= 1e-3 < r["min_depth"][-2]
    assert r["velocity"][-1, 2] > 5.0  # falling fast


def test_stop_when_target_lost_option():
    r = simulate("A", overrides={"simulation.t0_s": 95.0, "controller.safety.enabled": False,
                                 "camera.stop_when_target_lost": True})
    assert r.metrics["status"] == "target_lost"
    assert r["h"][-1] < 0 <= r["h"][:-1].min()


def test_freeze_rule_option_dead_locks():
    """docs/paper-corrections.md §6 (finding): with the literal freeze branch of (30) the rows
    freeze at once and never release; the helicopter does not land."""
    r = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.noise": "none",
                                 "controller.estimator.freeze_rule": True})
    assert r["frozen_rows"][5] == 3
    assert (r["frozen_rows"][5:] == 3).all()
    assert r.metrics["time_to_5cm_s"] is None


def test_durations_count_steps_not_rows():
    """A condition that holds for a whole 1 s run lasts 1 s (1000 steps, 1001 rows)."""
    r = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 1.0,
                                 "controller.safety.enabled": False,
                                 "helicopter.torque_max_nm": 0.001})
    assert r["saturated"].all()
    assert r.metrics["time_saturated_s"] == pytest.approx(1.0, abs=1e-12)


def test_start_below_the_deck_is_not_a_landing():
    """Contact needs the gear to come down through the deck; a run that starts with the gear
    below it (here with stop-at-contact on) neither crashes nor reports a touchdown."""
    r = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 0.5,
                                 "helicopter.initial_position_m": [0.0, 0.0, -0.05],
                                 "simulation.stop_at_contact": True})
    assert r["gear_height"][0] < 0
    assert r.metrics["contact"] is None or r.metrics["contact"]["time_s"] > 0
    assert r.metrics["status"] != "landed" or r.metrics["contact"] is not None


def test_compile_notice_speaks_only_when_compiling_is_slow():
    import io
    import time

    from shipland.jit import compile_notice

    class Fresh:  # a dispatcher with nothing compiled yet
        overloads: dict = {}

    class Warm:
        overloads = {"(float64,)": None}

    for dispatchers, pause, expect in [((Fresh(),), 0.3, True), ((Fresh(),), 0.0, False),
                                       ((Warm(),), 0.3, False)]:
        out = io.StringIO()
        with compile_notice(dispatchers, delay_s=0.1, stream=out):
            time.sleep(pause)
        time.sleep(0.05)
        assert ("compiling the closed loop" in out.getvalue()) is expect


def test_a_fresh_loop_compiles_in_a_child_only_when_no_cache_has_it(tmp_path, monkeypatch):
    """warm_loop_in_background starts a child only for a loop this process has not loaded and
    numba's cache lacks; the forked child (Scenario A's loop, loaded from the cache here) runs
    to its end."""
    from shipland.sim import simulate as simulate_module
    from shipland.sim.simulate import LoopCompile, needs_compile, warm_loop_in_background

    class Cache:
        def __init__(self, index):
            self._cache_file = type("File", (), {"_index_path": str(index)})()

    class Dispatcher:
        def __init__(self, overloads, index):
            self.overloads, self._cache = overloads, Cache(index)

    missing, present = tmp_path / "none.nbi", tmp_path / "loop.nbi"
    present.write_bytes(b"")
    assert needs_compile(Dispatcher({}, missing))
    assert not needs_compile(Dispatcher({}, present))  # an earlier process compiled it
    assert not needs_compile(Dispatcher({"sig": None}, missing))  # this process has it

    cfg = load_scenario("A")
    started = []
    monkeypatch.setattr(simulate_module, "needs_compile", lambda dispatcher: True)
    monkeypatch.setattr(simulate_module, "_start_child", lambda c: started.append(c) or "child")
    child = warm_loop_in_background(cfg)
    assert isinstance(child, LoopCompile) and child.process == "child" and started == [cfg]
    monkeypatch.setattr(simulate_module, "needs_compile", lambda dispatcher: False)
    assert warm_loop_in_background(cfg) is None
    monkeypatch.undo()

    real = simulate_module._start_child(cfg)  # forked on Linux, spawned elsewhere
    LoopCompile(real).join()
    assert getattr(real, "exitcode", getattr(real, "returncode", None)) == 0


@pytest.mark.parametrize("frequencies", [
    {},  # the paper's: every term at 0.5 rad/s
    {"force_sin_frequency_radps": [0.3, 0.5, 0.7], "force_cos_frequency_radps": [0.4, 0.5, 0.1],
     "torque_sin_frequency_radps": [0.5, 0.9, 0.9], "torque_cos_frequency_radps": [0.5, 0.9, 2.0]},
    {"force_sin_frequency_radps": [0.0, 0.5, 0.5], "force_cos_frequency_radps": [0.0, 0.0, 0.5]},
])
@pytest.mark.parametrize("tau", [0.0, 1.2345, 97.5])
def test_disturbances_are_section_v_term_by_term(frequencies, tau):
    """Section V's disturbances, each sine and cosine computed once per distinct argument, equal
    bit for bit the twelve terms evaluated one by one."""
    import math

    from shipland.dynamics.disturbance_block import disturbance_params, disturbances_into

    cfg = load_scenario("B", {"simulation.t0_s": 130.0,
                              **{f"disturbance.{k}": v for k, v in frequencies.items()}})
    d = disturbance_params(cfg, RunContext(130.0, 1e-3, 20.0, False))
    d_t, d_tau = np.empty(3), np.empty(3)
    disturbances_into(tau, d, d_t, d_tau)
    for i in range(3):
        assert d_t[i] == d.force_scale * (
            d.force_sin_amplitude_mps2[i] * math.sin(d.force_sin_frequency_radps[i] * tau)
            + d.force_cos_amplitude_mps2[i] * math.cos(d.force_cos_frequency_radps[i] * tau))
        assert d_tau[i] == d.torque_scale * (
            d.torque_bias_nm[i]
            + d.torque_sin_amplitude_nm[i] * math.sin(d.torque_sin_frequency_radps[i] * tau)
            + d.torque_cos_amplitude_nm[i] * math.cos(d.torque_cos_frequency_radps[i] * tau))


@pytest.mark.parametrize("t", [0.0, 95.0, 131.7])
def test_roll_and_pitch_reusing_shared_sines_are_the_sums_term_by_term(t):
    """Roll and pitch of the deck, pitch reusing roll's sine where their k-th arguments agree,
    equal bit for bit the sums of Section V term by term; a zero amplitude adds nothing and
    a zero argument is its own sine."""
    import math

    from shipland.ship.motion import PITCH, ROLL, roll_pitch_values

    amps = np.zeros((5, 5))
    freqs = np.zeros((5, 5))
    phases = np.zeros((5, 5))
    amps[ROLL] = [0.021, 0.043, 0.0, 0.022, 0.01]
    amps[PITCH] = [0.0005, 0.0096, 0.007, 0.0, 0.02]
    freqs[ROLL] = [0.46, 0.54, 0.62, 0.7, 0.0]
    freqs[PITCH] = [0.46, 0.55, 0.62, 0.82, 0.0]
    phases[PITCH, 1] = 0.3
    phases[ROLL, 4] = -0.0
    roll, pitch = roll_pitch_values(t, amps, freqs, phases)
    want = [0.0, 0.0]
    for row, out in ((ROLL, 0), (PITCH, 1)):
        for k in range(5):
            if amps[row, k] != 0.0:
                want[out] += amps[row, k] * math.sin(freqs[row, k] * t + phases[row, k])
    assert (roll, pitch) == (want[0], want[1])
