"""The disturbance block of Section V: ``d_t`` (m/s^2) and ``d_tau`` (N m) as sums of a bias and
sinusoids of the landing time ``tau`` (``disturbance.model = "sinusoids"``; the wind's
disturbances are :mod:`shipland.wind.wind_block`).

=================  ==========================================================================
reads              the time alone (a time-only block)
writes             ``d_t`` (3, m/s^2 after ``force_scale``; logged), ``d_tau`` (3, N m; logged)
keeps              nothing
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.framework.block import Block, Output, RunContext
from shipland.jit import inline_kernel


class DisturbanceParams(NamedTuple):
    """``disturbance``: the amplitudes and frequencies of Section V, with the schema's names;
    ``force_scale`` is ``scale`` (times ``1/m`` for ``force_units = "newton"``) and
    ``torque_scale`` is ``scale``."""

    force_scale: float  # 1 (acceleration) or 1/m (newton), times disturbance.scale
    force_sin_amplitude_mps2: np.ndarray  # (3,) m/s^2 or N
    force_sin_frequency_radps: np.ndarray
    force_cos_amplitude_mps2: np.ndarray
    force_cos_frequency_radps: np.ndarray
    torque_bias_nm: np.ndarray
    torque_sin_amplitude_nm: np.ndarray
    torque_sin_frequency_radps: np.ndarray
    torque_cos_amplitude_nm: np.ndarray
    torque_cos_frequency_radps: np.ndarray
    torque_scale: float


class DisturbanceWork(NamedTuple):
    d_t: np.ndarray  # (3,) m/s^2
    d_tau: np.ndarray  # (3,) N m


def _vec(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).copy()


def disturbance_params(cfg, context: RunContext) -> DisturbanceParams:
    dist = cfg.disturbance
    force_scale = dist.scale * (1.0 / cfg.helicopter.mass_kg if dist.force_units == "newton"
                                else 1.0)
    return DisturbanceParams(
        force_scale=force_scale,
        force_sin_amplitude_mps2=_vec(dist.force_sin_amplitude_mps2),
        force_sin_frequency_radps=_vec(dist.force_sin_frequency_radps),
        force_cos_amplitude_mps2=_vec(dist.force_cos_amplitude_mps2),
        force_cos_frequency_radps=_vec(dist.force_cos_frequency_radps),
        torque_bias_nm=_vec(dist.torque_bias_nm),
        torque_sin_amplitude_nm=_vec(dist.torque_sin_amplitude_nm),
        torque_sin_frequency_radps=_vec(dist.torque_sin_frequency_radps),
        torque_cos_amplitude_nm=_vec(dist.torque_cos_amplitude_nm),
        torque_cos_frequency_radps=_vec(dist.torque_cos_frequency_radps),
        torque_scale=dist.scale,
    )


def disturbance_work(params: DisturbanceParams, out) -> DisturbanceWork:
    return DisturbanceWork(out("d_t", 3), out("d_tau", 3))


@inline_kernel
def disturbances_into(tau: float, d, d_t: np.ndarray, d_tau: np.ndarray) -> None:
    """``d_t`` (m/s^2) and ``d_tau`` (N m) of Section V at landing time ``tau`` (s), with the
    parameters ``d`` (:class:`DisturbanceParams`).

    The twelve terms share their frequencies in the paper (all 0.5 rad/s): each sine and cosine
    is computed once per distinct argument (:func:`_sin_cos_reused`), the same values as twelve
    calls."""
    last_a, last_b, sin_a, cos_b = np.nan, np.nan, 0.0, 0.0
    for i in range(3):
        a, b = d.force_sin_frequency_radps[i] * tau, d.force_cos_frequency_radps[i] * tau
        sin_a, cos_b = _sin_cos_reused(a, b, last_a, last_b, sin_a, cos_b)
        last_a, last_b = a, b
        d_t[i] = d.force_scale * (d.force_sin_amplitude_mps2[i] * sin_a
                                  + d.force_cos_amplitude_mps2[i] * cos_b)
    for i in range(3):
        a, b = d.torque_sin_frequency_radps[i] * tau, d.torque_cos_frequency_radps[i] * tau
        sin_a, cos_b = _sin_cos_reused(a, b, last_a, last_b, sin_a, cos_b)
        last_a, last_b = a, b
        d_tau[i] = d.torque_scale * (d.torque_bias_nm[i] + d.torque_sin_amplitude_nm[i] * sin_a
                                     + d.torque_cos_amplitude_nm[i] * cos_b)


@inline_kernel
def _sin_cos_reused(a, b, last_a, last_b, sin_last_a, cos_last_b):
    """``(sin a, cos b)``, reusing the sine and cosine of the last arguments where ``a`` and
    ``b`` are theirs, and one sincos where ``a == b``. A zero argument is computed afresh:
    0.0 == -0.0, but their sines differ in sign."""
    if a == last_a and b == last_b and a != 0.0:
        return sin_last_a, cos_last_b
    if a == b and a != 0.0:
        return np.sin(a), np.cos(a)
    return np.sin(a), np.cos(b)


@inline_kernel
def disturbance_output(tau, params, work) -> None:
    disturbances_into(tau, params, work.d_t, work.d_tau)


SECTION_V_DISTURBANCE = Block(
    name="disturbance", variant="sinusoids",
    summary="d_t, d_tau of Section V: bias and sinusoids of tau",
    make_params=disturbance_params, make_work=disturbance_work,
    outputs=(Output("d_t", 3, log="d_t"), Output("d_tau", 3, log="d_tau")),
    output=disturbance_output, time_only=True)
