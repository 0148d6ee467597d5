"""The spectral sea in the closed loop: the deck grid and its interpolation, the logged deck
motion, the run's own sea stream, the predictor on sea-state scenarios."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.prediction.schedule import predict_landing_window
from shipland.ship.deck import (
    KNOT_MPS,
    deck_from_grid_into,
    deck_grid,
    spectral_components,
    spectral_motion,
)
from shipland.sim.simulate import simulate


def _course_at(cfg, t_s):
    heading = math.radians(cfg.ship.spectral.heading_deg)
    return np.array([math.cos(heading), math.sin(heading), 0.0]) * (
        cfg.ship.spectral.speed_kn * KNOT_MPS * t_s)


def test_the_grid_interpolates_the_deck_motion_and_its_derivatives():
    cfg = load_scenario("SS5", {"simulation.seed": 31})
    t0 = 100.0
    grid, dt = deck_grid(cfg, t0, 20.0)
    taus = np.linspace(0.0, 20.0, 1501) + 0.00371  # between the grid points
    taus[-1] = 20.0
    exact = spectral_motion(cfg, t0 + taus)
    ship, euler = np.empty(9), np.empty(3)
    worst = np.zeros(4)
    for j, tau in enumerate(taus):
        deck_from_grid_into(tau, grid, dt, ship, euler)
        errors = (ship[0:3] - (exact.position_m[j] - _course_at(cfg, t0)),
                  ship[3:6] - exact.velocity_mps[j], ship[6:9] - exact.acceleration_mps2[j],
                  euler - exact.euler_rad[j])
        worst = np.maximum(worst, [np.max(np.abs(e)) for e in errors])
    assert worst[0] < 1e-6  # m
    assert worst[1] < 1e-6  # m/s
    assert worst[2] < 1e-5  # m/s^2
    assert worst[3] < 1e-8  # rad


def test_a_sea_state_landing_logs_the_deck_motion_of_its_sea():
    cfg = load_scenario("SS5", {"simulation.seed": 32, "simulation.t0_s": 100.0,
                                "simulation.duration_s": 6.0, "simulation.profile": "improved"})
    result = simulate(cfg)
    sig = result.signals
    assert np.all(np.isfinite(sig["ship_position"])) and sig["time"].size > 100
    exact = spectral_motion(cfg, 100.0 + sig["time"])
    np.testing.assert_allclose(sig["ship_position"], exact.position_m - _course_at(cfg, 100.0),
                               atol=1e-6)
    np.testing.assert_allclose(sig["ship_euler"], exact.euler_rad, atol=1e-8)
    # the deck sails at 15 kn: the helicopter, started with the ship, keeps up
    assert np.mean(sig["ship_velocity"][:, 0]) == pytest.approx(15.0 * KNOT_MPS, rel=0.2)


def test_each_run_meets_its_own_sea_unless_the_sea_seed_is_fixed():
    a = spectral_components(load_scenario("SS4", {"simulation.seed": 1}))
    b = spectral_components(load_scenario("SS4", {"simulation.seed": 2}))
    assert not np.array_equal(a.phase_rad, b.phase_rad)
    fixed = {"ship.spectral.seed": 77}
    c = spectral_components(load_scenario("SS4", {"simulation.seed": 1, **fixed}))
    d = spectral_components(load_scenario("SS4", {"simulation.seed": 2, **fixed}))
    np.testing.assert_array_equal(c.phase_rad, d.phase_rad)
    np.testing.assert_array_equal(c.omega_radps, d.omega_radps)


@pytest.mark.parametrize("scenario", ["SS3", "SS6"])
def test_the_predictor_reads_the_spectral_ship(scenario):
    cfg = load_scenario(scenario, {"simulation.seed": 33})
    window = predict_landing_window(cfg)
    assert window.predictions  # fitted the sea's roll and pitch
    first = window.predictions[0]
    assert first.roll_order >= 1 and np.isfinite(first.mean_abs_roll_rad)
    # its forecasts are compared with what the ship then did: the same sea
    assert first.roll_rmse_rad is not None and first.roll_rmse_rad < math.radians(10.0)


def test_shipland_sea_writes_the_record_its_statistics_and_the_figure(tmp_path, capsys):
    import json

    from shipland.cli import main

    out = tmp_path / "sea"
    assert main(["sea", "SS4", "--duration", "900", "--seed", "5", "--heave-rate-limit", "1.0",
                 "--out", str(out)]) == 0
    with np.load(out / "sea.npz") as npz:
        assert str(npz["ship_euler__unit"]) == "rad" and npz["time"].size == 9000
        assert npz["deck_position"].shape == (9000, 3)
        elevation = npz["wave_elevation"]
    report = json.loads((out / "sea.json").read_text())
    stats = report["statistics"]
    assert stats["hs_record_m"] == pytest.approx(4.0 * np.std(elevation))
    assert 0.0 <= report["quiescent"]["fraction_of_time"] <= 1.0
    assert report["quiescent"]["limits"]["heave_rate_mps"] == 1.0
    assert len(report["maxima_10min"]["roll_deg"]) == 2  # 900 s: two 10-minute blocks
    assert (out / "sea_spectra.png").stat().st_size > 10_000
    assert "Hs of the record" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "field"), [
    (["sea", "A"], "ship.model"),
    (["sea", "SS5", "--duration", "-1"], "--duration"),
    (["sea", "SS5", "--rate", "nan"], "--rate"),
    (["sea", "SS5", "--set", "ship.spectral.wind_sea.hs_m=0"], "ship.spectral.wind_sea.hs_m"),
])
def test_shipland_sea_refuses_bad_input_in_one_line(tmp_path, capsys, argv, field):
    from shipland.cli import main

    assert main([*argv, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("shipland: error:") and field in err[0]


def test_the_window_can_also_limit_the_deck_heave_rate():
    base = load_scenario("SS4", {"simulation.seed": 34})
    plain = predict_landing_window(base)
    loose = predict_landing_window(load_scenario(
        "SS4", {"simulation.seed": 34, "prediction.heave_rate_threshold_mps": 100.0}))
    assert loose.t0_s == plain.t0_s  # a limit nothing reaches changes nothing
    assert all(c.mean_abs_heave_rate_mps is not None for c in loose.predictions)
    assert loose.to_dict()["heave_rate_threshold_mps"] == 100.0
    assert "heave_rate_threshold_mps" not in plain.to_dict()
    tight_cfg = load_scenario("SS4", {"simulation.seed": 34,
                                      "prediction.heave_rate_threshold_mps": 1e-4})
    tight = predict_landing_window(tight_cfg, decision_only=True)
    assert tight.t0_s is None  # the deck always heaves faster than 0.1 mm/s on average
    for cycle in tight.predictions:  # fitted only where roll and pitch passed
        rp_pass = (cycle.mean_abs_pitch_rad is not None
                   and cycle.mean_abs_roll_rad <= tight.roll_threshold_rad
                   and cycle.mean_abs_pitch_rad <= tight.pitch_threshold_rad)
        assert (cycle.mean_abs_heave_rate_mps is not None) == rp_pass


def test_a_heave_rate_limit_needs_a_ship_that_heaves_before_t0():
    from shipland.config import ConfigError

    with pytest.raises(ConfigError, match="prediction.heave_rate_threshold_mps"):
        load_scenario("A", {"prediction.heave_rate_threshold_mps": 0.5})
