"""The loads on the deck after touchdown (``shipland.dynamics.securing``) against statics in
closed form, and the ``securing`` record of a landing with the recovery manager."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shipland.config import load_scenario
from shipland.config.schema import SecuringConfig
from shipland.dynamics.securing import hold_down_needed, on_deck_loads, securing_record
from shipland.sim.simulate import simulate

MASS, G = 7.4, 9.81


def _loads(acceleration, roll_rad=0.0, pitch_rad=0.0):
    # the ship-to-inertial rotation Rz(yaw) Ry(pitch) Rx(roll); the yaw does not matter
    rotation = Rotation.from_euler("ZYX", [0.3, pitch_rad, roll_rad]).as_matrix()
    return on_deck_loads(np.atleast_2d(acceleration), rotation[None], MASS, G)


def test_a_still_level_deck_carries_the_weight_and_needs_no_friction():
    loads = _loads([0.0, 0.0, 0.0])
    assert loads.normal_n[0] == pytest.approx(MASS * G, rel=1e-15)
    assert loads.tangential_n[0] == pytest.approx(0.0, abs=1e-12)
    assert hold_down_needed(loads, 0.5, 0.3, 0.2)[0] == 0.0


@pytest.mark.parametrize("angle_deg", [5.0, 20.0, 40.0])
def test_on_a_still_inclined_deck_the_friction_needed_is_the_slope(angle_deg):
    """On a deck inclined by theta (in roll or in pitch) the weight splits into m g cos(theta)
    along the normal and m g sin(theta) across: the gear needs friction tan(theta); past the
    friction coefficient the lock must add m g (sin / mu - cos), past the tipping ratio
    w / h, m g (sin h / w - cos)."""
    theta = math.radians(angle_deg)
    for roll, pitch in ((theta, 0.0), (0.0, theta)):
        loads = _loads([0.0, 0.0, 0.0], roll, pitch)
        assert loads.normal_n[0] == pytest.approx(MASS * G * math.cos(theta), rel=1e-12)
        assert loads.tangential_n[0] == pytest.approx(MASS * G * math.sin(theta), rel=1e-12)
        needed = hold_down_needed(loads, 0.5, 0.3, 0.2)[0]
        expected = max(0.0, MASS * G * (math.sin(theta) / 0.5 - math.cos(theta)),
                       MASS * G * (math.sin(theta) * 0.3 / 0.2 - math.cos(theta)))
        assert needed == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert (needed > 0.0) == (math.tan(theta) > 0.5)  # here sliding comes before tipping


def test_a_deck_falling_faster_than_gravity_lifts_the_helicopter_off():
    """The deck's normal force is m (g - a_down): zero at a = g, negative beyond, where only
    the lock holds it, with the force -N."""
    assert _loads([0.0, 0.0, G]).normal_n[0] == pytest.approx(0.0, abs=1e-12)
    loads = _loads([0.0, 0.0, 1.5 * G])
    assert loads.normal_n[0] == pytest.approx(-0.5 * MASS * G, rel=1e-12)
    assert hold_down_needed(loads, 0.5, 0.3, 0.2)[0] == pytest.approx(0.5 * MASS * G, rel=1e-12)
    up = _loads([0.0, 0.0, -2.0])  # the deck accelerating upwards presses it down harder
    assert up.normal_n[0] == pytest.approx(MASS * (G + 2.0), rel=1e-12)
    # a lateral acceleration of the spot is held by friction as a slope is
    side = _loads([0.0, 3.0, 0.0])
    assert side.tangential_n[0] / side.normal_n[0] == pytest.approx(3.0 / G, rel=1e-12)


def test_the_record_says_whether_friction_or_the_lock_holds_it():
    loads = _loads(np.array([[0.0, 0.0, 0.0], [0.0, 0.6 * G, 0.0], [0.0, 0.0, 1.2 * G]]))
    free = securing_record(loads, SecuringConfig())
    assert free["lifts_off"] and not free["held"]
    assert free["least_normal_force_n"] == pytest.approx(-0.2 * MASS * G, rel=1e-12)
    assert free["friction_needed"] == pytest.approx(0.6, rel=1e-12)  # where the deck pushes
    assert free["tipping_ratio"] == pytest.approx(0.6 * 0.3 / 0.2, rel=1e-12)
    needed = max(MASS * G * (0.6 * 1.5 - 1.0), MASS * G * (0.6 / 0.5 - 1.0), 0.2 * MASS * G)
    assert free["hold_down_needed_n"] == pytest.approx(needed, rel=1e-12)
    locked = securing_record(loads, SecuringConfig(deck_lock=True))
    assert locked["held"] and needed <= SecuringConfig().lock_force_n
    weak = securing_record(loads, SecuringConfig(deck_lock=True, lock_force_n=0.5 * needed))
    assert not weak["held"]


def test_a_landing_with_the_manager_records_its_securing():
    """SS3's landing: the deck's force along its normal within a few per cent of the weight
    (heave accelerations of decimetres a second squared), the friction needed that of a deck
    inclined by about a degree: the gear holds it without a lock."""
    over = {"simulation.profile": "improved", "recovery.max_wait_s": 40.0,
            "recovery.final_s": 20.0}
    result = simulate("SS3", overrides=over)
    assert result.status == "landed", result.message
    rec = result.metrics["securing"]
    assert rec["window_s"] == 10.0 and rec["deck_lock"] is False
    assert 0.85 * MASS * G < rec["least_normal_force_n"] < MASS * G
    assert 0.0 < rec["friction_needed"] < math.tan(math.radians(3.0))
    assert rec["hold_down_needed_n"] == 0.0 and rec["held"] is True
    from shipland.analysis.catalog import METRIC_FIELDS

    listed = {f.key.split(".", 1)[1] for f in METRIC_FIELDS if f.key.startswith("securing.")}
    assert listed == set(rec)  # every key documented (docs/file-formats.md), none more
    a = simulate("A", overrides={"simulation.profile": "improved"})  # no manager: no record
    assert "securing" not in a.metrics
    cfg = load_scenario("SS3", {"recovery.securing.deck_lock": True})
    assert cfg.recovery.securing.deck_lock


def test_the_deck_after_contact_is_the_loop_s_deck():
    """The securing evaluates the deck where the loop no longer runs
    (``shipland.ship.deck.scenario_motion`` at ``t0 + tau``): at the loop's own times it is the
    acceleration and attitude the ship block logged, to rounding (the loop's grid points fall
    on the logged times)."""
    from shipland.ship.deck import scenario_motion

    result = simulate("SS3", overrides={"simulation.duration_s": 2.0,
                                        "recovery.enabled": False})
    t = result.time[::50]
    deck = scenario_motion(result.config, result.metrics["t0_s"] + t)
    logged_a = result.signals["ship_acceleration"][::50]
    logged_e = result.signals["ship_euler"][::50]
    assert np.max(np.abs(logged_a)) > 0.1 and np.max(np.abs(logged_e[:, :2])) > 5e-3
    np.testing.assert_allclose(deck.acceleration_mps2, logged_a, rtol=0, atol=1e-9)
    np.testing.assert_allclose(deck.euler_rad, logged_e, rtol=0, atol=1e-9)
