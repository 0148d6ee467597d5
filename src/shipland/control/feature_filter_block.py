"""The feature filter block: the features the controller and the observer use, ``q_ctrl``: the
measured ones (the paper), or their first-order low-pass of time constant
``camera.feature_filter_time_constant_s`` (improved).

=================  ==========================================================================
reads              ``q_meas`` (camera)
writes             ``q_ctrl`` (3, m; logged ``feature_control`` unless a latency compensation
                   supersedes it)
keeps              ``feature_filtered`` (3, m; continuous)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.framework.block import Block, Output, RunContext
from shipland.framework.fields import Field
from shipland.jit import inline_kernel

#: State of the low-pass on the measured features (a slice of the packed state).
FEATURE_FILTER_STATE = (
    Field("feature_filtered", 3, "m", "low-passed features (improved profile; unused in paper)"),
)


class FeatureFilterParams(NamedTuple):
    time_constant_s: float  # camera.feature_filter_time_constant_s (0: no low-pass)


class FeatureFilterWork(NamedTuple):
    q_ctrl: np.ndarray  # (3,) m


def feature_filter_params(cfg, context: RunContext) -> FeatureFilterParams:
    return FeatureFilterParams(cfg.camera.feature_filter_time_constant_s)


def feature_filter_work(params: FeatureFilterParams, out) -> FeatureFilterWork:
    return FeatureFilterWork(out("q_ctrl", 3))


@inline_kernel
def feature_filter_output(x, xdot, q_meas, params, work) -> None:
    """``q_ctrl``: the low-passed features (``x``) and the filter's rate, or the measured
    features when the time constant is 0."""
    if params.time_constant_s > 0.0:
        for i in range(3):
            work.q_ctrl[i] = x[i]
            xdot[i] = (q_meas[i] - x[i]) / params.time_constant_s
    else:
        for i in range(3):
            work.q_ctrl[i] = q_meas[i]
            xdot[i] = 0.0


FEATURE_FILTER = Block(
    name="feature_filter", variant="first-order low-pass (or none)",
    summary="the features the controller uses: measured, or low-passed",
    make_params=feature_filter_params, make_work=feature_filter_work,
    state=FEATURE_FILTER_STATE, outputs=(Output("q_ctrl", 3, log="feature_control"),),
    output=feature_filter_output)
