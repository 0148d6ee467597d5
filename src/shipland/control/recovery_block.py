"""The recovery manager block: a landing with judgement (``recovery.enabled``).

The manager is a sampled block of discrete state only. At its rate (``recovery.rate_hz``) it
moves through its phases and holds the set-point block's mode (hold at the hover height, or
descend); a second update, every ``recovery.forecast_interval_s``, pauses the loop so that
Python forecasts the deck from the ship's motion sensor
(:class:`shipland.prediction.forecaster.DeckForecaster`) into its work record.

Phases (the logged signal ``recovery_phase``)::

    1 approach --aligned at the hover height--> 2 station --settle_s--> 3 wait
    3 wait --the rule passes--> 4 descent --contact--> the run ends (judged by the touchdown
                                                       limits: landed or unsafe_touchdown)
    4 descent --a predicted touchdown beyond the limits, the thrust margin spent, the target
                lost (above commit_height_m)--> 5 wave-off --back at the hover height--> 2

``recovery.max_wait_s`` after arrival no new descent starts: the run ends as
``no_safe_window``; the target lost for ``target_lost_timeout_s`` ends it as ``target_lost``.

=================  ==========================================================================
reads              (its updates) ``q_ctrl`` (the features the controller uses), ``q_d``
                   (set-point), ``v_a_hat`` (observer), ``d_hat`` (translational),
                   ``thrust_demand`` (plant), ``h`` (visibility), ``wave_off`` (a rendered
                   camera's; none otherwise)
writes             ``recovery_phase`` (1; logged), ``recovery_mode`` (1: 0 descend, 1 hold at
                   the hover height; the set-point block reads it), ``hold_ref`` (3: the
                   hold's gear height above the deck (m) and its rate (m/s, up) at the last
                   decision that computed them, and its tau (s)): held outputs
keeps              its phase, timers and counts, the low-passed D_hat, the last forecast
                   (discrete)
ends a run         ``no_safe_window``, ``target_lost`` (its check, after the contact's)
=================  ==========================================================================
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shipland.control.recovery import (
    deck_inclination_max,
    energy_index_max,
    forecast_index,
    hover_ceiling_m,
    inertial_hold,
    modelled_touchdown,
    thrust_envelope,
    window_passes_21,
)
from shipland.framework.block import Block, Check, Output, RunContext, Update
from shipland.framework.runtime import RUN_COMPLETED, RUN_NO_SAFE_WINDOW, RUN_TARGET_LOST
from shipland.jit import inline_kernel

#: Phases of the manager (``recovery_phase``; 0: a loop without the manager).
APPROACH, STATION, WAIT, DESCENT, WAVE_OFF = 1, 2, 3, 4, 5
PHASE_NAMES = {0: "none", APPROACH: "approach", STATION: "station", WAIT: "wait",
               DESCENT: "descent", WAVE_OFF: "wave-off"}
#: The set-point block's modes (``recovery_mode``).
MODE_DESCEND, MODE_HOLD = 0.0, 1.0
#: Rules (``recovery.rule``) as the compiled update reads them.
RULES = {"paper": 0, "quiescent": 1, "reachability": 2, "hold": 3}
#: Why a descent was given up: the counters of the work record's ``aborts``.
ABORT_REASONS = ("predicted_touchdown", "thrust_margin", "target_lost")
#: Fields of ``stats``: the manager's record of the run (read by ``simulate`` at its end).
STATS = ("wave_offs", "descents", "first_station_s", "first_wait_s", "last_descent_s",
         "forecasts")
#: Downward acceleration (m/s^2) the reachability model allows the helicopter: half of g.
DOWN_SHARE = 0.5


class RecoveryParams(NamedTuple):
    """``recovery`` for the loop, with the limits it judges against."""

    rate_period_s: float  # 1 / recovery.rate_hz
    forecast_period_s: float
    fc_dt_s: float  # prediction.sample_period_s
    fc_steps: int
    rule: int  # RULES
    hover_height_m: float  # gear above the deck (inertial hold: above the forecast's highest)
    hold_inertial: bool  # recovery.hold == "inertial"
    hover_ceiling_m: float  # the inertial hold's highest gear height above the deck
    desired_depth_m: float  # z*
    max_wait_s: float
    align_tolerance_m: float
    height_tolerance_m: float
    settle_s: float
    retry_delay_s: float
    commit_height_m: float
    saturation_abort_s: float
    target_lost_abort_s: float
    target_lost_timeout_s: float
    disturbance_time_constant_s: float
    aborts: bool
    # rule (21)
    window_21_s: float
    roll_threshold_rad: float
    pitch_threshold_rad: float
    # quiescent
    quiescent_window_s: float
    quiescent_roll_rad: float
    quiescent_pitch_rad: float
    quiescent_heave_rate_mps: float
    # reachability and the predicted touchdown
    reach_window_s: float
    touchdown_speed_mps: float
    abort_speed_mps: float
    inclination_limit_deg: float  # touchdown limit less the rule's margin
    inclination_abort_deg: float  # the touchdown limit less the abort's margin
    thrust_reserve: float
    loop_frequency_radps: float
    loop_damping: float
    timing_margin_s: float
    late_margin_s: float
    abort_late_s: float  # a wave-off's test: the inclination this long after the contact
    rate_gain: float
    rate_min_mps: float
    rate_max_mps: float
    overshoot_m: float
    thrust_per_mass_mps2: float
    thrust_max_n: float
    gravity_mps2: float


class RecoveryWork(NamedTuple):
    recovery_phase: np.ndarray  # (1,) held, logged
    recovery_mode: np.ndarray  # (1,) held: MODE_DESCEND or MODE_HOLD
    hold_ref: np.ndarray  # (3,) held: the hold's gear height (m), its rate (m/s up), tau (s)
    wave_off: np.ndarray  # (1,) default of the optional port (no rendered camera: 0)
    clock: np.ndarray  # (1,) tau of the last decision (s), -1 before the first
    settled_s: np.ndarray  # (1,) time on station so far
    saturated_s: np.ndarray  # (1,) time the thrust demand has been at the limit
    lost_s: np.ndarray  # (1,) time the target has been lost
    retry_at_s: np.ndarray  # (1,) no try before this tau
    end_code: np.ndarray  # (1,) what the check returns
    d_lp: np.ndarray  # (3,) low-passed D_hat (m/s^2)
    stats: np.ndarray  # (len(STATS),)
    aborts: np.ndarray  # (len(ABORT_REASONS),)
    fc: np.ndarray  # (5, steps) the last forecast (control.recovery.FORECAST_ROWS)
    fc_start: np.ndarray  # (1,) tau of its first sample (s); NaN: none yet
    prediction: np.ndarray  # (3,) the modelled touchdown of the last judgement
    judged: np.ndarray  # (3,) at the last descent's start: modelled time, speed, inclination


def recovery_params(cfg, context: RunContext) -> RecoveryParams:
    r, d, pc = cfg.recovery, cfg.controller.descent, cfg.prediction
    heli, td = cfg.helicopter, cfg.touchdown
    steps = int(math.ceil(r.horizon_s / pc.sample_period_s - 1e-9)) + 1
    return RecoveryParams(
        rate_period_s=1.0 / r.rate_hz, forecast_period_s=r.forecast_interval_s,
        fc_dt_s=pc.sample_period_s, fc_steps=steps, rule=RULES[r.rule],
        hover_height_m=r.hover_height_m, hold_inertial=r.hold == "inertial",
        hover_ceiling_m=hover_ceiling_m(cfg), desired_depth_m=cfg.camera.desired_depth_m,
        max_wait_s=r.max_wait_s, align_tolerance_m=r.align_tolerance_m,
        height_tolerance_m=r.height_tolerance_m, settle_s=r.settle_s,
        retry_delay_s=r.retry_delay_s, commit_height_m=r.commit_height_m,
        saturation_abort_s=r.saturation_abort_s, target_lost_abort_s=r.target_lost_abort_s,
        target_lost_timeout_s=r.target_lost_timeout_s,
        disturbance_time_constant_s=r.disturbance_time_constant_s, aborts=r.aborts,
        window_21_s=pc.horizon_s, roll_threshold_rad=math.radians(pc.roll_threshold_deg),
        pitch_threshold_rad=math.radians(pc.pitch_threshold_deg),
        quiescent_window_s=r.quiescent.window_s,
        quiescent_roll_rad=math.radians(r.quiescent.roll_deg),
        quiescent_pitch_rad=math.radians(r.quiescent.pitch_deg),
        quiescent_heave_rate_mps=r.quiescent.heave_rate_mps,
        reach_window_s=r.reachability.window_s,
        touchdown_speed_mps=r.reachability.touchdown_speed_mps,
        abort_speed_mps=r.reachability.abort_speed_mps,
        inclination_limit_deg=td.max_deck_inclination_deg - r.reachability.inclination_margin_deg,
        inclination_abort_deg=(td.max_deck_inclination_deg
                               - r.reachability.abort_inclination_margin_deg),
        thrust_reserve=r.reachability.thrust_reserve,
        loop_frequency_radps=r.reachability.loop_frequency_radps,
        loop_damping=r.reachability.loop_damping,
        timing_margin_s=r.reachability.timing_margin_s,
        late_margin_s=r.reachability.late_margin_s,
        abort_late_s=r.reachability.abort_late_s,
        rate_gain=d.rate_gain, rate_min_mps=d.rate_min_mps, rate_max_mps=d.rate_max_mps,
        overshoot_m=d.overshoot_m, thrust_per_mass_mps2=heli.thrust_max_n / heli.mass_kg,
        thrust_max_n=heli.thrust_max_n, gravity_mps2=heli.gravity_mps2,
    )


def recovery_work(params: RecoveryParams, out) -> RecoveryWork:
    work = RecoveryWork(
        out("recovery_phase", 1), out("recovery_mode", 1), out("hold_ref", 3), np.zeros(1),
        np.full(1, -1.0),
        np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(3),
        np.zeros(len(STATS)), np.zeros(len(ABORT_REASONS)), np.zeros((5, params.fc_steps)),
        np.full(1, np.nan), np.full(3, np.nan), np.full(3, np.nan))
    # held outputs: the block's own state from the start (the first decision is at tau = 0)
    work.recovery_phase[0] = APPROACH
    work.recovery_mode[0] = MODE_HOLD
    work.hold_ref[0] = params.hover_height_m
    work.stats[STATS.index("first_station_s")] = np.nan
    work.stats[STATS.index("first_wait_s")] = np.nan
    work.stats[STATS.index("last_descent_s")] = np.nan
    return work


@inline_kernel
def _touchdown_ahead(tau, height, rate_up, reference, params, work) -> bool:
    """The modelled touchdown of the descent from now (``work.prediction``); whether there is
    one within the window."""
    a_up = thrust_envelope(params.thrust_per_mass_mps2, work.d_lp, params.gravity_mps2,
                           params.thrust_reserve)
    return modelled_touchdown(work.fc, work.fc_start[0], params.fc_dt_s, tau, height, rate_up,
                              reference, a_up, DOWN_SHARE * params.gravity_mps2,
                              params.loop_frequency_radps, params.loop_damping,
                              params.rate_gain, params.rate_min_mps, params.rate_max_mps,
                              params.overshoot_m, params.reach_window_s, work.prediction)


@inline_kernel
def _rule_passes(tau, height, rate_up, reference, params, work) -> bool:
    """Whether ``recovery.rule`` finds an opportunity in the last forecast now."""
    if params.rule == 3 or not math.isfinite(work.fc_start[0]):  # hold: station-keeping
        return False
    dt = params.fc_dt_s
    i0 = forecast_index(tau, work.fc_start[0], dt)
    if params.rule == 0:
        n = int(round(params.window_21_s / dt))
        return window_passes_21(work.fc, i0, n, params.roll_threshold_rad,
                                params.pitch_threshold_rad)
    if params.rule == 1:
        n = int(round(params.quiescent_window_s / dt))
        return energy_index_max(work.fc, i0, n, params.quiescent_roll_rad,
                                params.quiescent_pitch_rad,
                                params.quiescent_heave_rate_mps) <= 1.0
    if not _touchdown_ahead(tau, height, rate_up, reference, params, work):
        return False
    return (work.prediction[1] <= params.touchdown_speed_mps
            and _inclination_near(tau, params.timing_margin_s, params.late_margin_s, params,
                                  work) <= params.inclination_limit_deg)


@inline_kernel
def _inclination_near(tau, early_s, late_s, params, work) -> float:
    """The largest forecast deck inclination (deg) from ``early_s`` before the modelled
    touchdown (``work.prediction``, from ``tau``) to ``late_s`` after it, which it also writes
    there."""
    t_c = tau + work.prediction[0]
    worst = deck_inclination_max(work.fc, work.fc_start[0], params.fc_dt_s, t_c - early_s,
                                 t_c + late_s)
    work.prediction[2] = worst
    return worst


@inline_kernel
def recovery_forecast(pause, work) -> bool:
    """The compiled part of the forecast: none; the loop pauses and Python writes the deck's
    forecast into ``work.fc`` and ``work.fc_start`` (the step is then evaluated again)."""
    work.stats[5] += 1.0
    return True


@inline_kernel
def recovery_decide(tau, q_ctrl, q_d, v_a_hat, d_hat, thrust_demand, h, wave_off, params,
                    work) -> bool:
    """One decision of the manager (module docstring); True when the set-point's mode
    changed (or, with the inertial hold, its reference ``hold_ref``)."""
    last = work.clock[0]
    dt = 0.0 if last < 0.0 else tau - last
    work.clock[0] = tau
    # the steady disturbance of the thrust envelope, d = -D_hat low-passed (m/s^2)
    if last < 0.0:
        for i in range(3):
            work.d_lp[i] = -d_hat[i]
    else:
        a = min(1.0, dt / params.disturbance_time_constant_s)
        for i in range(3):
            work.d_lp[i] += a * (-d_hat[i] - work.d_lp[i])
    height = q_ctrl[2] - params.desired_depth_m  # the gear above the deck, from the image
    reference = q_d[2] - params.desired_depth_m
    rate_up = -v_a_hat[2]
    e_h = math.sqrt(q_ctrl[0] ** 2 + q_ctrl[1] ** 2)
    lost = h[0] < 0.0 or wave_off[0] > 0.0
    work.lost_s[0] = work.lost_s[0] + dt if lost else 0.0
    at_limit = thrust_demand[0] >= (1.0 - 1e-3) * params.thrust_max_n
    work.saturated_s[0] = work.saturated_s[0] + dt if at_limit else 0.0
    if work.lost_s[0] >= params.target_lost_timeout_s:
        work.end_code[0] = RUN_TARGET_LOST
    phase = int(work.recovery_phase[0])
    mode_before = work.recovery_mode[0]
    if params.hold_inertial and math.isfinite(work.fc_start[0]) and inertial_hold(
            work.fc, work.fc_start[0], params.fc_dt_s, tau, params.hover_height_m,
            params.hover_ceiling_m, work.hold_ref):
        work.hold_ref[2] = tau  # the time of the height and rate just written
    hold = work.hold_ref[0]  # the hold's gear height above the deck now
    # on station: at the hover height, or with the inertial hold (whose height moves with the
    # deck and steps with each new forecast crest) following the set-point that moves to it
    steady_height = reference if params.hold_inertial else hold
    aligned = e_h < params.align_tolerance_m
    at_height = abs(height - hold) < params.height_tolerance_m
    steady = abs(height - steady_height) < params.height_tolerance_m
    if phase != DESCENT and tau >= params.max_wait_s:
        work.end_code[0] = RUN_NO_SAFE_WINDOW
    elif phase == APPROACH:
        if aligned and at_height:
            phase = STATION
            work.settled_s[0] = 0.0
            if not math.isfinite(work.stats[2]):
                work.stats[2] = tau
    elif phase == STATION:
        work.settled_s[0] = work.settled_s[0] + dt if aligned and steady else 0.0
        if work.settled_s[0] >= params.settle_s:
            phase = WAIT
            if not math.isfinite(work.stats[3]):
                work.stats[3] = tau
    elif phase == WAIT:
        if (e_h > 2.0 * params.align_tolerance_m
                or abs(height - steady_height) > 2.0 * params.height_tolerance_m):
            phase = STATION
            work.settled_s[0] = 0.0
        elif tau >= work.retry_at_s[0] and not lost and _rule_passes(
                tau, height, rate_up, reference, params, work):
            phase = DESCENT
            work.stats[1] += 1.0
            work.stats[4] = tau
            for i in range(3):
                work.judged[i] = work.prediction[i]
    elif phase == DESCENT:
        if params.aborts and height > params.commit_height_m:
            reason = -1
            if work.lost_s[0] >= params.target_lost_abort_s:
                reason = 2
            elif work.saturated_s[0] >= params.saturation_abort_s:
                reason = 1
            elif math.isfinite(work.fc_start[0]) and _touchdown_ahead(
                    tau, height, rate_up, reference, params, work) and (
                    work.prediction[1] > params.abort_speed_mps
                    or _inclination_near(tau, 0.5 * params.timing_margin_s,
                                         params.abort_late_s, params, work)
                    > params.inclination_abort_deg):
                reason = 0
            if reason >= 0:
                phase = WAVE_OFF
                work.stats[0] += 1.0
                work.aborts[reason] += 1.0
    elif phase == WAVE_OFF:
        if height >= hold - params.height_tolerance_m:
            phase = STATION
            work.settled_s[0] = 0.0
            work.retry_at_s[0] = tau + params.retry_delay_s
    work.recovery_phase[0] = phase
    work.recovery_mode[0] = MODE_DESCEND if phase == DESCENT else MODE_HOLD
    # an inertial hold's reference moves with every decision: the step is evaluated again
    return work.recovery_mode[0] != mode_before or params.hold_inertial


@inline_kernel
def recovery_end(work) -> int:
    """The run's end the manager decided (``no_safe_window``, ``target_lost``), else none."""
    code = int(work.end_code[0])
    return code if code != 0 else RUN_COMPLETED


RECOVERY = Block(
    name="recovery", variant="phases, a rule on the deck's forecast",
    summary="the recovery manager: station-keeping, waiting for an opportunity, descent, "
            "wave-off and another try",
    make_params=recovery_params, make_work=recovery_work,
    outputs=(Output("recovery_phase", 1, log="recovery_phase"), Output("recovery_mode", 1),
             Output("hold_ref", 3)),
    held_outputs=("recovery_phase", "recovery_mode", "hold_ref"),
    updates=(Update(recovery_forecast, when="step_outputs", period_field="forecast_period_s",
                    reevaluate=True, pauses=True),
             Update(recovery_decide, when="step_outputs", period_field="rate_period_s",
                    reevaluate=True)),
    checks=(Check(recovery_end, order=6),),
    discrete=("phase", "timers", "counts", "d_lp", "forecast"),
    optional=("wave_off",))
