"""The recovery manager (``recovery.enabled``): its judgement's kernels against closed forms, the
model-based forecast against an AR process's own predictor and the simulator's sea, and the
manager in the loop: it lands, waves off and tries again, ends without a safe window, and is the
same run bit for bit with the same seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipland.config import ConfigError, load_scenario
from shipland.control.recovery import (
    HEAVE,
    HEAVE_ACCELERATION,
    PITCH,
    ROLL,
    deck_inclination_max,
    energy_index_max,
    forecast_index,
    inertial_hold,
    modelled_touchdown,
    thrust_envelope,
    window_passes_21,
)
from shipland.control.recovery_block import (
    APPROACH,
    DESCENT,
    STATION,
    WAIT,
    WAVE_OFF,
    hover_ceiling_m,
)
from shipland.prediction.model import linear_predictor, response_autocovariance
from shipland.sim.metrics import touchdown_verdict
from shipland.sim.simulate import simulate

DT = 0.1  # s, the forecast's sample period
#: A short wait keeps the runs of the default test run short (a landing comes within it).
SHORT = {"simulation.profile": "improved", "recovery.max_wait_s": 40.0, "recovery.final_s": 20.0}


def _forecast(steps=150, roll=0.0, pitch=0.0, heave_rate=0.0, accel=0.0):
    fc = np.zeros((5, steps))
    fc[ROLL], fc[PITCH], fc[3], fc[HEAVE_ACCELERATION] = roll, pitch, heave_rate, accel
    return fc


# -------------------------------------------------------------------------------- the kernels

def test_rule_21_is_the_window_mean_of_the_absolute_forecast():
    fc = _forecast(roll=np.radians(np.linspace(-2.0, 2.0, 150)), pitch=np.radians(0.5))
    # samples 50..149: roll from -0.66 to 2 deg, mean |roll| about 0.89 deg
    mean = np.mean(np.abs(fc[ROLL, 50:150]))
    assert window_passes_21(fc, 50, 100, mean + 1e-12, np.radians(0.6))
    assert not window_passes_21(fc, 50, 100, mean - 1e-9, np.radians(0.6))
    assert not window_passes_21(fc, 50, 100, 1.0, np.radians(0.4))  # pitch 0.5 deg fails
    assert not window_passes_21(fc, 51, 100, 1.0, 1.0)  # past the forecast: no window


def test_the_energy_index_weighs_the_deck_against_its_limits():
    fc = _forecast(roll=np.radians(1.0), pitch=np.radians(0.5), heave_rate=0.3)
    expected = (1.0 / 2.0) ** 2 + (0.5 / 2.0) ** 2 + (0.3 / 0.6) ** 2
    assert energy_index_max(fc, 0, 100, np.radians(2.0), np.radians(2.0), 0.6) == pytest.approx(
        expected, rel=1e-12)
    fc[3, 80] = 1.2  # one sample's heave rate twice its limit
    assert energy_index_max(fc, 0, 100, np.radians(2.0), np.radians(2.0), 0.6) >= 4.0
    assert energy_index_max(fc, 0, 100, np.radians(2.0), np.radians(2.0), 0.6) == pytest.approx(
        expected - 0.25 + 4.0, rel=1e-12)
    assert energy_index_max(fc, 100, 100, 1.0, 1.0, 1.0) == math.inf


def test_the_thrust_envelope_is_the_rotor_less_gravity_and_the_air():
    g = 9.81
    assert thrust_envelope(85.0 / 7.4, np.zeros(3), g, 0.0) == pytest.approx(85.0 / 7.4 - g)
    d = np.array([0.6, -0.3, 1.2])  # a downdraft of 1.2 m/s^2 and drag across
    f = 0.95 * 85.0 / 7.4
    assert thrust_envelope(85.0 / 7.4, d, g, 0.05) == pytest.approx(
        math.sqrt(f * f - 0.36 - 0.09) - g - 1.2, rel=1e-12)
    assert thrust_envelope(85.0 / 7.4, np.array([0.0, 0.0, 2.5]), g, 0.0) < 0.0  # cannot hover


def test_the_modelled_descent_of_a_still_deck_is_the_gated_descent_s_reference():
    """On a deck that does not move, a stiff model loop meets it when the reference does: from
    2 m at 0.6 m/s to 1.2 m, then at 0.5 (r) 1/s to 0.3 m, then 0.15 m/s: 4/3 + 2 ln 4 + 2 s."""
    out = np.empty(3)
    met = modelled_touchdown(_forecast(), 0.0, DT, 0.0, 2.0, 0.0, 2.0, 5.0, 5.0, 30.0, 1.0,
                             0.5, 0.15, 0.6, 0.15, 12.0, out)
    assert met
    assert out[0] == pytest.approx(0.8 / 0.6 + 2.0 * math.log(4.0) + 2.0, abs=0.05)
    assert out[1] == pytest.approx(0.15, abs=0.01)
    assert out[2] == 0.0  # a level deck


def test_a_deck_rising_beyond_the_thrust_envelope_meets_the_gear_faster():
    out_free, out_held = np.empty(3), np.empty(3)
    rising = _forecast(accel=-1.5)  # the deck accelerates upwards at 1.5 m/s^2 (NED down < 0)
    args = (0.0, DT, 0.0, 1.0, 0.0, 1.0)
    modelled_touchdown(rising, *args, 5.0, 5.0, 4.0, 0.9, 0.5, 0.15, 0.6, 0.15, 12.0, out_free)
    modelled_touchdown(rising, *args, 0.3, 5.0, 4.0, 0.9, 0.5, 0.15, 0.6, 0.15, 12.0, out_held)
    assert out_free[1] == pytest.approx(0.15, abs=0.03)  # the envelope holds: as on a still deck
    assert out_held[1] > 1.0 and out_held[0] < out_free[0]  # 0.3 m/s^2 cannot follow 1.5


def test_the_inertial_hold_is_the_hover_height_above_the_highest_forecast_deck():
    """A deck heaving ``a sin(w t)`` (NED down) between -1.5 m and +1.5 m: the gear is held
    2 m above its highest point (1.5 m up), so its height above the deck is
    ``2 + 1.5 + heave`` and that height's rate the heave's rate; a forecast that does not reach
    a crest holds above the highest deck it shows."""
    a, w = 1.5, 2.0 * math.pi / 8.0
    t = np.arange(150) * DT
    fc = _forecast(heave_rate=a * w * np.cos(w * t))
    fc[HEAVE] = a * np.sin(w * t)
    out = np.full(2, np.nan)
    assert inertial_hold(fc, 0.0, DT, 3.0, 2.0, np.inf, out)
    assert out[0] == pytest.approx(2.0 + a + a * math.sin(w * 3.0), rel=1e-12)
    assert out[1] == pytest.approx(a * w * math.cos(w * 3.0), rel=1e-12)
    # from 14.2 s the forecast shows the deck past its trough, sinking: the highest deck it
    # shows is the one now, 1.48 m up, and the gear is held 2 m above it
    tau = 14.2
    top = -np.min(fc[HEAVE, forecast_index(tau, 0.0, DT):])
    assert 1.4 < top < a and top == pytest.approx(-a * math.sin(w * tau), rel=1e-9)
    assert inertial_hold(fc, 0.0, DT, tau, 2.0, np.inf, out)
    assert out[0] == pytest.approx(2.0, rel=1e-9)
    # a deck that only sinks (heave >= 0) below its mean: 2 m above the mean
    fc[HEAVE] = np.abs(fc[HEAVE])
    assert inertial_hold(fc, 0.0, DT, 3.0, 2.0, np.inf, out)
    assert out[0] == pytest.approx(2.0 + abs(a * math.sin(w * 3.0)), rel=1e-12)
    out[:] = -1.0
    assert not inertial_hold(fc, 0.0, DT, 20.0, 2.0, np.inf, out) and np.all(out == -1.0)
    # a ceiling of 4 m above the deck: the trough (heave +1.5 at 2 s, 5 m below the hold) is
    # followed down at 4 m and a still height, the crest side (2.7 m) is held in the air
    fc[HEAVE] = a * np.sin(w * t)
    assert inertial_hold(fc, 0.0, DT, 2.0, 2.0, 4.0, out) and list(out) == [4.0, 0.0]
    assert inertial_hold(fc, 0.0, DT, 6.0, 2.0, 4.0, out)
    assert out[0] == pytest.approx(2.0 + a + a * math.sin(w * 6.0), rel=1e-12) and out[0] < 4.0
    assert out[1] == pytest.approx(a * w * math.cos(w * 6.0), rel=1e-12)


def test_the_inertial_hold_keeps_a_rendered_camera_s_marker_within_its_range():
    """By default the ceiling is where the 0.2 m marker's side is three times the detector's
    least (8 px) at the rendered lens's 457 px: 457 * 0.2 / 24 m of depth, less z*; none with
    the ideal camera; ``recovery.max_hover_height_m`` where it is given."""
    ideal = load_scenario("SS5", overrides={"recovery.hold": "inertial"})
    assert hover_ceiling_m(ideal) == math.inf
    rendered = load_scenario("SS5", overrides={"recovery.hold": "inertial",
                                               "camera.perception": "rendered",
                                               "camera.frame_rate_hz": 30.0})
    focal_px = 320.0 / math.tan(math.radians(35.0))
    assert hover_ceiling_m(rendered) == pytest.approx(focal_px * 0.2 / 24.0 - 0.1, rel=1e-12)
    assert 3.7 < hover_ceiling_m(rendered) < 3.8
    given = load_scenario("SS5", overrides={"recovery.max_hover_height_m": 5.5})
    assert hover_ceiling_m(given) == 5.5


def test_the_largest_forecast_inclination_over_a_stretch():
    roll = np.radians(np.linspace(0.0, 3.0, 150))  # rising: the largest at the stretch's end
    fc = _forecast(roll=roll, pitch=np.radians(1.0))
    worst = deck_inclination_max(fc, 0.0, DT, 2.0, 4.05)
    at_end = np.radians(3.0 * 40.5 / 149)
    expected = math.degrees(math.acos(math.cos(at_end) * math.cos(np.radians(1.0))))
    assert worst == pytest.approx(expected, rel=1e-6)
    assert deck_inclination_max(fc, 0.0, DT, 10.0, 20.0) == math.inf  # past the forecast
    assert forecast_index(0.25, 0.1, DT) == 2 and forecast_index(-1.0, 0.0, DT) == 0


# ---------------------------------------------------------------------- the response model

def test_the_linear_predictor_of_an_ar2_autocovariance_is_the_ar2_recursion():
    """An AR(2) process x_j = a1 x_(j-1) + a2 x_(j-2) + e_j: its one-step predictor from its
    autocovariance (Yule-Walker) weighs the last two samples by a2, a1 and the others by 0."""
    a1, a2 = 1.6, -0.8
    rho1 = a1 / (1.0 - a2)
    rho = [1.0, rho1]
    for _ in range(20):
        rho.append(a1 * rho[-1] + a2 * rho[-2])
    exact = linear_predictor(np.array(rho), 0.0, 6, 1, jitter=0.0)
    np.testing.assert_allclose(exact.coefficients[0], [0, 0, 0, 0, a2, a1], atol=1e-9)
    # two steps ahead: x_(j+1) = a1 x_j + a2 x_(j-1), once more
    two = linear_predictor(np.array(rho), 0.0, 6, 2, jitter=0.0).coefficients[1]
    np.testing.assert_allclose(two, [0, 0, 0, 0, a1 * a2, a1 * a1 + a2], atol=1e-9)
    # the default jitter (model mismatch) shrinks them a little towards 0
    shrunk = linear_predictor(np.array(rho), 0.0, 6, 1).coefficients[0]
    assert np.abs(shrunk[-2:]).sum() < np.abs([a2, a1]).sum() and np.allclose(
        shrunk[-2:], [a2, a1], atol=0.1)


def test_the_response_model_s_autocovariance_is_the_simulated_sea_s():
    from shipland.ship.deck import spectral_motion

    cfg = load_scenario("SS5")
    lags = np.array([0.0, 1.0, 3.0])
    model = response_autocovariance(cfg, lags)
    t = np.arange(0.0, 3600.0, DT)
    motion = spectral_motion(cfg, t)
    for name, x in (("roll", motion.euler_rad[:, 0]), ("heave", motion.position_m[:, 2])):
        x = x - x.mean()
        empirical = [np.mean(x[: x.size - k] * x[k:]) for k in (lags / DT).astype(int)]
        # one hour of one sea: its variance within about 15 % of the spectrum's
        np.testing.assert_allclose(model[name], empirical, rtol=0.2, atol=0.05 * model[name][0])


def test_a_forecast_reads_only_the_samples_before_its_time():
    from shipland.prediction.forecaster import DeckForecaster

    cfg = load_scenario("SS4", {"simulation.seed": 3})
    one = DeckForecaster(cfg, 80.0, 60.0)
    start, rows = one.forecast(95.03)
    assert start == pytest.approx(95.1)  # the first sample at or after t
    other = DeckForecaster(cfg, 80.0, 60.0)
    other._record_to(2000)
    for name in other.measured:  # a different future changes nothing before 95.03 s
        other.measured[name][951:] += 1.0
    _, again = other.forecast(95.03)
    np.testing.assert_array_equal(rows, again)


# ---------------------------------------------------------------------- the judgement's inputs

def test_a_touchdown_breaking_any_limit_is_unsafe():
    cfg = load_scenario("SS5")
    good = {"relative_vertical_speed_mps": 0.4, "relative_lateral_speed_mps": 0.2,
            "deck_inclination_deg": 1.0, "position_error_m": 0.03}
    assert touchdown_verdict(good, cfg.touchdown) == {"safe": True, "limits_broken": ""}
    bad = {**good, "relative_vertical_speed_mps": 1.2, "deck_inclination_deg": 3.5}
    assert touchdown_verdict(bad, cfg.touchdown) == {
        "safe": False, "limits_broken": "vertical_speed, deck_inclination"}


def test_the_relative_speed_at_contact_includes_the_deck_s_rotation():
    """A deck rolling starboard down at 0.1 rad/s about its centre, the gear 0.4 m to port and
    still: the deck's point under the gear rises at 0.04 m/s, so the gear meets it at 0.04 m/s
    (to starboard the deck would fall away from it at 0.04 m/s)."""
    from shipland.sim.metrics import contact_record

    t = np.array([0.0, 0.01])
    roll = 0.1 * t
    euler = np.column_stack([roll, np.zeros(2), np.zeros(2)])
    position = np.array([[0.0, -0.4, -0.1002], [0.0, -0.4, -0.1002]])
    quaternion = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])
    gear = np.array([0.0002, -0.0002])  # crossing the plane between the rows
    record = contact_record(t, gear, position, np.zeros((2, 3)), np.zeros((2, 3)),
                            np.zeros((2, 3)), euler, quaternion, 0.1, np.zeros((2, 3)))
    assert record["vertical_speed_mps"] == pytest.approx(0.0, abs=1e-12)  # against the centre
    assert record["relative_vertical_speed_mps"] == pytest.approx(0.04, rel=1e-3)
    assert record["deck_inclination_deg"] == pytest.approx(math.degrees(0.0005), rel=1e-6)
    starboard = contact_record(t, gear, position * [1.0, -1.0, 1.0], np.zeros((2, 3)),
                               np.zeros((2, 3)), np.zeros((2, 3)), euler, quaternion, 0.1,
                               np.zeros((2, 3)))
    assert starboard["relative_vertical_speed_mps"] == pytest.approx(-0.04, rel=1e-3)


@pytest.mark.parametrize(("overrides", "field"), [
    ({"recovery.horizon_s": 5.0}, "recovery.horizon_s"),
    ({"ship.model": "recorded", "ship.recorded.path": "deck.csv"}, "recovery.predictor"),
    ({"helicopter.airframe": "rmax_lift", "helicopter.thrust_max_n": 85.0},
     "helicopter.thrust_max_n"),
    ({"recovery.rate_hz": 0.0}, "recovery.rate_hz"),
    ({"recovery.reachability.late_margin_s": -1.0}, "recovery.reachability.late_margin_s"),
])
def test_a_bad_recovery_setting_is_one_line_naming_its_field(overrides, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")) as info:
        load_scenario("SS4", overrides)
    assert "\n" not in str(info.value)


def test_the_rmax_airframe_sets_the_thrust_limit_from_its_lift_ratio():
    cfg = load_scenario("SS4", {"helicopter.airframe": "rmax_lift"})
    assert cfg.helicopter.thrust_max_n == pytest.approx(94.0 / 64.0 * 7.4 * 9.81)
    again = load_scenario(cfg)  # a resolved configuration loads again as it is
    assert again.helicopter.thrust_max_n == cfg.helicopter.thrust_max_n


# ------------------------------------------------------------------------- the manager flies

@pytest.fixture(scope="module")
def ss3_landing():
    return simulate("SS3", overrides={**SHORT, "simulation.seed": 1})


def test_the_manager_lands_through_its_phases(ss3_landing):
    r = ss3_landing
    assert r.status == "landed", r.message
    phase = r.signals["recovery_phase"]
    order = [int(p) for i, p in enumerate(phase) if i == 0 or p != phase[i - 1]]
    assert order == [APPROACH, STATION, WAIT, DESCENT]
    rec, contact = r.metrics["recovery"], r.metrics["contact"]
    assert rec["wave_offs"] == 0 and rec["descents"] == 1 and rec["first_try"]
    assert rec["time_to_land_s"] == contact["time_s"]
    assert contact["safe"] and contact["relative_vertical_speed_mps"] <= 0.5
    # it descended only after station-keeping at the hover height
    t = r.signals["time"]
    wait = (phase == WAIT) | (phase == STATION)
    gear = r.signals["gear_height"][wait & (t > rec["time_to_wait_s"] - 1.0)]
    assert np.all(np.abs(gear - 2.0) < 0.5)


def test_the_margins_along_the_hover_are_those_of_its_station_and_wait(ss3_landing):
    """``recovery.hover_thrust_margin`` and ``hover_tilt_margin_deg``: the run's margins over
    its station and wait phases alone (at least its whole run's, which has the approach)."""
    r = ss3_landing
    rec, cfg = r.metrics["recovery"], r.config
    hover = np.isin(r.signals["recovery_phase"], (STATION, WAIT))
    peak = r.signals["thrust_demand"][hover].max()
    assert rec["hover_thrust_margin"] == pytest.approx(1.0 - peak / cfg.helicopter.thrust_max_n,
                                                       rel=1e-12)
    u = r.signals["u_applied"][hover]
    tilt = np.degrees(np.arccos(np.min(u[:, 2] / np.linalg.norm(u, axis=1))))
    assert rec["hover_tilt_margin_deg"] == pytest.approx(
        cfg.controller.limits.max_tilt_deg - tilt, abs=1e-9)
    assert rec["hover_thrust_margin"] >= r.metrics["thrust_margin"]
    assert rec["hover_tilt_margin_deg"] >= r.metrics["tilt_margin_deg"]


@pytest.mark.parametrize("abort", [
    # an abort speed below the descent's own 0.15 m/s: every descent is given up
    {"recovery.reachability.abort_speed_mps": 0.05},
    # an abort margin of all but 0.01 deg of the 3 deg limit: every descent's deck is too steep
    {"recovery.reachability.abort_inclination_margin_deg": 2.99},
], ids=["too_hard", "deck_too_steep"])
def test_a_descent_whose_predicted_touchdown_breaks_a_limit_is_waved_off_and_tried_again(abort):
    r = simulate("SS3", overrides={**SHORT, "simulation.seed": 1, "recovery.max_wait_s": 30.0,
                                   **abort})
    assert r.status == "no_safe_window", r.message
    rec = r.metrics["recovery"]
    assert rec["wave_offs"] >= 1 and rec["wave_offs"] == rec["wave_offs_predicted_touchdown"]
    assert rec["descents"] == rec["wave_offs"] and r.metrics["contact"] is None
    phase = r.signals["recovery_phase"]
    after = phase[np.argmax(phase == WAVE_OFF):]
    assert STATION in after  # it climbed back to the hover height
    assert r.signals["time"][-1] >= 30.0


def test_a_wave_off_reads_the_forecast_inclination_until_abort_late_s_after_the_contact():
    """The wave-off's test covers the deck from half the timing margin before the modelled
    contact to ``abort_late_s`` after it: a roll of 4 deg 2 s after the contact is seen with
    3 s, not with 0.5 s."""
    from shipland.control.recovery_block import (
        _inclination_near,
        recovery_params,
        recovery_work,
    )
    from shipland.framework.block import RunContext

    cfg = load_scenario("SS3", {"recovery.reachability.abort_late_s": 3.0})
    params = recovery_params(cfg, RunContext(0.0, 1e-3, 60.0, False))
    assert params.abort_late_s == 3.0 and params.inclination_abort_deg == pytest.approx(2.5)
    work = recovery_work(params, lambda name, size: np.zeros(size))
    fc = _forecast(steps=params.fc_steps)
    contact_s = 4.0
    spike = slice(int(round((contact_s + 2.0) / DT)), int(round((contact_s + 2.2) / DT)))
    fc[ROLL, spike] = math.radians(4.0)
    work.fc[:] = fc
    work.fc_start[0] = 0.0
    work.prediction[0] = contact_s  # the modelled contact, from tau = 0
    late = _inclination_near(0.0, 0.5, params.abort_late_s, params, work)
    early = _inclination_near(0.0, 0.5, 0.5, params, work)
    assert late == pytest.approx(4.0, abs=1e-9) and early == pytest.approx(0.0, abs=1e-9)


def test_no_descent_within_the_wait_is_no_safe_window():
    r = simulate("SS3", overrides={**SHORT, "recovery.rule": "hold", "recovery.max_wait_s": 12.0,
                                   "recovery.final_s": 5.0})
    assert r.status == "no_safe_window" and r.metrics["contact"] is None
    assert not np.any(r.signals["recovery_phase"] == DESCENT)
    assert r.signals["time"][-1] == pytest.approx(12.0, abs=0.2)


def test_the_same_seed_gives_the_same_run_bit_for_bit(ss3_landing):
    again = simulate("SS3", overrides={**SHORT, "simulation.seed": 1})
    for name, values in ss3_landing.signals.items():
        np.testing.assert_array_equal(values, again.signals[name], err_msg=name)


@pytest.mark.parametrize("rule", ["paper", "quiescent"])
def test_each_rule_lands_in_a_light_sea(rule):
    r = simulate("SS3", overrides={**SHORT, "simulation.seed": 2, "recovery.rule": rule})
    assert r.status == "landed", r.message
    assert r.metrics["contact"]["relative_vertical_speed_mps"] <= 1.0


def test_the_inertial_hold_stays_still_in_the_air_where_the_deck_hold_follows_the_deck():
    """Station-keeping in SS6's sea (the deck heaving metres, 25 kn, the RMAX lift): the
    deck-following hold rides the heave (its vertical speed that of the deck), the inertial hold
    (``recovery.hold``) stays in the air above the deck's highest, moving only to climb over
    the next crest its forecast shows; under a ceiling (``recovery.max_hover_height_m``) it
    follows a deep trough down instead of rising metres above it."""
    base = {**SHORT, "simulation.seed": 3, "recovery.rule": "hold", "recovery.max_wait_s": 40.0,
            "helicopter.airframe": "rmax_lift", "disturbance.wind.over_deck_kn": 25.0}
    holds = {"deck": {"recovery.hold": "deck"}, "inertial": {"recovery.hold": "inertial"},
             "ceiling": {"recovery.hold": "inertial", "recovery.max_hover_height_m": 4.0}}
    ratio, least_gear, most_gear = {}, {}, {}
    for hold, over in holds.items():
        r = simulate("SS6", overrides={**base, **over})
        assert r.status == "no_safe_window", (hold, r.message)
        hover = np.isin(r.signals["recovery_phase"], (STATION, WAIT))
        deck_rate = r.signals["ship_velocity"][hover, 2]
        heli_rate = r.signals["velocity"][hover, 2]
        assert np.sqrt(np.mean(deck_rate ** 2)) > 0.5  # a deck heaving at metres a second
        ratio[hold] = np.sqrt(np.mean(heli_rate ** 2) / np.mean(deck_rate ** 2))
        least_gear[hold] = np.min(r.signals["gear_height"][hover])
        most_gear[hold] = np.max(r.signals["gear_height"][hover])
    assert ratio["deck"] > 0.9 and ratio["inertial"] < 0.5, ratio
    assert least_gear["inertial"] > 1.8 and least_gear["ceiling"] > 1.8, least_gear
    assert most_gear["inertial"] > 6.0 and most_gear["ceiling"] < 4.0 + 0.5, most_gear
    assert ratio["inertial"] < ratio["ceiling"] < ratio["deck"], ratio


def test_a_run_s_bits_do_not_depend_on_the_blas_threads_of_its_process():
    """A spectral sea's deck and the manager's forecasts are matrix products, which BLAS splits
    over its threads: an SS5 landing computed with one thread (a campaign's worker) and with
    two (``shipland run`` on a two-core machine) differed in the last bits before a run held
    the pools at one thread (``shipland.numerics.threads``)."""
    from threadpoolctl import threadpool_limits

    over = {**SHORT, "recovery.max_wait_s": 20.0, "simulation.seed": 1,
            "helicopter.airframe": "rmax_lift"}
    runs = []
    for threads in (1, 2):
        with threadpool_limits(threads):
            runs.append(simulate("SS5", overrides=over))
    for name, values in runs[0].signals.items():
        np.testing.assert_array_equal(values, runs[1].signals[name], err_msg=name)


def test_an_inertial_hold_closer_than_its_hover_height_climbs_from_the_deck():
    """A wave-off 1 m above a deck rising at 2.5 m/s: the inertial hold's own reference (still
    in the air) would let the deck come up at 1.5 m/s; below the hover height it climbs from
    the deck as the deck hold does, at ``rate_gain`` times the height left (0.5 m/s)."""
    from shipland.control.set_point_block import set_point_output, set_point_params, set_point_work
    from shipland.framework.block import RunContext

    cfg = load_scenario("SS6", {"simulation.profile": "improved", "recovery.hold": "inertial"})
    params = set_point_params(cfg, RunContext(0.0, 1e-3, 60.0, True))
    assert params.hold_inertial and params.enabled
    work = set_point_work(params, lambda name, size: np.zeros(size))
    z_star = cfg.camera.desired_depth_m
    q_ctrl = np.array([0.0, 0.0, z_star + 1.0])
    xdot = np.zeros(1)
    for gear_m, expected in ((1.0, 0.5), (2.5, -2.5 + 0.5 * 0.5)):
        # the hold 3 m above the deck now, the deck rising at 2.5 m/s
        hold_ref = np.array([3.0, -2.5, 0.0])
        set_point_output(0.0, np.array([z_star + gear_m]), xdot, q_ctrl, np.zeros(1), np.ones(1),
                         hold_ref, params, work)
        assert xdot[0] == pytest.approx(expected, rel=1e-12), gear_m
