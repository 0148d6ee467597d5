"""The BEM frigate shipped with shipland (``ship.spectral.rao = "frigate-bem"``): it needs no
solver at run time, it records how it was made, and its conventions (phase, heave up,
headings) are those of the RAO table, shown in the time domain against the waves themselves."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import asdict

import numpy as np
import pytest

from shipland.config import ConfigError, load_scenario
from shipland.ship.bem import FRIGATE_MASS, FRIGATE_SETTINGS
from shipland.ship.rao_table import builtin_rao_table, builtin_table_path, read_table_comments
from shipland.ship.sea import SeaComponents, deck_motion
from shipland.ship.spectra import GRAVITY_MPS2


@pytest.fixture(scope="module")
def table():
    return builtin_rao_table("frigate-bem")


def test_the_shipped_table_needs_no_solver():
    code = """
import sys
sys.modules["capytaine"] = None
sys.modules["meshio"] = None
import numpy as np
from shipland.config import load_scenario
from shipland.ship.deck import spectral_motion
cfg = load_scenario("SS4", {"ship.spectral.rao": "frigate-bem", "ship.spectral.seed": 2})
m = spectral_motion(cfg, np.arange(0.0, 30.0, 0.5))
assert np.all(np.isfinite(m.euler_rad)) and np.std(m.euler_rad[:, 0]) > 0.0
print("ok")
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr


def test_it_records_solver_mesh_and_settings():
    comments = read_table_comments(builtin_table_path("frigate-bem"))
    heads = {line.split(":", 1)[0]: line for line in comments}
    assert heads["solver"].startswith("solver: capytaine ")
    assert "indirect" in heads["solver"] and "Delhommeau" in heads["solver"]
    assert "encounter-frequency correction" in heads["forward speed"]
    assert "parametric hull" in heads["mesh"] and "L 120 m, B 14.5 m, T 4.5 m" in heads["mesh"]
    assert f"GM {FRIGATE_MASS.metacentric_height_m:.3f} m" in heads["mass"]
    settings = json.loads(heads["settings"].removeprefix("settings: "))
    assert settings == json.loads(json.dumps(asdict(FRIGATE_SETTINGS)))


def test_the_scenario_key_selects_it_beside_the_parametric_frigate():
    cfg = load_scenario("SS4")
    assert cfg.ship.spectral.rao == "frigate"  # the default stays the parametric frigate
    assert load_scenario("SS4", {"ship.spectral.rao": "frigate-bem"}).ship.spectral.rao == (
        "frigate-bem")
    with pytest.raises(ConfigError, match="ship.spectral.rao: Input should be 'frigate' or"):
        load_scenario("SS4", {"ship.spectral.rao": "destroyer"})
    with pytest.raises(ConfigError, match="rao_table: give a table file or rao"):
        load_scenario("SS4", {"ship.spectral.rao": "frigate-bem",
                              "ship.spectral.rao_table": "x.csv"})


def _one_wave(omega, from_deg, phase=0.4):
    direction = math.radians(from_deg) + math.pi  # from -> to
    return SeaComponents(np.array([omega]), np.array([1.0]), np.array([direction]),
                         np.array([phase]))


@pytest.mark.parametrize("heading_deg", [0.0, 30.0])
@pytest.mark.parametrize("relative_from_deg", [0.0, 45.0, 90.0, 135.0, 180.0, 270.0, 300.0])
def test_long_waves_in_the_time_domain_show_the_conventions(table, heading_deg,
                                                            relative_from_deg):
    """A wave of 63 s (6 km long) lifts and tilts the ship with the water surface: the
    deck at the centre of gravity goes up with the crest (NED down = -elevation), the bow rises
    with the surface's slope ahead (pitch = slope along the ship) and the ship heels away from
    the rising side (roll, starboard down, = -slope across to starboard). The elevation and
    slopes are the wave's own, computed here; waves from ahead, the bows, abeam to port and to
    starboard, the quarters and astern, for two courses. The dynamics leave a few per cent in
    heave and pitch; roll is 20 % larger and 10 deg earlier, because at this period (63 s) the
    course-keeping spring (60 s, shipland.ship.bem) holds the ship's sway, which couples with
    roll (a free ship: 1.00 and 1 deg). A wrong sign, heading or time convention would be off by
    100 % or more."""
    omega = 0.1
    comp = _one_wave(omega, heading_deg + relative_from_deg)
    t = np.linspace(0.0, 2.0 * math.pi / omega, 400)
    m = deck_motion(comp, t, model=table, speed_mps=0.0, heading_deg=heading_deg,
                    lever_arm_m=(0.0, 0.0, 0.0))
    k = omega**2 / GRAVITY_MPS2
    theta = omega * t + comp.phase_rad[0]
    beta = comp.direction_rad[0]
    elevation = np.cos(theta)  # at the origin, where the centre of gravity is (speed 0)
    grad_north, grad_east = k * math.cos(beta) * np.sin(theta), k * math.sin(beta) * np.sin(theta)
    psi = math.radians(heading_deg)
    slope_ahead = grad_north * math.cos(psi) + grad_east * math.sin(psi)
    slope_starboard = -grad_north * math.sin(psi) + grad_east * math.cos(psi)
    np.testing.assert_allclose(m.position_m[:, 2], -elevation, atol=0.02)
    np.testing.assert_allclose(m.euler_rad[:, 1], slope_ahead, atol=0.06 * k)
    np.testing.assert_allclose(m.euler_rad[:, 0], -slope_starboard, atol=0.35 * k)


def test_heave_tends_to_one_in_long_waves_at_every_heading_and_speed(table):
    h = np.abs(table.values[..., 0, 2])  # the lowest frequency, heave
    np.testing.assert_allclose(h, 1.0, atol=0.02)


def test_the_roll_peak_is_at_the_recorded_natural_roll_period(table):
    comments = read_table_comments(builtin_table_path("frigate-bem"))
    periods = next(c for c in comments if c.startswith("natural periods"))
    roll_period = float(periods.split("roll ")[1].split(" s")[0])
    _, raos = table.raos(table.frequency_radps, np.full(table.frequency_radps.size,
                                                        math.pi / 2), 0.0)
    peak = table.frequency_radps[int(np.argmax(np.abs(raos[3])))]
    step = 0.015
    assert abs(peak - 2.0 * math.pi / roll_period) <= step
    assert 9.0 < roll_period < 13.0  # frigates roll in 9 to 13 s
