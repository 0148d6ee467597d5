"""The page around a report: one HTML file with its style, script, data and figures inline.

Nothing in the page is fetched: the style sheet and the script (``assets/``) are copied into it,
the data is a JSON ``<script>`` block and every figure a base64 ``data:`` URI, so the file opens
without a network and can be mailed or archived on its own.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Iterable, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from shipland.jsonio import dumps


def asset(name: str) -> str:
    """Text of a file of ``shipland/report/assets`` (the script and the style sheet)."""
    return resources.files("shipland.report").joinpath("assets", name).read_text("utf-8")


def escape(value: Any) -> str:
    """``str(value)`` with ``& < > " '`` escaped for HTML text and attributes."""
    return html.escape(str(value), quote=True)


def cell(value: Any) -> str:
    """A metric as table text: None as ``-``, booleans as yes/no, floats to 5 significant
    digits, lists of numbers comma-separated in brackets."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if not math.isfinite(value) else f"{value:.5g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(cell(v) for v in value) + "]"
    return str(value)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]], *, css: str = "",
          sortable: bool = False) -> str:
    """An HTML table; cells through :func:`cell`, numbers right-aligned.

    Parameters
    ----------
    header : sequence of str
        Column titles.
    rows : iterable of sequences
        One sequence of values per row.
    css : str
        Class of the ``<table>``.
    sortable : bool
        Mark the table for the script's click-to-sort (each cell carries its raw value in
        ``data-v`` so that numbers sort as numbers).
    """
    classes = " ".join(c for c in (css, "sortable" if sortable else "") if c)
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for value in row:
            number = isinstance(value, int | float) and not isinstance(value, bool)
            attrs = ' class="num"' if number else ""
            if sortable:
                raw = "" if value is None else value
                if isinstance(raw, float) and not math.isfinite(raw):
                    raw = ""
                attrs += f' data-v="{escape(raw)}"'
            cells.append(f"<td{attrs}>{escape(cell(value))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (f'<table class="{classes}"><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table>")


def metrics_table(flat: Mapping[str, Any]) -> str:
    """Two-column table of flattened metrics (name, value)."""
    return table(["metric", "value"], flat.items(), css="metrics")


def side_by_side(columns: Mapping[str, Mapping[str, Any]]) -> str:
    """One row per metric, one column per named set of metrics (keys in first-seen order)."""
    keys: list[str] = []
    for flat in columns.values():
        keys += [k for k in flat if k not in keys]
    rows = [[k, *(columns[name].get(k) for name in columns)] for k in keys]
    return table(["metric", *columns], rows, css="metrics")


#: The figure files a report shows, by suffix, and their media types.
IMAGE_TYPES = {".png": "image/png", ".svg": "image/svg+xml"}


def png_data_uri(path: str | Path) -> str:
    """A PNG (or SVG) file as a ``data:image/png;base64,...`` URI."""
    kind = IMAGE_TYPES.get(Path(path).suffix, "image/png")
    return f"data:{kind};base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def figure_paths(folder: Path, pattern: str = "*") -> list[Path]:
    """The figures of ``folder`` matching ``pattern`` (without suffix) that a page can show:
    each figure's PNG, or its SVG where no PNG was written (``--figure-format svg``); a
    figure written only as PDF is not shown."""
    found: dict[Path, Path] = {}
    for suffix in (".svg", ".png"):  # the PNG wins where there are both
        for path in folder.glob(pattern + suffix):
            found[path.with_suffix("")] = path
    return [found[stem] for stem in sorted(found)]


def figures(paths: Iterable[Path], root: Path | None = None) -> str:
    """Every figure inline, each in a ``<figure>`` captioned with its file name (relative to
    ``root`` when given)."""
    items = []
    for path in paths:
        name = path.relative_to(root) if root is not None else path.name
        items.append(f'<figure><img alt="{escape(name)}" src="{png_data_uri(path)}">'
                     f"<figcaption>{escape(name)}</figcaption></figure>")
    if not items:
        return "<p>No figures in this folder.</p>"
    return '<div class="figures">' + "".join(items) + "</div>"


def playback_controls(speeds: Sequence[float]) -> str:
    """The controls of a replay: play, the time slider, the clock, the playback speeds (``1``
    selected) and the deck-relative switch (the element ids the page's script reads)."""
    options = "".join(f'<option value="{v:g}"{" selected" if v == 1 else ""}>{v:g}x</option>'
                      for v in speeds)
    return ('<div class="controls">\n'
            '  <button id="play" type="button">Play</button>\n'
            '  <input id="slider" type="range" min="0" max="0" value="0" step="1" '
            'aria-label="time">\n'
            '  <span id="clock" class="clock">t = 0.00 s</span>\n'
            f'  <label>speed <select id="speed">{options}</select></label>\n'
            '  <label><input id="follow" type="checkbox" checked> deck-relative</label>\n'
            '</div>\n')


def made_by(record: Mapping[str, Any]) -> str:
    """``shipland 0.2.0, commit 1a2b3c4 (modified)``: which shipland made an output, from its
    provenance (or a run's metrics); empty when the record says nothing."""
    version = record.get("shipland_version")
    if not version:
        return ""
    commit = record.get("git_commit")
    text = f"shipland {version}"
    if commit:
        text += f", commit {commit[:10]}" + (" (modified)" if record.get("git_tree_modified")
                                             else "")
    return text


def section(title: str, body: str, ident: str = "", open_: bool = True) -> str:
    """A collapsible section (``<details>``) with a heading."""
    anchor = f' id="{escape(ident)}"' if ident else ""
    state = " open" if open_ else ""
    return (f"<details{anchor}{state}><summary><h2>{escape(title)}</h2></summary>"
            f"{body}</details>")


def json_block(data: Any) -> str:
    """Strict JSON (NaN as null) safe inside ``<script>``: ``</`` and ``<!--`` cannot end it."""
    text = dumps(data, separators=(",", ":"))
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def page(title: str, subtitle: str, body: str, data: Mapping[str, Any]) -> str:
    """The whole report: style, header, ``body``, the data block and the script.

    Parameters
    ----------
    title, subtitle : str
        The page heading and the line under it.
    body : str
        HTML of the sections.
    data : mapping
        What the script draws (``data["kind"]`` says which views: run, comparison, campaign).
    """
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(title)}</title><style>{asset('report.css')}</style></head>"
        f"<body><header><h1>{escape(title)}</h1><p>{escape(subtitle)}</p></header>"
        f"<main>{body}</main>"
        f'<script type="application/json" id="shipland-data">{json_block(data)}</script>'
        f"<script>{asset('report.js')}</script></body></html>\n"
    )
