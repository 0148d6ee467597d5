"""The flight deck has edges (issue #32): its outline in the scenario, the contact judged
against it (``missed_deck``, never ``landed``), the outcome counted in campaigns, and the
rendered deck over the same outline."""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import pytest

from shipland.campaign import run_campaign
from shipland.campaign.summary import touchdown_goals
from shipland.cli import main
from shipland.config.loader import ConfigError, load_scenario
from shipland.sim.result import RunStatus
from shipland.sim.simulate import simulate

IMPROVED_A = {"simulation.t0_s": 95.0, "simulation.profile": "improved"}
#: A deck 2 cm by 2 cm about the spot: Scenario A's landing, 2.5 cm off the spot, misses it.
TINY_DECK = {"ship.flight_deck.length_m": 0.02, "ship.flight_deck.width_m": 0.02}


def test_the_paper_scenarios_keep_a_deck_no_landing_can_miss_and_the_seas_a_frigate_s():
    for name in ("A", "B"):
        deck = load_scenario(name).ship.flight_deck
        x_min, x_max, y_min, y_max = deck.bounds_from_spot_m()
        run_away = load_scenario(name).simulation.divergence_distance_m
        assert min(-x_min, x_max, -y_min, y_max) > run_away + 1.0  # the run ends first
    for name in ("SS3", "SS4", "SS5", "SS6"):
        deck = load_scenario(name).ship.flight_deck
        assert (deck.length_m, deck.width_m, deck.spot_m) == (20.0, 14.0, [0.0, 0.0])
    deck = load_scenario("A", {"ship.flight_deck.spot_m": [-6.0, 2.0],
                               "ship.flight_deck.length_m": 20.0,
                               "ship.flight_deck.width_m": 14.0}).ship.flight_deck
    assert deck.bounds_from_spot_m() == (-4.0, 16.0, -9.0, 5.0)


def test_a_spot_off_the_deck_is_refused_in_one_line(tmp_path, capsys):
    with pytest.raises(ConfigError, match=r"^ship\.flight_deck\.spot_m: the spot must lie on "
                                          r"the deck") as err:
        load_scenario("SS4", {"ship.flight_deck.spot_m": [10.5, 0.0]})
    assert "\n" not in str(err.value)
    scenario = tmp_path / "deck.toml"
    scenario.write_text("[ship.flight_deck]\nspot_m = [0.0, 7.0]\n")
    assert main(["validate", str(scenario)]) == 2
    assert "ship.flight_deck.spot_m" in capsys.readouterr().err


def test_gear_that_meets_the_plane_off_the_deck_missed_it_and_the_loop_is_unchanged():
    """The outline is judged at the contact crossing the loop already reports: the same run on
    a deck 2 cm across is ``missed_deck`` with the same signals, bit for bit."""
    landed = simulate("A", overrides=IMPROVED_A)
    missed = simulate("A", overrides={**IMPROVED_A, **TINY_DECK})
    assert landed.status == RunStatus.LANDED and landed.metrics["contact"]["on_deck"] is True
    assert missed.status == RunStatus.MISSED_DECK and missed.metrics["status"] == "missed_deck"
    for name in landed.signals:
        np.testing.assert_array_equal(landed[name], missed[name], err_msg=name)
    a, b = landed.metrics["contact"], missed.metrics["contact"]
    assert b["on_deck"] is False
    assert {k: v for k, v in a.items() if k != "on_deck"} == {
        k: v for k, v in b.items() if k != "on_deck"}
    assert max(abs(b["deck_x_m"]), abs(b["deck_y_m"])) > 0.01  # off the 2 cm deck
    assert np.hypot(b["deck_x_m"], b["deck_y_m"]) == pytest.approx(b["position_error_m"],
                                                                    rel=1e-6, abs=1e-9)
    assert "off the flight deck" in missed.message and "ship.flight_deck" in missed.message


def test_landed_means_on_the_deck_in_the_touchdown_goals():
    table = pa.table({"contact.position_error_m": [0.02, 0.02, 0.02],
                      "contact.vertical_speed_mps": [0.1, 0.1, 0.1],
                      "contact.time_s": [9.0, 9.0, 9.0],
                      "contact.on_deck": [True, False, None]})
    assert touchdown_goals(table)["count"] == 2  # null: a table made before the deck's edges


def test_a_campaign_counts_missed_deck_as_its_own_outcome(tmp_path):
    out = tmp_path / "tiny"
    result = run_campaign("A", 2, out_dir=out, overrides={**IMPROVED_A, **TINY_DECK},
                          master_seed=7, workers=0, progress=False, plots=False)
    rows = result.table.to_pylist()
    assert [r["status"] for r in rows] == ["missed_deck", "missed_deck"]
    assert [r["contact.on_deck"] for r in rows] == [False, False]
    assert all(isinstance(r["contact.deck_x_m"], float) for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status_counts"]["missed_deck"] == 2
    assert summary["status_counts"]["landed"] == 0
    assert summary["touchdown_goals"]["count"] == 0
    from shipland.report.campaign import status_counts

    assert list(status_counts(["landed", "missed_deck", "diverged"])) == [
        "diverged", "missed_deck", "landed"]
    assert main(["report", str(out)]) == 0
    assert "missed_deck" in (out / "report.html").read_text()


def _frigate_frame(height_m: float):
    pytest.importorskip("cv2")
    from shipland.perception.render import FrameRenderer, MarkerBoard, true_corners_px
    from shipland.perception.sensor import SensorModel

    cfg = load_scenario("SS4")
    board = MarkerBoard.create(cfg.target.half_side_m,
                               deck_outline_m=cfg.ship.flight_deck.bounds_from_spot_m())
    sensor = SensorModel(noise_std=0.0)
    corners = np.array([[0.1, 0.1, 0.0], [-0.1, 0.1, 0.0], [-0.1, -0.1, 0.0], [0.1, -0.1, 0.0]])
    camera_at = np.array([0.0, 0.0, -height_m])
    image = FrameRenderer(sensor, board).render(np.eye(3), camera_at, corners)

    def pixel(x_m, y_m):
        return true_corners_px(sensor, np.eye(3), camera_at, np.array([[x_m, y_m, 0.0]]))[0]

    return image, pixel


def test_the_rendered_deck_covers_the_outline_and_the_sea_lies_beyond():
    """The frigate's deck (20 m x 14 m about the spot) seen from 16 m: deck grey within the
    outline, beyond the textured square about the spot as well, the sea outside it."""
    from shipland.perception.render import DECK_GREY, SEA

    image, pixel = _frigate_frame(16.0)

    def grey(x_m, y_m):
        col, row = np.round(pixel(x_m, y_m)).astype(int)
        return int(image[row, col])

    assert abs(grey(8.0, 0.5) - DECK_GREY) <= 25  # on the deck, beyond the 6 m texture
    assert abs(grey(-7.5, 5.0) - DECK_GREY) <= 25
    assert grey(0.0, 7.6) == SEA and grey(0.0, -7.6) == SEA  # over the side
    assert grey(10.6, 0.0) == SEA and grey(-10.6, 3.0) == SEA  # beyond the ends
    assert abs(grey(3.0, 3.0) - DECK_GREY) <= 25


def test_the_texture_about_the_spot_is_the_same_on_any_deck_that_holds_it():
    pytest.importorskip("cv2")
    from shipland.perception.render import SEA, MarkerBoard

    plane = MarkerBoard.create(0.1)
    big = MarkerBoard.create(0.1, deck_outline_m=(-125.0, 125.0, -125.0, 125.0))
    assert all(np.array_equal(a, b) for a, b in zip(plane.deck_levels, big.deck_levels,
                                                    strict=True))
    near_edge = MarkerBoard.create(0.1, deck_outline_m=(-2.0, 10.0, -7.0, 7.0))
    level0 = near_edge.deck_levels[0]  # 1 cm texels, columns along deck x from -6 m
    assert (level0[:, :390] == SEA).all() and (level0[:, 410:] != SEA).any()
    with pytest.raises(ValueError, match="deck_outline_m: the deck must hold the marker"):
        MarkerBoard.create(0.1, deck_outline_m=(-0.05, 1.0, -1.0, 1.0))
