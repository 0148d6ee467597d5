"""The velocity observer block (65) [fix]: ``V_a_hat`` from the features alone, driven by the
applied command (or the thrust along the measured body axis) and ``D_hat``; or the observer
that models the feature low-pass (:mod:`shipland.control.observer`).

Its output depends on its state and the features alone, so that a camera's latency can be
compensated from it (:mod:`shipland.control.latency_block`) before the controller reads the
features. With the latency compensated, its model runs on the frames' time (the inputs of one
latency ago, from the latency block); while a rendered camera has no detection (``blind``), on
``D_hat`` as it was when the target was last seen, or on its low-pass over the frames seen
(``camera.rendered.blind_disturbance_time_constant_s``): the noise of the frames just before a
loss can leave the last ``D_hat`` at the estimator's bound.

=================  ==========================================================================
reads              output: ``q_ctrl`` (or ``q_meas``); rates: ``u_applied``, ``thrust``,
                   ``r_measured``, ``d_hat``, and where the diagram has them ``blind``
                   (camera), ``u_delayed``, ``d_delayed`` (latency)
writes             ``v_a_hat`` (3, m/s; logged unless a latency compensation supersedes it),
                   ``q_tilde`` (3, m), ``u_observer`` (3, m/s^2: the model's input)
keeps              ``q_hat``, ``v_o``, ``q_f_hat`` (3 each; continuous); ``d_seen`` (3,
                   m/s^2: ``D_hat`` when the target was last seen, or its low-pass over the
                   frames with a detection, updated at each step's outputs)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shipland.control.observer import (
    OBSERVER_STATE,
    filtered_observer_gains,
    filtered_observer_rates_into,
    observer_rates_into,
    velocity_estimate_into,
)
from shipland.framework.block import Block, Output, RunContext, Update
from shipland.framework.runtime import steps_of
from shipland.jit import inline_kernel
from shipland.numerics.arrays import put


class ObserverParams(NamedTuple):
    """``controller.observer``: (65) or its filter-aware model."""

    lambda1: float
    lambda2: float
    filtered_features: bool  # the observer reads q_ctrl (else q_meas)
    measured_thrust_direction: bool  # model input along the measured body axis
    models_feature_filter: bool  # filter-aware observer (needs the feature low-pass)
    gains: np.ndarray  # (3,) l_f (1/s), l_q (1/s), l_v (1/s^2) of that observer
    time_constant_s: float  # the feature low-pass's
    mass_kg: float
    gravity_mps2: float
    sampled: bool  # a sampled camera: D_hat kept for blind frames
    seen_gain: float  # dt / its time constant: D_hat low-passed for blind frames (0: the last)
    compensate_latency: bool  # the model runs on the frames' time


class ObserverWork(NamedTuple):
    v_a_hat: np.ndarray  # (3,) m/s
    q_tilde: np.ndarray  # (3,) m
    u_observer: np.ndarray  # (3,) m/s^2
    d_seen: np.ndarray  # (3,) m/s^2
    blind: np.ndarray  # (1,) no blind frames without a rendered camera
    u_delayed: np.ndarray  # (3,) unread without a latency compensation
    d_delayed: np.ndarray  # (3,)


def compensates_latency(cfg) -> bool:
    """Whether the loop compensates the camera's latency (``camera.latency_compensation``
    with a latency of a step or more)."""
    return (cfg.camera.latency_compensation
            and steps_of(cfg.camera.latency_s, cfg.simulation.dt_s) > 0)


def models_feature_filter(cfg) -> bool:
    """Whether the observer models the feature low-pass."""
    obs = cfg.controller.observer
    return (obs.models_feature_filter and cfg.camera.feature_filter_time_constant_s > 0.0
            and obs.filtered_features)


def _seen_gain(cfg, dt_s: float) -> float:
    """The step's share (1) of the low-pass of ``D_hat`` kept for blind frames: ``dt`` over
    ``camera.rendered.blind_disturbance_time_constant_s``, at most 1; 0 without it."""
    time_constant_s = cfg.camera.rendered.blind_disturbance_time_constant_s
    if cfg.camera.perception != "rendered" or time_constant_s <= 0.0:
        return 0.0
    return min(1.0, dt_s / time_constant_s)


def observer_params(cfg, context: RunContext) -> ObserverParams:
    obs = cfg.controller.observer
    tau_s = cfg.camera.feature_filter_time_constant_s
    models_filter = models_feature_filter(cfg)
    return ObserverParams(
        lambda1=obs.lambda1,
        lambda2=obs.lambda2,
        filtered_features=obs.filtered_features,
        measured_thrust_direction=obs.measured_thrust_direction,
        models_feature_filter=models_filter,
        gains=np.array(filtered_observer_gains(obs.lambda1, tau_s) if models_filter
                       else (0.0, 0.0, 0.0)),
        time_constant_s=tau_s,
        mass_kg=cfg.helicopter.mass_kg,
        gravity_mps2=cfg.helicopter.gravity_mps2,
        sampled=cfg.camera.frame_rate_hz is not None,
        seen_gain=_seen_gain(cfg, context.dt_s),
        compensate_latency=compensates_latency(cfg),
    )


def observer_work(params: ObserverParams, out) -> ObserverWork:
    return ObserverWork(out("v_a_hat", 3), out("q_tilde", 3), out("u_observer", 3),
                        np.zeros(3), np.zeros(1), np.zeros(3), np.zeros(3))


@inline_kernel
def observer_output(x, q_ctrl, q_meas, params, work) -> None:
    """``V_a_hat`` of (65) (m/s) and its innovation ``q_tilde``; with the filter-aware model,
    ``V_a_hat`` is its state ``v_o``."""
    q_hat = x[0:3]
    v_o = x[3:6]
    q_f_hat = x[6:9]
    if params.models_feature_filter:  # V_a_hat is a state; q_tilde is the innovation on q_f
        for i in range(3):
            work.v_a_hat[i] = v_o[i]
            work.q_tilde[i] = q_ctrl[i] - q_f_hat[i]
    else:
        q_observed = q_ctrl if params.filtered_features else q_meas
        velocity_estimate_into(q_observed, q_hat, v_o, params.lambda1, work.v_a_hat,
                               work.q_tilde)


@inline_kernel
def observer_rates(x, xdot, q_ctrl, u_applied, thrust, r_measured, d_hat, blind, u_delayed,
                   d_delayed, params, work) -> None:
    """Rates of (65) (or of its filter-aware model), driven by the applied command or the
    thrust along the measured body axis."""
    q_hat = x[0:3]
    v_o = x[3:6]
    q_f_hat = x[6:9]
    if params.measured_thrust_direction:  # along the measured body axis: no R = R_c assumption
        for i in range(3):
            work.u_observer[i] = thrust[0] / params.mass_kg * r_measured[i, 2]
    else:
        put(work.u_observer, 0, u_applied)
    u_model, d_model = work.u_observer, d_hat
    if params.compensate_latency:  # the observer runs on the frames' time
        u_model, d_model = u_delayed, d_delayed
    if blind[0] > 0.0:  # dead reckoning: D_hat as it was when the target was last seen (the
        d_model = work.d_seen  # estimator, fed the observer's own features, has nothing to learn)
    elif params.sampled and params.seen_gain == 0.0:  # (else low-passed by keep_seen_disturbance)
        put(work.d_seen, 0, d_model)
    if params.models_feature_filter:
        filtered_observer_rates_into(
            q_ctrl, q_f_hat, q_hat, v_o, u_model, d_model, params.gravity_mps2,
            params.time_constant_s, params.gains[0], params.gains[1], params.gains[2],
            xdot[6:9], xdot[0:3], xdot[3:6])
    else:
        observer_rates_into(work.q_tilde, work.v_a_hat, u_model, d_model, params.gravity_mps2,
                            params.lambda1, params.lambda2, xdot[0:3], xdot[3:6])
        for i in range(3):
            xdot[6 + i] = 0.0


@inline_kernel
def keep_seen_disturbance(d_hat, blind, d_delayed, params, work) -> None:
    """``d_seen`` (m/s^2), the low-pass of the model's ``D_hat`` (of the frames' time where the
    latency is compensated) over the steps whose frame has a detection, for the dead reckoning
    of blind ones (``camera.rendered.blind_disturbance_time_constant_s``)."""
    if blind[0] > 0.0:
        return
    d_model = d_delayed if params.compensate_latency else d_hat
    for i in range(3):
        work.d_seen[i] += params.seen_gain * (d_model[i] - work.d_seen[i])


def _observer(low_pass: bool) -> Block:
    return Block(
        name="observer",
        variant="(65) or filter-aware" + (", D_hat low-passed for blind frames" if low_pass
                                          else ""),
        summary="velocity observer (65): V_a_hat from the features alone",
        make_params=observer_params, make_work=observer_work, state=OBSERVER_STATE,
        state_outputs={"q_hat": "q_hat"},
        outputs=(Output("v_a_hat", 3, log="v_a_hat"), Output("q_tilde", 3),
                 Output("u_observer", 3)),
        output=observer_output, rates=observer_rates,
        updates=(Update(keep_seen_disturbance, when="step_outputs"),) if low_pass else (),
        optional=("blind", "u_delayed", "d_delayed"), discrete=("d_seen",))


OBSERVER = _observer(False)
#: The observer whose dead reckoning runs on a low-pass of D_hat (``observer_block(cfg)``).
OBSERVER_LOW_PASS = _observer(True)


def observer_block(cfg) -> Block:
    """The observer of a validated scenario: with ``D_hat`` low-passed for blind frames where
    ``camera.rendered.blind_disturbance_time_constant_s`` asks for it."""
    return OBSERVER_LOW_PASS if _seen_gain(cfg, cfg.simulation.dt_s) > 0.0 else OBSERVER
