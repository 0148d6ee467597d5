"""Dryden turbulence (MIL-HDBK-1797, low altitude): its intensities and lengths, and the exact
realisation's variance, autocorrelation and spectrum against the closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from shipland.wind.turbulence import (
    FT_M,
    DrydenParameters,
    dryden_filter_psd,
    dryden_series,
    low_altitude_parameters,
)


def test_low_altitude_intensities_and_lengths_follow_the_handbook():
    p = low_altitude_parameters(20.0 * FT_M, 10.0)
    base = 0.177 + 0.000823 * 20.0
    assert p.sigma_mps[2] == pytest.approx(1.0)  # 0.1 W20
    assert p.sigma_mps[0] == p.sigma_mps[1] == pytest.approx(1.0 / base**0.4)  # 1.93
    assert p.length_m[2] == pytest.approx(20.0 * FT_M)
    assert p.length_m[0] == pytest.approx(20.0 / base**1.2 * FT_M)  # 144 ft
    with pytest.raises(ValueError, match="height_m"):
        low_altitude_parameters(-1.0, 10.0)


@pytest.mark.parametrize("first_order", [True, False])
def test_the_filter_spectra_integrate_to_the_variance(first_order):
    omega = np.linspace(0.0, 4000.0, 2_000_001)
    psd = dryden_filter_psd(omega, 1.7, 50.0, 10.0, first_order)
    assert np.trapezoid(psd, omega) == pytest.approx(1.7**2, rel=2e-3)


@pytest.mark.parametrize("dt", [0.01, 0.2])
def test_realisations_have_the_variance_and_spectrum_of_the_forms(dt):
    params = DrydenParameters((1.5, 1.2, 0.8), (60.0, 60.0, 12.0))
    airspeed = 8.0
    n = int(round(20000.0 / dt))  # over a thousand correlation times of each component
    series = dryden_series(params, airspeed, dt, n, np.random.default_rng(5))
    for k in range(3):
        # exact discretisation: the variance does not depend on the step
        assert np.var(series[:, k]) == pytest.approx(params.sigma_mps[k] ** 2, rel=0.12)
    # u is first order: autocorrelation exp(-V tau / L)
    u = series[:, 0] - series[:, 0].mean()
    lag = int(round(params.length_m[0] / airspeed / dt))
    rho = float(np.dot(u[:-lag], u[lag:]) / np.dot(u, u))
    assert rho == pytest.approx(math.exp(-1.0), abs=0.08)
    if dt == 0.01:
        freq_hz, density = signal.welch(series[:, 2], fs=1.0 / dt, nperseg=8192)
        omega = 2.0 * math.pi * freq_hz
        band = (omega > 0.1) & (omega < 20.0)
        expected = dryden_filter_psd(omega[band], 0.8, 12.0, airspeed, False)
        measured = density[band] / (2.0 * math.pi)  # per Hz -> per rad/s
        ratio = measured / expected
        assert np.median(ratio) == pytest.approx(1.0, abs=0.1)


def test_a_realisation_is_reproducible_and_needs_airspeed():
    params = low_altitude_parameters(10.0, 8.0)
    a = dryden_series(params, 5.0, 0.01, 500, np.random.default_rng(1))
    b = dryden_series(params, 5.0, 0.01, 500, np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="airspeed_mps"):
        dryden_series(params, 0.0, 0.01, 10, np.random.default_rng(1))


def test_the_one_minus_cosine_gust_rises_to_its_amplitude_and_back():
    from shipland.wind.turbulence import one_minus_cosine_gust

    t = np.linspace(0.0, 10.0, 1001)
    gust = one_minus_cosine_gust(t, 2.0, 4.0, 3.0, (0.0, 2.0, 0.0))
    assert np.all(gust[:, [0, 2]] == 0.0)
    assert gust[np.argmin(np.abs(t - 4.0)), 1] == pytest.approx(3.0)  # the peak, mid-gust
    assert np.all(gust[t < 2.0] == 0.0) and np.all(gust[t > 6.0] == 0.0)
    assert np.trapezoid(gust[:, 1], t) == pytest.approx(0.5 * 3.0 * 4.0, rel=1e-4)
