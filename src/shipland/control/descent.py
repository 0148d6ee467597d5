"""Gated final descent (improved profile): the height set-point ``q_d,z`` of the features.

The paper regulates ``q`` to a fixed ``q_d = [0, 0, z*]`` from the start, so the helicopter
descends while it is still far off to the side; the target then drifts to the edge of the image
(Fig. 12) and the gear may meet the deck off centre. Here ``q_d,z`` starts at the initial height
and comes down at ``rate * gate`` with ``gate = max(0, 1 - (e_h / r_gate)^2)`` of the horizontal
feature error ``e_h`` (m), i.e. only while aligned, to ``z* - overshoot`` below the deck, so that
the gear really touches down.
"""

from __future__ import annotations

from shipland.jit import kernel


@kernel
def descent_rate(horizontal_error_m: float, height_ref_m: float, desired_depth_m: float,
                 gate_radius_m: float, rate_mps: float, overshoot_m: float) -> float:
    """Rate of descent (m/s, >= 0) of the height set-point ``q_d,z`` (m)."""
    if height_ref_m <= desired_depth_m - overshoot_m:
        return 0.0
    ratio = horizontal_error_m / gate_radius_m
    gate = 1.0 - ratio * ratio
    if gate <= 0.0:
        return 0.0
    return rate_mps * gate
