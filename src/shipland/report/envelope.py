"""The report of an envelope folder (``shipland envelope``): the chart, drawn in the page so
that a click on a cell opens that cell's campaign (its statistics, status counts, worst runs
with their replay commands and a sortable table of its runs, as a campaign's report shows
them), the table of every cell, and the chart's figure files."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

import shipland.report.html as html
from shipland.config.dotted import nested
from shipland.report.campaign import (
    TABLE_COLUMNS,
    derived_columns,
    status_counts,
    strings,
    table_rows,
    worst_table,
)

#: Size of a panel of the chart in the page (px) and its outer radius.
PANEL_PX, RADIUS_PX = 440, 190
#: Columns of the cells table: (column, title).
CELL_TABLE = (
    ("cell", "cell"), ("variant", "variant"), ("sea_state", "sea state"),
    ("waves_from_deg", "waves from (deg)"), ("wind_speed_kn", "wind (kn)"),
    ("from_deg", "from (deg)"), ("runs", "runs"), ("safe_rate", "safe rate"),
    ("safe_low", "safe low"), ("safe_high", "safe high"), ("precise_rate", "precise rate"),
    ("precise_low", "precise low"), ("wave_offs_per_run", "wave-offs per run"),
    ("median_time_to_land_s", "median time to land (s)"),
    ("median_contact_time_s", "median contact time (s)"),
    ("min_thrust_margin", "least thrust margin"),
    ("min_tilt_margin_deg", "least tilt margin (deg)"),
    ("in_envelope", "in envelope"), ("status_counts", "statuses"),
)


def _xy(speed: float, direction_deg: float, scale: float) -> tuple[float, float]:
    """A point of the chart: the bow up, starboard to the right, speed outward."""
    a = math.radians(direction_deg)
    return speed * scale * math.sin(a), -speed * scale * math.cos(a)


def _arc(speed: float, d0: float, d1: float, scale: float, steps: int = 12) -> list[tuple]:
    return [_xy(speed, d0 + (d1 - d0) * k / steps, scale) for k in range(steps + 1)]


def _path(points: list[tuple[float, float]], close: bool = True) -> str:
    text = " ".join(f"{'M' if k == 0 else 'L'}{x:.1f},{y:.1f}" for k, (x, y) in
                    enumerate(points))
    return text + (" Z" if close else "")


def chart_svg(table: pa.Table, rows: np.ndarray, title: str) -> str:
    """One panel of the chart as SVG: a wedge per cell coloured by its safe-touchdown rate
    (``data-cell`` its cell number, its numbers in a tooltip), the envelope's boundary in
    black, rings at the wind speeds and rays at the directions."""
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    from shipland.campaign.envelope_chart import COLORMAP, boundary_segments, panel_geometry

    cmap = colormaps[COLORMAP]
    geo = panel_geometry(table, rows)
    dir_edges, speed_edges = geo["dir_edges"], geo["speed_edges"]
    scale = RADIUS_PX / max(float(speed_edges[-1]), 1e-9)
    low = table.column("safe_low").to_pylist()
    parts, outline = [], []
    for i in range(geo["speeds"].size):
        for j in range(geo["dirs"].size):
            row = int(geo["index"][i, j])
            if row < 0:
                continue
            s0, s1, d0, d1 = speed_edges[i], speed_edges[i + 1], dir_edges[j], dir_edges[j + 1]
            points = _arc(s1, d0, d1, scale) + _arc(s0, d1, d0, scale)
            rate = geo["rates"][i, j]
            fill = "#cccccc" if not np.isfinite(rate) else to_hex(cmap(float(rate)))
            cell = int(table.column("cell")[row].as_py())
            tip = (f"cell {cell}: {geo['speeds'][i]:g} kn from {geo['dirs'][j]:g} deg; safe "
                   + ("-" if not np.isfinite(rate) else f"{100 * rate:.0f} %")
                   + (f" (lower bound {100 * low[row]:.0f} %)" if low[row] is not None else ""))
            parts.append(f'<path class="cell" data-cell="{cell}" d="{_path(points)}" '
                         f'fill="{fill}" stroke="#fff" stroke-width="0.6">'
                         f"<title>{html.escape(tip)}</title></path>")
    for kind, a, b, c in boundary_segments(geo["envelope"], dir_edges, speed_edges):
        points = _arc(a, b, c, scale) if kind == "arc" else [_xy(b, a, scale), _xy(c, a, scale)]
        outline.append(f'<path d="{_path(points, close=False)}" fill="none" stroke="#000" '
                       'stroke-width="2.6"/>')
    labels = []
    for s in geo["speeds"]:
        x, y = _xy(float(s), float(dir_edges[0]), scale)
        labels.append(f'<text x="{x:.1f}" y="{y:.1f}" class="tick">{s:g}</text>')
    for d in geo["dirs"]:
        x, y = _xy(float(speed_edges[-1]) * 1.08, float(d), scale)
        labels.append(f'<text x="{x:.1f}" y="{y:.1f}" class="tick" text-anchor="middle">'
                      f"{d:g}&#176;</text>")
    corners = [_xy(float(speed_edges[-1]) * 1.15, float(d), scale)
               for d in np.linspace(dir_edges[0], dir_edges[-1], 37)] + [(0.0, 0.0)]
    xs, ys = [p[0] for p in corners], [p[1] for p in corners]
    box = (min(xs) - 20, min(ys) - 20, max(xs) - min(xs) + 40, max(ys) - min(ys) + 40)
    return (f'<figure class="envelope-panel"><svg viewBox="{box[0]:.0f} {box[1]:.0f} '
            f'{box[2]:.0f} {box[3]:.0f}" width="{PANEL_PX}" role="img" '
            f'aria-label="{html.escape(title)}">' + "".join(parts) + "".join(outline)
            + "".join(labels) + "</svg>"
            f"<figcaption>{html.escape(title)}: wind over the deck (kn outward), from the "
            "bow (deg around, starboard to the right); colour the safe-touchdown rate (red 0, "
            "green 1), black the envelope's boundary. Click a cell for its campaign."
            "</figcaption></figure>")


def cell_campaign(folder: Path, table: pa.Table, cell_row: dict[str, Any],
                  thrust_max_n: float) -> str:
    """A cell's campaign: its numbers, its status counts, its worst runs (with the commands that
    replay them) and its runs (``table``, the cell's rows), sortable."""
    cell = cell_row["cell"]
    where = ", ".join(f"{k} {cell_row[k]}" for k in ("variant", "sea_state", "waves_from_deg")
                      if k in cell_row)
    head = (f"<h3>Cell {cell}: {cell_row['wind_speed_kn']:g} kn from {cell_row['from_deg']:g} "
            f"deg{'; ' + html.escape(where) if where else ''}</h3>")
    stats = html.metrics_table({k: v for k, v in cell_row.items() if k != "cell"})
    if table.num_rows == 0:
        return (f'<div class="cell-campaign" id="cell-{cell}" hidden>{head}{stats}'
                "<p>No runs recorded yet.</p></div>")
    numbers = derived_columns(table, thrust_max_n)
    counts = status_counts(strings(table, "status"))
    header = [title for _, title, *_ in TABLE_COLUMNS]
    return (f'<div class="cell-campaign" id="cell-{cell}" hidden>{head}'
            f'<div class="grid2"><div>{stats}</div><div><h3>Status</h3>'
            + html.table(["status", "runs"], [*counts.items(), ("all", table.num_rows)],
                         css="counts")
            + "</div></div>" + worst_table(folder, table, numbers)
            + '<div class="scroll">' + html.table(header, table_rows(table, numbers),
                                                  css="runs", sortable=True)
            + "</div></div>")


def envelope_report(folder: str | Path) -> str:
    """The HTML of the report of the envelope folder ``folder``."""
    import pyarrow.parquet as pq

    from shipland.campaign.envelope import ENVELOPE_JSON, ENVELOPE_TABLE
    from shipland.campaign.envelope_chart import panel_title, panels
    from shipland.campaign.store import CampaignStore

    folder = Path(folder)
    record = json.loads((folder / ENVELOPE_JSON).read_text())
    cells = pq.read_table(folder / ENVELOPE_TABLE)
    store = CampaignStore(folder)
    manifest = store.read_manifest() or {}
    runs = store.read_table()
    thrust_max = float(nested(manifest.get("config") or {}, "helicopter.thrust_max_n", 85.0))
    absent = ", ".join(record.get("absent_metrics") or []) or "none"
    subtitle = (f"scenario {record.get('scenario')}; {record.get('cells')} cells x "
                f"{record.get('runs_per_cell')} runs, master seed {manifest.get('master_seed')}; "
                f"{record.get('in_envelope')} cells in the envelope (safe-touchdown lower bound "
                f"> {record.get('level')}, {record.get('interval')} at "
                f"{record.get('confidence')}); safe touchdowns judged by "
                f"{record.get('safe_judged_by')}; metrics absent (null columns): {absent}"
                + (f"; {html.made_by(record.get('provenance') or {})}"
                   if html.made_by(record.get("provenance") or {}) else ""))
    charts = "".join(chart_svg(cells, rows, panel_title(values) or str(record.get("scenario")))
                     for values, rows in panels(cells))
    rows = cells.to_pylist()
    details = ""
    if runs is not None:
        cell_of = np.array(runs.column("cell").to_pylist())
        details = "".join(cell_campaign(folder, runs.filter(pa.array(cell_of == row["cell"])),
                                        row, thrust_max) for row in rows)
    chart = (f'<div class="envelope-charts">{charts}</div>'
             '<p id="cell-hint">Click a cell of the chart to open its campaign here.</p>'
             f"{details}")
    present = [(k, t) for k, t in CELL_TABLE if k in cells.column_names]
    table = ('<p>Click a column title to sort.</p><div class="scroll">'
             + html.table([t for _, t in present],
                          [[r.get(k) for k, _ in present] for r in rows], css="cells",
                          sortable=True) + "</div>")
    body = "".join([
        html.section("Chart", chart, "chart"),
        html.section("Cells", table, "cells"),
        html.section("Envelope record",
                     f"<pre>{html.escape(json.dumps(record, indent=2))}</pre>", "record",
                     open_=False),
        html.section("Figures", html.figures(html.figure_paths(folder, "envelope")), "figures"),
    ])
    return html.page(f"shipland envelope: {folder.name}", subtitle, body, {"kind": "envelope"})
