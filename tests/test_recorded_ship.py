"""Recorded deck motion: files read with their units, interpolated by a quintic spline whose
derivatives are the velocities and accelerations, and landed on in the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipland.config import load_scenario
from shipland.ship.deck import spectral_motion
from shipland.ship.recorded import RecordError, read_deck_record, recorded_motion
from shipland.sim.simulate import simulate

RATE_HZ = 20.0


def _truth():
    cfg = load_scenario("SS4", {"simulation.seed": 41, "ship.spectral.speed_kn": 0.0})
    return cfg, spectral_motion(cfg, np.arange(0.0, 160.0, 1.0 / RATE_HZ))


def _write_csv(path, motion):
    header = "time_s,north_cm,east_m,down_mm,roll_deg,pitch_rad,yaw_deg"
    data = np.column_stack([motion.time_s, 100.0 * motion.position_m[:, 0],
                            motion.position_m[:, 1], 1000.0 * motion.position_m[:, 2],
                            np.degrees(motion.euler_rad[:, 0]), motion.euler_rad[:, 1],
                            np.degrees(motion.euler_rad[:, 2])])
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.17g")
    return path


def test_a_csv_record_is_read_with_its_units_and_interpolated_smoothly(tmp_path):
    _, truth = _truth()
    path = _write_csv(tmp_path / "deck.csv", truth)
    t, values = read_deck_record(path)
    np.testing.assert_allclose(values[:, 0], truth.position_m[:, 0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(values[:, 3], truth.euler_rad[:, 0], rtol=1e-12, atol=1e-15)
    between = np.linspace(10.0, 150.0, 997)  # off the samples
    exact = spectral_motion(_truth()[0], between)
    got = recorded_motion(path, between)
    assert np.max(np.abs(got.position_m - exact.position_m)) < 2e-4  # m, from 20 Hz samples
    assert np.max(np.abs(got.velocity_mps - exact.velocity_mps)) < 2e-3
    assert np.max(np.abs(got.acceleration_mps2 - exact.acceleration_mps2)) < 3e-2
    assert np.max(np.abs(got.euler_rad - exact.euler_rad)) < 1e-5
    at_samples = recorded_motion(path, t[100:110])
    np.testing.assert_allclose(at_samples.euler_rad, values[100:110, 3:6], atol=1e-13)


def test_a_parquet_record_reads_like_the_csv(tmp_path):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    _, truth = _truth()
    table = pa.table({"time_s": truth.time_s, "roll_rad": truth.euler_rad[:, 0],
                      "pitch_rad": truth.euler_rad[:, 1], "down_m": truth.position_m[:, 2]})
    pq.write_table(table, tmp_path / "deck.parquet")
    t, values = read_deck_record(tmp_path / "deck.parquet")
    np.testing.assert_array_equal(t, truth.time_s)
    np.testing.assert_array_equal(values[:, 1], 0.0)  # no east column: zero
    np.testing.assert_array_equal(values[:, 4], truth.euler_rad[:, 1])


def test_a_landing_on_a_recorded_deck(tmp_path):
    _, truth = _truth()
    path = _write_csv(tmp_path / "deck.csv", truth)
    cfg = load_scenario("A", {"ship.model": "recorded", "ship.recorded.path": str(path),
                              "simulation.t0_s": 100.0, "simulation.duration_s": 5.0,
                              "simulation.profile": "improved"})
    result = simulate(cfg)
    sig = result.signals
    assert np.all(np.isfinite(sig["ship_euler"])) and sig["time"].size > 100
    expected = recorded_motion(path, 100.0 + sig["time"])
    np.testing.assert_allclose(sig["ship_euler"], expected.euler_rad, atol=1e-8)
    assert sig["ship_position"][0, 0] == pytest.approx(0.0, abs=1e-9)  # from the deck at t0


def test_the_predictor_reads_a_recorded_deck(tmp_path):
    from shipland.prediction.schedule import predict_landing_window

    _, truth = _truth()
    path = _write_csv(tmp_path / "deck.csv", truth)
    cfg = load_scenario("A", {"ship.model": "recorded", "ship.recorded.path": str(path),
                              "prediction.search_limit_s": 100.0})
    window = predict_landing_window(cfg)
    assert window.predictions and window.predictions[0].roll_rmse_rad < math.radians(5.0)


@pytest.mark.parametrize(("text", "match"), [
    ("time_s,pitch_rad\n" + "".join(f"{i},0\n" for i in range(10)), "roll_<unit>"),
    ("time_s,roll_rad,pitch_rad\n" + "".join(f"{10 - i},0,0\n" for i in range(10)),
     "strictly increasing"),
    ("time_s,roll_rad,pitch_rad\n0,0,0\n1,0,0\n", "at least 6 samples"),
    ("time_s,roll_furlong,pitch_rad\n" + "".join(f"{i},0,0\n" for i in range(10)),
     "roll_<unit>"),
])
def test_bad_records_are_named(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(RecordError, match=match):
        read_deck_record(path)


def test_the_cli_refuses_a_missing_or_short_record_in_one_line(tmp_path, capsys):
    from shipland.cli import main

    code = main(["run", "A", "--set", "ship.model=recorded", "--set",
                 f"ship.recorded.path={tmp_path / 'none.csv'}", "--t0", "95", "--no-plots",
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "ship.recorded.path: no such file" in err[0]
    _, truth = _truth()
    path = _write_csv(tmp_path / "deck.csv", truth)  # 160 s: too short for t0 = 150 + 20 s
    code = main(["run", "A", "--set", "ship.model=recorded", "--set",
                 f"ship.recorded.path={path}", "--t0", "150", "--no-plots",
                 "--out", str(tmp_path / "o2")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "covers 0 to" in err[0]
    with pytest.raises(Exception, match="recorded.path"):
        load_scenario("A", {"ship.model": "recorded"})
