"""The contact block: the landing gear's height above the deck plane and the touchdown that
ends a run (:mod:`shipland.dynamics.contact`; evaluated in logged evaluations).

=================  ==========================================================================
reads              ``position``, ``quaternion`` (the helicopter's state), ``r_ship``,
                   ``deck_motion`` (ship)
writes             ``gear_height`` (1, m; logged)
keeps              the gear's height at the last step (discrete, every step), for the crossing
ends a run         the gear meets the deck (a crossing of zero height from above), with
                   ``simulation.stop_at_contact`` (the profile's rule)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.dynamics.contact import gear_height, touched_down
from shipland.framework.block import Block, Check, Output, RunContext, Update
from shipland.framework.runtime import RUN_COMPLETED, RUN_LANDED
from shipland.jit import inline_kernel


class ContactParams(NamedTuple):
    desired_depth_m: float  # z*: the gear is this far below the camera along the body z axis
    stop_at_contact: bool


class ContactWork(NamedTuple):
    gear_height: np.ndarray  # (1,) m
    gear_prev: np.ndarray  # (1,) m, -inf at first: contact needs a crossing from above


def contact_params(cfg, context: RunContext) -> ContactParams:
    return ContactParams(cfg.camera.desired_depth_m, bool(context.stop_at_contact))


def contact_work(params: ContactParams, out) -> ContactWork:
    return ContactWork(out("gear_height", 1), np.full(1, -np.inf))


@inline_kernel
def contact_output(position, quaternion, r_ship, deck_motion, params, work) -> None:
    work.gear_height[0] = gear_height(position, quaternion, params.desired_depth_m, r_ship,
                                      deck_motion[0:3])


@inline_kernel
def landed(params, work) -> int:
    if params.stop_at_contact and touched_down(work.gear_prev[0], work.gear_height[0]):
        return RUN_LANDED
    return RUN_COMPLETED


@inline_kernel
def keep_gear_height(work) -> None:
    work.gear_prev[0] = work.gear_height[0]


CONTACT = Block(
    name="contact", variant="gear on the deck plane",
    summary="the landing gear's height above the deck and the touchdown crossing",
    make_params=contact_params, make_work=contact_work,
    outputs=(Output("gear_height", 1, log="gear_height"),), output=contact_output,
    checks=(Check(landed, order=5),),
    updates=(Update(keep_gear_height, when="step_outputs"),), discrete=("gear_prev",))
