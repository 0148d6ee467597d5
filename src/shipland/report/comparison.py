"""The report of a comparison folder (``shipland compare``): the profiles' landings overlaid
on one time slider, and their metrics side by side."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import shipland.report.html as html
from shipland.config.dotted import nested
from shipland.report.data import load_config, load_run_signals, timeseries_path
from shipland.report.run import REPLAY_SIGNALS, camera_view, replay_data

#: Sub-folder of a comparison that holds one profile's run (``profile-paper``, ...).
PROFILE_PREFIX = "profile-"

OVERLAY_HTML = "\n" + html.playback_controls((0.5, 1, 2, 4)) + """<div class="replay">
  <figure class="view"><canvas id="view3d" width="720" height="520"></canvas>
    <figcaption>Every profile's landing over the deck (as the first profile meets it; drag
    to turn, wheel to zoom).</figcaption></figure>
  <figure class="view"><canvas id="image" width="440" height="440"></canvas>
    <figcaption>Image plane (mm): the four points of each profile.</figcaption></figure>
</div>
<div class="curves">
  <figure><canvas id="plot-error" width="580" height="220"></canvas>
    <figcaption>Distance of the helicopter to the deck centre (m).</figcaption></figure>
  <figure><canvas id="plot-gear" width="580" height="220"></canvas>
    <figcaption>Landing gear above the deck plane (m).</figcaption></figure>
  <figure><canvas id="plot-h" width="580" height="220"></canvas>
    <figcaption>Barrier h (mm&#178;).</figcaption></figure>
  <figure><canvas id="plot-thrust" width="580" height="220"></canvas>
    <figcaption>Applied thrust (N) and the limit.</figcaption></figure>
</div>
"""


def profile_folders(folder: Path, names: list[str]) -> list[tuple[str, Path]]:
    """``(profile, folder)`` of each profile run saved in the comparison, in the order of
    ``names`` (the comparison's columns), then any other ``profile-*`` folder."""
    found = {p.name.removeprefix(PROFILE_PREFIX): p for p in sorted(folder.glob(
        f"{PROFILE_PREFIX}*")) if timeseries_path(p) is not None}
    order = [n for n in names if n in found] + [n for n in found if n not in names]
    return [(n, found[n]) for n in order]


def comparison_data(profiles: list[tuple[str, Path]]) -> dict[str, Any]:
    """The data block of a comparison report: each profile's replay (camera and limits from
    the first)."""
    runs, config = [], {}
    for k, (name, path) in enumerate(profiles):
        cfg, _ = load_config(path / "config.toml")
        if k == 0:
            config = cfg
        metrics_path = path / "metrics.json"
        metrics = json.loads(metrics_path.read_text()) if metrics_path.is_file() else {}
        signals = load_run_signals(path, REPLAY_SIGNALS)
        if "time" not in signals or signals["time"].size == 0:
            continue
        runs.append({"name": name, **replay_data(signals),
                     "contact_t": (metrics.get("contact") or {}).get("time_s")})
    return {"kind": "comparison", "profiles": runs, "camera": camera_view(config),
            "target_half_side_m": float(nested(config, "target.half_side_m", 0.1)),
            "thrust_max_n": float(nested(config, "helicopter.thrust_max_n", 85.0))}


def comparison_report(folder: str | Path) -> str:
    """The HTML of the report of the comparison folder ``folder`` (``comparison.json``, the
    figures, and the ``profile-NAME`` run folders that ``shipland compare`` writes)."""
    from shipland.campaign.compare import read_comparison

    folder = Path(folder)
    columns, provenance = read_comparison(folder / "comparison.json")
    header = (folder / "comparison.md").read_text().splitlines()[0].lstrip("# ") \
        if (folder / "comparison.md").is_file() else "comparison"
    if html.made_by(provenance):
        header += f"; {html.made_by(provenance)}"
    profiles = profile_folders(folder, list(columns))
    data = comparison_data(profiles)
    overlay = (OVERLAY_HTML if data["profiles"] else
               "<p>No profile runs saved in this folder (made before they were kept).</p>")
    pngs = html.figure_paths(folder) + html.figure_paths(folder, "campaign-*/*")
    body = "".join([
        html.section("Profiles overlaid", overlay, "overlay"),
        html.section("Metrics side by side", html.side_by_side(columns), "metrics"),
        html.section("Figures", html.figures(pngs, folder), "figures"),
    ])
    return html.page(f"shipland comparison: {folder.name}", header, body, data)
