"""Units and meanings of the outputs that are not logged signals: the keys of ``metrics.json``,
the columns of a campaign's Parquet table, and the one way a metrics record becomes columns.

The logged signals have theirs in :data:`shipland.sim.layout.SIGNAL_FIELDS`. Here every key of
``metrics.json`` is listed once (:data:`METRIC_FIELDS`, nested records by dotted key), and
:func:`flatten_metrics` turns a metrics record into scalar columns with one key convention,
the one campaigns, reports and comparisons all use: a nested record's fields by dotted key
(``contact.time_s``), a 3-vector by ``.x``, ``.y``, ``.z`` (``landing_point_10s_m.x``), another
list of numbers by ``.0``, ``.1``, ...; a list of records (``prediction.predictions``) stays a
list, a nested column of the table. A sampled parameter's column is its dotted schema field
with the same component suffixes (``disturbance.force_sin_amplitude_mps2.x``).

Every quantity's unit is the last suffix of its name (``_m``, ``_mps``, ``_deg``, ...:
:data:`NAME_UNITS`); a pure number has the unit ``1``, text and flags none. :func:`column_unit`
gives the unit of any campaign column; the docs' file-format page and the Parquet field
metadata are made from these tables.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any, NamedTuple

#: What a key holds: a number, a count or identifier, a flag, text, a record, or a list of them.
KINDS = ("float", "int", "bool", "text", "record", "list")


class OutputField(NamedTuple):
    """One documented output: its key, unit (``"1"`` for a pure number, ``""`` for text, a
    flag or an identifier), meaning and kind (one of :data:`KINDS`; ``float`` by default)."""

    key: str
    unit: str
    description: str
    kind: str = "float"


#: Component suffixes of a 3-vector (any other list of numbers: ``.0``, ``.1``, ...).
VECTOR_COMPONENTS = ("x", "y", "z")
#: Records of ``metrics.json`` that may be null: a boolean column of the record's name says
#: whether the run has one (``contact``: the gear met the deck).
PRESENCE_RECORDS = ("contact",)

_VEC = " (x, y, z; columns ``.x``, ``.y``, ``.z``)"


def _text(key: str, description: str) -> OutputField:
    return OutputField(key, "", description, "text")


def _flag(key: str, description: str) -> OutputField:
    return OutputField(key, "", description, "bool")


def _count(key: str, description: str) -> OutputField:
    return OutputField(key, "1", description, "int")


def _record(key: str, description: str) -> OutputField:
    return OutputField(key, "", description, "record")


#: Every key of ``metrics.json``, in the order a run writes them; ``a.b`` is key ``b`` of the
#: record ``a`` (``null`` when the run has none).
METRIC_FIELDS: tuple[OutputField, ...] = (
    _text("status", "how the run ended: landed, unsafe_touchdown, converged, timeout, "
                    "target_lost, diverged, no_window, no_safe_window"),
    _text("message", "one line on how the run ended"),
    _text("scenario", "scenario name"),
    OutputField("t0_s", "s", "switching time t0 of the landing phase"),
    _text("t0_source", "fixed (simulation.t0_s), predicted (the ship-motion predictor) or "
                       "arrival (the recovery manager's, prediction.first_prediction_s)"),
    OutputField("time_to_5cm_s", "s", "first time the feature error |q - q_d| is under 5 cm"),
    OutputField("error_at_10s_m", "m", "feature error |q - q_d| at tau = 10 s"),
    OutputField("landing_point_10s_m", "m",
                "landing point at tau = 10 s, -(q - q_d) (Fig. 18)" + _VEC, "list"),
    OutputField("max_error_after_10s_m", "m", "largest feature error after tau = 10 s"),
    OutputField("final_error_m", "m", "feature error at the last logged row"),
    _record("contact", "first touchdown of the landing gear on the deck, or null"),
    OutputField("contact.time_s", "s", "landing-phase time of the touchdown"),
    OutputField("contact.position_error_m", "m", "gear offset from the deck centre, in the "
                                                 "deck plane"),
    OutputField("contact.vertical_speed_mps", "m/s", "gear speed relative to the deck along "
                                                     "its normal (positive: into the deck)"),
    OutputField("contact.horizontal_speed_mps", "m/s", "gear speed relative to the deck "
                                                       "across its normal"),
    OutputField("contact.deck_roll_deg", "deg", "deck roll at touchdown"),
    OutputField("contact.deck_pitch_deg", "deg", "deck pitch at touchdown"),
    OutputField("contact.relative_vertical_speed_mps", "m/s",
                "gear speed into the deck relative to the deck's point under it, along the "
                "deck's normal (both rotations included; positive: into the deck)"),
    OutputField("contact.relative_lateral_speed_mps", "m/s",
                "gear speed relative to the deck's point under it, across the normal"),
    OutputField("contact.deck_inclination_deg", "deg", "angle of the deck's normal from the "
                                                       "vertical at touchdown"),
    _flag("contact.safe", "the touchdown kept every limit of the touchdown section"),
    _text("contact.limits_broken", "the touchdown limits it broke (vertical_speed, "
                                   "lateral_speed, deck_inclination, distance), comma-separated"),
    OutputField("contact.deck_x_m", "m", "gear position from the spot along the deck's x axis "
                                         "(forward)"),
    OutputField("contact.deck_y_m", "m", "gear position from the spot along the deck's y axis "
                                         "(to starboard)"),
    _flag("contact.on_deck", "true when the gear met the deck within the flight deck's outline "
                             "(ship.flight_deck); false: missed_deck"),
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
    _record("barrier_at_start", "what the barrier's guarantee needs at tau = 0"),
    OutputField("barrier_at_start.h_m2", "m^2", "h at tau = 0 (smallest over the points)"),
    OutputField("barrier_at_start.h_dot_plus_k1_h_m2ps", "m^2/s",
                "h_dot + k1 h at tau = 0 (smallest over the points)"),
    _flag("barrier_at_start.admissible", "both are >= 0"),
    OutputField("d_hat_rmse_after_3s_mps2", "m/s^2", "RMS error of D_hat against D after 3 s"
                + _VEC, "list"),
    OutputField("d_rms_after_3s_mps2", "m/s^2", "RMS of D after 3 s (the error of no estimate)"
                + _VEC, "list"),
    OutputField("v_hat_rmse_after_1s_mps", "m/s", "RMS error of the observer's V_a after 1 s"
                + _VEC, "list"),
    OutputField("peak_tilt_deg", "deg", "largest angle of U_con from the vertical"),
    OutputField("thrust_margin", "1", "1 - peak thrust demand / helicopter.thrust_max_n"),
    OutputField("tilt_margin_deg", "deg", "controller.limits.max_tilt_deg - peak_tilt_deg"),
    OutputField("seed", "", "noise seed (simulation.seed)", "int"),
    _text("profile", "controller profile: paper or improved"),
    _text("controller", "the controller that flew: built-in (the profile's), or the class of "
                        "a controller of one's own (simulation.controller)"),
    _flag("visibility", "the visibility safety filter was on"),
    _text("noise", "measurement-noise model: paper, centered or none"),
    OutputField("dt_s", "s", "integration step"),
    OutputField("duration_s", "s", "landing-phase duration asked for"),
    OutputField("log_period_s", "s", "time between logged rows"),
    _text("shipland_version", "the shipland that made the file (its release number)"),
    _text("git_commit", "the git commit of the shipland source that made it (null: not run "
                        "from a git checkout, e.g. an installed wheel)"),
    _flag("git_tree_modified", "that checkout had changes not committed (null: no checkout)"),
    _record("prediction", "the ship-motion predictor's search, when t0 was predicted (absent "
                          "with a fixed t0)"),
    OutputField("prediction.t0_s", "s", "the switching time it chose (null: none found)"),
    _flag("prediction.found", "a landing window was found"),
    OutputField("prediction.roll_threshold_rad", "rad", "roll threshold of (21)"),
    OutputField("prediction.pitch_threshold_rad", "rad", "pitch threshold of (21)"),
    OutputField("prediction.heave_rate_threshold_mps", "m/s",
                "heave-rate threshold (only when the window limits it)"),
    OutputField("prediction.sample_period_s", "s", "sample period Ts of the AR fits"),
    OutputField("prediction.horizon_s", "s", "window length Delta t"),
    _text("prediction.criterion", "AR order-selection criterion"),
    _record("prediction.attitude", "with prediction.attitude_source = image: the deck "
                                   "attitude the predictor fitted, from rendered frames"),
    _text("prediction.attitude.source", "image"),
    _count("prediction.attitude.frames", "frames rendered, one per sample"),
    _count("prediction.attitude.missing", "frames without a detection (the last estimate "
                                          "held)"),
    OutputField("prediction.attitude.view_angle_deg", "deg", "line of sight to the deck "
                                                             "centre from the deck's normal"),
    OutputField("prediction.attitude.error_rms_deg", "deg", "RMS of the roll and pitch errors "
                                                            "together over the detected frames"),
    OutputField("prediction.attitude.roll_error_rms_deg", "deg", "RMS roll error over every "
                                                                 "sample fitted"),
    OutputField("prediction.attitude.pitch_error_rms_deg", "deg", "RMS pitch error over every "
                                                                  "sample fitted"),
    OutputField("prediction.predictions", "", "every prediction cycle (t_pred_s, orders, "
                                              "window means, passed, ...); in a campaign "
                                              "table, a nested column (a list of records)",
                "list"),
    _record("recovery", "the recovery manager's record (recovery.enabled; absent without "
                        "it)"),
    _count("recovery.wave_offs", "descents given up and flown back to the hover height"),
    _count("recovery.wave_offs_predicted_touchdown", "wave-offs for a predicted touchdown "
                                                     "beyond the limits"),
    _count("recovery.wave_offs_thrust_margin", "wave-offs for the thrust margin spent"),
    _count("recovery.wave_offs_target_lost", "wave-offs for the target lost"),
    _count("recovery.descents", "descents started"),
    _count("recovery.forecasts", "deck forecasts made"),
    OutputField("recovery.time_to_station_s", "s", "arrival (tau = 0) to station over the "
                                                   "spot at the hover height (null: never)"),
    OutputField("recovery.time_to_wait_s", "s", "arrival to the start of the wait for an "
                                                "opportunity (null: never)"),
    OutputField("recovery.last_descent_s", "s", "start of the last descent (null: none)"),
    OutputField("recovery.time_to_land_s", "s", "arrival to touchdown (null: no contact)"),
    _flag("recovery.first_try", "the gear met the deck without a wave-off"),
    OutputField("recovery.judged_touchdown_s", "s", "the rule's modelled touchdown, from the "
                                                    "last descent's start (reachability rule)"),
    OutputField("recovery.judged_speed_mps", "m/s", "its modelled speed into the deck"),
    OutputField("recovery.judged_inclination_deg", "deg", "its forecast deck inclination"),
    OutputField("recovery.hover_thrust_margin", "1", "1 - peak thrust demand / limit over "
                                                     "the station and wait phases (null: no "
                                                     "hover)"),
    OutputField("recovery.hover_tilt_margin_deg", "deg", "the tilt limit less the passed-on "
                                                         "command's largest tilt over the "
                                                         "station and wait phases"),
    OutputField("recovery.time_approach_s", "s", "time in the approach phase"),
    OutputField("recovery.time_station_s", "s", "time on station, settling"),
    OutputField("recovery.time_wait_s", "s", "time waiting for an opportunity"),
    OutputField("recovery.time_descent_s", "s", "time descending"),
    OutputField("recovery.time_wave_off_s", "s", "time climbing back in wave-offs"),
    _record("securing", "the time on the deck after a landing with the recovery manager "
                        "(recovery.securing; absent otherwise)"),
    OutputField("securing.window_s", "s", "time after contact over which the loads are judged"),
    _flag("securing.deck_lock", "a deck lock holds the helicopter (recovery.securing.deck_lock)"),
    OutputField("securing.least_normal_force_n", "N", "least force of the deck along its "
                                                      "normal (<= 0: lifts off)"),
    _flag("securing.lifts_off", "the deck's normal force reaches zero"),
    OutputField("securing.friction_needed", "1", "largest ratio of the force across the deck "
                                                 "to the force along its normal"),
    OutputField("securing.tipping_ratio", "1", "largest ratio of the tipping moment to the "
                                               "righting moment about the gear's edge"),
    OutputField("securing.hold_down_needed_n", "N", "least pull into the deck that keeps the "
                                                    "helicopter from lifting off, sliding and "
                                                    "tipping"),
    _flag("securing.held", "the deck holds it: no pull needed, or with a lock within "
                           "its force"),
    _record("perception", "the rendered camera's record (camera.perception = rendered; absent "
                          "with the ideal camera)"),
    _count("perception.frames", "frames captured"),
    OutputField("perception.detected_fraction", "1", "frames with an accepted detection"),
    OutputField("perception.corner_error_rms_px", "px", "RMS of the detected corners against "
                                                        "the true projection"),
    _count("perception.loss_episodes", "times the detections stopped"),
    _count("perception.wave_offs", "wave-offs (climbs after camera.rendered.wave_off_after_s "
                                   "without a detection)"),
    OutputField("perception.blind_descent_m", "m", "largest height lost during a wave-off"),
    OutputField("perception.nested_fraction", "1", "frames measured on the nested marker"),
    OutputField("perception.deck_attitude_error_rms_deg", "deg",
                "RMS of the deck roll and pitch from the image against the true ones"),
    OutputField("perception.start_moved_m", "m", "how far the start was moved so that the "
                                                 "camera sees the spot "
                                                 "(camera.rendered.start_in_view)"),
    OutputField("wall_time_s", "s", "wall-clock time of the run"),
)

#: Columns of a campaign's table that are not metrics (the metrics follow, flattened).
CAMPAIGN_FIELDS: tuple[OutputField, ...] = (
    OutputField("index", "", "run index i", "int"),
    OutputField("seed_entropy", "", "the master seed: run i draws from "
                                    "SeedSequence(seed_entropy).spawn(N)[i]", "int"),
    OutputField("noise_seed", "", "the run's simulation.seed", "int"),
    OutputField("KEY, KEY.x, ...", "from the name", "each sampled parameter by its dotted field "
                                                    "name, lists by component"),
    _text("status", "the run's status, or failed when the simulation raised"),
    _text("error", "the exception text of a failed run, else null"),
    _flag("contact", "true when the gear met the deck (the contact record's fields follow as "
                     "contact.time_s, ...)"),
)

#: Unit suffixes of field and metric names (the longest match wins).
NAME_UNITS = {
    "m": "m", "m2": "m^2", "m2ps": "m^2/s", "s": "s", "mps": "m/s", "mps2": "m/s^2", "n": "N",
    "nm": "N m", "deg": "deg", "rad": "rad", "radps": "rad/s", "kg": "kg", "kgm2": "kg m^2",
    "hz": "Hz", "px": "px", "kn": "kn", "1ps": "1/s",
}
_COMPONENT = re.compile(r"\.(x|y|z|\d+)$")


def component_names(key: str, size: int) -> list[str]:
    """Column names of a list of ``size`` numbers under ``key``: ``KEY.x``, ``KEY.y``,
    ``KEY.z`` for a 3-vector, else ``KEY.0``, ``KEY.1``, ..."""
    if size == len(VECTOR_COMPONENTS):
        return [f"{key}.{c}" for c in VECTOR_COMPONENTS]
    return [f"{key}.{i}" for i in range(size)]


def _numbers(value: Any) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) or v is None
               for v in value)


def flatten_metrics(metrics: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Every metric of a ``metrics.json`` record as a column: the one key convention of
    campaigns, reports and comparisons (see the module docstring).

    Parameters
    ----------
    metrics : mapping
        A run's metrics (or a part of them, with ``prefix``).
    prefix : str
        Dotted key of ``metrics`` inside the whole record (``"contact."``).

    Returns
    -------
    dict
        Scalar values by dotted key, in the record's order: ``{"status": "landed",
        "landing_point_10s_m.x": 0.01, ..., "contact": True, "contact.time_s": 10.4, ...}``;
        a record of :data:`PRESENCE_RECORDS` gives a boolean of its own name (its fields are
        absent when it is null); a vector metric that a run could not give has its three
        columns, null; a list that is not all numbers (``prediction.predictions``) is kept as
        it is.
    """
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if name in PRESENCE_RECORDS:
            out[name] = value is not None
        if isinstance(value, Mapping):
            out.update(flatten_metrics(value, f"{name}."))
        elif isinstance(value, list | tuple) and value and _numbers(value):
            out.update(zip(component_names(name, len(value)), value, strict=True))
        elif value is None and name in VECTOR_METRICS:  # the same columns, null
            out.update(dict.fromkeys(component_names(name, len(VECTOR_COMPONENTS))))
        elif name not in PRESENCE_RECORDS or value is not None:
            out[name] = list(value) if isinstance(value, tuple) else value
    return out


def unit_from_name(name: str) -> str | None:
    """The unit a name carries in its last suffix (``mass_kg``: kg), a component suffix
    (``.x``, ``.0``) stripped first; None when it carries none."""
    stem = _COMPONENT.sub("", name).rsplit(".", 1)[-1]
    for suffix in sorted(NAME_UNITS, key=len, reverse=True):
        if stem.endswith(f"_{suffix}"):
            return NAME_UNITS[suffix]
    return None


_METRICS = {f.key: f for f in METRIC_FIELDS}
#: The metrics that are 3-vectors (columns ``.x``, ``.y``, ``.z``).
VECTOR_METRICS = tuple(f.key for f in METRIC_FIELDS if f.kind == "list" and f.unit)
_FIXED = {f.key: f for f in CAMPAIGN_FIELDS if " " not in f.key}


def column_field(name: str) -> OutputField | None:
    """The documented field of a campaign column (a metric's, a component's of a vector
    metric, or a fixed column's); None for a sampled parameter and an unknown name."""
    field = _FIXED.get(name) or _METRICS.get(name)
    if field is None and _COMPONENT.search(name):
        vector = _METRICS.get(_COMPONENT.sub("", name))
        if vector is not None and vector.kind == "list":
            component = _COMPONENT.search(name).group(1)
            field = OutputField(name, vector.unit,
                                f"{vector.description.replace(_VEC, '')}, {component}")
    return field


def column_unit(name: str) -> str | None:
    """The unit of a campaign table column, or None where it has none (text, flags,
    identifiers, a parameter whose field name carries no unit)."""
    field = column_field(name)
    unit = field.unit if field is not None else unit_from_name(name)
    return unit or None


def column_description(name: str) -> str:
    """The meaning of a campaign table column (a sampled parameter: its schema field)."""
    field = column_field(name)
    if field is not None:
        return field.description
    return "a sampled parameter: the schema field of this name (docs: Scenario files)"


def metric_keys(metrics: Mapping[str, Any], prefix: str = "") -> list[str]:
    """The dotted keys of a ``metrics.json`` dictionary (nested records by ``a.b``; the items of
    ``prediction.predictions`` are not walked)."""
    keys = []
    for key, value in metrics.items():
        dotted = f"{prefix}{key}"
        keys.append(dotted)
        if isinstance(value, Mapping):
            keys.extend(metric_keys(value, f"{dotted}."))
    return keys


def campaign_columns() -> list[OutputField]:
    """The columns of a campaign table, in order: the fixed ones, then every metric flattened
    as :func:`flatten_metrics` does (records by ``record.field``, 3-vectors by ``.x``, ``.y``,
    ``.z``); the sampled parameters' columns (``KEY``) stand for themselves."""
    fixed = {f.key: f for f in CAMPAIGN_FIELDS}
    out = [f for f in CAMPAIGN_FIELDS if f.key not in ("status", "error", "contact")]
    for f in METRIC_FIELDS:
        if f.key == "status":
            out += [fixed["status"], fixed["error"]]
        elif f.key in PRESENCE_RECORDS:
            out.append(fixed[f.key])
        elif f.kind == "record":
            continue
        elif f.kind == "list" and f.key != "prediction.predictions":
            description = f.description.replace(_VEC, "")
            out.extend(OutputField(name, f.unit, f"{description}, {name[-1]}")
                       for name in component_names(f.key, len(VECTOR_COMPONENTS)))
        else:
            out.append(f)
    return out
