"""The wind block (``disturbance.model = "wind"``): the air at the helicopter (the mean wind over
the deck, Dryden turbulence, gusts and the hangar's airwake, :mod:`shipland.wind.field`) and the
aerodynamic disturbances ``d_t``, ``d_tau`` it makes (:mod:`shipland.wind.aero`), in place of
Section V's.

=================  ==========================================================================
reads              ``position``, ``velocity``, ``quaternion`` (the helicopter's state),
                   ``deck_motion`` (ship: the landing point)
writes             ``wind`` (3, m/s, inertial; logged ``wind_mps``), ``gust`` (3, m/s; logged
                   ``gust_mps``), ``d_t`` (3, m/s^2; logged), ``d_tau`` (3, N m; logged)
keeps              nothing (the turbulence is a grid in its parameters)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.frames.quaternion import rotation_matrix_into
from shipland.framework.block import Block, Output, RunContext
from shipland.jit import inline_kernel
from shipland.wind.aero import aero_disturbance_into
from shipland.wind.field import WindParams, wind_at_into, wind_params


class WindBlockParams(NamedTuple):
    wind: WindParams
    mass_kg: float


class WindWork(NamedTuple):
    wind: np.ndarray  # (3,) m/s
    gust: np.ndarray  # (3,) m/s
    d_t: np.ndarray  # (3,) m/s^2
    d_tau: np.ndarray  # (3,) N m
    rate_gust: np.ndarray  # (3,) angular-rate gust (rad/s, inertial)
    r_body: np.ndarray  # (3, 3) R(Q)


def wind_block_params(cfg, context: RunContext) -> WindBlockParams:
    return WindBlockParams(wind_params(cfg, context.duration_s), cfg.helicopter.mass_kg)


def wind_work(params: WindBlockParams, out) -> WindWork:
    return WindWork(out("wind", 3), out("gust", 3), out("d_t", 3), out("d_tau", 3),
                    np.zeros(3), np.zeros((3, 3)))


@inline_kernel
def wind_output(tau, position, velocity, quaternion, deck_motion, params, work) -> None:
    """The air at the helicopter and the disturbances it makes."""
    w = params.wind
    wind_at_into(tau, position, deck_motion[0:3], w, work.wind, work.gust, work.rate_gust)
    rotation_matrix_into(quaternion, work.r_body)
    aero_disturbance_into(work.wind, work.rate_gust, velocity, work.r_body, params.mass_kg,
                          w.drag_per_mass_1ps, w.hub_height_m, w.yaw_stiffness_nm_per_mps,
                          w.rate_moment_nm_per_radps,
                          work.d_t, work.d_tau)


WIND = Block(
    name="wind", variant="mean wind, turbulence, gusts, airwake",
    summary="the air at the helicopter and its aerodynamic d_t, d_tau",
    make_params=wind_block_params, make_work=wind_work,
    outputs=(Output("wind", 3, log="wind_mps"), Output("gust", 3, log="gust_mps"),
             Output("d_t", 3, log="d_t"), Output("d_tau", 3, log="d_tau")),
    output=wind_output)
