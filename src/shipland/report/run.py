"""The report of one run folder (``shipland run``): replay, metrics, configuration, figures."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

import shipland.report.html as html
from shipland.analysis.catalog import flatten_metrics
from shipland.config.dotted import nested
from shipland.report.data import (
    REPLAY_RATE_HZ,
    decimation_indices,
    load_config,
    load_run_signals,
    series,
)

#: Signals the replay reads (``timeseries.npz`` names).
REPLAY_SIGNALS = ("time", "position", "quaternion", "ship_position", "ship_euler", "image_u",
                  "image_n", "h", "thrust", "thrust_demand", "gear_height", "recovery_phase")
#: Rate of the h and thrust curves under the replay (Hz).
PLOT_RATE_HZ = 100.0
#: Most replay frames and curve points of a page: a long run (the recovery manager's wait of
#: up to 10 minutes) is replayed at a lower rate.
MAX_FRAMES, MAX_CURVE_POINTS = 6000, 12000


def camera_view(config: Mapping[str, Any]) -> dict[str, Any]:
    """What the 3-D view and the image plane need of ``camera`` (lengths in mm on the image).

    Parameters
    ----------
    config : mapping
        The resolved configuration (``config.toml`` as a dict).

    Returns
    -------
    dict
        ``model`` (gimbal, strapdown), ``shape`` (circle, or rectangle for a body-fixed
        rectangular sensor), ``radius_mm``, ``half_widths_mm``, ``focal_mm``, ``tilt_deg`` and
        ``mount_m`` (camera position in body axes).
    """
    model = nested(config, "camera.model", "gimbal")
    shape = nested(config, "camera.fov_shape", "circle")
    return {
        "model": model,
        "shape": "rectangle" if model == "strapdown" and shape == "rectangle" else "circle",
        "radius_mm": 1e3 * float(nested(config, "camera.fov_radius_m", 7e-3)),
        "half_widths_mm": [1e3 * float(v)
                           for v in nested(config, "camera.fov_half_widths_m", [6e-3, 4.5e-3])],
        "focal_mm": 1e3 * float(nested(config, "camera.focal_length_m", 3.2e-3)),
        "tilt_deg": float(nested(config, "camera.tilt_deg", 0.0)) if model == "strapdown" else 0.0,
        "mount_m": ([float(v) for v in nested(config, "camera.mount_offset_m", [0.0, 0.0, 0.0])]
                    if model == "strapdown" else [0.0, 0.0, 0.0]),
    }


def replay_data(signals: Mapping[str, np.ndarray], rate_hz: float = REPLAY_RATE_HZ,
                plot_rate_hz: float = PLOT_RATE_HZ) -> dict[str, Any]:
    """The signals of the replay, decimated and rounded for the page.

    Parameters
    ----------
    signals : mapping of ndarray
        At least :data:`REPLAY_SIGNALS` (``h`` and the thrusts may be absent).
    rate_hz : float
        Rate of the replay frames (3-D view, image plane).
    plot_rate_hz : float
        Rate of the h and thrust curves.

    Returns
    -------
    dict
        ``frames``: ``t`` (s), ``pos``, ``ship`` (m, NED), ``quat`` (scalar first, body to
        NED), ``euler`` (ship roll, pitch, yaw, rad), ``u``, ``n`` (mm, four points);
        ``curves``: ``t`` (s), ``h`` (mm^2), ``thrust``, ``thrust_demand`` (N), ``gear`` (m),
        ``phase`` (the recovery manager's, 0 without it). A run longer than
        :data:`MAX_FRAMES` / ``rate_hz`` is decimated further.
    """
    time = np.asarray(signals["time"], dtype=float).reshape(-1)
    span = float(time[-1] - time[0]) if time.size > 1 else 0.0
    if span > 0.0:
        rate_hz = min(rate_hz, MAX_FRAMES / span)
        plot_rate_hz = min(plot_rate_hz, MAX_CURVE_POINTS / span)
    k = decimation_indices(time, rate_hz)
    frames = {
        "t": series(time[k], 4),
        "pos": series(signals["position"][k], 4),
        "ship": series(signals["ship_position"][k], 4),
        "quat": series(signals["quaternion"][k], 5),
        "euler": series(signals["ship_euler"][k], 5),
        "u": series(signals["image_u"][k], 4, 1e3),
        "n": series(signals["image_n"][k], 4, 1e3),
    }
    j = decimation_indices(time, plot_rate_hz)

    def curve(name: str, decimals: int, scale: float = 1.0) -> list[Any]:
        if name not in signals:
            return [None] * len(j)
        return series(np.asarray(signals[name], dtype=float).reshape(len(time), -1)[j, 0],
                      decimals, scale)

    curves = {"t": series(time[j], 4), "h": curve("h", 4, 1e6), "thrust": curve("thrust", 3),
              "thrust_demand": curve("thrust_demand", 3), "gear": curve("gear_height", 4),
              "phase": curve("recovery_phase", 0)}
    return {"frames": frames, "curves": curves}


def run_data(signals: Mapping[str, np.ndarray], config: Mapping[str, Any],
             metrics: Mapping[str, Any]) -> dict[str, Any]:
    """The data block of a run report (``kind = "run"``): replay, camera and limits."""
    contact = metrics.get("contact") or {}
    return {
        "kind": "run",
        **replay_data(signals),
        "camera": camera_view(config),
        "target_half_side_m": float(nested(config, "target.half_side_m", 0.1)),
        "thrust_max_n": float(nested(config, "helicopter.thrust_max_n", 85.0)),
        "contact_t": contact.get("time_s"),
        "status": metrics.get("status"),
    }


REPLAY_HTML = "\n" + html.playback_controls((0.25, 0.5, 1, 2, 4)) + """<div class="replay">
  <figure class="view"><canvas id="view3d" width="720" height="520"></canvas>
    <figcaption>3-D replay (drag to turn, wheel to zoom): deck and target square, body axes
    <span class="x">x</span> <span class="y">y</span> <span class="z">z</span>, the camera's
    field of view, the path so far; NED, altitude up.</figcaption></figure>
  <figure class="view"><canvas id="image" width="440" height="440"></canvas>
    <figcaption>Image plane (mm): field of view and the four target points, with their
    tracks so far.</figcaption></figure>
</div>
<div class="curves">
  <figure><canvas id="plot-h" width="580" height="220"></canvas>
    <figcaption>Barrier h of the worst point (mm&#178;); below 0 a point is outside the view.
    </figcaption></figure>
  <figure><canvas id="plot-thrust" width="580" height="220"></canvas>
    <figcaption>Thrust (N): applied, demanded, and the limit.</figcaption></figure>
</div>
"""


RECOVERY_HTML = """<div class="curves">
  <figure><canvas id="plot-phase" width="580" height="220"></canvas>
    <figcaption>The recovery manager's phase: 1 approach, 2 station, 3 wait, 4 descent,
    5 wave-off.</figcaption></figure>
  <figure><canvas id="plot-gear" width="580" height="220"></canvas>
    <figcaption>Gear height above the deck plane (m).</figcaption></figure>
</div>
"""


def subtitle(metrics: Mapping[str, Any], config: Mapping[str, Any]) -> str:
    """One line: scenario, profile, status and its message, and the shipland that made it."""
    parts = [f"scenario {nested(config, 'name', '?')}",
             f"profile {nested(config, 'simulation.profile', '?')}",
             f"status {metrics.get('status', '?')}"]
    if metrics.get("message"):
        parts[-1] += f" ({metrics['message']})"
    if html.made_by(metrics):
        parts.append(html.made_by(metrics))
    return "; ".join(parts)


def phases_html(signals: Mapping[str, np.ndarray], metrics: Mapping[str, Any]) -> str:
    """The recovery manager's phases of a run as a table (each stretch's phase, start, end and
    length, s) under its outcome, wave-offs, time to land and, after a landing, its securing on
    the deck; "" without the manager."""
    from shipland.analysis.phases import phase_stretches
    from shipland.control.recovery_block import PHASE_NAMES

    if "recovery_phase" not in signals:
        return ""
    stretches = phase_stretches(signals["time"], signals["recovery_phase"])
    if not stretches:
        return ""
    rec = metrics.get("recovery") or {}
    to_land = rec.get("time_to_land_s")
    line = (f"<p>{html.escape(metrics.get('status', ''))}: {rec.get('wave_offs', 0)} wave-offs"
            f", {rec.get('descents', 0)} descents, time from arrival to touchdown "
            f"{'n/a' if to_land is None else f'{to_land:.1f} s'}.</p>")
    secure = metrics.get("securing")
    if secure:  # the time on the deck after the landing (shipland.dynamics.securing)
        how = ("held by the deck lock" if secure["deck_lock"] else "held by the gear's friction")
        if not secure["held"]:
            how = "not held"
        def num(key, digits):
            value = secure.get(key)
            return "n/a" if value is None else f"{value:.{digits}f}"

        line += (f"<p>On the deck for {secure['window_s']:g} s after contact: {how} (least "
                 f"normal force {num('least_normal_force_n', 1)} N, friction needed "
                 f"{num('friction_needed', 3)}, hold-down needed "
                 f"{num('hold_down_needed_n', 1)} N).</p>")
    rows = [[PHASE_NAMES.get(p, str(p)), round(a, 2), round(b, 2), round(b - a, 2)]
            for a, b, p in stretches]
    return line + html.table(["phase", "from (s)", "to (s)", "for (s)"], rows, css="counts")


def run_report(folder: str | Path) -> str:
    """The HTML of the report of the run folder ``folder``.

    Parameters
    ----------
    folder : str or Path
        A ``shipland run`` folder: ``metrics.json``, ``timeseries.npz``, ``config.toml`` and
        the PNG figures (any of them may be missing; the report says so).
    """
    folder = Path(folder)
    metrics = (json.loads((folder / "metrics.json").read_text())
               if (folder / "metrics.json").is_file() else {})
    config, config_text = load_config(folder / "config.toml")
    signals = load_run_signals(folder, REPLAY_SIGNALS)
    has_rows = "time" in signals and np.size(signals["time"]) > 0
    data = run_data(signals, config, metrics) if has_rows else {"kind": "run", "frames": None}
    replay = REPLAY_HTML if has_rows else "<p>No logged rows to replay.</p>"
    phases = phases_html(signals, metrics) if has_rows else ""
    if phases:
        replay += RECOVERY_HTML
    body = "".join([
        html.section("Replay", replay, "replay"),
        *([html.section("Recovery", phases, "recovery")] if phases else []),
        html.section("Metrics", html.metrics_table(flatten_metrics(metrics)), "metrics"),
        html.section("Configuration", f"<pre>{html.escape(config_text)}</pre>", "config",
                     open_=False),
        html.section("Figures", html.figures(html.figure_paths(folder)), "figures"),
    ])
    return html.page(f"shipland run: {folder.name}", subtitle(metrics, config), body, data)
