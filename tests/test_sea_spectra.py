"""Wave spectra and spreading against waveresponse and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipland.ship.spectra import (
    cos2s_spreading,
    jonswap,
    pierson_moskowitz,
    spectral_moment,
    torsethaugen,
    wave_spectrum,
)

wr = pytest.importorskip("waveresponse")

OMEGA = np.linspace(0.05, 6.0, 4000)  # rad/s


@pytest.mark.parametrize(("hs", "tp"), [(0.88, 7.5), (1.88, 8.8), (3.25, 9.7), (5.0, 12.4)])
def test_pierson_moskowitz_matches_waveresponse_and_its_closed_forms(hs, tp):
    ours = pierson_moskowitz(OMEGA, hs, tp)
    _, theirs = wr.ModifiedPiersonMoskowitz(OMEGA)(hs, tp)
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-300)
    omega = np.linspace(1e-3, 40.0, 400_000)  # the tail decays as w^-5: integrate far out
    s = pierson_moskowitz(omega, hs, tp)
    m0, m2 = spectral_moment(omega, s, 0), spectral_moment(omega, s, 2)
    assert m0 == pytest.approx(hs**2 / 16.0, rel=1e-4)
    wp = 2.0 * math.pi / tp
    m2 += 5.0 / 16.0 * hs**2 * wp**4 / (2.0 * omega[-1] ** 2)  # the w^-3 tail beyond the grid
    tz = 2.0 * math.pi * math.sqrt(m0 / m2)
    assert tz / tp == pytest.approx((1.25 * math.pi) ** -0.25, rel=1e-5)  # 0.7104
    assert OMEGA[np.argmax(ours)] == pytest.approx(2.0 * math.pi / tp, abs=OMEGA[1] - OMEGA[0])


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
def test_jonswap_matches_waveresponse(gamma):
    ours = jonswap(OMEGA, 3.25, 9.7, gamma)
    _, theirs = wr.JONSWAP(OMEGA)(3.25, 9.7, gamma=gamma)
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-300)
    m0 = spectral_moment(OMEGA, ours, 0)
    assert m0 == pytest.approx(3.25**2 / 16.0, rel=0.02)  # DNV's normalisation: within ~1 %
    if gamma == 1.0:
        np.testing.assert_allclose(ours, pierson_moskowitz(OMEGA, 3.25, 9.7), rtol=1e-14)


@pytest.mark.parametrize(("hs", "tp"), [(3.25, 6.0), (3.25, 9.7), (5.0, 12.4), (1.88, 14.0)])
def test_torsethaugen_matches_waveresponse(hs, tp):
    ours = torsethaugen(OMEGA, hs, tp)
    _, theirs = wr.Torsethaugen(OMEGA)(hs, tp)
    np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-300)
    assert spectral_moment(OMEGA, ours, 0) == pytest.approx(hs**2 / 16.0, rel=0.08)


@pytest.mark.parametrize("s", [1.0, 2.0, 5.0, 15.0])
def test_cos2s_spreading_integrates_to_one_and_matches_waveresponse(s):
    theta = np.linspace(-math.pi, math.pi, 20001)
    d = cos2s_spreading(theta, s)
    assert np.trapezoid(d, theta) == pytest.approx(1.0, rel=1e-8)
    theirs = wr.CosineFullSpreading(s=int(s))(None, theta) if float(s).is_integer() else None
    if theirs is not None:
        np.testing.assert_allclose(d, theirs, rtol=1e-10)
    assert np.argmax(d) == theta.size // 2  # peaks at the main direction


def test_bad_spectrum_inputs_name_the_field():
    with pytest.raises(ValueError, match="hs_m"):
        jonswap(OMEGA, -1.0, 9.7)
    with pytest.raises(ValueError, match="tp_s"):
        pierson_moskowitz(OMEGA, 1.0, float("nan"))
    with pytest.raises(ValueError, match="spectrum must be one of"):
        wave_spectrum("bretschneider", OMEGA, 1.0, 8.0)
    with pytest.raises(ValueError, match="gamma"):
        jonswap(OMEGA, 1.0, 8.0, 0.5)
