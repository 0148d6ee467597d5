"""The visibility safety filter block (60)-(66) with the thrust and tilt limits: ``U_con``
(:mod:`shipland.control.visibility`).

Variants, by camera and row set: the gimbal's or the body-fixed camera's filter, each on the
worst point's row (``safety.rows = "worst_point"``, or the filter off, with the exact limits
after it) or as the QP with a row per point (``"every_point"``, ``"commanded_attitude"``, with
the polyhedral limits as hard rows).

=================  ==========================================================================
reads              ``u_nominal``, ``d_hat`` (translational), ``q_ctrl``, ``v_a_hat`` (the
                   features and velocity the controller uses), ``q_true``, ``image_u/n``,
                   ``seen_u/n`` (camera), ``deck_motion`` (ship), ``velocity``, ``omega``
                   (the helicopter's state), ``d_tau_hat`` (attitude); body-fixed:
                   ``cam_u/n``, ``cam_points``, ``r_true``, ``r_meas``, ``virt_u/n`` (camera);
                   its update: ``torque`` (plant)
writes             ``u_applied`` (3, m/s^2; logged), ``v_a`` (3, m/s; logged), the logged
                   ``h``, ``h_dot``, ``worst_point``, ``barrier_bound``, ``barrier_lhs``,
                   ``qp_active``, ``command_limited``, ``barrier_relaxed``, ``barrier_slack``,
                   and ``target_yaw`` (1, rad)
keeps              body-fixed: the applied torque of the last step (discrete, every step),
                   for its model of ``Omega_dot``; the QP's last active set (its warm start)
=================  ==========================================================================
"""

from __future__ import annotations

import math

import numpy as np

from shipland.control.attitude import target_yaw, yaw_align_weight
from shipland.control.attitude_block import aligns_yaw
from shipland.control.limits import inner_ball, relax_toward_nominal_into, thrust_tilt_rows_into
from shipland.control.visibility import (
    MAX_LIMIT_ROWS,
    MAX_SOFT_ROWS,
    GimbalViewInputs,
    StrapdownViewInputs,
    VisibilityParams,
    VisibilityWork,
    WorstPointWork,
    filter_work,
    gimbal_filter,
    gimbal_soft_rows,
    qp_filter,
    rows_violated,
    strapdown_filter,
    strapdown_soft_rows,
)
from shipland.framework.block import Block, Check, Output, RunContext, Update
from shipland.framework.runtime import RUN_COMPLETED, RUN_TARGET_LOST
from shipland.jit import inline_kernel
from shipland.numerics.slack_qp import make_slack_work
from shipland.vision.camera_block import camera_mount
from shipland.vision.strapdown import BarrierGains


def solves_qp(rows: str) -> bool:
    """Whether the filter's row set (``controller.safety.rows``) is solved by the QP with a
    row per point (``every_point``, ``commanded_attitude``) rather than projected onto the
    worst point's row."""
    return rows in ("every_point", "commanded_attitude")


def polyhedral_limits(cfg) -> tuple[np.ndarray, np.ndarray]:
    """Hard rows ``A U <= b`` (m/s^2) of the QP filter: a polyhedron inside the thrust ball
    ``||U|| <= T_max / m`` and the tilt cone of ``limits.max_tilt_deg``
    (:func:`shipland.control.limits.thrust_tilt_rows_into`); no rows unless the QP filter
    (``safety.rows = "every_point"`` or ``"commanded_attitude"``) and ``limits.limit_command``
    are both on."""
    limits = cfg.controller.limits
    if not (limits.limit_command and solves_qp(cfg.controller.safety.rows)):
        return np.zeros((0, 3)), np.zeros(0)
    count = limits.polytope_azimuths * (1 + limits.polytope_elevations)
    rows, bounds = np.zeros((count, 3)), np.zeros(count)
    thrust_tilt_rows_into(cfg.helicopter.thrust_max_n / cfg.helicopter.mass_kg,
                          math.tan(math.radians(limits.max_tilt_deg)), limits.polytope_azimuths,
                          limits.polytope_elevations, rows, bounds, 0)
    return rows, bounds


def visibility_params(cfg, context: RunContext) -> VisibilityParams:
    cam, safety, limits, heli = cfg.camera, cfg.controller.safety, cfg.controller.limits, \
        cfg.helicopter
    rows, bounds = polyhedral_limits(cfg)
    return VisibilityParams(
        enabled=safety.enabled,
        gains=BarrierGains(safety.k1, safety.k2),
        margin_m=safety.margin_m,
        every_point=solves_qp(safety.rows),
        commanded_attitude=safety.rows == "commanded_attitude",
        angle_margin_rad=math.radians(safety.angle_margin_deg),
        preview_s=safety.preview_s,
        slack_weight=safety.slack_weight,
        per_row_slack=safety.slack == "per_row",
        nominal_length=safety.nominal_length,
        strapdown=cam.model == "strapdown",
        mount=camera_mount(cfg),
        fov_radius_m=cam.fov_radius_m,
        fov_rectangle=cam.fov_shape == "rectangle",
        fov_half_widths_m=np.asarray(cam.fov_half_widths_m, dtype=np.float64).copy(),
        sampled=cam.frame_rate_hz is not None,
        limit_command=limits.limit_command,
        max_tilt_tan=math.tan(math.radians(limits.max_tilt_deg)),
        limit_rows=rows,
        limit_bounds=bounds,
        limit_ball=inner_ball(rows, bounds),
        thrust_max_n=heli.thrust_max_n,
        mass_kg=heli.mass_kg,
        gravity_mps2=heli.gravity_mps2,
        inertia_kgm2=np.asarray(heli.inertia_kgm2, dtype=np.float64).copy(),
        align_yaw=aligns_yaw(cfg),
        yaw_align_depths_m=np.asarray(cfg.controller.attitude.yaw_align_depths_m,
                                      dtype=np.float64).copy(),
        stop_when_target_lost=cam.stop_when_target_lost,
    )


def visibility_work(params: VisibilityParams, out) -> VisibilityWork | WorstPointWork:
    """The QP filter's :class:`VisibilityWork`, or the worst point's :class:`WorstPointWork`
    (``params.every_point`` false, or the filter off)."""
    outputs = (out("u_applied", 3), out("v_a", 3), out("h", 1), out("h_dot", 1),
               out("worst_point", 1), out("barrier_bound", 1), out("barrier_lhs", 1),
               out("qp_active", 1), out("command_limited", 1), out("barrier_relaxed", 1),
               out("barrier_slack", 1), out("target_yaw", 1))
    rows = (np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((2, 3)),
            np.zeros(2))
    qp = filter_work(MAX_SOFT_ROWS, MAX_LIMIT_ROWS)
    if not (params.enabled and params.every_point):
        return WorstPointWork(*outputs, *rows, qp)
    return VisibilityWork(*outputs, *rows, np.zeros((MAX_SOFT_ROWS, 3)), np.zeros(MAX_SOFT_ROWS),
                          qp, make_slack_work(MAX_SOFT_ROWS, MAX_LIMIT_ROWS),
                          np.zeros(MAX_SOFT_ROWS), np.zeros(3))


@inline_kernel
def _relative_velocity(velocity, deck_motion, work) -> None:
    for i in range(3):
        work.v_a[i] = velocity[i] - deck_motion[3 + i]


@inline_kernel
def _limits_after(params, inp, work, bound, relaxed):
    """Without the QP: the exact thrust and tilt limits after the filter (the hard limits win
    over the barrier, and say so). Returns ``(limited, relaxed)``."""
    limited = False
    if params.limit_command:
        limited = relax_toward_nominal_into(inp.u_nominal, work.u_applied,
                                            params.thrust_max_n / params.mass_kg,
                                            params.max_tilt_tan)
        if limited and params.enabled:
            relaxed = relaxed or rows_violated(params, work, bound)
    return limited, relaxed


@inline_kernel
def _log(work, worst, h, h_true_dot, bound, lhs, qp_active, limited, relaxed, slack) -> None:
    work.worst_point[0] = worst
    work.h[0] = h
    work.h_dot[0] = h_true_dot
    work.barrier_bound[0] = bound
    work.barrier_lhs[0] = lhs
    work.qp_active[0] = 1.0 if qp_active else 0.0
    work.command_limited[0] = 1.0 if limited else 0.0
    work.barrier_relaxed[0] = 1.0 if relaxed else 0.0
    work.barrier_slack[0] = slack


@inline_kernel
def gimbal_visibility_output(u_nominal, q_ctrl, q_true, image_u, image_n, seen_u, seen_n,
                             v_a_hat, d_hat, velocity, deck_motion, params, work) -> None:
    """The gimbal camera's filter on the worst point's row (or off), then the exact limits."""
    inp = GimbalViewInputs(u_nominal, q_ctrl, q_true, image_u, image_n, seen_u, seen_n,
                           v_a_hat, d_hat)
    _relative_velocity(velocity, deck_motion, work)
    worst, h, h_true_dot, bound, lhs, qp_active, relaxed = gimbal_filter(params, inp, work)
    limited, relaxed = _limits_after(params, inp, work, bound, relaxed)
    _log(work, worst, h, h_true_dot, bound, lhs, qp_active, limited, relaxed, 0.0)


@inline_kernel
def gimbal_qp_visibility_output(u_nominal, q_ctrl, q_true, image_u, image_n, seen_u, seen_n,
                                v_a_hat, d_hat, velocity, deck_motion, params, work) -> None:
    """The gimbal camera's QP filter: a row per point, the limits as hard rows."""
    inp = GimbalViewInputs(u_nominal, q_ctrl, q_true, image_u, image_n, seen_u, seen_n,
                           v_a_hat, d_hat)
    _relative_velocity(velocity, deck_motion, work)
    worst, h, h_true_dot, bound, lhs, qp_active, relaxed = gimbal_filter(params, inp, work)
    n_soft = gimbal_soft_rows(params, inp, work)
    bound, lhs, qp_active, limited, relaxed, slack = qp_filter(params, inp, work, n_soft)
    _log(work, worst, h, h_true_dot, bound, lhs, qp_active, limited, relaxed, slack)


@inline_kernel
def _target_yaw(params, inp, work) -> None:
    if params.align_yaw:  # the yaw the attitude block will command
        work.target_yaw[0] = yaw_align_weight(inp.q_ctrl[2], params.yaw_align_depths_m[0],
                                              params.yaw_align_depths_m[1]) * target_yaw(
            inp.virt_u, inp.virt_n)


@inline_kernel
def strapdown_visibility_output(u_nominal, q_ctrl, q_true, seen_u, seen_n, v_a_hat, d_hat,
                                cam_u, cam_n, cam_points, r_true, r_meas, virt_u, virt_n,
                                velocity, deck_motion, omega, d_tau_hat, params,
                                work) -> None:
    """The body-fixed camera's filter on the worst point's rows (or off), then the exact
    limits."""
    inp = StrapdownViewInputs(u_nominal, q_ctrl, q_true, seen_u, seen_n, v_a_hat, d_hat, cam_u,
                              cam_n, cam_points, r_true, r_meas, virt_u, virt_n)
    _relative_velocity(velocity, deck_motion, work)
    _target_yaw(params, inp, work)
    worst, h, h_true_dot, bound, lhs, qp_active, relaxed = strapdown_filter(
        params, inp, work, omega, d_tau_hat)
    limited, relaxed = _limits_after(params, inp, work, bound, relaxed)
    _log(work, worst, h, h_true_dot, bound, lhs, qp_active, limited, relaxed, 0.0)


@inline_kernel
def strapdown_qp_visibility_output(u_nominal, q_ctrl, q_true, seen_u, seen_n, v_a_hat, d_hat,
                                   cam_u, cam_n, cam_points, r_true, r_meas, virt_u, virt_n,
                                   velocity, deck_motion, omega, d_tau_hat, params,
                                   work) -> None:
    """The body-fixed camera's QP filter: a row per point (or at the commanded attitude), the
    limits as hard rows."""
    inp = StrapdownViewInputs(u_nominal, q_ctrl, q_true, seen_u, seen_n, v_a_hat, d_hat, cam_u,
                              cam_n, cam_points, r_true, r_meas, virt_u, virt_n)
    _relative_velocity(velocity, deck_motion, work)
    _target_yaw(params, inp, work)
    worst, h, h_true_dot, bound, lhs, qp_active, relaxed = strapdown_filter(
        params, inp, work, omega, d_tau_hat)
    n_soft = strapdown_soft_rows(params, inp, work, omega)
    bound, lhs, qp_active, limited, relaxed, slack = qp_filter(params, inp, work, n_soft)
    _log(work, worst, h, h_true_dot, bound, lhs, qp_active, limited, relaxed, slack)


@inline_kernel
def hold_torque(torque, work) -> None:
    """After each step: the applied torque, the model's input at the next step."""
    for i in range(3):
        work.torque_held[i] = torque[i]


@inline_kernel
def target_lost(h, params) -> int:
    """``camera.stop_when_target_lost``: a point outside the view (``h < 0``) ends the run."""
    return RUN_TARGET_LOST if params.stop_when_target_lost and h[0] < 0.0 else RUN_COMPLETED


_OUTPUTS = (Output("u_applied", 3, log="u_applied"), Output("v_a", 3, log="v_a"),
            Output("h", 1, log="h"), Output("h_dot", 1, log="h_dot"),
            Output("worst_point", 1, log="worst_point"),
            Output("barrier_bound", 1, log="barrier_bound"),
            Output("barrier_lhs", 1, log="barrier_lhs"),
            Output("qp_active", 1, log="qp_active"),
            Output("command_limited", 1, log="command_limited"),
            Output("barrier_relaxed", 1, log="barrier_relaxed"),
            Output("barrier_slack", 1, log="barrier_slack"), Output("target_yaw", 1))


def _block(strapdown: bool, qp: bool) -> Block:
    camera = "body-fixed" if strapdown else "gimbal"
    output = {(False, False): gimbal_visibility_output, (False, True): gimbal_qp_visibility_output,
              (True, False): strapdown_visibility_output,
              (True, True): strapdown_qp_visibility_output}[(strapdown, qp)]
    return Block(
        name="visibility", variant=f"{camera}, {'QP, a row per point' if qp else 'worst point'}",
        summary="visibility safety filter (60)-(66) and the thrust and tilt limits",
        make_params=visibility_params, make_work=visibility_work, outputs=_OUTPUTS,
        output=output, checks=(Check(target_lost, order=4),),
        updates=(Update(hold_torque, when="step_outputs"),) if strapdown else (),
        discrete=(("torque_held",) if strapdown else ()) + (("qp",) if qp else ()))


VISIBILITY_BLOCKS = {(s, q): _block(s, q) for s in (False, True) for q in (False, True)}


def visibility_block(cfg) -> Block:
    safety = cfg.controller.safety
    return VISIBILITY_BLOCKS[(cfg.camera.model == "strapdown",
                              safety.enabled and solves_qp(safety.rows))]
