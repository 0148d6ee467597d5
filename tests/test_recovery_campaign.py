"""The goals of the recovery manager on a reduced campaign of each sea state (slow), on a master
seed held out of all tuning (:data:`shipland.config.profiles.HELD_OUT_MASTER_SEEDS`).

Goals (of 200 runs, scaled to the runs here with the same share of misses, rounded down):
no unsafe touchdown in any sea state; landed within 10 minutes of arrival in SS3 200/200, SS4
198/200, SS5 190/200; of the landings at least 95 % within the precise goals (5 cm, 0.5 m/s
relative to the deck) in SS3-SS5. SS5 and SS6 fly the RMAX lift ratio (``helicopter.airframe =
"rmax_lift"``): the paper's 85 N cannot hover in SS5's 25 kn airwake (docs/results.md, "The
airframe's part"). SS6 is reported against the unsafe-touchdown goal alone, which it does not
meet yet (an expected failure).

The default test run has the short one: a campaign of two SS3 runs whose summary carries the
manager's outcomes."""

from __future__ import annotations

import math

import pytest

from shipland.campaign.runner import run_campaign
from shipland.config.profiles import HELD_OUT_MASTER_SEEDS

RUNS = 10
MASTER = HELD_OUT_MASTER_SEEDS[0]
RMAX = {"helicopter.airframe": "rmax_lift"}
#: Sea state: (overrides, landed within 10 minutes of 200, whether the precise share counts).
GOALS = {"SS3": ({}, 200, True), "SS4": ({}, 198, True), "SS5": (RMAX, 190, True),
         "SS6": (RMAX, None, False)}


def _campaign(scenario, runs, out, overrides):
    return run_campaign(scenario, runs, out_dir=out, master_seed=MASTER, workers=0,
                        progress=False, plots=False,
                        overrides={"simulation.profile": "improved", **overrides})


def test_a_short_campaign_summarises_the_manager_s_outcomes(tmp_path):
    rec = _campaign("SS3", 2, tmp_path / "c", {"recovery.max_wait_s": 40.0,
                                               "recovery.final_s": 20.0}).summary["recovery"]
    assert rec["of"] == 2
    assert (rec["landed"] + rec["no_safe_window"] + rec["unsafe_touchdown"]
            + rec["target_lost"] + rec["other"]) == 2
    assert rec["landed_first_try"] + sum(rec["landed_after_wave_offs"].values()) == rec["landed"]
    assert rec["unsafe_touchdown"] == 0
    # every landing of SS3's sea is held on the deck by the gear's friction alone
    assert rec["secured"]["of_landed"] == rec["landed"] == rec["secured"]["count"]
    assert rec["secured"]["hold_down_needed_n"]["max"] == 0.0


#: SS6's 35 kn is beyond what the RMAX lift holds with a 10 % margin (25 kn, docs/results.md,
#: "The airframe's part"): its gear meets a heaving, tilting deck; the goal of no unsafe
#: touchdown is open there (strict: the test says so once it is met).
SS6_OPEN = pytest.mark.xfail(strict=True, reason="SS6 in 35 kn: unsafe touchdowns remain "
                                                 "(docs/results.md)")


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [pytest.param(s, marks=SS6_OPEN) if s == "SS6" else s
                                      for s in GOALS])
def test_a_reduced_campaign_meets_the_goals(scenario, tmp_path):
    overrides, of_200, precise_counts = GOALS[scenario]
    rec = _campaign(scenario, RUNS, tmp_path / scenario, overrides).summary["recovery"]
    assert rec["unsafe_touchdown"] == 0, rec
    if of_200 is not None:
        allowed = math.floor(RUNS * (200 - of_200) / 200)
        assert rec["landed_in_time"] >= RUNS - allowed, rec
    if precise_counts and rec["landed"]:
        assert rec["precise"]["count"] >= math.ceil(0.95 * rec["landed"]), rec


#: The inertial hold (``recovery.hold``) in the seas where the deck hold meets the deck hard: SS5
#: and SS6's sea, each in 25 kn, the strongest wind the RMAX lift holds with a 10 % thrust
#: margin (docs/results.md, "SS6: where the hover meets the deck"); SS6 is judged against the
#: unsafe-touchdown goal and the precise share, its landings reported.
INERTIAL = {**RMAX, "recovery.hold": "inertial", "disturbance.wind.over_deck_kn": 25.0}


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "of_200"), [("SS5", 190), ("SS6", None)])
def test_the_inertial_hold_meets_the_goals_where_the_airframe_holds_the_wind(scenario, of_200,
                                                                              tmp_path):
    rec = _campaign(scenario, RUNS, tmp_path / scenario, INERTIAL).summary["recovery"]
    assert rec["unsafe_touchdown"] == 0, rec
    if of_200 is not None:
        assert rec["landed_in_time"] >= RUNS - math.floor(RUNS * (200 - of_200) / 200), rec
    if rec["landed"]:
        assert rec["precise"]["count"] >= math.ceil(0.95 * rec["landed"]), rec


#: The rendered gimbal camera of the goals: 640 x 480 at 30 Hz with 30 ms of latency, the moved
#: start 60 px inside the image (docs/results.md, "With the rendered camera").
RENDERED = {"camera.perception": "rendered", "camera.frame_rate_hz": 30.0,
            "camera.latency_s": 0.03, "camera.rendered.start_margin_px": 60.0}


@pytest.mark.slow
def test_the_inertial_hold_meets_the_goals_on_the_rendered_image(tmp_path):
    """SS5 in 25 kn with the RMAX lift on what the rendered camera sees: the inertial hold under
    its ceiling (the marker kept within the detector's range) lands without an unsafe
    touchdown, in time and precisely."""
    pytest.importorskip("cv2")
    rec = _campaign("SS5", RUNS, tmp_path / "SS5", {**INERTIAL, **RENDERED}).summary["recovery"]
    assert rec["unsafe_touchdown"] == 0, rec
    assert rec["landed_in_time"] >= RUNS - math.floor(RUNS * (200 - 190) / 200), rec
    assert rec["precise"]["count"] >= math.ceil(0.95 * rec["landed"]), rec

