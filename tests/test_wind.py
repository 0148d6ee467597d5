"""Wind over the deck (``disturbance.model = "wind"``): the angular-rate gusts against the Dryden
forms, the airwake's symmetry and far field, the aerodynamic force and moment against a hand
computation, the in-loop wind against its parts, and wind with no air against the sinusoids."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from scipy.spatial.transform import Rotation

from shipland.config.loader import load_scenario
from shipland.config.schema import ScenarioConfig
from shipland.sim.simulate import simulate
from shipland.wind.aero import aero_disturbance_into
from shipland.wind.airwake import airwake_factors
from shipland.wind.field import KNOT_MPS, wind_at_into, wind_params
from shipland.wind.turbulence import (
    DrydenParameters,
    dryden_filter_psd,
    dryden_series,
    one_minus_cosine_gust,
    roll_rate_psd,
)

WAKE = dict(hangar_height_m=5.0, half_width_m=6.0, deficit=0.4, downdraft=0.15,
            recirculation_length_m=10.0, shear_thickness_m=1.0, shear_growth=0.1,
            shear_turbulence=1.0, turbulence_decay_m=20.0)


def _wake(xi, zeta, eta, strength=1.0):
    return airwake_factors(xi, zeta, eta, strength, *WAKE.values())


def test_angular_rate_gusts_follow_the_dryden_forms():
    params = DrydenParameters((1.5, 1.2, 0.8), (60.0, 60.0, 12.0))
    airspeed, span, dt = 10.0, 1.8, 0.01
    series = dryden_series(params, airspeed, dt, 400_000, np.random.default_rng(3),
                           rotor_diameter_m=span)
    assert series.shape == (400_000, 6)
    freq_hz, density = signal.welch(series, fs=1.0 / dt, nperseg=8192, axis=0)
    omega = 2.0 * math.pi * freq_hz
    band = (omega > 0.2) & (omega < 20.0)
    measured = density[band] / (2.0 * math.pi)  # one-sided per rad/s
    w_band = omega[band]
    lag_q, lag_r = 4.0 * span / (math.pi * airspeed), 3.0 * span / (math.pi * airspeed)
    expected = {
        3: roll_rate_psd(w_band, 0.8, 12.0, airspeed, span),
        4: (w_band / airspeed) ** 2 / (1.0 + (lag_q * w_band) ** 2)
        * dryden_filter_psd(w_band, 0.8, 12.0, airspeed, False),
        5: (w_band / airspeed) ** 2 / (1.0 + (lag_r * w_band) ** 2)
        * dryden_filter_psd(w_band, 1.2, 60.0, airspeed, False),
    }
    for column, form in expected.items():
        assert np.median(measured[:, column] / form) == pytest.approx(1.0, abs=0.06), column
    # the roll-rate gust's variance is the integral of its form
    grid = np.linspace(0.0, 0.5 * math.pi / dt, 200_001)
    assert np.var(series[:, 3]) == pytest.approx(
        np.trapezoid(roll_rate_psd(grid, 0.8, 12.0, airspeed, span), grid), rel=0.05)
    # q is the lagged gradient of w, r minus that of v (frozen field passed at V): the series
    # follow (1/V) dw/dt and -(1/V) dv/dt through their lags
    for column, source, lag, sign in ((4, 2, lag_q, 1.0), (5, 1, lag_r, -1.0)):
        gradient = np.gradient(series[:, source], dt) / airspeed
        lagged = signal.lfilter([dt / (lag + dt)], [1.0, -lag / (lag + dt)], gradient)
        assert np.corrcoef(sign * lagged, series[:, column])[0, 1] > 0.9, column
    # the velocities keep their own variances with the rate states added
    for k in range(3):
        assert np.var(series[:, k]) == pytest.approx(params.sigma_mps[k] ** 2, rel=0.1)


def test_the_airwake_is_symmetric_and_vanishes_far_from_the_ship():
    for xi, eta in [(2.0, 1.0), (10.0, 3.0), (15.0, 6.0)]:
        for zeta in (0.5, 3.0, 7.0):
            assert _wake(xi, zeta, eta) == _wake(xi, -zeta, eta)
    deficit, down, factor = _wake(3.0, 0.0, 2.0)
    assert deficit > 0.2 and down > 0.0 and factor >= 1.0
    # the downdraft peaks one recirculation length behind the face, at its parameter
    xs = np.linspace(0.1, 40.0, 4000)
    downs = np.array([_wake(x, 0.0, 2.0)[1] for x in xs])
    assert xs[np.argmax(downs)] == pytest.approx(10.0, abs=0.02)
    assert downs.max() == pytest.approx(0.15, rel=1e-3)
    # the shear layer's turbulence peaks at the roof's height
    etas = np.linspace(0.0, 12.0, 1201)
    factors = np.array([_wake(4.0, 0.0, e)[2] for e in etas])
    assert etas[np.argmax(factors)] == pytest.approx(5.0, abs=0.02)
    for far in [(1000.0, 0.0, 2.0), (5.0, 60.0, 2.0), (5.0, 0.0, 80.0)]:
        deficit, down, factor = _wake(*far)
        assert deficit == pytest.approx(0.0, abs=1e-9)
        assert down == pytest.approx(0.0, abs=1e-9)
        assert factor == pytest.approx(1.0, abs=1e-9)
    # continuous at the hangar face, nothing upstream of it or in a wind from astern
    assert _wake(1e-6, 0.0, 2.0)[0] == pytest.approx(0.0, abs=1e-5)
    assert _wake(-1.0, 0.0, 2.0) == (0.0, 0.0, 1.0)
    assert _wake(5.0, 0.0, 2.0, strength=0.0) == (0.0, 0.0, 1.0)


def test_the_aerodynamic_force_and_moment_match_a_hand_computation():
    rot = Rotation.from_euler("ZYX", [30.0, 8.0, -5.0], degrees=True)
    r_body = rot.as_matrix()
    wind = np.array([-6.0, 2.0, 0.8])
    velocity = np.array([1.0, -0.5, 0.3])
    rate_gust = np.array([0.05, -0.02, 0.01])
    drag = np.array([0.05, 0.15, 0.6])
    mass, hub, yaw_k, rate_k = 7.4, 0.25, 0.2, np.array([0.5, 0.4, 0.1])
    d_t, d_tau = np.empty(3), np.empty(3)
    aero_disturbance_into(wind, rate_gust, velocity, r_body, mass, drag, hub, yaw_k, rate_k,
                          d_t, d_tau)
    b = r_body.T @ (wind - velocity)  # air relative to the body, body axes
    force_body = mass * drag * b
    np.testing.assert_allclose(d_t, r_body @ force_body / mass, rtol=1e-13)
    hub_moment = np.cross([0.0, 0.0, -hub], [force_body[0], force_body[1], 0.0])
    expected_tau = hub_moment + np.array([0.0, 0.0, -yaw_k * b[1]]) + rate_k * (
        r_body.T @ rate_gust)
    np.testing.assert_allclose(d_tau, expected_tau, rtol=1e-13, atol=1e-15)
    # a head wind on a level helicopter: pushed aft, nose pitched up
    d_t, d_tau = np.empty(3), np.empty(3)
    aero_disturbance_into(np.array([-10.0, 0.0, 0.0]), np.zeros(3), np.zeros(3), np.eye(3),
                          mass, drag, hub, yaw_k, rate_k, d_t, d_tau)
    assert d_t[0] == pytest.approx(-0.5) and d_tau[1] == pytest.approx(hub * mass * 0.5)


def _wind_scenario(**wind) -> ScenarioConfig:
    cfg = load_scenario("A").model_copy(deep=True)
    cfg.disturbance.model = "wind"
    for key, value in wind.items():
        section, _, name = key.rpartition("__")
        target = cfg.disturbance.wind
        for part in filter(None, section.split("__")):
            target = getattr(target, part)
        setattr(target, name, value)
    return ScenarioConfig.model_validate(cfg.model_dump())


def _evaluate(params, tau, position, deck):
    wind, gust, rate = np.empty(3), np.empty(3), np.empty(3)
    wind_at_into(tau, np.asarray(position, float), np.asarray(deck, float), params, wind, gust,
                 rate)
    return wind, gust, rate


def test_the_mean_wind_over_the_deck_adds_the_ship_velocity():
    cfg = _wind_scenario(over_deck_kn=20.0, from_deg=30.0, turbulence__model="none",
                         airwake__enabled=False)
    params = wind_params(cfg, 10.0)
    wind, gust, _ = _evaluate(params, 3.0, [0.0, 0.0, -4.0], [0.0, 0.0, 0.0])
    u = 20.0 * KNOT_MPS
    relative = -u * np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0)), 0.0])
    np.testing.assert_allclose(wind, np.array(cfg.ship.drift_mps) + relative, atol=1e-12)
    np.testing.assert_array_equal(gust, 0.0)


def test_the_turbulence_in_the_loop_has_the_specified_intensity_away_from_the_wake():
    sigma = [1.2, 0.9, 0.6]
    cfg = _wind_scenario(over_deck_kn=25.0, turbulence__sigma_mps=sigma,
                         turbulence__length_m=[40.0, 40.0, 8.0], airwake__enabled=False)
    duration = 3000.0
    params = wind_params(cfg, duration)
    taus = np.arange(0.0, duration, 0.05)
    gusts = np.array([_evaluate(params, t, [0.0, 0.0, -4.0], [0.0, 0.0, 0.0])[1] for t in taus])
    # wind axes: the head wind moves aft (-x), the lateral axis is e_down x e_wind = -y
    along, lateral, down = -gusts[:, 0], -gusts[:, 1], gusts[:, 2]
    for values, s in zip((along, lateral, down), sigma, strict=True):
        assert np.std(values) == pytest.approx(s, rel=0.12)
    # the same seed, the same turbulence; between grid samples it is interpolated linearly
    again = wind_params(cfg, duration)
    np.testing.assert_array_equal(params.grid, again.grid)
    mid = _evaluate(params, 0.5 * params.grid_dt, [0.0, 0.0, -4.0], [0.0, 0.0, 0.0])[1]
    ends = [_evaluate(params, t, [0.0, 0.0, -4.0], [0.0, 0.0, 0.0])[1]
            for t in (0.0, params.grid_dt)]
    np.testing.assert_allclose(mid, 0.5 * (ends[0] + ends[1]), atol=1e-12)


def test_the_airwake_turbulence_and_downdraft_act_behind_the_hangar():
    cfg = _wind_scenario(over_deck_kn=30.0, turbulence__model="none")
    params = wind_params(cfg, 5.0)
    # A's ship drifts along +x: the hangar is 10 m ahead of the landing point
    above_spot = _evaluate(params, 1.0, [0.0, 0.0, -3.0], [0.0, 0.0, 0.0])[0]
    far_aft = _evaluate(params, 1.0, [-300.0, 0.0, -3.0], [0.0, 0.0, 0.0])[0]
    assert above_spot[2] > 0.1  # a downdraft
    assert abs(above_spot[0] - cfg.ship.drift_mps[0]) < abs(far_aft[0] - cfg.ship.drift_mps[0])


def test_discrete_gusts_are_logged_with_their_one_minus_cosine_shape():
    gust = {"start_s": 2.0, "duration_s": 3.0, "amplitude_mps": 4.0, "direction": [0, 1, 0]}
    cfg = _wind_scenario(over_deck_kn=0.0, turbulence__model="none", airwake__enabled=False)
    cfg = ScenarioConfig.model_validate(
        {**cfg.model_dump(), "disturbance": {**cfg.disturbance.model_dump(), "wind": {
            **cfg.disturbance.wind.model_dump(), "gusts": [gust]}}})
    cfg.simulation.duration_s = 6.0
    cfg.simulation.t0_s = 95.0
    result = simulate(cfg, stop_at_contact=False)
    expected = one_minus_cosine_gust(result.time, 2.0, 3.0, 4.0, (0.0, 1.0, 0.0))
    np.testing.assert_allclose(result["gust_mps"], expected, atol=1e-12)
    np.testing.assert_allclose(result["wind_mps"] - expected,
                               np.tile(cfg.ship.drift_mps, (result.time.size, 1)), atol=1e-12)
    # the air moves the helicopter: d_t is the drag of the relative air
    assert np.abs(result["d_t"][:, 1]).max() > 0.1


def test_wind_with_no_air_is_the_sinusoid_scenario_with_no_disturbance_bit_for_bit():
    base = load_scenario("A").model_copy(deep=True)
    base.simulation.duration_s = 3.0
    base.simulation.t0_s = 95.0
    calm = base.model_copy(deep=True)
    for name in ("force_sin_amplitude_mps2", "force_cos_amplitude_mps2", "torque_bias_nm",
                 "torque_sin_amplitude_nm", "torque_cos_amplitude_nm"):
        setattr(calm.disturbance, name, [0.0, 0.0, 0.0])
    still = calm.model_copy(deep=True)
    still.disturbance.model = "wind"
    still.disturbance.wind.turbulence.model = "none"
    still.disturbance.wind.airwake.enabled = False
    still.disturbance.wind.aero.drag_per_mass_1ps = [0.0, 0.0, 0.0]
    still.disturbance.wind.aero.hub_height_m = 0.0
    still.disturbance.wind.aero.yaw_stiffness_nm_per_mps = 0.0
    still.disturbance.wind.aero.rate_moment_nm_per_radps = [0.0, 0.0, 0.0]
    a, b = simulate(calm), simulate(still)
    for name, values in a.signals.items():
        if name not in ("wind_mps", "gust_mps"):
            np.testing.assert_array_equal(values, b.signals[name], err_msg=name)


@pytest.mark.parametrize("field, value, message", [
    ("disturbance.wind.from_deg", 200.0, "from_deg"),
    ("disturbance.wind.over_deck_kn", -1.0, "over_deck_kn"),
    ("disturbance.wind.turbulence.grid_rate_hz", 1.0, "grid_rate_hz"),
    ("disturbance.wind.aero.drag_per_mass_1ps", [0.1, -0.1, 0.5], "drag_per_mass_1ps"),
])
def test_bad_wind_fields_are_named(field, value, message):
    with pytest.raises(Exception, match=message):
        load_scenario("A", {"disturbance.model": "wind", field: value})


def test_a_gust_needs_a_direction():
    with pytest.raises(Exception, match="direction"):
        load_scenario("A", {"disturbance.model": "wind",
                            "disturbance.wind.gusts": [{"direction": [0.0, 0.0, 0.0]}]})


def test_the_tilt_of_the_command_is_its_angle_from_the_vertical():
    from shipland.sim.metrics import command_tilt_deg

    g = 9.81
    u = np.array([[0.0, 0.0, g], [g * math.tan(math.radians(20.0)), 0.0, g],
                  [0.0, -g * math.tan(math.radians(35.0)), g]])
    assert command_tilt_deg(u) == pytest.approx(35.0)
    assert command_tilt_deg(u[:1]) == pytest.approx(0.0)
