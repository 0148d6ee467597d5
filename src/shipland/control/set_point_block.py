"""The set-point block: ``q_d`` (m), fixed (the paper) or the gated descent of its height
(improved, :mod:`shipland.control.descent`); while a rendered camera waves off (``wave_off``)
the reference climbs at ``camera.rendered.wave_off_climb_rate_mps`` to
``camera.rendered.wave_off_height_m`` (a step to it without the gated descent), and the descent
starts again from where it is when the target is found. With the recovery manager
(``recovery_mode`` 1, :mod:`shipland.control.recovery_block`) the reference holds the hover
height ``z* + recovery.hover_height_m``: from above it comes down by the gated descent's rate, no
faster than ``rate_gain`` times the height left; from below it climbs at
``recovery.climb_rate_mps``, no faster than ``rate_gain`` times the height left (a wave-off).
Without the gated descent (the paper's profile) ``q_d`` steps to the hover height and, when
the manager releases it, back to ``z*``. With the inertial hold (``recovery.hold``) the hover
height is the manager's ``hold_ref``, which moves with the forecast heave: the reference follows
its rate and converges to it as above; closer to the deck than the hover height (a wave-off),
it climbs from the deck at least as the deck hold does.

=================  ==========================================================================
reads              ``q_ctrl`` (the features the controller uses), ``wave_off`` (camera; none
                   without a rendered camera), ``recovery_mode`` (the recovery manager's held
                   mode; none without it: descend), ``hold_ref`` (its inertial hold's gear
                   height, rate and time; none without it)
writes             ``q_d`` (3, m; logged), ``set_point_accel`` (1, m/s^2: the set-point's
                   vertical acceleration to feed forward; 0 without ``descent.feed_forward``)
keeps              ``descent_ref`` (1, m; continuous)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.control.descent import DESCENT_STATE, descent_acceleration, descent_rate
from shipland.control.recovery import hover_ceiling_m
from shipland.framework.block import Block, Output, RunContext
from shipland.jit import inline_kernel


class SetPointParams(NamedTuple):
    """``controller.descent`` with the final set-point and the wave-off of a rendered
    camera."""

    q_d: np.ndarray  # (3,) m, [0, 0, z*]
    desired_depth_m: float
    enabled: bool
    gate_min_m: float
    gate_slope: float
    rate_min_mps: float
    rate_max_mps: float
    rate_gain: float
    overshoot_m: float
    commit_height_m: float
    feed_forward: bool
    wave_off_height_m: float  # feature height q_d z of a wave-off (rendered perception)
    wave_off_climb_rate_mps: float  # rate of its set-point's climb (m/s)
    hover_ref_m: float  # q_d z of the recovery manager's hover: z* + recovery.hover_height_m
    hover_climb_rate_mps: float  # recovery.climb_rate_mps
    hold_inertial: bool  # recovery.hold == "inertial": the hover height is hold_ref's
    hold_ceiling_ref_m: float  # q_d z of its highest: z* + the hold's ceiling (inf: none)


class SetPointWork(NamedTuple):
    q_d: np.ndarray  # (3,) m
    set_point_accel: np.ndarray  # (1,) m/s^2
    wave_off: np.ndarray  # (1,) no wave-off without a rendered camera
    recovery_mode: np.ndarray  # (1,) without the recovery manager: 0, descend
    hold_ref: np.ndarray  # (3,) without the recovery manager: unused


def set_point_params(cfg, context: RunContext) -> SetPointParams:
    d = cfg.controller.descent
    cam = cfg.camera
    return SetPointParams(
        q_d=np.array([0.0, 0.0, cam.desired_depth_m]),
        desired_depth_m=cam.desired_depth_m,
        enabled=d.enabled, gate_min_m=d.gate_min_m, gate_slope=d.gate_slope,
        rate_min_mps=d.rate_min_mps, rate_max_mps=d.rate_max_mps, rate_gain=d.rate_gain,
        overshoot_m=d.overshoot_m, commit_height_m=d.commit_height_m,
        feed_forward=d.feed_forward,
        wave_off_height_m=cam.rendered.wave_off_height_m,
        wave_off_climb_rate_mps=cam.rendered.wave_off_climb_rate_mps,
        hover_ref_m=cam.desired_depth_m + cfg.recovery.hover_height_m,
        hover_climb_rate_mps=cfg.recovery.climb_rate_mps,
        hold_inertial=cfg.recovery.enabled and cfg.recovery.hold == "inertial",
        hold_ceiling_ref_m=cam.desired_depth_m + hover_ceiling_m(cfg),
    )


def set_point_work(params: SetPointParams, out) -> SetPointWork:
    return SetPointWork(out("q_d", 3), out("set_point_accel", 1), np.zeros(1), np.zeros(1),
                        np.zeros(3))


@inline_kernel
def _rate_to_hover(reference, hover_ref, q_ctrl, params) -> float:
    """The rate (m/s) at which the reference ``q_d z`` moves to the hover's ``hover_ref`` (m):
    it climbs at ``recovery.climb_rate_mps``, or comes down by the gated descent's rate, no
    faster than ``rate_gain`` times the height left."""
    left = hover_ref - reference
    if left >= 0.0:  # climb to it
        return min(params.hover_climb_rate_mps, params.rate_gain * left)
    rate = descent_rate(  # come down to it by the gated descent
        np.sqrt(q_ctrl[0] ** 2 + q_ctrl[1] ** 2), q_ctrl[2], reference,
        params.desired_depth_m, params.gate_min_m, params.gate_slope,
        params.rate_min_mps, params.rate_max_mps, params.rate_gain,
        params.overshoot_m, params.commit_height_m)
    return -min(rate, -params.rate_gain * left)


@inline_kernel
def set_point_output(tau, x, xdot, q_ctrl, wave_off, recovery_mode, hold_ref, params,
                     work) -> None:
    """``q_d`` and the descent reference's rate (module docstring)."""
    q_d = work.q_d
    q_d[0] = params.q_d[0]
    q_d[1] = params.q_d[1]
    set_point_accel = 0.0
    if recovery_mode[0] > 0.5 and params.hold_inertial and not wave_off[0] > 0.0:
        # the inertial hold: its reference moves at the hold's rate and converges to it
        target = params.desired_depth_m + hold_ref[0] + hold_ref[1] * (tau - hold_ref[2])
        hold_rate = hold_ref[1]
        if target > params.hold_ceiling_ref_m:  # extrapolated past its ceiling: held there
            target = params.hold_ceiling_ref_m
            hold_rate = 0.0
        if not params.enabled:
            q_d[2] = target
            xdot[0] = 0.0
        else:
            q_d[2] = x[0]
            xdot[0] = hold_rate + _rate_to_hover(x[0], target, q_ctrl, params)
            if x[0] < params.hover_ref_m:  # closer than the hover height (a wave-off): it
                # climbs from the deck at least as the deck hold does, never towards it
                xdot[0] = max(xdot[0], _rate_to_hover(x[0], params.hover_ref_m, q_ctrl, params))
    elif recovery_mode[0] > 0.5 and not params.enabled and not wave_off[0] > 0.0:
        q_d[2] = params.hover_ref_m  # the hover without a descent reference: a step to it
        xdot[0] = 0.0
    elif recovery_mode[0] > 0.5 and not wave_off[0] > 0.0:  # hold the hover height
        q_d[2] = x[0]
        xdot[0] = _rate_to_hover(x[0], params.hover_ref_m, q_ctrl, params)
    elif wave_off[0] > 0.0 and params.enabled:  # the target is lost: climb at a rate
        q_d[2] = x[0]
        xdot[0] = (params.wave_off_climb_rate_mps if x[0] < params.wave_off_height_m else 0.0)
    elif wave_off[0] > 0.0:  # no descent reference to ramp: the set-point steps up
        q_d[2] = params.wave_off_height_m
        xdot[0] = 0.0
    elif params.enabled:
        q_d[2] = x[0]
        rate = descent_rate(
            np.sqrt(q_ctrl[0] ** 2 + q_ctrl[1] ** 2), q_ctrl[2], x[0],
            params.desired_depth_m, params.gate_min_m, params.gate_slope,
            params.rate_min_mps, params.rate_max_mps, params.rate_gain,
            params.overshoot_m, params.commit_height_m)
        xdot[0] = -rate
        if params.feed_forward:
            set_point_accel = descent_acceleration(
                rate, x[0], params.desired_depth_m, params.rate_min_mps,
                params.rate_max_mps, params.rate_gain)
    else:
        q_d[2] = params.q_d[2]
        xdot[0] = 0.0
    work.set_point_accel[0] = set_point_accel


SET_POINT = Block(
    name="set_point", variant="fixed or gated descent",
    summary="the feature set-point q_d: fixed, or the gated descent of its height",
    make_params=set_point_params, make_work=set_point_work, state=DESCENT_STATE,
    outputs=(Output("q_d", 3, log="q_d"), Output("set_point_accel", 1)),
    output=set_point_output, optional=("wave_off", "recovery_mode", "hold_ref"))
