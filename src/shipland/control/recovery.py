"""The recovery manager's judgement: when to descend, and when a descent must be given up.

The manager (:mod:`shipland.control.recovery_block`) reads a forecast of the deck made from the
ship's motion sensor (:mod:`shipland.prediction.forecaster`): rows :data:`FORECAST_ROWS` at
``fc_start + j Ts`` (s, landing-phase time). Its decision rules are functions of that forecast
and of what the helicopter knows of itself; each is one of ``recovery.rule``:

``paper``
    Rule (21) as printed: the means of ``|phi_hat|`` and ``|theta_hat|`` over the window
    ``[now, now + Delta t]`` at most ``phi_bar``, ``theta_bar``.
``quiescent``
    An energy index of the forecast deck motion, after the Landing Period Designator's (the
    deck's motion weighed against its limits; Ferrier, Ouellette and Duncan's Energy Index):

        EI(t) = (phi / phi_lim)^2 + (theta / theta_lim)^2 + (z_dot / z_dot_lim)^2

    at most 1 at every sample of the window: a quiescent period that lasts the descent.
``reachability``
    The deck-landing-ability idea (the touchdown speeds a helicopter can reach between its
    least and greatest lift against the deck's coming heave): the descent is flown on the
    forecast by a model of the helicopter's height loop, :func:`modelled_touchdown`, whose
    upward acceleration is limited by the thrust envelope, :func:`thrust_envelope` (the
    rotor's limit less the estimated disturbance). It passes when the modelled gear meets the
    deck within the window at most ``touchdown_speed_mps`` into it, with the forecast deck
    inclination there inside its limit.

The same model judges a descent under way: a predicted touchdown that breaks a limit is one of
the manager's reasons to wave off.
"""

from __future__ import annotations

import math

import numpy as np

from shipland.jit import kernel
from shipland.vision.camera import DETECTOR_MIN_SIDE_PX

#: Rows of a deck forecast: roll, pitch (rad), heave (m, NED down), heave rate (m/s, down) and
#: heave acceleration (m/s^2, down) of the deck.
FORECAST_ROWS = ("roll", "pitch", "heave", "heave_rate", "heave_acceleration")
ROLL, PITCH, HEAVE, HEAVE_RATE, HEAVE_ACCELERATION = range(5)
#: Step (s) of the modelled descent of :func:`modelled_touchdown`.
MODEL_STEP_S = 0.02


@kernel
def forecast_index(tau: float, fc_start: float, fc_dt: float) -> int:
    """Index of the first forecast sample at or after ``tau`` (s; 0 before the first)."""
    x = (tau - fc_start) / fc_dt
    i = int(math.ceil(x - 1e-9))
    return 0 if i < 0 else i


@kernel
def forecast_at(fc: np.ndarray, row: int, t: float, fc_start: float, fc_dt: float) -> float:
    """Row ``row`` of the forecast at time ``t`` (s), linearly interpolated (NaN past its
    end)."""
    x = (t - fc_start) / fc_dt
    if x < 0.0:
        x = 0.0
    i = int(math.floor(x))
    if i >= fc.shape[1] - 1:
        return fc[row, fc.shape[1] - 1] if x <= fc.shape[1] - 1 + 1e-9 else np.nan
    s = x - i
    return fc[row, i] + s * (fc[row, i + 1] - fc[row, i])


@kernel
def window_passes_21(fc: np.ndarray, i0: int, n: int, roll_threshold_rad: float,
                     pitch_threshold_rad: float) -> bool:
    """Rule (21) on the forecast samples ``i0 .. i0 + n - 1``: the means of ``|phi_hat|`` and
    ``|theta_hat|`` at most the thresholds (rad); False when the forecast is shorter."""
    if n < 1 or i0 + n > fc.shape[1]:
        return False
    roll = 0.0
    pitch = 0.0
    for j in range(i0, i0 + n):
        roll += abs(fc[ROLL, j])
        pitch += abs(fc[PITCH, j])
    return roll / n <= roll_threshold_rad and pitch / n <= pitch_threshold_rad


@kernel
def energy_index_max(fc: np.ndarray, i0: int, n: int, roll_limit_rad: float,
                     pitch_limit_rad: float, heave_rate_limit_mps: float) -> float:
    """Largest energy index (module docstring) over the forecast samples ``i0 .. i0 + n - 1``;
    inf when the forecast is shorter."""
    if n < 1 or i0 + n > fc.shape[1]:
        return np.inf
    worst = 0.0
    for j in range(i0, i0 + n):
        e = ((fc[ROLL, j] / roll_limit_rad) ** 2 + (fc[PITCH, j] / pitch_limit_rad) ** 2
             + (fc[HEAVE_RATE, j] / heave_rate_limit_mps) ** 2)
        worst = max(worst, e)
    return worst


@kernel
def thrust_envelope(thrust_per_mass_mps2: float, disturbance_mps2: np.ndarray,
                    gravity_mps2: float, reserve: float) -> float:
    """Upward acceleration (m/s^2) the rotor can give beyond holding the helicopter against
    gravity and the disturbance ``d`` (m/s^2, NED: the air's force per unit mass), with a share
    ``reserve`` of the thrust limit kept back:

        a_up = sqrt(((1 - reserve) T_max / m)^2 - d_x^2 - d_y^2) - g - d_z

    (the thrust vector ``T / m R e3 = g e3 + d - V_dot`` of (11) at its limit, its horizontal
    part holding the horizontal disturbance). Negative: it cannot even hover."""
    f = (1.0 - reserve) * thrust_per_mass_mps2
    horizontal = disturbance_mps2[0] ** 2 + disturbance_mps2[1] ** 2
    if horizontal >= f * f:
        return -gravity_mps2
    return math.sqrt(f * f - horizontal) - gravity_mps2 - disturbance_mps2[2]


@kernel
def _inclination_at(fc: np.ndarray, t: float, fc_start: float, fc_dt: float) -> float:
    """Forecast inclination of the deck's normal from the vertical, ``acos(cos(roll)
    cos(pitch))`` (deg), at ``t`` (s); inf past the forecast."""
    roll = forecast_at(fc, ROLL, t, fc_start, fc_dt)
    pitch = forecast_at(fc, PITCH, t, fc_start, fc_dt)
    if not (math.isfinite(roll) and math.isfinite(pitch)):
        return np.inf
    return math.degrees(math.acos(min(1.0, math.cos(roll) * math.cos(pitch))))


@kernel
def deck_inclination_max(fc: np.ndarray, fc_start: float, fc_dt: float, t_from: float,
                         t_to: float) -> float:
    """Largest forecast inclination of the deck (deg, :func:`_inclination_at`) at both ends
    of ``[t_from, t_to]`` (s) and at the forecast samples between them; inf where the forecast
    does not cover them."""
    worst = max(_inclination_at(fc, t_from, fc_start, fc_dt),
                _inclination_at(fc, t_to, fc_start, fc_dt))
    j = forecast_index(t_from, fc_start, fc_dt)
    while fc_start + j * fc_dt < t_to and j < fc.shape[1]:
        worst = max(worst, _inclination_at(fc, fc_start + j * fc_dt, fc_start, fc_dt))
        j += 1
    return worst


#: The inertial hold's default ceiling with a rendered camera keeps the marker's side in the
#: image at least this many times the least the detector finds
#: (:data:`shipland.vision.camera.DETECTOR_MIN_SIDE_PX`).
CEILING_SIDE_FACTOR = 3.0


def hover_ceiling_m(cfg) -> float:
    """The highest gear height (m) above the deck of the inertial hold:
    ``recovery.max_hover_height_m``, or by default none with the ideal camera and, with the
    rendered one, the height at which the marker's side in the image is
    :data:`CEILING_SIDE_FACTOR` times the detector's least (never below the hover height)."""
    r, cam = cfg.recovery, cfg.camera
    if r.max_hover_height_m is not None:
        return float(r.max_hover_height_m)
    if cam.perception != "rendered":
        return math.inf
    side_px = CEILING_SIDE_FACTOR * DETECTOR_MIN_SIDE_PX
    depth_m = cam.rendered_focal_length_px() * 2.0 * cfg.target.half_side_m / side_px
    return max(depth_m - cam.desired_depth_m, r.hover_height_m)


@kernel
def inertial_hold(fc: np.ndarray, fc_start: float, fc_dt: float, tau: float,
                  hover_height_m: float, ceiling_m: float, out: np.ndarray) -> bool:
    """The hover that stays still in the air (``recovery.hold = "inertial"``): the gear
    ``hover_height_m`` (m) above the highest deck of the forecast from ``tau`` (s) to its end,
    the heave's zero being the deck's mean, and never more than ``ceiling_m`` (m) above the
    deck now (``recovery.max_hover_height_m``). Its gear height above the deck now and that
    height's rate are

        g = hover_height_m + max(0, max_j rise_j) - rise(tau),   g_dot = -rise_dot(tau)

    (rise = -heave, up; the forecast's rows :data:`HEAVE` and :data:`HEAVE_RATE`), or
    ``g = ceiling_m``, ``g_dot = 0`` where that is lower: over a deep trough the hover follows
    the deck down to the ceiling. Written to ``out[0]`` (m) and ``out[1]`` (m/s, up). Returns
    False, writing nothing, where the forecast does not cover ``tau``."""
    heave = forecast_at(fc, HEAVE, tau, fc_start, fc_dt)
    heave_rate = forecast_at(fc, HEAVE_RATE, tau, fc_start, fc_dt)
    if not (math.isfinite(heave) and math.isfinite(heave_rate)):
        return False
    top = 0.0
    for j in range(forecast_index(tau, fc_start, fc_dt), fc.shape[1]):
        top = max(top, -fc[HEAVE, j])
    height = hover_height_m + top + heave
    if height > ceiling_m:
        out[0] = ceiling_m
        out[1] = 0.0
    else:
        out[0] = height
        out[1] = heave_rate
    return True


@kernel
def modelled_touchdown(fc: np.ndarray, fc_start: float, fc_dt: float, tau: float,
                       height_m: float, rate_up_mps: float, reference_m: float,
                       a_up_mps2: float, a_down_mps2: float, frequency_radps: float,
                       damping: float, rate_gain: float, rate_min_mps: float,
                       rate_max_mps: float, overshoot_m: float, window_s: float,
                       out: np.ndarray) -> bool:
    """The descent flown on the forecast deck by a model of the helicopter (module docstring).

    The gear's height above the deck ``s`` (m) follows the gated descent's reference ``r``
    (``r_dot = -clip(rate_gain r, rate_min, rate_max)`` down to ``-overshoot``, the gate open)
    through a second-order loop of ``frequency_radps``, ``damping``, which follows the deck:

        a_heli = a_deck + w^2 (r - s) + 2 zeta w (r_dot - s_dot),   s_ddot = a_heli - a_deck

    and the helicopter's upward acceleration ``a_heli`` is held within ``[-a_down, a_up]``
    (the thrust envelope): where the deck rises faster than the envelope allows, the gear
    falls behind and meets it faster. (A lag of the controller's estimate of the deck's
    acceleration, ``D_hat``, made the modelled contact time no closer to the loop's on the
    tuning seeds: a bias of +0.18 s and a spread of 0.4 s without it, 0.2 s and 0.4-0.6 s
    with 0.5 s of lag.) Integrated from ``tau`` (s) in steps of :data:`MODEL_STEP_S` on the
    forecast deck acceleration, until the gear meets the deck or ``window_s`` has passed.

    Parameters
    ----------
    height_m, rate_up_mps, reference_m : float
        The gear's height above the deck (m), its rate (m/s, up) and the reference's height
        (m) now.
    out : ndarray, shape (3,)
        Written: the time of the modelled contact after ``tau`` (s), the gear's speed into the
        deck there (m/s) and the deck's inclination there (deg); NaN without a contact.

    Returns
    -------
    bool
        Whether the gear meets the deck within the window (and the forecast).
    """
    out[0] = np.nan
    out[1] = np.nan
    out[2] = np.nan
    s = height_m
    sd = rate_up_mps
    r = reference_m
    w2 = frequency_radps * frequency_radps
    c = 2.0 * damping * frequency_radps
    h = MODEL_STEP_S
    n = int(math.ceil(window_s / h))
    for k in range(n):
        t = tau + k * h
        accel_down = forecast_at(fc, HEAVE_ACCELERATION, t, fc_start, fc_dt)
        if not math.isfinite(accel_down):
            return False
        a_deck_up = -accel_down
        r_dot = 0.0
        if r > -overshoot_m:
            r_dot = -min(max(rate_gain * r, rate_min_mps), rate_max_mps)
        a_heli = a_deck_up + w2 * (r - s) + c * (r_dot - sd)
        a_heli = min(max(a_heli, -a_down_mps2), a_up_mps2)
        sd += (a_heli - a_deck_up) * h
        s_next = s + sd * h
        r += r_dot * h
        if s_next <= 0.0:
            frac = s / (s - s_next) if s > s_next else 1.0
            t_c = t + frac * h
            out[0] = t_c - tau
            out[1] = -sd
            out[2] = _inclination_at(fc, t_c, fc_start, fc_dt)
            return True
        s = s_next
    return False
