"""The improved profile: its goals on Scenarios A and B at fixed seeds (paper noise), its options,
and the command limit it adds after the visibility filter.

The fixed seeds here (0 and 1) are among the seeds the profile was tuned on
(``config.profiles.TUNING_RUN_SEEDS``); its campaign goals are checked on held-out master seeds
(``tests/test_campaign.py``, slow)."""

from __future__ import annotations

import numpy as np
import pytest
from qp_oracles import loop_filter_qp

from shipland.config import load_scenario
from shipland.config.profiles import PROFILES
from shipland.control.limits import (
    limit_thrust_tilt_into,
    relax_toward_nominal_into,
    within_thrust_tilt,
)
from shipland.sim.simulate import simulate

CASES = [("A", 95.0, 0), ("A", 95.0, 1), ("B", 130.0, 0), ("B", 130.0, 1), ("A", None, 0)]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[0]}-t0={c[1]}-seed{c[2]}")
def improved_run(request):
    scenario, t0, seed = request.param
    over = {"simulation.profile": "improved", "simulation.seed": seed}
    if t0 is not None:
        over["simulation.t0_s"] = t0
    return simulate(scenario, overrides=over)


def test_target_stays_in_view(improved_run):
    assert improved_run.metrics["min_h_m2"] >= 0.0
    assert (improved_run["h"] >= 0.0).all()


def test_lands_on_the_spot_softly_in_time(improved_run):
    m = improved_run.metrics
    assert m["status"] == "landed"
    contact = m["contact"]
    assert contact["position_error_m"] <= 0.05
    assert abs(contact["vertical_speed_mps"]) <= 0.5
    assert contact["time_s"] <= 15.0
    # the run ends at contact
    assert improved_run["time"][-1] == pytest.approx(contact["time_s"],
                                                     abs=2 * improved_run.config.simulation.dt_s)


def test_estimates_are_good(improved_run):
    m = improved_run.metrics
    ratio = np.array(m["d_hat_rmse_after_3s_mps2"]) / np.array(m["d_rms_after_3s_mps2"])
    assert (ratio <= 0.3).all(), ratio
    assert max(m["v_hat_rmse_after_1s_mps"]) <= 0.03


def test_passed_on_command_respects_thrust_and_tilt(improved_run):
    cfg = improved_run.config
    assert improved_run.metrics["peak_thrust_demand_n"] <= cfg.helicopter.thrust_max_n + 1e-9
    u = improved_run["u_applied"]
    tilt = np.degrees(np.arctan2(np.hypot(u[:, 0], u[:, 1]), u[:, 2]))
    assert tilt.max() <= cfg.controller.limits.max_tilt_deg + 1e-9


def test_profile_preset_sits_under_file_and_overrides():
    cfg = load_scenario("A", {"simulation.profile": "improved"})
    for key, value in PROFILES["improved"].items():
        node = cfg
        for part in key.split("."):
            node = getattr(node, part)
        assert node == value, key
    over = load_scenario("A", {"simulation.profile": "improved",
                               "controller.descent.enabled": False})
    assert over.controller.descent.enabled is False
    assert load_scenario("A").controller.descent.enabled is False  # paper untouched


def test_scenario_file_beats_the_preset(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[simulation]\nprofile = "improved"\n[controller.estimator]\nchi = 77.0\n')
    cfg = load_scenario(path)
    assert cfg.controller.estimator.chi == 77.0  # the file's value, not the preset's 20
    assert cfg.controller.descent.enabled is True  # the rest of the preset applies


def test_reloading_under_another_profile_drops_the_old_presets():
    improved = load_scenario("A", {"simulation.profile": "improved",
                                   "controller.estimator.chi": 77.0})
    paper = load_scenario(improved, {"simulation.profile": "paper"})
    assert paper.controller.descent.enabled is False
    assert paper.controller.attitude.filter_damping == 25.0
    assert paper.controller.estimator.chi == 77.0  # the user's own setting stays
    assert load_scenario(improved) == improved


def test_switching_the_gated_descent_off_shows_why_it_is_there():
    """Without the gate the stiffer loop heads for q_d = [0, 0, z*] at once, diagonally: the
    camera reaches the deck's plane off the target within seconds (the target is lost)."""
    r = simulate("A", overrides={"simulation.profile": "improved", "simulation.t0_s": 95.0,
                                 "controller.descent.enabled": False})
    np.testing.assert_allclose(r["q_d"][:, 2], 0.1)
    assert r.metrics["status"] in {"target_lost", "landed"}
    assert r.metrics["status"] == "target_lost" or r.metrics["contact"]["position_error_m"] > 0.05


@pytest.mark.parametrize("trial", range(200))
def test_thrust_tilt_limit_property(trial):
    rng = np.random.default_rng(trial)
    accel_max = 85.0 / 7.4
    tan_max = np.tan(np.radians(35.0))
    u = rng.normal(size=3) * 6 + np.array([0, 0, 9.81])
    if trial % 5 == 0:
        u[2] = 14.0  # above the thrust limit on its own
    before = u.copy()
    changed = limit_thrust_tilt_into(u, accel_max, tan_max)
    assert np.linalg.norm(u) <= accel_max + 1e-12
    assert np.hypot(u[0], u[1]) <= max(u[2], 0.0) * tan_max + 1e-12
    if not changed:
        np.testing.assert_array_equal(u, before)  # a command already inside passes untouched
    else:
        assert u[2] == min(before[2], accel_max)  # the vertical part is kept when it fits
        h0, h1 = np.hypot(*before[:2]), np.hypot(*u[:2])
        assert h1 <= h0 + 1e-12
        if h0 > 0 and h1 > 0:  # direction of the horizontal part kept
            np.testing.assert_allclose(u[:2] / h1, before[:2] / h0, atol=1e-12)


@pytest.mark.parametrize("trial", range(200))
def test_filter_then_limits_property(trial):
    """The filter followed by the hard limits: the result is always inside the thrust and tilt
    limits; a safe nominal command passes untouched; when the limits had to win, the barrier
    row may be violated and the loop flags it (``barrier_relaxed``); otherwise it holds."""
    rng = np.random.default_rng(1000 + trial)
    accel_max, tan_max = 85.0 / 7.4, np.tan(np.radians(35.0))
    u_nom = np.array([0, 0, 9.81]) + rng.normal(size=3) * 2
    row = rng.normal(size=3) * 1e-5
    bound = row @ u_nom + rng.normal() * 3e-4
    u, active, _ = loop_filter_qp(u_nom, row, bound)
    filtered = u.copy()
    changed = relax_toward_nominal_into(u_nom, u, accel_max, tan_max)
    assert within_thrust_tilt(u, accel_max, tan_max) or not within_thrust_tilt(
        u_nom, accel_max, tan_max) and np.linalg.norm(u) <= accel_max + 1e-12
    if not active and within_thrust_tilt(u_nom, accel_max, tan_max):
        np.testing.assert_array_equal(u, u_nom)
    if not changed:
        np.testing.assert_array_equal(u, filtered)
        assert row @ u <= bound + 1e-9 * abs(bound) + 1e-18
    elif within_thrust_tilt(u_nom, accel_max, tan_max):
        # moved back along the segment from the filtered towards the nominal command
        d = filtered - u_nom
        s = (u - u_nom) @ d / (d @ d)
        np.testing.assert_allclose(u, u_nom + s * d, atol=1e-9)
        assert 0.0 <= s < 1.0


def test_improved_runs_report_the_barrier_bookkeeping(improved_run):
    m = improved_run.metrics
    assert m["barrier_at_start"]["admissible"] is True
    assert m["time_barrier_relaxed_s"] == 0.0


def test_command_compensation_changes_nothing_when_nothing_is_corrected():
    over = {"simulation.t0_s": 95.0, "controller.safety.enabled": False,
            "simulation.duration_s": 4.0}
    plain = simulate("A", overrides=over)
    compensated = simulate(
        "A", overrides={**over, "controller.translational.command_compensation": True})
    np.testing.assert_array_equal(plain["u_applied"], plain["u_nominal"])
    np.testing.assert_array_equal(plain["position"], compensated["position"])
    np.testing.assert_array_equal(plain["d_hat"], compensated["d_hat"])


def test_command_compensation_stops_d_hat_winding_up_at_the_thrust_limit():
    """Run 128 of B's campaign (master seed 0) starts with the command at the thrust limit for
    about 2 s. Without the compensation D_hat learns the limit's correction as a disturbance
    (its error ratio passes 1 in one axis) and runs to its bound."""
    from shipland.campaign.sampling import sample_run

    over = sample_run(128, 0, load_scenario("B"))
    over.update({"simulation.t0_s": 130.0, "simulation.profile": "improved"})
    ratios, worst = {}, {}
    for on in (True, False):
        run = simulate("B", overrides={**over,
                                       "controller.translational.command_compensation": on})
        assert run.metrics["time_command_limited_s"] > 1.0  # the case this is about
        m = run.metrics
        ratios[on] = np.array(m["d_hat_rmse_after_3s_mps2"]) / np.array(m["d_rms_after_3s_mps2"])
        late = run["time"] > 3.0
        worst[on] = np.abs(run["d_hat"] - run["d_true"])[late].max()
    assert ratios[False].max() > 1.0 and ratios[True].max() < 0.5, ratios
    assert worst[True] < 0.5 * worst[False]


@pytest.mark.parametrize("horizontal_error_m", [0.0, 0.0164])
def test_descent_feed_forward_is_the_set_points_acceleration(horizontal_error_m):
    """With the gate held (open, or at 0.7 for a fixed horizontal error and a fixed allowance)
    the set-point obeys q_dot = -rate(q); the feed-forward must be its second derivative,
    including the zero where the rate is clipped."""
    from shipland.control.descent import descent_acceleration, descent_rate

    args = dict(desired_depth_m=0.1, gate_min_m=0.03, gate_slope=1e-9, rate_min_mps=0.15,
                rate_max_mps=0.6, rate_gain=0.5, overshoot_m=0.15)
    gate = 1.0 - (horizontal_error_m / args["gate_min_m"]) ** 2

    def rate(q):
        return descent_rate(horizontal_error_m, q, q, args["desired_depth_m"], args["gate_min_m"],
                            args["gate_slope"], args["rate_min_mps"], args["rate_max_mps"],
                            args["rate_gain"], args["overshoot_m"], 0.0)

    dt = 1e-4
    q = np.empty(80001)
    q[0] = 3.0
    for k in range(q.size - 1):  # RK4 of q_dot = -rate(q)
        k1 = -rate(q[k])
        k2 = -rate(q[k] + 0.5 * dt * k1)
        k3 = -rate(q[k] + 0.5 * dt * k2)
        k4 = -rate(q[k] + dt * k3)
        q[k + 1] = q[k] + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert rate(1.0) == pytest.approx(gate * 0.45)  # the gate is what the test says
    accel_fd = (q[2:] - 2 * q[1:-1] + q[:-2]) / dt**2
    accel = np.array([descent_acceleration(rate(v), v, args["desired_depth_m"],
                                           args["rate_min_mps"], args["rate_max_mps"],
                                           args["rate_gain"]) for v in q[1:-1]])
    proportional = args["rate_gain"] * (q[1:-1] - args["desired_depth_m"])
    smooth = (np.abs(proportional - 0.6) > 1e-3) & (np.abs(proportional - 0.15) > 1e-3)
    assert (accel[smooth] > 0).any() and (accel[smooth] == 0).any()  # both regimes seen
    np.testing.assert_allclose(accel[smooth], accel_fd[smooth], atol=1e-5)


def test_committed_descent_goes_on_whatever_the_alignment():
    """``descent.commit_height_m``: within it above z* the gate is open (the gate-free rate),
    above it the gate holds as before; 0 leaves the gate as it was at every height."""
    from shipland.control.descent import descent_rate

    def rate(error, ref, commit):
        return descent_rate(error, ref, ref, 0.1, 0.04, 1.0, 0.15, 0.6, 0.5, 0.15, commit)

    assert rate(0.045, 0.115, 0.02) == 0.15  # committed: misaligned, but 1.5 cm from the deck
    assert rate(0.045, 0.115, 0.0) == 0.0  # the gate holds
    assert rate(0.045, 0.13, 0.02) == 0.0  # above the commit height: the gate holds
    assert rate(0.02, 0.13, 0.02) == rate(0.02, 0.13, 0.0) == pytest.approx(0.15 * 0.75)
    assert rate(0.045, 0.09, 0.02) == 0.15  # below z* too, down to z* - overshoot
    assert rate(0.0, 0.1 - 0.15, 0.02) == 0.0
    for ref in np.linspace(-0.04, 1.0, 50):  # commit 0: the gate of the module's docstring
        for error in (0.0, 0.03, 0.05):
            allowed = max(0.04, 1.0 * max(ref - 0.1, 0.0))
            gate = max(0.0, 1.0 - (error / allowed) ** 2)
            expected = gate * min(max(0.5 * (ref - 0.1), 0.15), 0.6)
            assert rate(error, ref, 0.0) == pytest.approx(expected, rel=1e-15, abs=1e-300)


def test_descent_feed_forward_takes_the_descent_out_of_d_hat():
    """Scenario A: without it D_hat z learns the set-point's deceleration (0.3 m/s^2 when the
    rate leaves its 0.6 m/s cap), and its error ratio in z is about twice as large."""
    over = {"simulation.profile": "improved", "simulation.t0_s": 95.0}
    ratios = {}
    for on in (True, False):
        m = simulate("A", overrides={**over, "controller.descent.feed_forward": on}).metrics
        ratios[on] = m["d_hat_rmse_after_3s_mps2"][2] / m["d_rms_after_3s_mps2"][2]
    assert ratios[True] < 0.2 < 0.25 < ratios[False]


def test_barrier_at_start_checks_every_point():
    """Gimbal camera: the smallest h over the points is the logged worst point's, and the
    smallest h_dot + k1 h over the points is at most the worst point's; a point that is not the
    logged worst one can make the start inadmissible, which the logged values do not show."""
    from shipland.sim.metrics import barrier_at_start

    run = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 1.0})
    cfg = run.config
    iota, k1, lam = cfg.camera.fov_radius_m, cfg.controller.safety.k1, cfg.camera.focal_length_m
    every = barrier_at_start(run.signals, iota, k1, lam)
    worst = barrier_at_start(run.signals, iota, k1)
    assert every["h_m2"] == pytest.approx(run["h"][0], rel=1e-12)
    assert every["h_dot_plus_k1_h_m2ps"] <= worst["h_dot_plus_k1_h_m2ps"] + 1e-15
    assert run.metrics["barrier_at_start"] == every
    # the worst point's row of (63) is the logged h_dot
    u, n = run["image_u"][0], run["image_n"][0]
    k = int(run["worst_point"][0])
    z = run["feature"][0, 2]
    row = 2 * np.array([lam * u[k] / z, lam * n[k] / z, -(u[k] ** 2 + n[k] ** 2) / z])
    assert row @ run["v_a"][0] == pytest.approx(run["h_dot"][0], rel=1e-9)
    # move a non-worst point fast towards the edge: the start is no longer admissible
    signals = {name: np.array(run.signals[name]) for name in
               ("h", "h_dot", "image_u", "image_n", "feature", "v_a")}
    other = (k + 1) % 4
    signals["image_u"][0, other] = 0.9 * iota * np.sign(signals["image_u"][0, other] or 1.0)
    signals["image_n"][0, other] = 0.0
    # u_dot = -lambda V_a,x / z + ..., so V_a against u's sign drives the point outwards
    signals["v_a"][0] = [-np.sign(signals["image_u"][0, other]) * 50.0, 0.0, 0.0]
    assert barrier_at_start(signals, iota, k1)["admissible"] is True  # logged values: fine
    assert barrier_at_start(signals, iota, k1, lam)["admissible"] is False
