"""Profiles side by side: one landing each (or a campaign each), every metric in one table, and
overlaid figures (image-plane tracks, h, landing points)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from shipland.analysis.catalog import flatten_metrics
from shipland.jsonio import dumps
from shipland.sim.result import SimResult

#: Metrics left out of a comparison's columns: text of one run, the predictor's record of
#: cycles (a list), the wall-clock time.
SKIP = ("message", "prediction.predictions", "wall_time_s")


def comparison_columns(metrics: dict[str, Any]) -> dict[str, Any]:
    """A run's (or a campaign summary's) metrics as one column of the comparison: flattened
    by :func:`shipland.analysis.catalog.flatten_metrics`, the keys of :data:`SKIP` and a
    summary's ``provenance`` (in the comparison's own) left out."""
    return {k: v for k, v in flatten_metrics(metrics).items()
            if k not in SKIP and not k.startswith("provenance.")}


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def comparison_table(columns: dict[str, dict[str, Any]]) -> str:
    """Markdown table: one row per metric, one column per profile."""
    names = list(columns)
    keys: list[str] = []
    for flat in columns.values():
        keys += [k for k in flat if k not in keys]
    lines = ["| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for key in keys:
        lines.append(f"| {key} | " + " | ".join(_cell(columns[n].get(key)) for n in names) + " |")
    return "\n".join(lines) + "\n"


def _title(fig: Figure, text: str) -> None:
    fig.suptitle(text, fontsize=11)


def overlay_image_plane(results: dict[str, SimResult]) -> Figure:
    """Tracks of the four target points on the virtual image plane (mm), one colour per
    profile, with the field-of-view circle."""
    fig = Figure(figsize=(6.5, 6.5))
    ax = fig.subplots()
    colors = ["tab:red", "tab:blue", "tab:green", "tab:purple"]
    iota = None
    for (name, r), color in zip(results.items(), colors, strict=False):
        iota = r.config.camera.fov_radius_m
        u, n = r["image_u"] * 1e3, r["image_n"] * 1e3
        for i in range(u.shape[1]):
            ax.plot(u[:, i], n[:, i], color=color, lw=0.8, label=name if i == 0 else None)
    if iota is not None:
        theta = np.linspace(0, 2 * np.pi, 200)
        ax.plot(iota * 1e3 * np.cos(theta), iota * 1e3 * np.sin(theta), color="green", lw=2,
                label=f"FoV, iota = {iota * 1e3:g} mm")
    ax.set_aspect("equal")
    ax.set_xlabel("u (mm)")
    ax.set_ylabel("n (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    _title(fig, "Image-plane tracks by profile")
    return fig


def overlay_barrier(results: dict[str, SimResult]) -> Figure:
    """h over time (mm^2) for each profile; below zero a target point is outside the view."""
    fig = Figure(figsize=(8.0, 4.0))
    ax = fig.subplots()
    for name, r in results.items():
        ax.plot(r.time, r["h"] * 1e6, lw=1.0,
                label=f"{name} (min {r.metrics['min_h_m2'] * 1e6:.1f} mm$^2$)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel(r"landing-phase time $\tau$ (s)")
    ax.set_ylabel(r"h (mm$^2$)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    _title(fig, "Visibility barrier h by profile")
    return fig


def overlay_landing_points(points: dict[str, np.ndarray], side_m: float = 0.2) -> Figure:
    """Landing points (m, deck plane; one row per run) of each profile with the target square."""
    fig = Figure(figsize=(6.0, 6.0))
    ax = fig.subplots()
    h = side_m / 2
    ax.plot([-h, h, h, -h, -h], [-h, -h, h, h, -h], color="k", lw=1.2, label=f"{side_m} m square")
    for name, xy in points.items():
        ax.scatter(xy[:, 0], xy[:, 1], s=12, label=f"{name} ({len(xy)})")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    _title(fig, "Landing points by profile")
    return fig


def write_comparison(out: Path, columns: dict[str, dict[str, Any]], figures: dict[str, Figure],
                     header: str, provenance: dict[str, Any] | None = None,
                     options: Any = None) -> list[Path]:
    """Write ``comparison.md``, ``comparison.json`` and the figures; returns the paths.

    ``comparison.json`` holds ``title``, ``provenance`` (:func:`shipland.metadata.provenance`:
    version, git commit, seed, command, each profile's configuration) and ``columns``, the
    metrics of each profile by dotted key. The figures are written in the formats of
    ``options`` (a :class:`shipland.analysis.plots.FigureOptions`; PNG by default).
    """
    from shipland.analysis.plots import save_figure

    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "comparison.md", out / "comparison.json"]
    paths[0].write_text(f"# {header}\n\n" + comparison_table(columns))
    document = {"title": header, "provenance": provenance, "columns": columns}
    paths[1].write_text(dumps(document, indent=2) + "\n")
    for name, fig in figures.items():
        paths += save_figure(fig, out, name, options)
    return paths


def read_comparison(path: str | Path) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """The columns and the provenance of a ``comparison.json`` (one of shipland 0.1, a bare
    mapping of columns, gives an empty provenance)."""
    data = json.loads(Path(path).read_text())
    if "columns" in data and isinstance(data["columns"], dict):
        return data["columns"], data.get("provenance") or {}
    return data, {}
