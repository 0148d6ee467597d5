"""Touchdown: the landing gear's height above the deck plane and the crossing that is contact.

The gear is ``z*`` (``camera.desired_depth_m``) below the camera along the body z axis; its
height is measured along the deck normal ``R_ship e3`` (positive above the deck). Contact is the
first step at which the height reaches zero from above, so a run that starts with the gear below
the deck does not count as landed at once. The integrator (stop at contact) and the metrics
(the contact record) use the same rule.
"""

from __future__ import annotations

import numpy as np

from shipland.frames.quaternion import body_z_axis
from shipland.jit import kernel


@kernel
def gear_height(position: np.ndarray, quaternion: np.ndarray, desired_depth_m: float,
                r_ship: np.ndarray, ship_position: np.ndarray) -> float:
    """Height (m) of the landing gear above the deck plane through ``ship_position`` whose
    normal is ``r_ship[:, 2]``; NED axes, so "above" is ``-normal``."""
    body_z = body_z_axis(quaternion)
    height = 0.0
    for i in range(3):
        gear_i = position[i] + desired_depth_m * body_z[i]
        height -= r_ship[i, 2] * (gear_i - ship_position[i])
    return height


@kernel
def touched_down(height_before: float, height_now: float) -> bool:
    """Contact: the gear height reached zero from above between two steps."""
    return height_now <= 0.0 < height_before


@kernel
def _first_touchdown_index(heights: np.ndarray) -> int:
    """:func:`first_touchdown` compiled; -1 for none."""
    for k in range(heights.shape[0] - 1):
        if touched_down(heights[k], heights[k + 1]):
            return k
    return -1


def first_touchdown(heights: np.ndarray) -> int | None:
    """Index ``k`` of the first logged row after which :func:`touched_down` holds between rows
    ``k`` and ``k + 1``, or None."""
    k = _first_touchdown_index(np.ascontiguousarray(heights, dtype=np.float64))
    return None if k < 0 else int(k)
