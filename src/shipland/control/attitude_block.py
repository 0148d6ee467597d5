"""The attitude block (46)-(53): the commanded attitude extracted from ``U_con`` (46) (turned by
the target's yaw for a rectangular body-fixed sensor), the command filter (49), the desired
rates (47)-(48), the attitude error (50), the sliding-mode torque (52) and the adaptive bound
(53).

=================  ==========================================================================
reads              ``u_applied`` (visibility filter), ``target_yaw``, ``q_meas_att``
                   (camera), ``omega`` (the helicopter's state)
writes             ``q_c`` (4; logged ``quaternion_cmd``), ``omega_c`` (3, rad/s; logged
                   ``omega_cmd``), ``torque_demand`` (3, N m; logged), ``r_measured`` (3, 3:
                   R(Q measured))
keeps              ``filter_x1``, ``filter_x2`` (4 each), ``d_tau_hat`` (3, N m) (continuous)
=================  ==========================================================================
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shipland.control.attitude import (
    ATTITUDE_STATE,
    adaptive_bound_rate_into,
    attitude_error_into,
    attitude_torque_into,
    clip_into,
    command_attitude_into,
    command_filter_rate_into,
    desired_rates_into,
    yaw_command_into,
)
from shipland.framework.block import Block, Output, RunContext
from shipland.jit import inline_kernel
from shipland.numerics.arrays import put


class AttitudeParams(NamedTuple):
    """``controller.attitude``: command filter (49), control (52), adaptive law (53)."""

    filter_damping: float
    filter_frequency_radps: float
    beta: float
    gamma: float
    k_s: float
    k_d: float
    varpi: float
    track_filtered_command: bool
    filter_acceleration_limit: float  # bound on |X2_dot| of (49), 1/s^2 (inf: none)
    align_yaw: bool  # yaw_command "align_sensor" with a rectangular body-fixed sensor
    inertia_kgm2: np.ndarray  # (3,) diagonal of J


class AttitudeWork(NamedTuple):
    q_c: np.ndarray  # (4,) Q_c of (46)
    omega_c: np.ndarray  # (3,) rad/s
    torque_demand: np.ndarray  # (3,) N m
    r_measured: np.ndarray  # (3, 3) R(Q measured)
    q_c_ddot: np.ndarray  # (4,)
    g_c: np.ndarray  # (4, 3)
    g_c_dot: np.ndarray  # (4, 3)
    omega_c_dot: np.ndarray  # (3,)
    q_e: np.ndarray  # (4,)
    r_c: np.ndarray  # (3, 3)
    r_e: np.ndarray  # (3, 3)
    s2: np.ndarray  # (3,)
    s2_tanh: np.ndarray  # (3,) Tanh(s2 / varpi) of (52), (53)
    q_c_used: np.ndarray  # (4,) attitude command the attitude loop tracks
    target_yaw: np.ndarray  # (1,) no target yaw without a filter that computes it


def aligns_yaw(cfg) -> bool:
    """Whether the attitude command turns a rectangular body-fixed sensor's sides along the
    target's edges (``attitude.yaw_command = "align_sensor"``)."""
    return (cfg.controller.attitude.yaw_command == "align_sensor"
            and cfg.camera.model == "strapdown" and cfg.camera.fov_shape == "rectangle")


def attitude_params(cfg, context: RunContext) -> AttitudeParams:
    a = cfg.controller.attitude
    return AttitudeParams(
        filter_damping=a.filter_damping, filter_frequency_radps=a.filter_frequency_radps,
        beta=a.beta, gamma=a.gamma, k_s=a.k_s, k_d=a.k_d, varpi=a.varpi,
        track_filtered_command=a.track_filtered_command,
        filter_acceleration_limit=(math.inf if a.filter_acceleration_limit is None
                                   else a.filter_acceleration_limit),
        align_yaw=aligns_yaw(cfg),
        inertia_kgm2=np.asarray(cfg.helicopter.inertia_kgm2, dtype=np.float64).copy(),
    )


def attitude_work(params: AttitudeParams, out) -> AttitudeWork:
    return AttitudeWork(
        out("q_c", 4), out("omega_c", 3), out("torque_demand", 3), out("r_measured", (3, 3)),
        np.zeros(4), np.zeros((4, 3)), np.zeros((4, 3)), np.zeros(3), np.zeros(4),
        np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3), np.zeros(4), np.zeros(1))


@inline_kernel
def attitude_output(x, u_applied, target_yaw, q_meas_att, omega, params, work) -> None:
    """Extraction (46) of ``Q_c`` from ``U_con``, command filter (49), desired rates
    (47)-(48), attitude error (50) and the torque demand (52) (N m)."""
    filter_x1 = x[0:4]
    filter_x2 = x[4:8]
    d_tau_hat = x[8:11]
    command_attitude_into(u_applied, work.q_c)
    if params.align_yaw:  # a rectangular sensor's sides along the target's edges
        yaw_command_into(work.q_c, target_yaw[0])
    command_filter_rate_into(filter_x1, filter_x2, work.q_c, params.filter_damping,
                             params.filter_frequency_radps, work.q_c_ddot)
    if params.filter_acceleration_limit < np.inf:  # (49) with X2_dot bounded
        clip_into(work.q_c_ddot, params.filter_acceleration_limit)
    if params.track_filtered_command:  # track X1 (normalised), whose rates are X2 and X2_dot
        norm_x1 = np.sqrt(filter_x1[0] ** 2 + filter_x1[1] ** 2 + filter_x1[2] ** 2
                          + filter_x1[3] ** 2)
        for i in range(4):
            work.q_c_used[i] = filter_x1[i] / norm_x1
    else:
        for i in range(4):
            work.q_c_used[i] = work.q_c[i]
    desired_rates_into(work.q_c_used, filter_x2, work.q_c_ddot, work.g_c, work.g_c_dot,
                       work.omega_c, work.omega_c_dot)
    attitude_error_into(work.q_c_used, q_meas_att, work.r_measured, work.r_c, work.q_e,
                        work.r_e)
    attitude_torque_into(work.q_e, work.r_e, omega, work.omega_c, work.omega_c_dot, d_tau_hat,
                         params.inertia_kgm2, params.beta, params.k_s, params.varpi,
                         work.torque_demand, work.s2, work.s2_tanh)


@inline_kernel
def attitude_rates(x, xdot, params, work) -> None:
    """Derivatives of the command filter (49) and of the adaptive torque bound (53)."""
    filter_x2 = x[4:8]
    d_tau_hat = x[8:11]
    put(xdot, 0, filter_x2)
    put(xdot, 4, work.q_c_ddot)
    adaptive_bound_rate_into(work.s2, work.s2_tanh, d_tau_hat, params.gamma, params.beta,
                             params.k_d, xdot[8:11])


ATTITUDE = Block(
    name="attitude", variant="(46)-(53)",
    summary="attitude extraction (46), command filter (49), adaptive attitude control (52)-(53)",
    make_params=attitude_params, make_work=attitude_work, state=ATTITUDE_STATE,
    state_outputs={"d_tau_hat": "d_tau_hat"},
    outputs=(Output("q_c", 4, log="quaternion_cmd"), Output("omega_c", 3, log="omega_cmd"),
             Output("torque_demand", 3, log="torque_demand"), Output("r_measured", 9)),
    output=attitude_output, rates=attitude_rates, optional=("target_yaw",))
