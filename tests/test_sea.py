"""The spectral sea and the deck motion of the parametric frigate: statistics of the record,
symmetries, derivatives and the encounter frequency, against closed forms and scipy."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import signal, stats

from shipland.ship.sea import (
    DOFS,
    FrigateModel,
    SeaComponents,
    WaveSystem,
    deck_motion,
    encounter_frequency,
    frigate_raos,
    motion_statistics,
    sea_components,
)
from shipland.ship.spectra import GRAVITY_MPS2, jonswap

SS5 = WaveSystem("jonswap", 3.25, 9.7, 3.3, from_direction_deg=45.0, spreading_s=4.0)


@pytest.mark.parametrize("seed", [21, 22, 23])
def test_a_30_minute_record_has_the_target_hs_and_gaussian_elevation(seed):
    comp = sea_components([SS5], 1000, np.random.default_rng(seed))
    motion = deck_motion(comp, np.arange(0.0, 1800.0, 0.25), speed_mps=0.0)
    hs = motion_statistics(motion)["hs_record_m"]
    assert abs(hs / SS5.hs_m - 1.0) <= 3 * 0.045  # sigma of a 30-minute Hs, about 4.5 %
    assert stats.kurtosis(motion.wave_elevation_m, fisher=False) == pytest.approx(3.0, abs=0.3)


def test_fixed_amplitudes_carry_equal_energy_and_m0():
    comp = sea_components([SS5], 1000, np.random.default_rng(5), random_amplitudes=False)
    m0 = float(np.sum(comp.amplitude_m**2) / 2.0)
    omega = np.linspace(0.01, 8.0, 200_000)
    assert m0 == pytest.approx(np.trapezoid(jonswap(omega, 3.25, 9.7, 3.3), omega), rel=2e-3)
    np.testing.assert_allclose(comp.amplitude_m, comp.amplitude_m[0])
    gaps = np.diff(np.sort(comp.omega_radps))
    assert np.all(gaps > 0.0) and gaps.std() > 0.1 * gaps.mean()  # not a uniform grid


def test_swell_gets_its_own_components_and_direction():
    swell = WaveSystem("pierson_moskowitz", 1.5, 14.0, from_direction_deg=270.0)
    comp = sea_components([SS5, swell], 1000, np.random.default_rng(3))
    assert comp.omega_radps.size == 1000
    swell_part = np.isclose(comp.direction_rad, math.radians(270.0) + math.pi)
    assert swell_part.sum() >= 16  # long-crested swell: every component on its direction
    m0 = 0.5 * np.sum(comp.amplitude_m[swell_part] ** 2)
    assert 4.0 * math.sqrt(m0) == pytest.approx(1.5, rel=0.2)


def _long_crested(chi_deg, seed=9):
    comp = sea_components([replace(SS5, spreading_s=None, from_direction_deg=0.0)], 400,
                          np.random.default_rng(seed))
    heading = 0.0
    # waves going at chi relative to the heading
    return SeaComponents(comp.omega_radps, comp.amplitude_m,
                         np.full(comp.omega_radps.size, math.radians(chi_deg) + heading),
                         comp.phase_rad)


def test_head_seas_long_crested_give_no_roll_sway_or_yaw():
    motion = deck_motion(_long_crested(180.0), np.arange(0.0, 300.0, 0.5), lever_arm_m=(
        -45.0, 0.0, -6.0))
    assert np.max(np.abs(motion.euler_rad[:, 0])) < 1e-12
    assert np.max(np.abs(motion.position_m[:, 1])) < 1e-9
    assert np.max(np.abs(motion.euler_rad[:, 1])) > 1e-3  # but it pitches


def test_mirrored_headings_mirror_the_motion():
    t = np.arange(0.0, 200.0, 0.5)
    port = deck_motion(_long_crested(135.0), t, lever_arm_m=(-45.0, 0.0, -6.0))
    starboard = deck_motion(_long_crested(-135.0), t, lever_arm_m=(-45.0, 0.0, -6.0))
    np.testing.assert_allclose(starboard.euler_rad[:, 0], -port.euler_rad[:, 0], atol=1e-12)
    np.testing.assert_allclose(starboard.euler_rad[:, 1], port.euler_rad[:, 1], atol=1e-12)
    np.testing.assert_allclose(starboard.position_m[:, 1], -port.position_m[:, 1], atol=1e-9)
    np.testing.assert_allclose(starboard.position_m[:, [0, 2]], port.position_m[:, [0, 2]],
                               atol=1e-9)
    assert np.max(np.abs(port.euler_rad[:, 0])) > 1e-3  # it rolls in bow-quartering seas


@pytest.mark.parametrize("ramp_s", [0.0, 8.0])
def test_velocities_and_accelerations_are_the_derivatives(ramp_s):
    comp = sea_components([SS5], 300, np.random.default_rng(4))
    t = np.arange(0.0, 20.0, 1e-3)
    m = deck_motion(comp, t, ramp_s=ramp_s)
    h = t[1] - t[0]

    def central(x):
        return (x[2:] - x[:-2]) / (2.0 * h)

    # the ramp's jerk jumps where it ends: the central difference is first order there only
    smooth = np.abs(t[1:-1] - ramp_s) > 2.5 * h if ramp_s else np.ones(t.size - 2, bool)
    for value, rate in ((m.position_m, m.velocity_mps), (m.velocity_mps, m.acceleration_mps2),
                        (m.euler_rad, m.euler_rate_radps)):
        scale = np.max(np.abs(rate)) + 1e-12
        np.testing.assert_allclose(central(value)[smooth], rate[1:-1][smooth],
                                   atol=1e-5 * scale)
    if ramp_s:
        assert np.all(m.euler_rad[0, :2] == 0.0)  # the ramp starts from rest


def test_heave_rms_matches_the_spectral_integral_of_its_rao():
    """The record's heave (and pitch) RMS against ``sqrt(integral |H|^2 S d omega)``, the RAO
    and the spectrum integrated on a fine grid, independently of the components."""
    system = replace(SS5, spreading_s=None, from_direction_deg=30.0)  # chi = 210 deg
    comp = sea_components([system], 2000, np.random.default_rng(17), random_amplitudes=False)
    motion = deck_motion(comp, np.arange(0.0, 4 * 3600.0, 0.5), speed_mps=5.0,
                         lever_arm_m=(0.0, 0.0, 0.0))
    omega = np.linspace(0.02, 6.0, 100_000)
    _, raos = frigate_raos(FrigateModel(), omega, math.radians(210.0), 5.0)
    spectrum = jonswap(omega, 3.25, 9.7, 3.3)
    for dof, series in ((2, motion.position_m[:, 2]), (4, motion.euler_rad[:, 1])):
        expected = math.sqrt(np.trapezoid(np.abs(raos[dof]) ** 2 * spectrum, omega))
        assert np.std(series) == pytest.approx(expected, rel=0.03)


def test_the_encountered_spectrum_peaks_at_the_encounter_frequency():
    system = WaveSystem("jonswap", 2.0, 9.7, 7.0, from_direction_deg=0.0)  # head seas
    comp = sea_components([system], 1000, np.random.default_rng(8))
    speed = 7.7
    ts = 0.1
    motion = deck_motion(comp, np.arange(0.0, 3 * 3600.0, ts), speed_mps=speed)
    freq_hz, power = signal.welch(motion.wave_elevation_m, fs=1.0 / ts, nperseg=4096)
    omega_rec = 2.0 * math.pi * freq_hz
    peak = omega_rec[np.argmax(power)]
    omega_p = 2.0 * math.pi / 9.7
    expected = float(encounter_frequency(np.array([omega_p]), math.pi, speed)[0])
    assert expected == pytest.approx(omega_p + omega_p**2 / GRAVITY_MPS2 * speed)
    assert peak == pytest.approx(expected, abs=0.06)  # 0.98 rad/s against 0.65 at rest
    # the median of the energy, free of the periodogram's noise: omega_e maps the wave
    # spectrum's median (head seas: omega_e grows with omega)
    omega = np.linspace(0.02, 6.0, 100_000)
    cumulative = np.cumsum(jonswap(omega, 2.0, 9.7, 7.0))
    median_wave = omega[np.searchsorted(cumulative, 0.5 * cumulative[-1])]
    median_expected = float(encounter_frequency(np.array([median_wave]), math.pi, speed)[0])
    energy = np.cumsum(power)
    median_record = omega_rec[np.searchsorted(energy, 0.5 * energy[-1])]
    assert median_record == pytest.approx(median_expected, rel=0.01)


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="n_components"):
        sea_components([SS5], 8, np.random.default_rng(0))
    with pytest.raises(ValueError, match="hs_m"):
        sea_components([replace(SS5, hs_m=-1.0)], 100, np.random.default_rng(0))
    with pytest.raises(ValueError, match="at least one wave system"):
        sea_components([], 100, np.random.default_rng(0))


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # inside waveresponse
def test_response_variance_matches_waveresponse_calculate_response():
    """A short-crested JONSWAP sea (cos-2s, s = 4) from 45 deg on the ship at rest: the
    variance of heave and roll that the components carry (``sum |H a|^2 / 2``, the variance of
    the generated record in the long run) against ``waveresponse.calculate_response`` of the
    same spectrum, with the frigate's RAOs given to it on a frequency x direction grid (its
    convention: directions the waves come from, clockwise, relative to the bow). 20 000
    components keep the sampling of the spreading within about 1 %."""
    wr = pytest.importorskip("waveresponse")
    system = WaveSystem("jonswap", 3.25, 9.7, 3.3, from_direction_deg=45.0, spreading_s=4.0)
    comp = sea_components([system], 20_000, np.random.default_rng(29), random_amplitudes=False)
    _, component_raos = frigate_raos(FrigateModel(), comp.omega_radps, comp.direction_rad, 0.0)
    freq = np.linspace(0.05, 4.0, 400)
    dirs_deg = np.arange(0.0, 360.0, 2.0)
    omega_grid, dir_grid = np.meshgrid(freq, dirs_deg, indexing="ij")
    # coming from theta (relative, clockwise) is going to chi = theta + 180 deg
    _, raos = frigate_raos(FrigateModel(), omega_grid.ravel(),
                           np.radians(dir_grid.ravel() + 180.0), 0.0)
    wave = wr.WaveSpectrum.from_spectrum1d(
        freq, dirs_deg, jonswap(freq, 3.25, 9.7, 3.3), wr.CosineFullSpreading(4, degrees=True),
        45.0, degrees=True, clockwise=True, waves_coming_from=True)
    for dof in (2, 3, 4):  # heave, roll, pitch
        rao = wr.RAO(freq, dirs_deg, raos[dof].reshape(omega_grid.shape), degrees=True,
                     clockwise=True, waves_coming_from=True)
        expected = wr.calculate_response(rao, wave, 0.0, heading_degrees=True).var()
        ours = float(np.sum(np.abs(component_raos[dof] * comp.amplitude_m) ** 2) / 2.0)
        assert ours == pytest.approx(expected, rel=0.03), DOFS[dof]
