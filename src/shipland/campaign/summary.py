"""What a campaign shows: ``summary.json`` and its figures (Fig. 18 of the paper and histograms).

Every goal count (``h_nonnegative``, ``inside_square``, ``touchdown_goals``) is taken among all
rows: a run without the metric (a failed run, a run that lost the target, a NaN) fails the goal
rather than leaving the denominator, so ``of`` is always the number of rows.

Figures are :class:`matplotlib.figure.Figure` objects, built without pyplot and never shown.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa

from shipland.sim.result import RunStatus

if TYPE_CHECKING:  # matplotlib is imported by the figures only: a campaign without plots
    from matplotlib.figure import Figure  # does not pay for it

FAILED = "failed"
STATUSES = (*(str(s) for s in RunStatus), FAILED)


def column(table: pa.Table, name: str) -> np.ndarray:
    """A column as float64 with NaN for null (all NaN when the column is absent)."""
    if name not in table.column_names:
        return np.full(table.num_rows, np.nan)
    values = table.column(name).to_pylist()
    return np.array([np.nan if v is None else float(v) for v in values], dtype=float)


def horizontal_landing_error(table: pa.Table) -> np.ndarray:
    """``hypot(x, y)`` of ``landing_point_10s_m`` (m); NaN where a run has none."""
    return np.hypot(column(table, "landing_point_10s_m.x"), column(table, "landing_point_10s_m.y"))


def inside_square(table: pa.Table, target_half_side_m: float) -> np.ndarray:
    """Whether each run's landing point at 10 s lies in the landing square, ``|x|, |y| <= half
    side``, from the table's own numbers (a run without a finite landing point is outside).
    ``summary.json``, Fig. 18 and the campaign report all count from this."""
    x, y = column(table, "landing_point_10s_m.x"), column(table, "landing_point_10s_m.y")
    has_point = np.isfinite(x) & np.isfinite(y)
    return has_point & (np.abs(x) <= target_half_side_m) & (np.abs(y) <= target_half_side_m)


def statistics(values: np.ndarray) -> dict[str, Any]:
    """Count, minimum, mean, median, 95th percentile and maximum of the finite values (None if
    none)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return {"count": 0, "min": None, "mean": None, "p50": None, "p95": None, "max": None}
    return {"count": int(finite.size), "min": float(finite.min()), "mean": float(finite.mean()),
            "p50": float(np.percentile(finite, 50)), "p95": float(np.percentile(finite, 95)),
            "max": float(finite.max())}


def _fraction(count: int, total: int) -> float | None:
    return count / total if total else None


def touchdown_goals(table: pa.Table, max_error_m: float = 0.05, max_speed_mps: float = 0.5,
                    max_time_s: float = 15.0) -> dict[str, Any]:
    """Runs whose gear met the deck within ``max_error_m`` of its centre, at a vertical speed
    of at most ``max_speed_mps``, within ``max_time_s`` of t0 (the improved profile's landing
    goals), and not off the flight deck (``contact.on_deck`` false: ``missed_deck``; null, as in
    tables made before the deck had edges, is not judged), among all rows."""
    error = column(table, "contact.position_error_m")
    speed = np.abs(column(table, "contact.vertical_speed_mps"))
    time = column(table, "contact.time_s")
    met = (error <= max_error_m) & (speed <= max_speed_mps) & (time <= max_time_s)  # NaN fails
    if "contact.on_deck" in table.column_names:
        met &= np.array([v is not False for v in table.column("contact.on_deck").to_pylist()])
    return {"max_error_m": max_error_m, "max_speed_mps": max_speed_mps,
            "max_time_s": max_time_s, "count": int(met.sum()), "of": table.num_rows,
            "fraction": _fraction(int(met.sum()), table.num_rows)}


#: The recovery goals' precise tier (m, m/s: the paper's 5 cm and 0.5 m/s, at any time) and
#: the time limit of a landing from arrival (s).
PRECISE_ERROR_M, PRECISE_SPEED_MPS, LAND_WITHIN_S = 0.05, 0.5, 600.0


def recovery_outcomes(table: pa.Table) -> dict[str, Any] | None:
    """The outcomes of a campaign with the recovery manager (None without its columns): landed
    on the first try, landed after N wave-offs, no safe window, unsafe touchdown, lost target
    (and any other status), landed within :data:`LAND_WITHIN_S` of arrival, the landings
    within the precise goals (5 cm and 0.5 m/s relative to the deck), the statistics of the
    time from arrival to touchdown, of the relative vertical speed at contact and of the
    wave-offs; counts among all rows."""
    if ("recovery.wave_offs" not in table.column_names
            or table.column("recovery.wave_offs").null_count == table.num_rows):
        return None  # a campaign without the manager (its columns are null where known)
    status = np.array(table.column("status").to_pylist(), dtype=object)
    wave_offs = column(table, "recovery.wave_offs")
    landed = status == str(RunStatus.LANDED)
    to_land = column(table, "recovery.time_to_land_s")
    speed = column(table, "contact.relative_vertical_speed_mps")
    error = column(table, "contact.position_error_m")
    precise = landed & (error <= PRECISE_ERROR_M) & (np.abs(speed) <= PRECISE_SPEED_MPS)
    after = {int(n): int(np.sum(landed & (wave_offs == n)))
             for n in sorted(set(wave_offs[landed & (wave_offs >= 1)].tolist()))}
    n_landed = int(landed.sum())
    return {
        "of": table.num_rows,
        "landed_first_try": int(np.sum(landed & (wave_offs == 0))),
        "landed_after_wave_offs": after,
        "landed": n_landed,
        "landed_within_s": LAND_WITHIN_S,
        "landed_in_time": int(np.sum(landed & (to_land <= LAND_WITHIN_S))),
        "no_safe_window": int(np.sum(status == str(RunStatus.NO_SAFE_WINDOW))),
        "unsafe_touchdown": int(np.sum(status == str(RunStatus.UNSAFE_TOUCHDOWN))),
        "target_lost": int(np.sum(status == str(RunStatus.TARGET_LOST))),
        "other": int(table.num_rows - n_landed - np.sum(np.isin(status, [
            str(RunStatus.NO_SAFE_WINDOW), str(RunStatus.UNSAFE_TOUCHDOWN),
            str(RunStatus.TARGET_LOST)]))),
        "precise": {"max_error_m": PRECISE_ERROR_M, "max_speed_mps": PRECISE_SPEED_MPS,
                    "count": int(precise.sum()), "of_landed": n_landed,
                    "fraction": _fraction(int(precise.sum()), n_landed)},
        "time_to_land_s": statistics(np.where(landed, to_land, np.nan)),
        "relative_vertical_speed_mps": statistics(speed),
        "wave_offs": statistics(wave_offs),
        "secured": _secured(table, landed),
    }


def _secured(table: pa.Table, landed: np.ndarray) -> dict[str, Any] | None:
    """Of the landings, those the deck held over the securing window (``securing.held``), and
    the largest hold-down force they needed; None in tables made before it was judged."""
    if "securing.held" not in table.column_names:
        return None
    held = np.array([v is True for v in table.column("securing.held").to_pylist()])
    needed = column(table, "securing.hold_down_needed_n")
    n_landed = int(landed.sum())
    return {"count": int(np.sum(held & landed)), "of_landed": n_landed,
            "fraction": _fraction(int(np.sum(held & landed)), n_landed),
            "hold_down_needed_n": statistics(np.where(landed, needed, np.nan))}


def thrust_margin_summary(table: pa.Table, near: float = 0.05) -> dict[str, Any]:
    """Statistics of the runs' thrust margin (``1 - peak demand / limit``) and how many runs
    came within ``near`` of the limit (or past it); absent in tables of older campaigns."""
    if "thrust_margin" not in table.column_names:
        return {"near_fraction": near, "near_limit": None, "statistics": None}
    margin = column(table, "thrust_margin")
    return {"near_fraction": near, "near_limit": int(np.sum(margin < near)),
            "statistics": statistics(margin)}


def summarize(table: pa.Table, manifest: dict[str, Any], timing: dict[str, Any],
              sessions: Sequence[dict[str, Any]] = (), *,
              target_half_side_m: float) -> dict[str, Any]:
    """The content of ``summary.json``.

    Parameters
    ----------
    table : pyarrow.Table
        The campaign's rows.
    manifest : dict
        ``campaign.json``.
    timing : dict
        This session's ``executor``, ``workers``, ``runs``, ``wall_time_s``, ``startup_s`` (until
        every worker was ready), ``first_result_s``.
    sessions : sequence of dict
        The timing of every session of the campaign (``sessions.jsonl``), for the totals.
    target_half_side_m : float
        Half the side of the landing square (0.1 m: the 0.2 m square of Fig. 18).

    Returns
    -------
    dict
        ``status_counts``; ``h_nonnegative`` (runs with ``min_h_m2 >= 0`` among all rows: a
        missing or non-finite ``min_h_m2`` counts as failing); ``landing_error_10s_m``
        (horizontal landing-point error at 10 s) and ``contact_error_m`` (contact position
        error, runs with contact) and ``contact_time_s`` statistics; ``touchdown_goals``
        (:func:`touchdown_goals`); ``thrust_margin`` (:func:`thrust_margin_summary`);
        ``inside_square`` (landing points with ``|x|, |y| <= half side``, among all rows: a run
        without a finite landing point counts as outside); ``timing``, this session's, with
        its runs per second; ``sessions``, the number of sessions and their runs and wall time
        in all.
    """
    statuses = table.column("status").to_pylist()
    counts = {s: statuses.count(s) for s in STATUSES}
    counts.update({s: statuses.count(s) for s in set(statuses) - set(counts)})
    rows = table.num_rows
    min_h = column(table, "min_h_m2")
    h_ok = np.isfinite(min_h) & (min_h >= 0)  # NaN compares False: a run without it fails
    inside = inside_square(table, target_half_side_m)
    run_wall = column(table, "wall_time_s")
    wall = timing.get("wall_time_s") or 0.0
    return {
        "scenario": manifest.get("scenario"),
        "runs": manifest.get("runs"),
        "rows": table.num_rows,
        "master_seed": manifest.get("master_seed"),
        "vary": manifest.get("vary"),
        "status_counts": counts,
        "h_nonnegative": {"count": int(h_ok.sum()), "of": rows,
                          "fraction": _fraction(int(h_ok.sum()), rows)},
        "landing_error_10s_m": statistics(horizontal_landing_error(table)),
        "contact_error_m": statistics(column(table, "contact.position_error_m")),
        "contact_time_s": statistics(column(table, "contact.time_s")),
        "touchdown_goals": touchdown_goals(table),
        "thrust_margin": thrust_margin_summary(table),
        "recovery": recovery_outcomes(table),
        "inside_square": {"side_m": 2 * target_half_side_m, "count": int(inside.sum()),
                          "of": rows, "fraction": _fraction(int(inside.sum()), rows)},
        "timing": {
            **timing,
            "runs_per_second": timing["runs"] / wall if wall > 0 else None,
            "runs_per_second_after_startup": (timing["runs"] / (wall - timing["startup_s"])
                                              if wall > timing.get("startup_s", 0.0) else None),
            "mean_run_wall_time_s": statistics(run_wall)["mean"],
        },
        "sessions": {"count": len(sessions),
                     "runs": sum(t.get("runs") or 0 for t in sessions),
                     "wall_time_s": sum(t.get("wall_time_s") or 0.0 for t in sessions)},
    }


def landing_points_figure(table: pa.Table, target_half_side_m: float) -> Figure:
    """Fig. 18: the horizontal landing points at 10 s on the deck, with the landing square."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    x, y = column(table, "landing_point_10s_m.x"), column(table, "landing_point_10s_m.y")
    ok = np.isfinite(x) & np.isfinite(y)
    inside = inside_square(table, target_half_side_m)
    fig = Figure(figsize=(5.5, 5.0), layout="constrained")
    ax = fig.add_subplot()
    s = target_half_side_m
    ax.add_patch(Rectangle((-s, -s), 2 * s, 2 * s, fill=False, color="k", lw=1.2,
                           label=f"{2 * s:g} m square"))
    ax.scatter(x[inside], y[inside], s=10, color="tab:blue", label=f"inside ({inside.sum()})")
    ax.scatter(x[ok & ~inside], y[ok & ~inside], s=10, color="tab:red", marker="x",
               label=f"outside ({(ok & ~inside).sum()})")
    ax.set_aspect("equal", adjustable="box")
    reach = max(1.5 * s, float(np.nanmax(np.abs(np.r_[x[ok], y[ok]]))) * 1.1 if ok.any() else 0)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Landing points at tau = 10 s ({ok.sum()} of {table.num_rows} runs)")
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig


def histogram_figure(values: np.ndarray, xlabel: str, title: str,
                     marker: float | None = None) -> Figure:
    """A histogram of the finite ``values``, with an optional vertical line at ``marker``."""
    from matplotlib.figure import Figure

    finite = values[np.isfinite(values)]
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.add_subplot()
    if finite.size:
        ax.hist(finite, bins=min(50, max(5, int(np.sqrt(finite.size)) + 1)), color="tab:blue")
    if marker is not None:
        ax.axvline(marker, color="k", lw=1.0, ls="--")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("runs")
    ax.set_title(f"{title} ({finite.size} runs)")
    ax.grid(True, alpha=0.3)
    return fig


def write_figures(table: pa.Table, out_dir: str | Path, target_half_side_m: float,
                  options: Any = None) -> list[Path]:
    """Write ``landing_points.png``, ``landing_error_hist.png`` and ``min_h_hist.png`` (in the
    formats, dpi and style of ``options``, a :class:`shipland.analysis.plots.FigureOptions`;
    PNG at 120 dpi by default)."""
    from shipland.analysis.plots import FigureOptions, save_figure

    options = options or FigureOptions(dpi=120)
    out_dir = Path(out_dir)
    figures = {
        "landing_points.png": landing_points_figure(table, target_half_side_m),
        "landing_error_hist.png": histogram_figure(
            horizontal_landing_error(table), "horizontal landing-point error at 10 s (m)",
            "Landing error", marker=target_half_side_m),
        "min_h_hist.png": histogram_figure(
            column(table, "min_h_m2"), "min h over the run (m^2)", "Visibility margin", 0.0),
    }
    paths = []
    for name, fig in figures.items():
        paths += save_figure(fig, out_dir, name.removesuffix(".png"), options)
    return paths
