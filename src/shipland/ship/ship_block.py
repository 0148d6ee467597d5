"""The ship block: the deck's motion and the target's corners at landing time ``tau``.

Two variants, by ``ship.model``:

- ``sinusoids``: Section V's sums of sines (:mod:`shipland.ship.motion`): positions and yaw at
  ``tau``, roll and pitch at the absolute time ``t0 + tau``;
- ``grid``: a spectral or recorded deck, precomputed for the landing phase and interpolated
  (:func:`shipland.ship.deck.deck_from_grid_into`).

=================  ==========================================================================
reads              the time alone (a time-only block: once per distinct time)
writes             ``deck_motion`` (9: deck-centre position m, velocity m/s, acceleration
                   m/s^2; logged as ``ship_position``, ``ship_velocity``,
                   ``ship_acceleration``), ``ship_euler`` (roll, pitch, yaw, rad; logged),
                   ``r_ship`` (3, 3: ship to inertial), ``corners`` (4, 3: the target's corners,
                   m, inertial)
keeps              nothing
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.framework.block import Block, Output, RunContext
from shipland.jit import inline_kernel
from shipland.ship.deck import GRID_COLUMNS, deck_from_grid_into, deck_grid
from shipland.ship.motion import (
    deck_points_into,
    deck_rotation_into,
    ship_attitude,
    ship_translation,
    sinusoid_tables,
    square_corners,
)


class ShipParams(NamedTuple):
    """``ship`` for the loop: the sums of sines of Section V as (5, K) tables (surge, sway,
    heave m; roll, pitch rad), or the grid of a spectral or recorded deck; and the target's
    corners in deck axes (``target.half_side_m``)."""

    t0_s: float  # switching time: roll and pitch use t0 + tau
    drift_mps: np.ndarray  # (3,)
    amps: np.ndarray  # (5, K) m or rad
    freqs: np.ndarray  # (5, K) rad/s
    phases: np.ndarray  # (5, K) rad
    yaw_bearing: bool  # ship.yaw == "bearing": yaw = atan2(y_s, x_s)
    grid: np.ndarray  # (n, 15) ship.deck.GRID_COLUMNS at tau = j grid_dt_s
    grid_dt_s: float
    corners_ship_m: np.ndarray  # (4, 3) the target's corners in deck axes


class ShipWork(NamedTuple):
    """The block's outputs (module docstring)."""

    deck_motion: np.ndarray  # (9,)
    ship_euler: np.ndarray  # (3,)
    r_ship: np.ndarray  # (3, 3)
    corners: np.ndarray  # (4, 3)


def ship_params(cfg, context: RunContext) -> ShipParams:
    """The ship's parameters for a validated scenario (the grid only for a gridded deck)."""
    amps, freqs, phases = sinusoid_tables(cfg.ship)
    if cfg.ship.model in ("spectral", "recorded"):
        grid, grid_dt = deck_grid(cfg, float(context.t0_s), context.duration_s)
    else:
        grid, grid_dt = np.zeros((2, GRID_COLUMNS)), 1.0
    return ShipParams(
        t0_s=float(context.t0_s),
        drift_mps=np.asarray(cfg.ship.drift_mps, dtype=np.float64).copy(),
        amps=amps, freqs=freqs, phases=phases,
        yaw_bearing=cfg.ship.yaw == "bearing",
        grid=grid, grid_dt_s=grid_dt,
        corners_ship_m=square_corners(cfg.target.half_side_m),
    )


def ship_work(params: ShipParams, out) -> ShipWork:
    return ShipWork(out("deck_motion", 9), out("ship_euler", 3), out("r_ship", (3, 3)),
                    out("corners", (4, 3)))


@inline_kernel
def sinusoid_ship_output(tau, params, work) -> None:
    """Section V: deck-centre motion at ``tau``, roll and pitch at ``t0 + tau``, yaw the
    bearing of the deck centre (or 0), the deck's rotation and the target's corners."""
    ship_translation(tau, params.drift_mps, params.amps, params.freqs, params.phases,
                     work.deck_motion)
    roll_s, pitch_s, yaw_s = ship_attitude(
        params.t0_s + tau, work.deck_motion[0], work.deck_motion[1], params.yaw_bearing,
        params.amps, params.freqs, params.phases,
    )
    work.ship_euler[0] = roll_s
    work.ship_euler[1] = pitch_s
    work.ship_euler[2] = yaw_s
    deck_rotation_into(roll_s, pitch_s, yaw_s, work.r_ship)
    deck_points_into(work.deck_motion[0:3], work.r_ship, params.corners_ship_m, work.corners)


@inline_kernel
def grid_ship_output(tau, params, work) -> None:
    """A spectral or recorded deck: its motion interpolated on the grid, the deck's rotation
    and the target's corners."""
    deck_from_grid_into(tau, params.grid, params.grid_dt_s, work.deck_motion, work.ship_euler)
    roll_s, pitch_s, yaw_s = work.ship_euler[0], work.ship_euler[1], work.ship_euler[2]
    deck_rotation_into(roll_s, pitch_s, yaw_s, work.r_ship)
    deck_points_into(work.deck_motion[0:3], work.r_ship, params.corners_ship_m, work.corners)


_OUTPUTS = (Output("deck_motion", 9, log="ship_position"),
            Output("ship_euler", 3, log="ship_euler"), Output("r_ship", 9),
            Output("corners", 12))

SINUSOID_SHIP = Block(
    name="ship", variant="sinusoids", summary="deck motion of Section V (sums of sines)",
    make_params=ship_params, make_work=ship_work, outputs=_OUTPUTS,
    output=sinusoid_ship_output, time_only=True)

GRID_SHIP = Block(
    name="ship", variant="grid",
    summary="deck motion of a spectral or recorded ship, interpolated on its grid",
    make_params=ship_params, make_work=ship_work, outputs=_OUTPUTS, output=grid_ship_output,
    time_only=True)


def ship_block(cfg) -> Block:
    """The ship block of a scenario (``ship.model``)."""
    return GRID_SHIP if cfg.ship.model in ("spectral", "recorded") else SINUSOID_SHIP
