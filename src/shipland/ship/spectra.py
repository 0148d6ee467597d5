"""Wave spectra and directional spreading of the spectral sea.

Every spectrum here is the one-sided variance spectrum ``S(omega)`` of the wave elevation at a
fixed point, in m^2 s/rad over the angular frequency ``omega`` in rad/s, so that its zeroth
moment is ``m0 = integral S d omega = Hs^2 / 16`` (``Hs = 4 sqrt(m0)``). The spectrum over the
frequency in Hz is ``S(f) = 2 pi S(omega)``.

* :func:`pierson_moskowitz`: the two-parameter (modified, ITTC or Bretschneider) form in ``Hs``
  and the peak period ``Tp``: ``S = 5/16 Hs^2 wp^4 / w^5 exp(-5/4 (wp / w)^4)``.
* :func:`jonswap`: fetch-limited seas, ``alpha(gamma) S_PM gamma^b`` with the peak width
  ``sigma = 0.07`` below and ``0.09`` above ``wp`` and ``alpha = 1 - 0.287 ln gamma``, the
  normalisation of DNV-RP-C205 that keeps ``m0`` near ``Hs^2 / 16`` (within about 1 % for
  ``1 <= gamma <= 7``); ``gamma = 1`` is Pierson-Moskowitz.
* :func:`torsethaugen`: the two-peaked wind sea plus swell of Torsethaugen and Haver (2004), from
  ``Hs`` and ``Tp`` alone.
* :func:`cos2s_spreading`: ``D(theta) = C(s) cos^2s(theta / 2) / (2 pi)`` over the full circle,
  ``C(s) = 2^2s Gamma(s + 1)^2 / Gamma(2 s + 1)``, which integrates to one.

Directions are angles of wave propagation (where the waves go) in radians.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import gammaln

GRAVITY_MPS2 = 9.80665

# Torsethaugen and Haver (2004): the constants of the two-peak model
_TORS_AF, _TORS_AE, _TORS_AU = 6.6, 2.0, 25.0
_TORS_A10, _TORS_A1, _TORS_KG, _TORS_B1 = 0.7, 0.5, 35.0, 2.0
_TORS_A20, _TORS_A2, _TORS_A3 = 0.6, 0.3, 6.0


def _check(hs_m: float, tp_s: float) -> None:
    if not (hs_m > 0.0 and math.isfinite(hs_m)):
        raise ValueError(f"hs_m must be a positive number of metres, got {hs_m}")
    if not (tp_s > 0.0 and math.isfinite(tp_s)):
        raise ValueError(f"tp_s must be a positive number of seconds, got {tp_s}")


def _pm_shape(omega: np.ndarray, hs_m: float, omega_peak: float) -> np.ndarray:
    """``5/16 Hs^2 wp^4 w^-5 exp(-5/4 (wp/w)^4)``, zero at ``w <= 0``."""
    w = np.asarray(omega, dtype=np.float64)
    out = np.zeros_like(w)
    pos = w > 0.0
    ratio = omega_peak / w[pos]
    out[pos] = 5.0 / 16.0 * hs_m**2 * omega_peak**4 / w[pos] ** 5 * np.exp(-1.25 * ratio**4)
    return out


def pierson_moskowitz(omega: np.ndarray, hs_m: float, tp_s: float) -> np.ndarray:
    """Two-parameter Pierson-Moskowitz spectrum (m^2 s/rad) at ``omega`` (rad/s).

    Its moments have closed forms: ``m0 = Hs^2 / 16`` and the zero-crossing period
    ``Tz = 2 pi sqrt(m0 / m2) = 0.710 Tp``.
    """
    _check(hs_m, tp_s)
    return _pm_shape(omega, hs_m, 2.0 * math.pi / tp_s)


def _peak_shape(omega: np.ndarray, omega_peak: float) -> np.ndarray:
    """Exponent ``b`` of the JONSWAP peak, ``exp(-(w - wp)^2 / (2 sigma^2 wp^2))``."""
    w = np.asarray(omega, dtype=np.float64)
    sigma = np.where(w <= omega_peak, 0.07, 0.09)
    return np.exp(-0.5 * ((w - omega_peak) / (sigma * omega_peak)) ** 2)


def jonswap(omega: np.ndarray, hs_m: float, tp_s: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectrum (m^2 s/rad) with peak enhancement ``gamma`` (1 to 7 as in DNV-RP-C205)."""
    _check(hs_m, tp_s)
    if not (1.0 <= gamma <= 10.0):
        raise ValueError(f"gamma must be in [1, 10], got {gamma}")
    omega_peak = 2.0 * math.pi / tp_s
    alpha = 1.0 - 0.287 * math.log(gamma)
    return alpha * _pm_shape(omega, hs_m, omega_peak) * gamma ** _peak_shape(omega, omega_peak)


def _torsethaugen_part(omega: np.ndarray, hs_m: float, tp_s: float) -> np.ndarray:
    """``3.26/16 Hs^2 wp^3 w^-4 exp(-(wp/w)^4)``, the shape of each Torsethaugen system."""
    w = np.asarray(omega, dtype=np.float64)
    wp = 2.0 * math.pi / tp_s
    out = np.zeros_like(w)
    pos = w > 0.0
    out[pos] = 3.26 / 16.0 * hs_m**2 * wp**3 / w[pos] ** 4 * np.exp(-(wp / w[pos]) ** 4)
    return out


def torsethaugen(omega: np.ndarray, hs_m: float, tp_s: float) -> np.ndarray:
    """Torsethaugen two-peak spectrum (m^2 s/rad): a wind sea and a swell, split by the period
    ``Tpf = 6.6 Hs^(1/3)`` of a fully developed sea (wind-dominated when ``Tp <= Tpf``)."""
    _check(hs_m, tp_s)
    tpf = _TORS_AF * hs_m ** (1.0 / 3.0)

    def peak_gamma(hs: float, tp: float) -> float:
        steepness = 2.0 * math.pi / GRAVITY_MPS2 * hs / tp**2
        return _TORS_KG * steepness ** (6.0 / 7.0)

    if tp_s <= tpf:  # wind dominated
        eps_l = min((tpf - tp_s) / (tpf - _TORS_AE * math.sqrt(hs_m)), 1.0)
        if eps_l < 0.0:
            raise ValueError(f"tp_s = {tp_s} s is below the Torsethaugen range for this hs_m")
        share = _TORS_A10 + (1.0 - _TORS_A10) * math.exp(-((eps_l / _TORS_A1) ** 2))
        hs1, tp1 = hs_m * share, tp_s
        gamma = peak_gamma(hs1, tp1)
        hs2, tp2 = hs_m * math.sqrt(1.0 - share**2), tpf + _TORS_B1
    else:  # swell dominated
        eps_u = min((tp_s - tpf) / (_TORS_AU - tpf), 1.0)
        if eps_u < 0.0:
            raise ValueError(f"tp_s = {tp_s} s is above the Torsethaugen range for this hs_m")
        share = _TORS_A20 + (1.0 - _TORS_A20) * math.exp(-((eps_u / _TORS_A2) ** 2))
        hs1, tp1 = hs_m * share, tp_s
        gamma = peak_gamma(hs_m, tpf) * (1.0 + _TORS_A3 * eps_u)
        hs2 = hs_m * math.sqrt(1.0 - share**2)
        tp2 = _TORS_AF * hs2 ** (1.0 / 3.0)
    gamma = max(gamma, 1.0)
    alpha = (1.0 + 1.1 * math.log(gamma) ** 1.19) / gamma
    wp1 = 2.0 * math.pi / tp1
    primary = alpha * _torsethaugen_part(omega, hs1, tp1) * gamma ** _peak_shape(omega, wp1)
    return primary + _torsethaugen_part(omega, hs2, tp2)


SPECTRA = {"jonswap": jonswap, "pierson_moskowitz": pierson_moskowitz,
           "torsethaugen": torsethaugen}


def wave_spectrum(kind: str, omega: np.ndarray, hs_m: float, tp_s: float,
                  gamma: float = 3.3) -> np.ndarray:
    """The spectrum named ``kind`` (``"jonswap"``, ``"pierson_moskowitz"``,
    ``"torsethaugen"``) at ``omega`` (rad/s), m^2 s/rad; ``gamma`` is JONSWAP's only."""
    if kind == "jonswap":
        return jonswap(omega, hs_m, tp_s, gamma)
    if kind in SPECTRA:
        return SPECTRA[kind](omega, hs_m, tp_s)
    raise ValueError(f"spectrum must be one of {sorted(SPECTRA)}, got {kind!r}")


def cos2s_spreading(theta: np.ndarray, s: float) -> np.ndarray:
    """Directional spreading ``D(theta)`` (1/rad) of the cos-2s form over the full circle,
    ``theta`` the angle from the main direction (rad); integrates to one over ``[-pi, pi]``."""
    if not (s > 0.0 and math.isfinite(s)):
        raise ValueError(f"spreading s must be a positive number, got {s}")
    log_c = 2.0 * s * math.log(2.0) + 2.0 * gammaln(s + 1.0) - gammaln(2.0 * s + 1.0)
    half = np.abs(np.cos(0.5 * np.asarray(theta, dtype=np.float64)))
    return np.exp(log_c) / (2.0 * math.pi) * half ** (2.0 * s)


def spectral_moment(omega: np.ndarray, spectrum: np.ndarray, order: int) -> float:
    """``m_n = integral omega^n S(omega) d omega`` by the trapezoidal rule on the given grid."""
    w = np.asarray(omega, dtype=np.float64)
    return float(np.trapezoid(w**order * np.asarray(spectrum, dtype=np.float64), w))
