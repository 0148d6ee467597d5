"""Atmospheric turbulence: the Dryden forms of MIL-HDBK-1797 (low altitude), realised exactly on
a time grid.

Intensities and scale lengths below 1000 ft, from the height ``h`` and the wind speed at 20 ft
``W20`` (the handbook's formulas are in feet; the functions here take and return SI units)::

    sigma_w = 0.1 W20,     sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4
    L_w = h,               L_u = L_v = h / (0.177 + 0.000823 h)^1.2            (h in ft)

The handbook gives one-sided spectra over the spatial frequency ``Omega`` (rad/m), frozen
turbulence carried past at the airspeed ``V`` (``omega = Omega V``). As time signals, they are the
outputs of the shaping filters

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
    H_v(s) = sigma_v sqrt(2 L_v / (pi V)) (1 + 2 sqrt(3) (L_v / V) s) / (1 + 2 (L_v / V) s)^2

(``w`` as ``v``, with ``L_w`` and ``sigma_w``) driven by white noise of one-sided spectral
density 1, so that each output's variance is ``sigma^2``.

:func:`dryden_series` realises them on a uniform grid by the exact discretisation of the
filters' state-space forms (Van Loan's matrix exponential for the covariance of the noise
over one step): the samples have exactly the spectra's covariance at every lag, whatever the
step, unlike a forward-Euler filter whose variance depends on the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_continuous_lyapunov

from shipland.jit import kernel

FT_M = 0.3048


@dataclass(frozen=True)
class DrydenParameters:
    """Intensities (m/s) and scale lengths (m) of the three linear components."""

    sigma_mps: tuple[float, float, float]  # u, v, w
    length_m: tuple[float, float, float]


def low_altitude_parameters(height_m: float, wind_20ft_mps: float) -> DrydenParameters:
    """MIL-HDBK-1797 low-altitude intensities and lengths at ``height_m`` (clipped to the
    handbook's 10-1000 ft) for a wind of ``wind_20ft_mps`` at 20 ft."""
    if not (math.isfinite(height_m) and height_m > 0.0):
        raise ValueError(f"height_m must be a positive number of metres, got {height_m}")
    if not (math.isfinite(wind_20ft_mps) and wind_20ft_mps >= 0.0):
        raise ValueError(f"wind_20ft_mps must be a non-negative speed, got {wind_20ft_mps}")
    h_ft = min(max(height_m / FT_M, 10.0), 1000.0)
    base = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * wind_20ft_mps
    sigma_uv = sigma_w / base**0.4
    length_uv = h_ft / base**1.2 * FT_M
    return DrydenParameters((sigma_uv, sigma_uv, sigma_w), (length_uv, length_uv, h_ft * FT_M))


def _state_space(sigma: float, length: float, airspeed: float, first_order: bool):
    """(A, B, C) of a Dryden filter (module docstring) in controllable form."""
    tau = length / airspeed
    gain = sigma * math.sqrt(2.0 * length / (math.pi * airspeed))
    if first_order:
        return np.array([[-1.0 / tau]]), np.array([[1.0]]), np.array([[gain / tau]])
    # gain (1 + 2 sqrt(3) tau s) / (1 + 2 tau s)^2 = gain (b1 s + b0) / (s^2 + a1 s + a0)
    a0, a1 = 1.0 / (2.0 * tau) ** 2, 1.0 / tau
    b1, b0 = gain * 2.0 * math.sqrt(3.0) * tau * a0, gain * a0
    return (np.array([[0.0, 1.0], [-a0, -a1]]), np.array([[0.0], [1.0]]),
            np.array([[b0, b1]]))


def _discretise(a: np.ndarray, b: np.ndarray, dt: float,
                intensity: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Q)``: the state transition over ``dt`` and the covariance of the noise it adds,
    for white noise of two-sided intensity ``intensity`` (Van Loan)."""
    n = a.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n] = -a
    block[:n, n:] = intensity * (b @ b.T)
    block[n:, n:] = a.T
    e = expm(block * dt)
    phi = e[n:, n:].T
    q = phi @ e[:n, n:]
    return phi, 0.5 * (q + q.T)


def dryden_filter_psd(omega_radps: np.ndarray, sigma: float, length: float, airspeed: float,
                      first_order: bool) -> np.ndarray:
    """One-sided spectral density (m^2/s^2 per rad/s) of a Dryden component at ``omega``."""
    w = np.asarray(omega_radps, dtype=np.float64)
    x = length * w / airspeed
    scale = sigma**2 * 2.0 * length / (math.pi * airspeed)
    if first_order:
        return scale / (1.0 + x**2)
    return scale * (1.0 + 12.0 * x**2) / (1.0 + 4.0 * x**2) ** 2


def _rate_systems(params: DrydenParameters, airspeed: float, rotor_diameter_m: float):
    """``[(A, B, C, columns)]`` of the six-column realisation: u alone; v with the yaw rate
    ``r_g`` it drives; w with the pitch rate ``q_g``; the roll rate ``p_g`` alone (module
    docstring). ``C`` has one row per output column."""
    span = rotor_diameter_m
    systems = []
    a_u, b_u, c_u = _state_space(params.sigma_mps[0], params.length_m[0], airspeed, True)
    systems.append((a_u, b_u, c_u, (0,)))
    for k, rate_column, lag_s, sign in ((1, 5, 3.0 * span / (math.pi * airspeed), -1.0),
                                         (2, 4, 4.0 * span / (math.pi * airspeed), 1.0)):
        a, b, c = _state_space(params.sigma_mps[k], params.length_m[k], airspeed, False)
        # rate = sign (s / V) / (1 + lag s) applied to the velocity: with the low-pass state
        # x_l = velocity / (1 + lag s), rate = sign (velocity - x_l) / (lag V)
        a_aug = np.zeros((3, 3))
        a_aug[:2, :2] = a
        a_aug[2, :2] = c[0] / lag_s
        a_aug[2, 2] = -1.0 / lag_s
        b_aug = np.vstack([b, [[0.0]]])
        c_aug = np.zeros((2, 3))
        c_aug[0, :2] = c[0]
        c_aug[1, :2] = sign * c[0] / (lag_s * airspeed)
        c_aug[1, 2] = -sign / (lag_s * airspeed)
        systems.append((a_aug, b_aug, c_aug, (k, rate_column)))
    lag_p = 4.0 * span / (math.pi * airspeed)
    gain_p = (params.sigma_mps[2] * math.sqrt(0.8 / airspeed) * (math.pi / (4.0 * span)) ** (1 / 6)
              / params.length_m[2] ** (1 / 3))
    systems.append((np.array([[-1.0 / lag_p]]), np.array([[1.0]]),
                    np.array([[gain_p / lag_p]]), (3,)))
    return systems


def roll_rate_psd(omega_radps: np.ndarray, sigma_w: float, length_w: float, airspeed: float,
                  rotor_diameter_m: float) -> np.ndarray:
    """One-sided spectral density ((rad/s)^2 per rad/s) of the Dryden roll-rate gust ``p_g``."""
    w = np.asarray(omega_radps, dtype=np.float64)
    lag = 4.0 * rotor_diameter_m / (math.pi * airspeed)
    scale = (sigma_w**2 * 0.8 / airspeed * (math.pi / (4.0 * rotor_diameter_m)) ** (1 / 3)
             / length_w ** (2 / 3))
    return scale / (1.0 + (lag * w) ** 2)


def dryden_series(params: DrydenParameters, airspeed_mps: float, dt_s: float, n_samples: int,
                  rng: np.random.Generator, rotor_diameter_m: float | None = None) -> np.ndarray:
    """Turbulence velocities (m/s), shape (n_samples, 3), columns u, v, w, at ``j dt_s`` for a
    vehicle moving through frozen turbulence at ``airspeed_mps``, started from the filters'
    stationary distribution (no transient).

    With ``rotor_diameter_m`` (the span ``b`` of the handbook's rate forms, m), shape
    (n_samples, 6): u, v, w and the angular-rate gusts p, q, r (rad/s) of MIL-HDBK-1797,
    ``q_g = (s/V) / (1 + 4b s/(pi V)) w_g`` and ``r_g = -(s/V) / (1 + 3b s/(pi V)) v_g`` (the
    gradients ``dw/dx`` and ``-dv/dx`` of a frozen field passed at ``V``, lagged over the span),
    realised jointly with the velocity they come from.
    """
    if not (math.isfinite(airspeed_mps) and airspeed_mps > 0.0):
        raise ValueError(f"airspeed_mps must be positive (frozen turbulence needs the vehicle "
                         f"to move through the air), got {airspeed_mps}")
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be positive, got {dt_s}")
    if rotor_diameter_m is None:
        systems = [(*_state_space(params.sigma_mps[k], params.length_m[k], airspeed_mps,
                                  k == 0), (k,)) for k in range(3)]
        out = np.empty((int(n_samples), 3))
    else:
        if not (math.isfinite(rotor_diameter_m) and rotor_diameter_m > 0.0):
            raise ValueError(f"rotor_diameter_m must be positive, got {rotor_diameter_m}")
        systems = _rate_systems(params, airspeed_mps, rotor_diameter_m)
        out = np.empty((int(n_samples), 6))
    for a, b, c, columns in systems:
        # white noise of one-sided density 1 per rad/s: E[eta(t) eta(t')] = pi delta(t - t')
        phi, q = _discretise(a, b, dt_s, math.pi)
        stationary = solve_continuous_lyapunov(a, -math.pi * (b @ b.T))
        n = a.shape[0]
        x0 = _factor(stationary) @ rng.standard_normal(n)
        noise = rng.standard_normal((int(n_samples), n)) @ _factor(q).T
        states = np.empty((int(n_samples), n))
        _states_into(phi, x0, noise, states)
        out[:, list(columns)] = states @ c.T
    return out


def _factor(cov: np.ndarray) -> np.ndarray:
    """A square root ``F F^T = cov`` of a covariance (symmetric eigen-decomposition: robust
    where the Cholesky factor of a nearly singular covariance is not)."""
    values, vectors = np.linalg.eigh(cov)
    return vectors * np.sqrt(np.clip(values, 0.0, None))


@kernel
def _states_into(phi: np.ndarray, x0: np.ndarray, noise: np.ndarray, out: np.ndarray) -> None:
    """``out[0] = x0``, ``out[j + 1] = phi out[j] + noise[j]``: the filter's states."""
    n = x0.shape[0]
    for i in range(n):
        out[0, i] = x0[i]
    for j in range(out.shape[0] - 1):
        for i in range(n):
            acc = noise[j, i]
            for m in range(n):
                acc += phi[i, m] * out[j, m]
            out[j + 1, i] = acc


def one_minus_cosine_gust(time_s: np.ndarray, start_s: float, duration_s: float,
                          amplitude_mps: float,
                          direction: tuple[float, float, float]) -> np.ndarray:
    """Discrete gust of the ``1 - cos`` shape (MIL-HDBK-1797): ``amplitude / 2 (1 - cos(2 pi
    (t - start) / duration))`` along the unit vector of ``direction`` while it lasts, zero
    otherwise; velocities (m/s), shape (T, 3)."""
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f"duration_s must be positive, got {duration_s}")
    d = np.asarray(direction, dtype=np.float64)
    norm = float(np.linalg.norm(d))
    if not norm > 0.0:
        raise ValueError("direction must be a non-zero vector")
    t = np.asarray(time_s, dtype=np.float64) - start_s
    inside = (t >= 0.0) & (t <= duration_s)
    shape = np.where(inside, 0.5 * amplitude_mps * (1.0 - np.cos(2.0 * math.pi * t / duration_s)),
                     0.0)
    return shape[:, None] * (d / norm)[None, :]
