"""One self-contained HTML report of a run, a comparison or a campaign folder.

``shipland report DIR`` (and ``run``, ``compare``, ``campaign`` unless ``--no-report``) writes
``DIR/report.html``: a page with its script, style, data and figures inline, which opens in a
browser without a network. A run's report replays the landing in 3-D beside the image plane,
with h and the thrust under them on one time slider; a comparison overlays its profiles; a
campaign shows its landing points, histograms, status counts, a sortable table of its runs and
the commands that replay the worst ones; an envelope (``shipland envelope``) its chart, each
cell's campaign on a click.
"""

from __future__ import annotations

from pathlib import Path

REPORT_NAME = "report.html"
KINDS = ("run", "comparison", "campaign", "envelope")


def folder_kind(folder: str | Path) -> str | None:
    """What ``folder`` holds: ``"envelope"`` (``envelope.json``), ``"campaign"``
    (``campaign.json``), ``"comparison"`` (``comparison.json``), ``"run"`` (``metrics.json``
    or a time series), else None."""
    folder = Path(folder)
    if (folder / "envelope.json").is_file():
        return "envelope"
    if (folder / "campaign.json").is_file():
        return "campaign"
    if (folder / "comparison.json").is_file():
        return "comparison"
    if any((folder / name).is_file() for name in ("metrics.json", "timeseries.npz",
                                                  "timeseries.nc")):
        return "run"
    return None


def render(folder: str | Path, kind: str | None = None) -> str:
    """The report's HTML text for ``folder`` (its kind found by :func:`folder_kind` unless
    given).

    Raises
    ------
    ValueError
        ``folder`` is none of the three kinds.
    """
    kind = kind or folder_kind(folder)
    if kind == "run":
        from shipland.report.run import run_report

        return run_report(folder)
    if kind == "comparison":
        from shipland.report.comparison import comparison_report

        return comparison_report(folder)
    if kind == "campaign":
        from shipland.report.campaign import campaign_report

        return campaign_report(folder)
    if kind == "envelope":
        from shipland.report.envelope import envelope_report

        return envelope_report(folder)
    raise ValueError(f"{folder}: not a run, comparison or campaign folder (no metrics.json, "
                     "comparison.json or campaign.json)")


def write_report(folder: str | Path, out: str | Path | None = None) -> Path:
    """Write the report of ``folder`` to ``out`` (default ``folder/report.html``); returns
    its path."""
    folder = Path(folder)
    path = Path(out) if out is not None else folder / REPORT_NAME
    path.write_text(render(folder), encoding="utf-8")
    return path


__all__ = ["KINDS", "REPORT_NAME", "folder_kind", "render", "write_report"]
