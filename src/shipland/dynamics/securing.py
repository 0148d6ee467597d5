"""On the deck after touchdown: the loads that keep the helicopter there, and the deck lock.

Once the gear is on the deck and the rotor at flat pitch (no thrust), the helicopter moves with
the landing spot: its acceleration is the spot's, ``a`` (NED, m/s^2), so the deck's whole force
on it is

    R = m (a - g e_3)

(quasi-static, the helicopter a rigid body on its gear; the deck's angular acceleration about
the spot and the rotor's forces left out). Along the deck's normal ``n`` (up, out of the deck)
the deck pushes ``N = R . n``; across it the gear must hold ``F_t = |R - N n|`` by friction. On
a level, still deck ``N = m g`` and ``F_t = 0``; on one inclined by ``theta``, ``F_t / N =
tan(theta)``. Without a lock the helicopter

- lifts off where ``N <= 0`` (the deck falls faster than gravity),
- slides where ``F_t > mu N`` (``mu``, the gear's friction on the deck),
- tips where ``F_t h > N w`` (the moment of ``F_t`` at the centre of mass's height ``h`` about
  the gear's edge, ``w`` from the centre).

A deck lock (a harpoon in a grid) pulls the helicopter into the deck with a force ``L`` along
``-n``, which adds to ``N``: the least ``L`` that keeps it from all three is

    L = max(0, -N, F_t / mu - N, F_t h / w - N).

The landing-gear and securing studies of ship-borne helicopters judge the on-deck phase by the
same sliding and tipping balances (with the rotor's lift and the airwake, which this model does
not have).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class OnDeckLoads(NamedTuple):
    """The deck's force on the helicopter at each sample (N): ``normal`` along the deck's
    normal (up), ``tangential`` across it."""

    normal_n: np.ndarray
    tangential_n: np.ndarray


def on_deck_loads(acceleration_mps2: np.ndarray, deck_rotation: np.ndarray, mass_kg: float,
                  gravity_mps2: float) -> OnDeckLoads:
    """The deck's force on a helicopter that moves with the landing spot (module docstring).

    Parameters
    ----------
    acceleration_mps2 : (n, 3) the landing spot's acceleration, NED (m/s^2)
    deck_rotation : (n, 3, 3) the ship-to-inertial rotation (its third column the deck's
        normal, down)
    mass_kg, gravity_mps2 : the helicopter's mass (kg) and gravity (m/s^2)
    """
    up = -deck_rotation[:, :, 2]
    reaction = mass_kg * (np.asarray(acceleration_mps2, dtype=np.float64)
                          - np.array([0.0, 0.0, gravity_mps2]))
    normal = np.einsum("ij,ij->i", reaction, up)
    tangential = np.linalg.norm(reaction - normal[:, None] * up, axis=1)
    return OnDeckLoads(normal, tangential)


def hold_down_needed(loads: OnDeckLoads, friction: float, cg_height_m: float,
                     gear_half_track_m: float) -> np.ndarray:
    """The least force (N) into the deck that keeps the helicopter from lifting off, sliding
    and tipping at each sample: ``max(0, -N, F_t / mu - N, F_t h / w - N)``."""
    n, f = loads.normal_n, loads.tangential_n
    return np.maximum.reduce([np.zeros_like(n), -n, f / friction - n,
                              f * cg_height_m / gear_half_track_m - n])


def securing_record(loads: OnDeckLoads, securing) -> dict:
    """What ``metrics.json`` says of the time on the deck (``recovery.securing``): the least
    normal force, the largest friction the gear needs and tipping ratio (where the deck
    pushes), the largest hold-down force needed, and whether the helicopter stays: without a
    lock where none is needed, with one (``deck_lock``) where the lock's force suffices."""
    n, f = loads.normal_n, loads.tangential_n
    pushing = n > 0.0
    needed = hold_down_needed(loads, securing.friction, securing.cg_height_m,
                              securing.gear_half_track_m)
    largest = float(np.max(needed))
    friction_needed = (f[pushing] / n[pushing]) if pushing.any() else np.array([np.inf])
    return {
        "window_s": securing.window_s,
        "deck_lock": securing.deck_lock,
        "least_normal_force_n": float(np.min(n)),
        "lifts_off": bool(not pushing.all()),
        "friction_needed": float(np.max(friction_needed)),
        "tipping_ratio": float(np.max(friction_needed) * securing.cg_height_m
                               / securing.gear_half_track_m),
        "hold_down_needed_n": largest,
        "held": bool(largest <= securing.lock_force_n if securing.deck_lock else largest == 0.0),
    }
