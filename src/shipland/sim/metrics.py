"""Outcome metrics of one landing, computed from the logged signals
(docs/paper-corrections.md §12)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shipland.control.safety import barrier_gradient_into, barrier_value
from shipland.dynamics.contact import first_touchdown
from shipland.frames.quaternion import body_z_axis, rotation_matrix, rotation_zyx
from shipland.numerics.arrays import column_rms_into

CONVERGED_RADIUS_M = 0.05


def _rmse_after(estimate: np.ndarray | None, truth: np.ndarray, time: np.ndarray,
                after_s: float):
    """RMS per column of ``estimate - truth`` (of ``truth`` alone for ``estimate=None``) over
    the rows at or after ``after_s``; None without such rows. A diverged run gives inf or NaN
    (then JSON null)."""
    start = int(np.searchsorted(time, after_s, side="left"))  # time is increasing
    if start >= time.size:
        return None
    out = np.empty(truth.shape[1])
    if estimate is None:
        column_rms_into(truth, truth, start, False, out)
    else:
        column_rms_into(estimate, truth, start, True, out)
    return [float(v) for v in out]


def _duration(mask: np.ndarray, dt_s: float) -> float:
    """Time (s) a condition held: one step per logged row that starts a step (the last row of a
    run starts none)."""
    return float(np.count_nonzero(mask[:-1]) * dt_s)


def _value_at(signal: np.ndarray, time: np.ndarray, at_s: float):
    if time.size == 0 or time[-1] < at_s - 1e-12:
        return None
    return np.array([np.interp(at_s, time, signal[:, i]) for i in range(signal.shape[1])])


def contact_record(time, gear_height, position, velocity, ship_position, ship_velocity,
                   ship_euler, quaternion, desired_depth_m, omega=None,
                   deck_bounds_m: tuple[float, float, float, float] | None = None
                   ) -> dict | None:
    """First touchdown: the landing gear (``z*`` below the camera along the body axis) meets the
    deck plane. Linear interpolation between the two logged steps that bracket it.

    Returns ``None`` without contact, else time (s), position error from the deck centre in the
    deck plane (m), relative speed of the gear to the deck centre along the deck normal and across
    it (m/s), the deck roll and pitch (deg), the gear's position from the spot in deck axes
    (``deck_x_m`` forward, ``deck_y_m`` to starboard, m) and, with ``deck_bounds_m`` (the flight
    deck's outline ``(x_min, x_max, y_min, y_max)`` from the spot, m, deck axes), ``on_deck``:
    whether the gear met the plane within the outline (``None`` without an outline); and, judged
    relative to the deck: the gear's velocity against the deck's point under it (the deck
    centre's velocity plus the deck's rotation about it, the gear's own the helicopter's
    velocity plus its rotation about the centre of mass, with the body rates ``omega`` when
    given) along the deck's normal (``relative_vertical_speed_mps``, positive into the deck) and
    across it (``relative_lateral_speed_mps``), and the deck's inclination, the angle of its
    normal from the vertical (deg). The deck's rotation rate is that of the deck's attitude
    between the two rows.
    """
    k = first_touchdown(gear_height)
    if k is None:
        return None
    g0, g1 = gear_height[k], gear_height[k + 1]
    frac = g0 / (g0 - g1) if g0 != g1 else 1.0

    def at(a):
        return a[k] + frac * (a[k + 1] - a[k])

    roll, pitch, yaw = at(ship_euler)
    deck_axes = rotation_zyx(yaw, pitch, roll)
    normal = deck_axes[:, 2]  # deck normal R_ship e3
    body_z = np.array([body_z_axis(quaternion[k]), body_z_axis(quaternion[k + 1])])
    gear = at(position) + desired_depth_m * (body_z[0] + frac * (body_z[1] - body_z[0]))
    offset = gear - at(ship_position)
    in_plane = offset - (offset @ normal) * normal
    rel_v = at(velocity) - at(ship_velocity)
    v_normal = float(rel_v @ normal)
    v_tangent = rel_v - v_normal * normal
    # relative to the deck's point under the gear, with both rotations
    r0 = rotation_zyx(ship_euler[k, 2], ship_euler[k, 1], ship_euler[k, 0])
    r1 = rotation_zyx(ship_euler[k + 1, 2], ship_euler[k + 1, 1], ship_euler[k + 1, 0])
    span = float(time[k + 1] - time[k])
    spin = (r1 - r0) @ (0.5 * (r0 + r1)).T / span if span > 0.0 else np.zeros((3, 3))
    deck_rate = np.array([spin[2, 1] - spin[1, 2], spin[0, 2] - spin[2, 0],
                          spin[1, 0] - spin[0, 1]]) / 2.0  # the skew part of R_dot R^T
    gear_v = at(velocity)
    if omega is not None:  # the gear turns with the body about the centre of mass
        q = at(quaternion)
        rot = rotation_matrix(q / np.linalg.norm(q))
        gear_v = gear_v + desired_depth_m * rot @ np.cross(at(omega), (0.0, 0.0, 1.0))
    deck_v = at(ship_velocity) + np.cross(deck_rate, gear - at(ship_position))
    rel_deck = gear_v - deck_v
    rel_normal = float(rel_deck @ normal)
    deck_x, deck_y = float(offset @ deck_axes[:, 0]), float(offset @ deck_axes[:, 1])
    on_deck = None
    if deck_bounds_m is not None:
        x_min, x_max, y_min, y_max = deck_bounds_m
        on_deck = bool(x_min <= deck_x <= x_max and y_min <= deck_y <= y_max)
    return {
        "time_s": float(at(time)),
        "position_error_m": float(np.linalg.norm(in_plane)),
        "vertical_speed_mps": v_normal,
        "horizontal_speed_mps": float(np.linalg.norm(v_tangent)),
        "deck_roll_deg": math.degrees(roll),
        "deck_pitch_deg": math.degrees(pitch),
        "relative_vertical_speed_mps": rel_normal,
        "relative_lateral_speed_mps": float(np.linalg.norm(rel_deck - rel_normal * normal)),
        "deck_inclination_deg": math.degrees(math.acos(min(1.0, abs(float(normal[2]))))),
        "deck_x_m": deck_x,
        "deck_y_m": deck_y,
        "on_deck": on_deck,
    }


def touchdown_verdict(contact: dict, limits) -> dict:
    """A contact judged against the safe-touchdown limits (``touchdown``, :class:`shipland.
    config.schema.TouchdownConfig`): relative vertical and lateral speed (m/s), the deck's
    inclination (deg), the distance from the spot (m). Returns ``{"safe": bool,
    "limits_broken": "vertical_speed, ..." or ""}``, the record's two verdict fields."""
    broken = []
    if contact["relative_vertical_speed_mps"] > limits.max_vertical_speed_mps:
        broken.append("vertical_speed")
    if contact["relative_lateral_speed_mps"] > limits.max_lateral_speed_mps:
        broken.append("lateral_speed")
    if contact["deck_inclination_deg"] > limits.max_deck_inclination_deg:
        broken.append("deck_inclination")
    if contact["position_error_m"] > limits.max_distance_m:
        broken.append("distance")
    return {"safe": not broken, "limits_broken": ", ".join(broken)}


def _max_finite(signal: np.ndarray) -> float:
    finite = signal[np.isfinite(signal)]
    return float(finite.max()) if finite.size else 0.0


def barrier_at_start(signals: dict[str, np.ndarray], fov_radius_m: float, barrier_k1: float,
                     focal_length_m: float | None = None) -> dict:
    """``h >= 0`` and ``h_dot + k1 h >= 0`` at tau = 0, which the barrier's guarantee needs.

    With ``focal_length_m`` (a virtual-plane camera) every point counts: ``h_i`` of (61) and
    ``h_dot_i = L_i V_a`` of (63) from the logged image points, depth ``q_z`` and true relative
    velocity, and the smallest of each is reported. Without it (a body-fixed camera) the logged
    worst point's ``h`` and ``h_dot``.
    """
    h0 = float(signals["h"][0])
    h_dot0 = float(signals["h_dot"][0])
    h_dot_plus = h_dot0 + barrier_k1 * h0
    if focal_length_m is not None:
        u, n = signals["image_u"][0], signals["image_n"][0]
        depth = float(signals["feature"][0, 2])
        h_points = np.array([barrier_value(u[i], n[i], fov_radius_m) for i in range(u.size)])
        row = np.empty(3)
        h_dot_points = np.empty(u.size)
        for i in range(u.size):  # the barrier row L of (63) of each point
            barrier_gradient_into(float(u[i]), float(n[i]), depth, focal_length_m, row)
            h_dot_points[i] = row @ signals["v_a"][0]
        h0 = float(h_points.min())
        h_dot_plus = float((h_dot_points + barrier_k1 * h_points).min())
    return {"h_m2": h0, "h_dot_plus_k1_h_m2ps": h_dot_plus,
            "admissible": bool(h0 >= 0.0 and h_dot_plus >= 0.0)}


def row_norms(vectors: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row of an ``(n, 3)`` array: ``np.linalg.norm(v, axis=1)`` bit for
    bit (the same sum, in the same order), column by column, which is several times faster on
    the strided columns of the log. A diverged run's huge rows give inf, without a warning."""
    x, y, z = vectors[:, 0], vectors[:, 1], vectors[:, 2]
    with np.errstate(over="ignore", invalid="ignore"):
        return np.sqrt(x * x + y * y + z * z)


def command_tilt_deg(u_applied: np.ndarray) -> float:
    """Largest angle (deg) of the passed-on command ``U_con`` (m/s^2, NED: hover is ``g e3``)
    from the vertical over the rows; NaN rows (none in a finished run) are ignored. The arccos
    falls with the cosine, so it is taken of the smallest cosine only."""
    norm = row_norms(u_applied)
    with np.errstate(invalid="ignore"):  # inf / inf in a diverged run: NaN, ignored below
        cos = np.clip(u_applied[:, 2] / np.where(norm > 0.0, norm, np.nan), -1.0, 1.0)
    finite = cos[np.isfinite(cos)]
    return float(np.degrees(np.arccos(finite.min()))) if finite.size else float("nan")


def landing_metrics(signals: dict[str, np.ndarray], dt_s: float, fov_radius_m: float,
                    desired_depth_m: float, barrier_k1: float = 10.0,
                    focal_length_m: float | None = None, thrust_max_n: float | None = None,
                    max_tilt_deg: float | None = None,
                    deck_bounds_m: tuple[float, float, float, float] | None = None) -> dict:
    """Metrics of docs/paper-corrections.md §12 from the logged signals of one run.

    Parameters
    ----------
    signals : dict
        Logged arrays by name (``sim.layout.SIGNAL_FIELDS``), first axis time.
    dt_s : float
        Step (s); times spent in a condition are counted in steps.
    fov_radius_m : float
        ``iota`` (m).
    desired_depth_m : float
        ``z*`` (m).
    barrier_k1 : float
        ``k1`` of (61): the barrier's guarantee needs ``h >= 0`` and ``h_dot + k1 h >= 0`` when
        the filter switches on (at tau = 0), reported as ``barrier_at_start``.
    focal_length_m : float, optional
        ``lambda`` (m) of a virtual-plane camera: ``barrier_at_start`` then checks every point
        (:func:`barrier_at_start`); without it, the logged worst point.
    thrust_max_n, max_tilt_deg : float, optional
        The rotor's thrust limit (N) and the tilt limit of the command (deg): the margins
        ``thrust_margin`` (``1 - peak demand / limit``) and ``tilt_margin_deg`` (the limit less
        ``peak_tilt_deg``, the largest angle of the passed-on ``U_con`` from the vertical).
    deck_bounds_m : tuple of float, optional
        The flight deck's outline ``(x_min, x_max, y_min, y_max)`` from the spot (m, deck axes;
        ``ship.flight_deck``): the contact record says whether the gear met the deck within it.
    """
    time = signals["time"]
    err = signals["feature_error"]
    err_norm = row_norms(err)
    inside = np.nonzero(err_norm < CONVERGED_RADIUS_M)[0]
    at10 = _value_at(err, time, 10.0)
    after10 = time >= 10.0
    h = signals["h"]
    min_h = float(h.min())
    peak_tilt = command_tilt_deg(signals["u_applied"])
    contact = contact_record(time, signals["gear_height"], signals["position"],
                             signals["velocity"], signals["ship_position"],
                             signals["ship_velocity"], signals["ship_euler"],
                             signals["quaternion"], desired_depth_m, signals["omega"],
                             deck_bounds_m)
    return {
        "time_to_5cm_s": float(time[inside[0]]) if inside.size else None,
        "error_at_10s_m": float(np.linalg.norm(at10)) if at10 is not None else None,
        "landing_point_10s_m": [float(-v) for v in at10] if at10 is not None else None,
        "max_error_after_10s_m": float(err_norm[after10].max()) if after10.any() else None,
        "final_error_m": float(err_norm[-1]),
        "contact": contact,
        "min_h_m2": min_h,
        # radius of the worst point for a circular field of view (iota^2 - min h)
        "worst_image_radius_m": float(math.sqrt(max(fov_radius_m**2 - min_h, 0.0))),
        "time_h_negative_s": _duration(h < 0.0, dt_s),
        "peak_thrust_demand_n": float(signals["thrust_demand"].max()),
        "peak_torque_demand_nm": float(np.abs(signals["torque_demand"]).max()),
        "time_saturated_s": _duration(signals["saturated"] > 0, dt_s),
        "time_qp_active_s": _duration(signals["qp_active"] > 0, dt_s),
        "time_command_limited_s": _duration(signals["command_limited"] > 0, dt_s),
        "time_barrier_relaxed_s": _duration(signals["barrier_relaxed"] > 0, dt_s),
        # largest slack of the QP filter's barrier rows (m/s^2; NaN steps are solver fallbacks,
        # counted in time_barrier_relaxed_s)
        "max_barrier_slack_mps2": _max_finite(signals["barrier_slack"]),
        "barrier_at_start": barrier_at_start(signals, fov_radius_m, barrier_k1, focal_length_m),
        "d_hat_rmse_after_3s_mps2": _rmse_after(signals["d_hat"], signals["d_true"], time, 3.0),
        "d_rms_after_3s_mps2": _rmse_after(None, signals["d_true"], time, 3.0),
        "v_hat_rmse_after_1s_mps": _rmse_after(signals["v_a_hat"], signals["v_a"], time, 1.0),
        "peak_tilt_deg": peak_tilt,
        "thrust_margin": (None if thrust_max_n is None
                          else 1.0 - float(signals["thrust_demand"].max()) / thrust_max_n),
        "tilt_margin_deg": None if max_tilt_deg is None else max_tilt_deg - peak_tilt,
    }


#: The landing goals a run is judged against (the paper's claims, and the touchdown that
#: shipland counts as a landing): the time to 5 cm, the target in view, the thrust limit, the
#: disturbance estimate and the touchdown (docs/results.md).
GOAL_TIME_TO_5CM_S = 10.0
GOAL_D_HAT_RATIO = 0.3
GOAL_CONTACT_ERROR_M = 0.05
GOAL_CONTACT_SPEED_MPS = 0.5
GOAL_CONTACT_TIME_S = 15.0


class Goal(NamedTuple):
    """One goal of a run: what it asks, whether the run met it (None: the run did not get
    that far, e.g. no landing window) and what the run gave."""

    name: str
    held: bool | None
    detail: str


def goal_verdicts(metrics: dict, thrust_max_n: float) -> list[Goal]:
    """Which goals a run met, from its ``metrics.json`` record.

    Parameters
    ----------
    metrics : dict
        A run's metrics (:func:`landing_metrics` and what ``simulate`` adds).
    thrust_max_n : float
        The rotor's thrust limit (N, ``helicopter.thrust_max_n``).

    Returns
    -------
    list of Goal
        In order: within 5 cm of q_d by tau = 10 s (the paper's "within 10 s"); the target
        kept in view, h >= 0 at every step (the visibility filter's guarantee); the thrust
        demand within the limit; D estimated, ``D_hat`` RMSE at most 0.3 RMS(D) on every axis
        (the Chebyshev estimator's task); a touchdown within 5 cm of the deck centre at most
        0.5 m/s into the deck, by tau = 15 s.
    """
    if metrics.get("status") == "no_window":
        reason = "no landing window, no landing phase"
        return [Goal(name, None, reason) for name in _goal_names(thrust_max_n)]
    names = _goal_names(thrust_max_n)
    t5 = metrics.get("time_to_5cm_s")
    goals = [Goal(names[0], t5 is not None and t5 <= GOAL_TIME_TO_5CM_S,
                  "never" if t5 is None else f"first at {t5:.2f} s")]
    min_h = metrics.get("min_h_m2")
    negative = metrics.get("time_h_negative_s")
    goals.append(Goal(names[1], min_h is not None and min_h >= 0.0,
                      "no value" if min_h is None else
                      ("h >= 0 throughout" if min_h >= 0.0 else f"h < 0 for {negative:.2f} s")))
    peak = metrics.get("peak_thrust_demand_n")
    goals.append(Goal(names[2], peak is not None and peak <= thrust_max_n,
                      "no value" if peak is None else f"peak {peak:.1f} N"))
    rmse, rms = metrics.get("d_hat_rmse_after_3s_mps2"), metrics.get("d_rms_after_3s_mps2")
    ratios = ([e / d if d else math.inf for e, d in zip(rmse, rms, strict=True)]
              if rmse and rms and None not in rmse and None not in rms else None)
    if ratios is None:
        goals.append(Goal(names[3], False, "no value"))
    else:
        worst = int(np.argmax(ratios))
        goals.append(Goal(names[3], max(ratios) <= GOAL_D_HAT_RATIO,
                          f"{ratios[worst]:.2f} RMS(D) in {'xyz'[worst]}"))
    contact = metrics.get("contact")
    if contact is None:
        goals.append(Goal(names[4], False, f"no contact: {metrics.get('status')}"))
    else:
        met = (contact["position_error_m"] <= GOAL_CONTACT_ERROR_M
               and abs(contact["vertical_speed_mps"]) <= GOAL_CONTACT_SPEED_MPS
               and contact["time_s"] <= GOAL_CONTACT_TIME_S)
        goals.append(Goal(names[4], met,
                          f"{100 * contact['position_error_m']:.1f} cm, "
                          f"{abs(contact['vertical_speed_mps']):.2f} m/s at "
                          f"{contact['time_s']:.2f} s"))
    return goals


def _goal_names(thrust_max_n: float) -> tuple[str, ...]:
    return (f"within 5 cm of q_d by tau = {GOAL_TIME_TO_5CM_S:g} s",
            "the target kept in view, h >= 0",
            f"thrust demand within the {thrust_max_n:g} N limit",
            f"D estimated, D_hat RMSE <= {GOAL_D_HAT_RATIO:g} RMS(D) on every axis",
            f"touchdown within {100 * GOAL_CONTACT_ERROR_M:g} cm at <= "
            f"{GOAL_CONTACT_SPEED_MPS:g} m/s by tau = {GOAL_CONTACT_TIME_S:g} s")
