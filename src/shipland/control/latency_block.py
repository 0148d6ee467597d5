"""The latency compensation block (:mod:`shipland.control.latency`): the observer has estimated
the frames' time; the features the controller uses and the velocity the filter uses are carried
over the camera's latency to now. In the diagram only with ``camera.latency_compensation`` and a
latency of a step or more.

=================  ==========================================================================
reads              ``q_ctrl`` (feature filter), ``v_a_hat`` (observer); its updates:
                   ``u_observer`` (observer), ``d_hat`` (translational)
writes             ``q_ctrl`` (3, m; logged ``feature_control``) and ``v_a_hat`` (3, m/s;
                   logged), superseding the ones it read for the blocks after it;
                   ``u_delayed``, ``d_delayed`` (3 each, m/s^2: the observer's inputs of one
                   latency ago)
keeps              the ring of the observer's inputs of the last ``L + 1`` steps (discrete,
                   every step: its window before the step, the step's inputs after it)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.control.latency import (
    latency_window_into,
    make_input_ring,
    predict_over_latency_into,
    record_input,
)
from shipland.framework.block import Block, Output, RunContext, Update
from shipland.framework.runtime import steps_of
from shipland.jit import inline_kernel


class LatencyParams(NamedTuple):
    latency_steps: int  # the latency in steps: a frame is used this many steps after capture
    compensated_latency_s: float  # latency_steps * dt (s)
    gravity_mps2: float


class LatencyWork(NamedTuple):
    q_ctrl: np.ndarray  # (3,) m, carried to now
    v_a_hat: np.ndarray  # (3,) m/s, carried to now
    u_delayed: np.ndarray  # (3,) m/s^2
    d_delayed: np.ndarray  # (3,)
    latency_dq: np.ndarray  # (3,) m: the predicted displacement terms over the latency
    latency_dv: np.ndarray  # (3,) m/s
    ring: np.ndarray  # (L + 1, 6)


def latency_params(cfg, context: RunContext) -> LatencyParams:
    steps = steps_of(cfg.camera.latency_s, cfg.simulation.dt_s)
    return LatencyParams(steps, steps * cfg.simulation.dt_s, cfg.helicopter.gravity_mps2)


def latency_work(params: LatencyParams, out) -> LatencyWork:
    return LatencyWork(out("q_ctrl", 3), out("v_a_hat", 3), out("u_delayed", 3),
                       out("d_delayed", 3), np.zeros(3), np.zeros(3),
                       make_input_ring(params.latency_steps, params.gravity_mps2))


@inline_kernel
def latency_output(q_ctrl, v_a_hat, params, work) -> None:
    """Features (m) and velocity (m/s) of the frames' time carried over the latency to now."""
    predict_over_latency_into(q_ctrl, v_a_hat, params.compensated_latency_s, work.latency_dq,
                              work.latency_dv, work.q_ctrl, work.v_a_hat)


@inline_kernel
def latency_window(step, dt, params, work) -> None:
    """Before the step: the observer's inputs of then, and the prediction since."""
    latency_window_into(work.ring, step, dt, params.gravity_mps2, work.u_delayed,
                        work.d_delayed, work.latency_dq, work.latency_dv)


@inline_kernel
def latency_record(step, u_observer, d_hat, work) -> None:
    """After the step's evaluation: its inputs, for the window of the steps to come."""
    record_input(work.ring, step, u_observer, d_hat)


LATENCY = Block(
    name="latency", variant="prediction over the latency",
    summary="features and velocity carried over the camera's latency to now",
    make_params=latency_params, make_work=latency_work,
    outputs=(Output("q_ctrl", 3, log="feature_control"), Output("v_a_hat", 3, log="v_a_hat"),
             Output("u_delayed", 3), Output("d_delayed", 3)),
    output=latency_output,
    updates=(Update(latency_window, when="step_start"),
             Update(latency_record, when="step_outputs")), discrete=("ring",))
