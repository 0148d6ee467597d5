"""RAO tables: the file's conventions, interpolation, mirroring, and the frigate tabulated and
read back."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipland.ship.rao_table import (
    RecordError,
    format_rao_table,
    load_rao_table,
    read_table_comments,
    write_rao_table,
)
from shipland.ship.sea import FrigateModel, SeaComponents, deck_motion

FREQS = np.round(np.arange(0.1, 3.001, 0.01), 10)  # fine enough for the roll resonance
HEADINGS = np.arange(0.0, 180.1, 15.0)
SPEEDS = np.array([0.0, 5.0, 10.0])


@pytest.fixture(scope="module")
def frigate_table(tmp_path_factory):
    path = tmp_path_factory.mktemp("rao") / "frigate.csv"
    write_rao_table(path, FrigateModel(), FREQS, HEADINGS, SPEEDS)
    return load_rao_table(path)


def test_the_tabulated_frigate_reads_back_on_its_grid(frigate_table):
    frigate = FrigateModel()
    for speed in (0.0, 5.0):
        for heading in (0.0, 45.0, 135.0, 180.0):
            _, expected = frigate.raos(FREQS, math.radians(heading), speed)
            _, got = frigate_table.raos(FREQS, math.radians(heading), speed)
            np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_the_other_side_is_the_mirror_image_and_between_points_it_interpolates(frigate_table):
    frigate = FrigateModel()
    for heading in (225.0, 300.0):  # not in the table: the mirror images of 135 and 60 deg
        _, expected = frigate.raos(FREQS, math.radians(heading), 5.0)
        _, got = frigate_table.raos(FREQS, math.radians(heading), 5.0)
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)
    # off the grid: bilinear in frequency and heading, linear in speed, of the complex RAO
    omega, heading, speed = 0.6337, 100.0, 7.5
    corners = {}
    for h in (90.0, 105.0):
        for s in (5.0, 10.0):
            _, raos = frigate.raos(np.array([0.63, 0.64]), math.radians(h), s)
            corners[h, s] = raos
    w_f, w_h, w_s = (omega - 0.63) / 0.01, (heading - 90.0) / 15.0, 0.5

    def at(h, s):
        return (1 - w_f) * corners[h, s][:, 0] + w_f * corners[h, s][:, 1]

    expected = ((1 - w_s) * ((1 - w_h) * at(90.0, 5.0) + w_h * at(105.0, 5.0))
                + w_s * ((1 - w_h) * at(90.0, 10.0) + w_h * at(105.0, 10.0)))
    _, got = frigate_table.raos(np.array([omega]), math.radians(heading), speed)
    np.testing.assert_allclose(got[:, 0], expected, rtol=1e-9, atol=1e-13)


def test_the_heave_convention_is_up_and_the_phase_a_lead(tmp_path):
    """A table with heave 1 m/m at phase 0 and roll 2 deg/m leading by 90 deg: the deck (at
    the centre of gravity) heaves with the wave (NED down = -elevation) and rolls a quarter
    period ahead of it."""
    rows = ["frequency_radps,heading_deg,speed_mps,dof,amplitude,phase_deg"]
    for w in (0.1, 3.0):
        for h in (0.0, 180.0, 360.0):
            for dof, amp, ph in (("surge", 0, 0), ("sway", 0, 0), ("heave", 1.0, 0.0),
                                 ("roll", 2.0, 90.0), ("pitch", 0, 0), ("yaw", 0, 0)):
                rows.append(f"{w},{h},0.0,{dof},{amp},{ph}")
    path = tmp_path / "rao.csv"
    path.write_text("\n".join(rows) + "\n")
    table = load_rao_table(path)
    comp = SeaComponents(np.array([0.7]), np.array([1.5]), np.array([math.pi / 3]),
                         np.array([0.4]))
    t = np.linspace(0.0, 30.0, 301)
    m = deck_motion(comp, t, model=table, speed_mps=0.0, lever_arm_m=(0.0, 0.0, 0.0))
    elevation = 1.5 * np.cos(0.7 * t + 0.4)
    np.testing.assert_allclose(m.position_m[:, 2], -elevation, atol=1e-12)
    np.testing.assert_allclose(m.wave_elevation_m, elevation, atol=1e-12)
    np.testing.assert_allclose(np.degrees(m.euler_rad[:, 0]),
                               2.0 * 1.5 * np.cos(0.7 * t + 0.4 + math.pi / 2), atol=1e-9)


def test_a_spectral_scenario_can_use_a_table(tmp_path):
    from shipland.config import load_scenario
    from shipland.ship.deck import spectral_motion

    path = write_rao_table(tmp_path / "f.csv", FrigateModel(), FREQS, HEADINGS, SPEEDS)
    t = np.arange(0.0, 60.0, 0.1)
    base = load_scenario("SS4", {"simulation.seed": 3, "ship.spectral.speed_kn": 0.0})
    tabled = load_scenario("SS4", {"simulation.seed": 3, "ship.spectral.speed_kn": 0.0,
                                   "ship.spectral.rao_table": str(path)})
    a, b = spectral_motion(base, t), spectral_motion(tabled, t)
    assert np.std(b.euler_rad[:, 0]) == pytest.approx(np.std(a.euler_rad[:, 0]), rel=0.05)
    assert np.std(b.position_m[:, 2]) == pytest.approx(np.std(a.position_m[:, 2]), rel=0.05)


def test_a_formatted_table_keeps_its_comments_and_reads_back(tmp_path):
    """format_rao_table (the writer of shipland rao): comment lines before the header, rotations
    in deg/m, 7 significant digits, the same bytes for the same values, and a motion that is
    zero everywhere written as 0."""
    frigate = FrigateModel()
    freqs, headings, speeds = FREQS[::10], HEADINGS, SPEEDS[:2]
    values = np.zeros((speeds.size, headings.size, freqs.size, 6), dtype=np.complex128)
    for s, speed in enumerate(speeds):
        for h, heading in enumerate(headings):
            _, raos = frigate.raos(freqs, math.radians(heading), float(speed))
            values[s, h] = (raos * np.array([1.0, 1.0, -1.0, 1.0, 1.0, 1.0])[:, None]).T
    text = format_rao_table(freqs, headings, speeds, values, header=["made here", "by a test"])
    assert text == format_rao_table(freqs, headings, speeds, values.copy(),
                                    header=["made here", "by a test"])
    path = tmp_path / "t.csv"
    path.write_text(text)
    assert read_table_comments(path) == ["made here", "by a test"]
    table = load_rao_table(path)
    for speed in speeds:
        for h in (0.0, 45.0, 135.0):
            _, expected = frigate.raos(freqs, math.radians(h), float(speed))
            _, got = table.raos(freqs, math.radians(h), float(speed))
            np.testing.assert_allclose(got, expected, rtol=2e-6, atol=1e-12)
    assert ",yaw,0,0" in text  # the frigate's yaw is held: zero, phase zero


@pytest.mark.parametrize(("text", "match"), [
    ("frequency_radps,heading_deg,speed_mps,dof,amplitude\n1,0,0,heave,1\n", "phase_deg"),
    ("frequency_radps,heading_deg,speed_mps,dof,amplitude,phase_deg\n1,0,0,bob,1,0\n",
     "dof must be one of"),
    ("frequency_radps,heading_deg,speed_mps,dof,amplitude,phase_deg\n1,0,0,heave,1,0\n",
     "every dof"),
])
def test_bad_tables_are_named(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(RecordError, match=match):
        load_rao_table(path)
