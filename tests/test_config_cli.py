"""Scenario configuration and the command line: overrides, clear one-line errors, outputs."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from shipland.cli import main
from shipland.config import ConfigError, dump_scenario, load_scenario, parse_override
from shipland.config.schema import ScenarioConfig


def test_builtin_scenarios_differ_where_the_paper_says():
    a, b = load_scenario("A"), load_scenario("B")
    assert a.helicopter.initial_position_m == [-3.0, 3.0, -4.0]
    assert b.helicopter.initial_position_m == [-2.0, 4.0, -5.0]
    assert b.disturbance.scale == 1.5 and a.disturbance.scale == 1.0
    assert b.prediction.roll_threshold_deg == 1.2
    # every other field is shared: the gains live in one place
    assert a.controller == b.controller and a.camera == b.camera


def test_schema_defaults_are_scenario_a_but_for_the_flight_deck_and_the_touchdown_limits():
    """The schema's flight deck is a frigate's; A's is one no landing reaches the edge of. The
    schema judges a touchdown by a frigate's safe-touchdown limits; A, as the paper, by its
    contact on the deck (and the precise goals)."""
    schema, a = ScenarioConfig(), load_scenario("A")
    skip = {"name": True, "description": True, "ship": {"flight_deck"},
            "touchdown": {"enabled"}}
    assert schema.model_dump(exclude=skip) == a.model_dump(exclude=skip)
    assert schema.touchdown.enabled and not a.touchdown.enabled
    assert not load_scenario("B").touchdown.enabled and load_scenario("SS4").touchdown.enabled
    assert (schema.ship.flight_deck.length_m, schema.ship.flight_deck.width_m) == (20.0, 14.0)
    assert (a.ship.flight_deck.length_m, a.ship.flight_deck.width_m) == (250.0, 250.0)


def test_override_parsing():
    assert parse_override("helicopter.mass_kg=8") == ("helicopter.mass_kg", 8)
    assert parse_override("simulation.noise=none") == ("simulation.noise", "none")
    assert parse_override("disturbance.torque_bias_nm=[0.1, 0.2, 0.3]")[1] == [0.1, 0.2, 0.3]
    cfg = load_scenario("A", {"controller.safety.k1": 5.0, "simulation.noise": "centered"})
    assert cfg.controller.safety.k1 == 5.0 and cfg.simulation.noise == "centered"


def test_resolved_config_round_trips(tmp_path):
    cfg = load_scenario("B", {"simulation.t0_s": 130.0})
    path = tmp_path / "b.toml"
    path.write_text(dump_scenario(cfg))
    assert load_scenario(path) == cfg


@pytest.mark.parametrize("override,fragment", [
    ({"helicopter.mas_kg": 1.0}, "helicopter.mas_kg: unknown key"),
    ({"helicopter.mass_kg": -1.0}, "helicopter.mass_kg: must be in [0.05, 50000]"),
    ({"helicopter.mass_kg": "heavy"}, "helicopter.mass_kg: Input should be a valid number"),
    ({"camera.focal_length_m": 0.0}, "camera.focal_length_m: must be in [0.0001, 1]"),
    ({"simulation.dt_s": 0.0}, "simulation.dt_s: must be in (0, 0.05]"),
    ({"simulation.dt_s": -1e-3}, "simulation.dt_s: must be in (0, 0.05]"),
    ({"simulation.noise": "loud"}, "simulation.noise: Input should be 'paper', 'centered' or"),
    ({"helicopter.inertia_kgm2": [1.0, 2.0]}, "helicopter.inertia_kgm2: List should have at"),
])
def test_bad_values_name_the_field(override, fragment):
    with pytest.raises(ConfigError) as err:
        load_scenario("A", override)
    assert fragment in str(err.value)
    assert "\n" not in str(err.value)


def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[helicopter]\nmass_kg = -2.0\n')
    cases = [
        ["validate", str(bad)],
        ["validate", str(tmp_path / "missing.toml")],
        ["run", "A", "--set", "helicopter.mass_kg=-1", "--no-plots", "--out", str(tmp_path)],
        ["run", "A", "--dt", "0", "--no-plots", "--out", str(tmp_path)],
        ["run", "A", "--set", "camera.focal_length_m=0", "--no-plots", "--out", str(tmp_path)],
        ["run", "A", "--set", "nonsense", "--no-plots", "--out", str(tmp_path)],
    ]
    for argv in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("shipland: error: "), err
        assert "Traceback" not in err


def test_cli_validate_ok(capsys):
    assert main(["validate", "B"]) == 0
    assert "valid scenario 'B'" in capsys.readouterr().out


REQUIRED_KEYS = {
    "status", "t0_s", "time_to_5cm_s", "error_at_10s_m", "landing_point_10s_m",
    "max_error_after_10s_m", "contact", "min_h_m2", "worst_image_radius_m", "time_h_negative_s",
    "peak_thrust_demand_n", "peak_torque_demand_nm", "time_saturated_s", "d_hat_rmse_after_3s_mps2",
    "v_hat_rmse_after_1s_mps", "seed", "profile", "visibility", "wall_time_s",
}


def test_cli_run_writes_metrics_signals_config_figures(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "A", "--t0", "95", "--duration", "12", "--noise", "none",
                 "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert REQUIRED_KEYS <= metrics.keys()
    assert metrics["status"] in {"landed", "converged", "timeout", "target_lost", "diverged"}
    assert metrics["visibility"] is True and metrics["t0_s"] == 95.0
    assert len(metrics["landing_point_10s_m"]) == 3
    data = np.load(out / "timeseries.npz")
    assert data["time"].shape == (12001,) and str(data["h__unit"]) == "m^2"
    assert data["position"].shape == (12001, 3)
    resolved = load_scenario(out / "config.toml")
    assert resolved.simulation.t0_s == 95.0 and resolved.simulation.noise == "none"
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert "fig12_image_plane.png" in pngs and len(pngs) >= 9
    printed = capsys.readouterr().out
    assert "status" in printed
    assert f"acted {metrics['time_qp_active_s']:.3f} s" in printed  # the filter's own line


def test_cli_run_reports_divergence_and_keeps_files(tmp_path, capsys):
    out = tmp_path / "div"
    code = main(["run", "A", "--t0", "95", "--no-plots", "--out", str(out),
                 "--set", "disturbance.force_sin_amplitude_mps2=[50, 0, 0]"])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "diverged"
    assert np.load(out / "timeseries.npz")["time"].size > 1
    assert "diverged" in capsys.readouterr().out


def test_cli_entry_point_in_a_subprocess(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "shipland.cli", "run", "A", "--set", "helicopter.mass_kg=-1"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "shipland: error: helicopter.mass_kg: must be in [0.05, 50000] (got -1)"]


def test_cli_predict_writes_predictions_and_figures(tmp_path, capsys):
    out = tmp_path / "pred"
    assert main(["predict", "A", "--noise", "none", "--out", str(out)]) == 0
    data = json.loads((out / "prediction.json").read_text())
    assert data["t0_s"] == 95.0 and data["found"] is True
    assert [c["t_pred_s"] for c in data["predictions"]] == [80.0, 85.0, 90.0, 95.0]
    assert len(data["predictions"][-1]["roll_forecast_rad"]) == 100
    for name in ("fig04_prediction.png", "fig05_window.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "landing window: t0 = 95 s" in capsys.readouterr().out


def test_cli_run_without_window_ends_as_no_window(tmp_path, capsys):
    out = tmp_path / "nw"
    assert main(["run", "B", "--noise", "none", "--no-plots", "--out", str(out),
                 "--set", "prediction.search_limit_s=90"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "no_window" and metrics["t0_s"] is None
    assert len(metrics["prediction"]["predictions"]) == 3  # 80, 85, 90 s kept
    assert "no_window" in capsys.readouterr().out


def test_cli_compare_writes_table_and_overlays(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "A", "--t0", "95", "--duration", "6", "--runs", "2", "--workers", "0",
                 "--out", str(out)]) == 0
    table = (out / "comparison.md").read_text()
    assert "| metric | paper | improved | paper (2 runs) | improved (2 runs) |" in table
    data = json.loads((out / "comparison.json").read_text())["columns"]
    assert data["paper"]["profile"] == "paper" and data["improved"]["profile"] == "improved"
    assert data["improved"]["min_h_m2"] > data["paper"]["min_h_m2"]  # the improved keeps h up
    for name in ("image_plane.png", "barrier.png", "landing_points.png"):
        assert (out / name).stat().st_size > 1000
    assert "| min_h_m2 |" in capsys.readouterr().out


def test_cli_compare_rejects_unknown_profile(tmp_path, capsys):
    assert main(["compare", "A", "--profiles", "paper,fancy", "--out", str(tmp_path)]) == 2
    assert "--profiles: fancy is not a profile" in capsys.readouterr().err


def test_cli_compare_rejects_negative_runs_before_any_work(tmp_path, capsys):
    with pytest.raises(SystemExit) as done:  # the parser's own one-line error
        main(["compare", "A", "--runs", "-1", "--out", str(tmp_path / "c")])
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert "--runs: must be an integer >= 0" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("argv", [
    ["run", "A", "--set", "simulation=5", "--no-plots"],
    ["run", "A", "--set", "camera=1", "--no-plots"],
])
def test_cli_section_replaced_by_a_value_is_one_line(argv, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("shipland: error: ")


def test_cli_binary_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe\x00binary")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a UTF-8 text file" in err
