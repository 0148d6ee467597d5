"""Units and meanings of the outputs that are not logged signals: the keys of ``metrics.json``
and the columns of a campaign's Parquet table.

The logged signals have theirs in :data:`shipland.sim.layout.SIGNAL_FIELDS`. Here every key of
``metrics.json`` is listed once (:data:`METRIC_FIELDS`, nested records by dotted key), and
:func:`column_unit` gives the unit of any campaign column: a metric's (flattened as
:func:`shipland.campaign.store.flatten_metrics` does, ``contact_time_s``,
``landing_point_10s_m_x``), a fixed column's, or a sampled parameter's from the unit its schema
field name carries (``helicopter.mass_kg``: kg). The docs' file-format page and the Parquet
schema metadata are made from these tables.
"""

from __future__ import annotations

import re
from typing import NamedTuple


class OutputField(NamedTuple):
    """One documented output: its key, unit (``"1"`` for a pure number, ``""`` for text or a
    flag) and meaning."""

    key: str
    unit: str
    description: str


_VEC = " (x, y, z; columns ``_x``, ``_y``, ``_z``)"

#: Every key of ``metrics.json``, in the order a run writes them; ``a.b`` is key ``b`` of the
#: record ``a`` (``null`` when the run has none).
METRIC_FIELDS: tuple[OutputField, ...] = (
    OutputField("status", "", "how the run ended: landed, converged, timeout, target_lost, "
                              "diverged, no_window"),
    OutputField("message", "", "one line on how the run ended"),
    OutputField("scenario", "", "scenario name"),
    OutputField("t0_s", "s", "switching time t0 of the landing phase"),
    OutputField("t0_source", "", "fixed (simulation.t0_s) or predicted (the ship-motion "
                                 "predictor)"),
    OutputField("time_to_5cm_s", "s", "first time the feature error |q - q_d| is under 5 cm"),
    OutputField("error_at_10s_m", "m", "feature error |q - q_d| at tau = 10 s"),
    OutputField("landing_point_10s_m", "m",
                "landing point at tau = 10 s, -(q - q_d) (Fig. 18)" + _VEC),
    OutputField("max_error_after_10s_m", "m", "largest feature error after tau = 10 s"),
    OutputField("final_error_m", "m", "feature error at the last logged row"),
    OutputField("contact", "", "first touchdown of the landing gear on the deck, or null"),
    OutputField("contact.time_s", "s", "landing-phase time of the touchdown"),
    OutputField("contact.position_error_m", "m", "gear offset from the deck centre, in the "
                                                 "deck plane"),
    OutputField("contact.vertical_speed_mps", "m/s", "gear speed relative to the deck along "
                                                     "its normal (positive: into the deck)"),
    OutputField("contact.horizontal_speed_mps", "m/s", "gear speed relative to the deck "
                                                       "across its normal"),
    OutputField("contact.deck_roll_deg", "deg", "deck roll at touchdown"),
    OutputField("contact.deck_pitch_deg", "deg", "deck pitch at touchdown"),
    OutputField("contact.deck_x_m", "m", "gear position from the spot along the deck's x axis "
                                         "(forward)"),
    OutputField("contact.deck_y_m", "m", "gear position from the spot along the deck's y axis "
                                         "(to starboard)"),
    OutputField("contact.on_deck", "", "true when the gear met the deck within the flight "
                                       "deck's outline (ship.flight_deck); false: missed_deck"),
    OutputField("min_h_m2", "m^2", "smallest barrier h (61) over the run (< 0: a point left "
                                   "the view)"),
    OutputField("worst_image_radius_m", "m", "image radius of the worst point, "
                                             "sqrt(iota^2 - min h)"),
    OutputField("time_h_negative_s", "s", "time with h < 0"),
    OutputField("peak_thrust_demand_n", "N", "largest commanded thrust m |U_con| (31)"),
    OutputField("peak_torque_demand_nm", "N m", "largest commanded torque component (52)"),
    OutputField("time_saturated_s", "s", "time an actuator limit clipped the command"),
    OutputField("time_qp_active_s", "s", "time the safety filter changed U"),
    OutputField("time_command_limited_s", "s", "time the thrust/tilt limit changed the command"),
    OutputField("time_barrier_relaxed_s", "s", "time a barrier row was left violated for the "
                                               "hard limits"),
    OutputField("max_barrier_slack_mps2", "m/s^2", "largest slack of the QP filter's barrier "
                                                   "rows"),
    OutputField("barrier_at_start", "", "what the barrier's guarantee needs at tau = 0"),
    OutputField("barrier_at_start.h_m2", "m^2", "h at tau = 0 (smallest over the points)"),
    OutputField("barrier_at_start.h_dot_plus_k1_h", "m^2/s", "h_dot + k1 h at tau = 0 "
                                                             "(smallest over the points)"),
    OutputField("barrier_at_start.admissible", "", "both are >= 0"),
    OutputField("d_hat_rmse_after_3s", "m/s^2", "RMS error of D_hat against D after 3 s" + _VEC),
    OutputField("d_rms_after_3s", "m/s^2", "RMS of D after 3 s (the error of no estimate)"
                + _VEC),
    OutputField("v_hat_rmse_after_1s", "m/s", "RMS error of the observer's V_a after 1 s"
                + _VEC),
    OutputField("peak_tilt_deg", "deg", "largest angle of U_con from the vertical"),
    OutputField("thrust_margin", "1", "1 - peak thrust demand / helicopter.thrust_max_n"),
    OutputField("tilt_margin_deg", "deg", "controller.limits.max_tilt_deg - peak_tilt_deg"),
    OutputField("seed", "", "noise seed (simulation.seed)"),
    OutputField("profile", "", "controller profile: paper or improved"),
    OutputField("visibility", "", "the visibility safety filter was on"),
    OutputField("noise", "", "measurement-noise model: paper, centered or none"),
    OutputField("dt_s", "s", "integration step"),
    OutputField("duration_s", "s", "landing-phase duration asked for"),
    OutputField("log_period_s", "s", "time between logged rows"),
    OutputField("shipland_version", "", "the shipland that made the file"),
    OutputField("prediction", "", "the ship-motion predictor's search, when t0 was predicted "
                                  "(absent with a fixed t0)"),
    OutputField("prediction.t0_s", "s", "the switching time it chose (null: none found)"),
    OutputField("prediction.found", "", "a landing window was found"),
    OutputField("prediction.roll_threshold_rad", "rad", "roll threshold of (21)"),
    OutputField("prediction.pitch_threshold_rad", "rad", "pitch threshold of (21)"),
    OutputField("prediction.heave_rate_threshold_mps", "m/s",
                "heave-rate threshold (only when the window limits it)"),
    OutputField("prediction.sample_period_s", "s", "sample period Ts of the AR fits"),
    OutputField("prediction.horizon_s", "s", "window length Delta t"),
    OutputField("prediction.criterion", "", "AR order-selection criterion"),
    OutputField("prediction.predictions", "", "every prediction cycle (t_pred_s, orders, "
                                              "window means, passed, ...); in a campaign "
                                              "table, its JSON text"),
    OutputField("perception", "", "the rendered camera's record (camera.perception = "
                                  "rendered; absent with the ideal camera)"),
    OutputField("perception.frames", "1", "frames captured"),
    OutputField("perception.detected_fraction", "1", "frames with an accepted detection"),
    OutputField("perception.corner_error_px_rms", "px", "RMS of the detected corners against "
                                                        "the true projection"),
    OutputField("perception.loss_episodes", "1", "times the detections stopped"),
    OutputField("perception.wave_offs", "1", "wave-offs (climbs after "
                                             "camera.rendered.wave_off_after_s without a "
                                             "detection)"),
    OutputField("perception.blind_descent_m", "m", "largest height lost during a wave-off"),
    OutputField("perception.nested_fraction", "1", "frames measured on the nested marker"),
    OutputField("perception.deck_attitude_error_deg_rms", "deg",
                "RMS of the deck roll and pitch from the image against the true ones"),
    OutputField("perception.start_moved_m", "m", "how far the start was moved so that the "
                                                 "camera sees the spot "
                                                 "(camera.rendered.start_in_view)"),
    OutputField("wall_time_s", "s", "wall-clock time of the run"),
)

#: Columns of a campaign's table that are not metrics (the metrics follow, flattened).
CAMPAIGN_FIELDS: tuple[OutputField, ...] = (
    OutputField("index", "", "run index i"),
    OutputField("seed_entropy", "", "the master seed: run i draws from "
                                    "SeedSequence(seed_entropy).spawn(N)[i]"),
    OutputField("noise_seed", "", "the run's simulation.seed"),
    OutputField("KEY, KEY_x, ...", "from the name", "each sampled parameter by its dotted "
                                                    "field name, lists by component"),
    OutputField("status", "", "the run's status, or failed when the simulation raised"),
    OutputField("error", "", "the exception text of a failed run, else null"),
    OutputField("contact", "", "true when the gear met the deck (the contact record's fields "
                               "follow as contact_time_s, ...)"),
)

#: Unit suffixes of field and metric names (the longest match wins).
NAME_UNITS = {
    "m": "m", "m2": "m^2", "s": "s", "mps": "m/s", "mps2": "m/s^2", "n": "N", "nm": "N m",
    "deg": "deg", "rad": "rad", "radps": "rad/s", "kg": "kg", "kgm2": "kg m^2", "hz": "Hz",
}
_COMPONENT = re.compile(r"_(x|y|z|\d+)$")


def unit_from_name(name: str) -> str | None:
    """The unit a name carries in its last suffix (``mass_kg``: kg), a component suffix
    (``_x``, ``_0``) stripped first; None when it carries none."""
    stem = _COMPONENT.sub("", name.rsplit(".", 1)[-1])
    for suffix in sorted(NAME_UNITS, key=len, reverse=True):
        if stem.endswith(f"_{suffix}"):
            return NAME_UNITS[suffix]
    return None


def _flat(key: str) -> str:
    return key.replace(".", "_")


_METRIC_UNITS = {_flat(f.key): f.unit for f in METRIC_FIELDS}
_FIXED_UNITS = {f.key: f.unit for f in CAMPAIGN_FIELDS if " " not in f.key}


def column_unit(name: str) -> str | None:
    """The unit of a campaign table column, or None where it has none (text, flags, indices,
    a parameter whose field name carries no unit)."""
    unit = _FIXED_UNITS.get(name)
    if unit is None:
        unit = _METRIC_UNITS.get(name)
    if unit is None and _COMPONENT.search(name):
        unit = _METRIC_UNITS.get(_COMPONENT.sub("", name))
    if unit is None and "." in name:
        unit = unit_from_name(name)
    return unit or None


def metric_keys(metrics: dict, prefix: str = "") -> list[str]:
    """The dotted keys of a ``metrics.json`` dictionary (nested records by ``a.b``; the items of
    ``prediction.predictions`` are not walked)."""
    keys = []
    for key, value in metrics.items():
        dotted = f"{prefix}{key}"
        keys.append(dotted)
        if isinstance(value, dict):
            keys.extend(metric_keys(value, f"{dotted}."))
    return keys


#: Metrics that are 3-vectors (a campaign table has them as ``_x``, ``_y``, ``_z`` columns).
VECTOR_METRICS = ("landing_point_10s_m", "d_hat_rmse_after_3s", "d_rms_after_3s",
                  "v_hat_rmse_after_1s")
#: Metrics that are records (their fields become columns ``record_field``).
RECORD_METRICS = ("contact", "barrier_at_start", "prediction")


def campaign_columns() -> list[OutputField]:
    """The columns of a campaign table, in order: the fixed ones, then every metric flattened
    (records by ``record_field``, 3-vectors by ``_x``, ``_y``, ``_z``); the sampled parameters'
    columns (``KEY``) stand for themselves."""
    fixed = {f.key: f for f in CAMPAIGN_FIELDS}
    out = [f for f in CAMPAIGN_FIELDS if f.key not in ("status", "error", "contact")]
    for f in METRIC_FIELDS:
        if f.key in RECORD_METRICS and f.key != "contact":
            continue
        if f.key in ("status", "contact"):
            out.append(fixed[f.key])
            if f.key == "status":
                out.append(fixed["error"])
            continue
        name = _flat(f.key)
        description = f.description.replace(_VEC, "")
        if f.key in VECTOR_METRICS:
            out.extend(OutputField(f"{name}_{c}", f.unit, f"{description}, {c}") for c in "xyz")
            out.append(OutputField(name, f.unit, "null: the column a run without it writes "
                                                 "instead of the three above"))
        else:
            out.append(OutputField(name, f.unit, description))
    return out
