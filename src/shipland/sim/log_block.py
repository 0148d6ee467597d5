"""The log block: the logged signals that no block computes for itself (evaluated in logged
evaluations only): the time, the true feature error and the true lumped uncertainty.

=================  ==========================================================================
reads              ``q_true`` (camera), ``deck_motion`` (ship), ``d_t`` (the disturbances)
writes             ``time`` (s), ``feature_error`` (3, m: ``q - q_d`` against the final
                   ``q_d = [0, 0, z*]``), ``d_true`` (3, m/s^2: ``D = V_t_dot - d_t``) (all
                   logged)
keeps              nothing
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.framework.block import Block, Output, RunContext
from shipland.jit import inline_kernel


class LogParams(NamedTuple):
    q_d: np.ndarray  # (3,) m, the final set-point [0, 0, z*]


class LogWork(NamedTuple):
    time: np.ndarray  # (1,) s
    feature_error: np.ndarray  # (3,) m
    d_true: np.ndarray  # (3,) m/s^2


def log_params(cfg, context: RunContext) -> LogParams:
    return LogParams(np.array([0.0, 0.0, cfg.camera.desired_depth_m]))


def log_work(params: LogParams, out) -> LogWork:
    return LogWork(out("time", 1), out("feature_error", 3), out("d_true", 3))


@inline_kernel
def log_output(tau, q_true, deck_motion, d_t, params, work) -> None:
    work.time[0] = tau
    for i in range(3):
        work.feature_error[i] = q_true[i] - params.q_d[i]
        work.d_true[i] = deck_motion[6 + i] - d_t[i]


LOG = Block(
    name="log", variant="derived signals",
    summary="time, true feature error and true lumped uncertainty D for the log",
    make_params=log_params, make_work=log_work,
    outputs=(Output("time", 1, log="time"), Output("feature_error", 3, log="feature_error"),
             Output("d_true", 3, log="d_true")),
    output=log_output)
