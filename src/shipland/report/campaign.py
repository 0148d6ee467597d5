"""The report of a campaign folder (``shipland campaign``): landing points, histograms, status
counts, a sortable per-run table and the commands that replay the worst runs."""

from __future__ import annotations

import json
import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

import shipland.report.html as html
from shipland.config.dotted import nested
from shipland.report.data import histogram, series

#: How bad each status is, worst first (the order of the worst-runs list).
SEVERITY = ("failed", "diverged", "missed_deck", "unsafe_touchdown", "target_lost",
            "no_window", "no_safe_window", "timeout", "converged", "landed")
#: Runs listed with their replay command.
WORST_RUNS = 5
#: Captions of the four histograms (their dashed lines).
HISTOGRAM_NOTES = (
    "Touchdown error of the runs with contact; dashed: the 5 cm goal.",
    "Vertical speed at contact; dashed: the 0.5 m/s goal.",
    "Thrust margin, 1 - peak thrust demand / limit; dashed: the limit.",
    "Horizontal landing-point error at 10 s; dashed: the target square's half side.",
)
#: Columns of the per-run table: (column, title, scale, decimals); computed ones included.
TABLE_COLUMNS = (
    ("index", "run", 1.0, None),
    ("status", "status", 1.0, None),
    ("contact.position_error_m", "touchdown error (cm)", 100.0, 2),
    ("contact.vertical_speed_mps", "vertical speed (m/s)", 1.0, 3),
    ("contact.relative_vertical_speed_mps", "speed into the deck (m/s)", 1.0, 3),
    ("contact.deck_inclination_deg", "deck inclination (deg)", 1.0, 2),
    ("contact.time_s", "contact time (s)", 1.0, 2),
    ("recovery.wave_offs", "wave-offs", 1.0, None),
    ("landing_error_10s_m", "landing error at 10 s (cm)", 100.0, 2),
    ("landing_point_10s_m.x", "x at 10 s (m)", 1.0, 4),
    ("landing_point_10s_m.y", "y at 10 s (m)", 1.0, 4),
    ("min_h_m2", "min h (mm^2)", 1e6, 3),
    ("peak_thrust_demand_n", "peak thrust (N)", 1.0, 2),
    ("thrust_margin", "thrust margin (%)", 100.0, 2),
    ("noise_seed", "noise seed", 1.0, None),
)


def column(table: pa.Table, name: str) -> np.ndarray:
    """A numeric column as float64, NaN for null (all NaN when absent)."""
    if name not in table.column_names:
        return np.full(table.num_rows, np.nan)
    values = table.column(name).to_pylist()
    return np.array([np.nan if v is None or isinstance(v, str) else float(v) for v in values])


def strings(table: pa.Table, name: str) -> list[str]:
    """A column as text ("" for null or absent)."""
    if name not in table.column_names:
        return [""] * table.num_rows
    return ["" if v is None else str(v) for v in table.column(name).to_pylist()]


def thrust_margin(table: pa.Table, thrust_max_n: float) -> np.ndarray:
    """``1 - peak thrust demand / limit`` of each run: the ``thrust_margin`` column where the
    run has it, computed from ``peak_thrust_demand_n`` and ``thrust_max_n`` elsewhere."""
    stored = column(table, "thrust_margin")
    computed = 1.0 - column(table, "peak_thrust_demand_n") / thrust_max_n
    return np.where(np.isfinite(stored), stored, computed)


def derived_columns(table: pa.Table, thrust_max_n: float) -> dict[str, np.ndarray]:
    """Every numeric column the report shows, by name, the computed ones included
    (``landing_error_10s_m``: horizontal distance of the 10 s landing point; ``thrust_margin``
    as :func:`thrust_margin`)."""
    names = [c for c, *_ in TABLE_COLUMNS if c not in ("status",)]
    out = {name: column(table, name) for name in names}
    out["landing_error_10s_m"] = np.hypot(out["landing_point_10s_m.x"],
                                          out["landing_point_10s_m.y"])
    out["thrust_margin"] = thrust_margin(table, thrust_max_n)
    return out


def worst_runs(status: Sequence[str], error: np.ndarray, count: int = WORST_RUNS) -> list[int]:
    """Positions of the ``count`` worst runs: by status (:data:`SEVERITY`, unknown statuses
    first), then by the larger ``error`` (NaN counts as the largest).

    Parameters
    ----------
    status : sequence of str
        Each run's status.
    error : ndarray
        Each run's error (m): the touchdown error, else the 10 s landing error.
    count : int
        How many.

    Returns
    -------
    list of int
        Row positions, worst first.
    """
    rank = {s: i for i, s in enumerate(SEVERITY)}
    keyed = [(rank.get(s, -1), -(np.inf if not np.isfinite(e) else e), i)
             for i, (s, e) in enumerate(zip(status, error, strict=True))]
    return [i for *_, i in sorted(keyed)[:count]]


def replay_command(folder: str | Path, index: int) -> str:
    """The shell command that runs campaign row ``index`` again, with its figures."""
    return f"shipland replay {shlex.quote(str(folder))} {int(index)}"


def status_counts(status: Sequence[str]) -> dict[str, int]:
    """Runs per status, in :data:`SEVERITY` order (then any other status), zeros left out."""
    counts = {s: list(status).count(s) for s in SEVERITY}
    for s in status:
        counts.setdefault(s, list(status).count(s))
    return {s: n for s, n in counts.items() if n}


def varied_columns(names: Sequence[str], vary: Sequence[str]) -> list[str]:
    """The table's columns that hold the ``--vary`` samples (``KEY`` itself, or its components
    ``KEY.x``, ``KEY.0``, ... for a list field), in the order of ``vary``."""
    out: list[str] = []
    for text in vary:
        key = text.split("=", 1)[0].split("[", 1)[0].strip()
        out += [n for n in names if (n == key or n.startswith(f"{key}.")) and n not in out]
    return out


def table_rows(table: pa.Table, numbers: Mapping[str, np.ndarray],
               extra: Sequence[str] = ()) -> list[list[Any]]:
    """Rows of the per-run table: :data:`TABLE_COLUMNS` in their units, then the ``extra``
    columns as they are (numbers to 6 significant digits); None where a value is missing."""
    status = strings(table, "status")
    extras = {name: table.column(name).to_pylist() for name in extra}
    rows = []
    for i in range(table.num_rows):
        row: list[Any] = []
        for name, _, factor, decimals in TABLE_COLUMNS:
            if name == "status":
                row.append(status[i])
                continue
            value = float(numbers[name][i])
            if not np.isfinite(value):
                row.append(None)
            elif decimals is None:
                row.append(int(value))
            else:
                row.append(round(value * factor, decimals))
        for name in extra:
            value = extras[name][i]
            row.append(float(f"{value:.6g}") if isinstance(value, float) else value)
        rows.append(row)
    return rows


def campaign_data(table: pa.Table, numbers: Mapping[str, np.ndarray],
                  half_side_m: float) -> dict[str, Any]:
    """The data block of a campaign report: landing points and histograms. Whether a point
    is inside the square comes from the table's own numbers
    (:func:`shipland.campaign.summary.inside_square`, as ``summary.json`` counts), not from
    the coordinates rounded for drawing."""
    from shipland.campaign.summary import inside_square

    return {
        "kind": "campaign",
        "target_half_side_m": half_side_m,
        "points": {"x": series(numbers["landing_point_10s_m.x"], 4),
                   "y": series(numbers["landing_point_10s_m.y"], 4),
                   "inside": [bool(v) for v in inside_square(table, half_side_m)],
                   "index": [int(v) if np.isfinite(v) else None for v in numbers["index"]]},
        "histograms": [
            {"title": "touchdown error", "xlabel": "contact position error (cm)",
             "marker": 5.0, **histogram(100 * numbers["contact.position_error_m"])},
            {"title": "vertical speed", "xlabel": "vertical speed at contact (m/s)",
             "marker": 0.5, **histogram(np.abs(numbers["contact.vertical_speed_mps"]))},
            {"title": "thrust margin", "xlabel": "1 - peak thrust demand / limit (%)",
             "marker": 0.0, **histogram(100 * numbers["thrust_margin"])},
            {"title": "landing error at 10 s", "xlabel": "horizontal landing-point error (cm)",
             "marker": 100 * half_side_m, **histogram(100 * numbers["landing_error_10s_m"])},
        ],
    }


def worst_table(folder: Path, table: pa.Table, numbers: Mapping[str, np.ndarray]) -> str:
    """The table of the worst runs (:func:`worst_runs`) with the command replaying each."""
    status, message = strings(table, "status"), strings(table, "message")
    error = np.where(np.isfinite(numbers["contact.position_error_m"]),
                     numbers["contact.position_error_m"], numbers["landing_error_10s_m"])
    rows = []
    for i in worst_runs(status, error):
        index = int(numbers["index"][i])
        rows.append([index, status[i], round(100 * error[i], 2) if np.isfinite(error[i]) else None,
                     message[i], replay_command(folder, index)])
    return ("<p>Worst first: by status (failed, diverged, target lost, no window, timeout, "
            "converged, landed), then by the touchdown error (the 10 s landing error without "
            "contact). Each command runs that row again with its figures.</p>"
            + html.table(["run", "status", "error (cm)", "message", "replay"], rows,
                         css="worst"))


def recovery_html(rec: Mapping[str, Any] | None) -> str:
    """The recovery manager's outcomes of ``summary.json`` as a table ("" without them):
    landed on the first try and after N wave-offs, no safe window, unsafe touchdown, lost
    target, the landings within the precise goals, the time from arrival to touchdown and the
    landings the deck held (with the hold-down force they needed)."""
    if not rec:
        return ""
    rows: list[list[Any]] = [["landed on the first try", rec["landed_first_try"]]]
    rows += [[f"landed after {n} wave-off{'s' if int(n) > 1 else ''}", c]
             for n, c in rec["landed_after_wave_offs"].items()]
    precise = rec["precise"]
    to_land = rec["time_to_land_s"]

    def fmt(v, unit):
        return "n/a" if v is None else f"{v:.1f} {unit}"

    rows += [["landed within " + f"{rec['landed_within_s']:g} s of arrival", rec["landed_in_time"]],
             ["no safe window", rec["no_safe_window"]],
             ["unsafe touchdown", rec["unsafe_touchdown"]],
             ["target lost", rec["target_lost"]], ["other", rec["other"]],
             ["all runs", rec["of"]],
             [f"landings within {100 * precise['max_error_m']:g} cm and "
              f"{precise['max_speed_mps']:g} m/s", f"{precise['count']} of "
              f"{precise['of_landed']}"],
             ["time from arrival to touchdown, p50 / p95 / max",
              f"{fmt(to_land['p50'], 's')} / {fmt(to_land['p95'], 's')} / "
              f"{fmt(to_land['max'], 's')}"]]
    secured = rec.get("secured")
    if secured:
        needed = secured["hold_down_needed_n"]
        rows += [["landings the deck held (securing)", f"{secured['count']} of "
                  f"{secured['of_landed']}"],
                 ["hold-down force needed, p50 / p95 / max",
                  f"{fmt(needed['p50'], 'N')} / {fmt(needed['p95'], 'N')} / "
                  f"{fmt(needed['max'], 'N')}"]]
    return html.table(["outcome", "runs"], rows, css="counts")


def campaign_report(folder: str | Path) -> str:
    """The HTML of the report of the campaign folder ``folder``."""
    from shipland.campaign.store import CampaignStore

    folder = Path(folder)
    store = CampaignStore(folder)
    manifest = store.read_manifest() or {}
    summary_path = folder / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    config = manifest.get("config") or {}
    half = float(nested(config, "target.half_side_m", 0.1))
    table = store.read_table()
    subtitle = (f"scenario {manifest.get('scenario', '?')}; {manifest.get('runs', '?')} runs, "
                f"master seed {manifest.get('master_seed', '?')}"
                + (f"; vary {', '.join(manifest['vary'])}" if manifest.get("vary") else "")
                + (f"; {html.made_by(manifest)}" if html.made_by(manifest) else ""))
    title = f"shipland campaign: {folder.name}"
    figures = html.section("Figures", html.figures(html.figure_paths(folder)), "figures")
    if table is None or table.num_rows == 0:
        return html.page(title, subtitle, "<p>No runs recorded yet.</p>" + figures,
                         {"kind": "campaign",
                          "points": {"x": [], "y": [], "inside": [], "index": []},
                          "histograms": [], "target_half_side_m": half})
    numbers = derived_columns(table, float(nested(config, "helicopter.thrust_max_n", 85.0)))
    counts = status_counts(strings(table, "status"))
    counts_html = html.table(["status", "runs"], [*counts.items(), ("all", table.num_rows)],
                             css="counts")
    overview = (
        f'<div class="grid2"><figure><canvas id="landing-points" width="460" height="460">'
        "</canvas><figcaption>Horizontal landing points at 10 s from the deck centre (Fig. 18) "
        "with the target square; red: outside it.</figcaption></figure>"
        f"<div><h3>Status</h3>{counts_html}</div></div>"
        '<div class="grid2">' + "".join(
            f'<figure><canvas id="hist-{k}" width="460" height="240"></canvas>'
            f"<figcaption>{html.escape(note)}</figcaption></figure>"
            for k, note in enumerate(HISTOGRAM_NOTES)) + "</div>")
    extra = varied_columns(table.column_names, manifest.get("vary") or [])
    header = [title_ for _, title_, *_ in TABLE_COLUMNS] + extra
    runs_table = ('<p>Click a column title to sort.</p><div class="scroll">'
                  + html.table(header, table_rows(table, numbers, extra), css="runs",
                             sortable=True)
                  + "</div>")
    recovery = recovery_html(summary.get("recovery"))
    body = "".join([
        html.section("Overview", overview, "overview"),
        *([html.section("Recovery", recovery, "recovery")] if recovery else []),
        html.section("Worst runs", worst_table(folder, table, numbers), "worst"),
        html.section("Runs", runs_table, "runs"),
        html.section("Summary", f"<pre>{html.escape(json.dumps(summary, indent=2))}</pre>",
                     "summary", open_=False),
        figures,
    ])
    return html.page(title, subtitle, body, campaign_data(table, numbers, half))
