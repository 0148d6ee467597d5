"""Figures 6-17 of the paper for one landing run, and the recovery manager's.

Every function of :data:`FIGURES` takes a :class:`~shipland.sim.result.SimResult` and returns a
:class:`matplotlib.figure.Figure` built without pyplot (no global state, never shown), so that it
works headless and in worker processes. :func:`save_all_figures` writes them as
``figNN_name.png`` (and ``.pdf``, ``.svg``: :class:`FigureOptions`), NN being the paper's figure
number (Scenario A's numbering, with the barrier and the velocity observer of Scenario B as 16
and 17). The ``paper`` style leaves the titles out of the figures, for a caption under them.
With the recovery manager every time axis shows its phases as bands, and ``recovery.png``
(:data:`RUN_FIGURES`) its landing.

Long signals are decimated before plotting: each line keeps the minimum and the maximum of each of
at most ``MAX_POINTS / 2`` buckets, so that noise and chattering keep their envelope while a 20 s
run at 1 ms draws in well under a second per figure. A run with fewer than two logged rows (no
landing window, or one that ended at once) gives a figure with a "no data" note.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

if TYPE_CHECKING:
    from matplotlib.axes import Axes


class SimResult(Protocol):
    """What a figure reads of a run (:class:`shipland.sim.result.SimResult` has it); a protocol,
    so that the figures do not depend on the simulator."""

    config: Any
    status: str
    message: str
    signals: Mapping[str, np.ndarray]

MAX_POINTS = 2000
DPI = 110
#: Figure file formats: raster PNG (``dpi``), vector PDF and SVG.
FIGURE_FORMATS = ("png", "pdf", "svg")
#: Figure styles: ``default`` with a title (and the run's header) in each figure; ``paper``
#: without titles.
FIGURE_STYLES = ("default", "paper")


@dataclass(frozen=True)
class FigureOptions:
    """How figures are written: file formats, the PNG resolution and the style.

    Attributes
    ----------
    formats : tuple of str
        Any of :data:`FIGURE_FORMATS`; one file per format and figure.
    dpi : int
        Dots per inch of the PNG files (the vector formats scale).
    style : str
        One of :data:`FIGURE_STYLES`.
    """

    formats: tuple[str, ...] = ("png",)
    dpi: int = DPI
    style: str = "default"

    def __post_init__(self) -> None:
        bad = [f for f in self.formats if f not in FIGURE_FORMATS]
        if bad or not self.formats:
            raise ValueError(f"formats: {bad or 'none'} (allowed: {', '.join(FIGURE_FORMATS)})")
        if self.style not in FIGURE_STYLES:
            raise ValueError(f"style: {self.style!r} (allowed: {', '.join(FIGURE_STYLES)})")


def strip_titles(fig: Figure) -> Figure:
    """The ``paper`` style: the figure's title and every panel's title removed, and the room
    above the panels that the title took given back (figures with a fixed layout)."""
    had_title = fig._suptitle is not None and fig._suptitle.get_text()
    if fig._suptitle is not None:
        fig._suptitle.set_text("")
    for ax in fig.axes:
        ax.set_title("")
    if had_title and fig.get_layout_engine() is None:
        height = fig.get_figheight()
        fig.subplots_adjust(top=1.0 - 0.3 / height)
    return fig


#: Vector files without their creation time, so that the same figure gives the same bytes.
_UNDATED = {"svg": {"Date": None}, "pdf": {"CreationDate": None}}


def warm_up() -> None:
    """Draw a small figure with a title, tick labels, a legend and mathtext to memory: the
    first figure of a process pays for matplotlib's fonts, glyph caches and the mathtext
    parser, which ``shipland run`` pays meanwhile, while the loop compiles."""
    from io import BytesIO

    fig = Figure(figsize=(2.0, 1.5))
    ax = fig.add_subplot()
    ax.plot([0.0, 1.0], [0.0, 1.0], label=r"$q_d$")
    ax.set_title(r"$\zeta_1$ (m)")
    ax.set_xlabel(r"landing-phase time $\tau$ (s)")
    ax.legend(fontsize=8)
    fig.suptitle("Scenario\nprofile", fontsize=11)
    fig.savefig(BytesIO(), format="png", dpi=40)


def save_figure(fig: Figure, out_dir: Path, stem: str,
                options: FigureOptions | None = None) -> list[Path]:
    """Write ``fig`` as ``out_dir/stem.FORMAT`` for each format of ``options``; returns the
    paths. The ``paper`` style strips the titles first (:func:`strip_titles`); an SVG keeps
    its text as text, a PDF and an SVG carry no creation date (the same figure, the same
    bytes)."""
    options = options or FigureOptions()
    if options.style == "paper":
        strip_titles(fig)
    from matplotlib import rc_context

    paths = []
    for fmt in options.formats:
        path = Path(out_dir) / f"{stem}.{fmt}"
        with rc_context({"svg.fonttype": "none"}):  # an SVG's text stays text, to edit
            fig.savefig(path, format=fmt, dpi=options.dpi, metadata=_UNDATED.get(fmt))
        paths.append(path)
    return paths
AXIS_NAMES = ("x", "y", "z")
AXIS_COLORS = ("tab:blue", "tab:orange", "tab:green")
POINT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
TRUE_COLOR = "black"


# ---------------------------------------------------------------- helpers


def _decimate_index(y: np.ndarray, max_points: int = MAX_POINTS) -> np.ndarray:
    """Row indices of a 1-D signal to plot: min and max of each bucket, first and last row.

    Falls back to a plain stride where the signal holds NaN or inf (a diverged run).
    """
    n = y.shape[0]
    if n <= max_points:
        return np.arange(n)
    buckets = max(max_points // 2, 1)
    size = -(-n // buckets)  # ceil
    full = n // size
    if not np.all(np.isfinite(y)):
        return np.unique(np.r_[np.arange(0, n, max(n // max_points, 1)), n - 1])
    body = y[: full * size].reshape(full, size)
    starts = np.arange(full) * size
    parts = [starts + body.argmin(axis=1), starts + body.argmax(axis=1), [0, n - 1]]
    if full * size < n:  # a last, partial bucket
        tail = y[full * size :]
        parts.append([full * size + tail.argmin(), full * size + tail.argmax()])
    return np.unique(np.concatenate(parts).astype(np.intp))


def _line(ax: Axes, t: np.ndarray, y: np.ndarray, *args, **kwargs):
    """``ax.plot`` of a decimated 1-D signal against time."""
    idx = _decimate_index(y)
    return ax.plot(t[idx], y[idx], *args, **kwargs)


def _stride(n: int, max_points: int = MAX_POINTS) -> np.ndarray:
    """Evenly strided row indices (first and last included), for 2-D tracks."""
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.r_[np.arange(0, n, -(-n // max_points)), n - 1])


def _moving_mean(t: np.ndarray, y: np.ndarray, window_s: float = 0.1) -> np.ndarray:
    """Centred moving mean of ``y`` over ``window_s`` (for chattering signals); NaN-safe."""
    n = y.shape[0]
    dt = float(np.median(np.diff(t))) if n > 1 else 0.0
    w = int(round(window_s / dt)) if dt > 0 else 1
    if w <= 1 or n < w or not np.all(np.isfinite(y)):
        return y
    c = np.concatenate(([0.0], np.cumsum(y)))
    mean = (c[w:] - c[:-w]) / w  # mean of y[i : i + w]
    lead = (w - 1) // 2
    return np.concatenate((np.full(lead, mean[0]), mean, np.full(n - mean.size - lead, mean[-1])))


def _header(result: SimResult) -> str:
    cfg = result.config
    vis = "on" if cfg.controller.safety.enabled else "off"
    t0 = cfg.simulation.t0_s
    t0_text = f", t0 = {t0:g} s" if t0 is not None else ""
    status = getattr(result.status, "value", result.status)
    return (
        f"Scenario {cfg.name} | profile {cfg.simulation.profile} | visibility filter {vis}"
        f"{t0_text} | {status}"
    )


def _new_figure(
    result: SimResult,
    title: str,
    size: tuple[float, float],
    margins: tuple[float, float, float, float] = (0.85, 0.25, 0.6, 0.95),
    hspace: float = 0.45,
    wspace: float = 0.3,
) -> Figure:
    """A Figure with the two-line suptitle; ``margins`` (left, right, bottom, top) in inches.

    The layout is fixed (subplots_adjust): constrained layout would double the drawing time.
    """
    fig = Figure(figsize=size)
    fig.suptitle(f"{title}\n{_header(result)}", fontsize=11)
    w, h = size
    left, right, bottom, top = margins
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        hspace=hspace, wspace=wspace)
    return fig


def _n_rows(result: SimResult) -> int:
    t = result.signals.get("time")
    return 0 if t is None else int(np.asarray(t).shape[0])


def _no_data(result: SimResult, title: str) -> Figure:
    fig = _new_figure(result, title, (6.0, 3.0))
    ax = fig.add_subplot()
    ax.set_title(title)
    ax.text(
        0.5, 0.5, f"no data: {_n_rows(result)} logged rows\n{result.message}",
        ha="center", va="center", transform=ax.transAxes,
    )
    ax.set_axis_off()
    return fig


def _has_data(result: SimResult, *names: str) -> bool:
    n = _n_rows(result)
    return n >= 2 and all(
        name in result.signals and np.asarray(result.signals[name]).shape[:1] == (n,)
        for name in names
    )


def _sig(result: SimResult, name: str) -> np.ndarray:
    return np.asarray(result.signals[name], dtype=float)


#: Background colours of the recovery manager's phases on the time axes (``recovery_phase``).
PHASE_COLORS = {1: ("approach", "#dddddd"), 2: ("station", "#cfe3f5"), 3: ("wait", "#fbe7c0"),
                4: ("descent", "#d5efd0"), 5: ("wave-off", "#f6cfcf")}


def phase_spans(result: SimResult) -> list[tuple[float, float, int]]:
    """``(start, end, phase)`` (s) of each stretch of the recovery manager's phase
    (:func:`shipland.analysis.phases.phase_stretches`); none without the manager."""
    if not _has_data(result, "recovery_phase"):
        return []
    from shipland.analysis.phases import phase_stretches

    return phase_stretches(_sig(result, "time"), _sig(result, "recovery_phase"))


def _phase_bands(axes, result: SimResult | None) -> None:
    """The recovery manager's phases as background bands on every time axis (the first
    axis's legend names them)."""
    spans = phase_spans(result) if result is not None else []
    if not spans:
        return
    seen: set[int] = set()
    first = np.ravel(axes)[0]
    for ax in np.ravel(axes):
        for a, b, phase in spans:
            name, color = PHASE_COLORS.get(phase, (str(phase), "#eeeeee"))
            label = name if ax is first and phase not in seen else None
            if ax is first:
                seen.add(phase)
            ax.axvspan(a, b, color=color, alpha=0.6, lw=0, zorder=0, label=label)
    handles, labels = first.get_legend_handles_labels()
    if labels:
        first.legend(fontsize=7, loc="best")


def _finish_time_axes(axes, bottom_label: str = r"landing-phase time $\tau$ (s)",
                      result: SimResult | None = None) -> None:
    for ax in np.ravel(axes):
        ax.grid(True, alpha=0.3)
    for ax in np.ravel(axes)[-1:]:
        ax.set_xlabel(bottom_label)
    _phase_bands(axes, result)


# ---------------------------------------------------------------- figures


def trajectory(result: SimResult) -> Figure:
    """Figs. 6 / 13: 3-D trajectories (altitude = -z up) and the XOY-plane view."""
    title = "Trajectories of helicopter and ship (Figs. 6, 13)"
    if not _has_data(result, "position", "ship_position"):
        return _no_data(result, title)
    heli = _sig(result, "position")
    ship = _sig(result, "ship_position")
    idx = _stride(heli.shape[0])
    heli, ship = heli[idx], ship[idx]
    fig = _new_figure(result, title, (12.0, 5.2))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    for pos, name, color in ((heli, "helicopter", "tab:blue"), (ship, "ship deck", "tab:red")):
        x, y, alt = pos[:, 0], pos[:, 1], -pos[:, 2]
        ax3.plot(x, y, alt, color=color, label=name)
        ax3.scatter(x[:1], y[:1], alt[:1], marker="s", s=40, color=color, edgecolor="k")
        ax3.scatter(x[-1:], y[-1:], alt[-1:], marker="*", s=120, color=color, edgecolor="k")
        ax2.plot(x, y, color=color, label=name)
        ax2.plot(x[:1], y[:1], "s", ms=7, color=color, mec="k")
        ax2.plot(x[-1:], y[-1:], "*", ms=12, color=color, mec="k")
    # marker legend entries, once
    ax2.plot([], [], "s", color="gray", mec="k", label="start")
    ax2.plot([], [], "*", ms=12, color="gray", mec="k", label="end")
    _equal_3d(ax3, np.vstack([heli * [1, 1, -1], ship * [1, 1, -1]]))
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("altitude -z (m)")
    ax3.set_title("3-D trajectories")
    ax3.legend(loc="upper left", fontsize=8)
    ax2.set_xlabel("x (m)")
    ax2.set_ylabel("y (m)")
    ax2.set_title("XOY plane (square: start, star: end)")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    return fig


def _equal_3d(ax, points: np.ndarray) -> None:
    """One metre is as long on the three axes of a 3-D panel: limits of one span about the
    centre of ``points`` (x, y, altitude; NaN rows ignored), a cubic box."""
    finite = points[np.all(np.isfinite(points), axis=1)]
    if finite.size == 0:
        return
    low, high = finite.min(axis=0), finite.max(axis=0)
    centre, half = (low + high) / 2, max(float(np.max(high - low)) / 2, 0.5) * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


def features(result: SimResult) -> Figure:
    """Fig. 7: image features q (true, measured, q_d) and the auxiliary variables zeta1, zeta2."""
    title = r"Image features $q$ and auxiliary variables $\zeta_1$, $\zeta_2$ (Fig. 7)"
    if not _has_data(result, "feature", "feature_measured", "feature_error", "zeta1", "zeta2"):
        return _no_data(result, title)
    t = _sig(result, "time")
    q = _sig(result, "feature")
    qm = _sig(result, "feature_measured")
    qd = q - _sig(result, "feature_error")
    z1 = _sig(result, "zeta1")
    z2 = _sig(result, "zeta2")
    fig = _new_figure(result, title, (13.0, 8.0))
    axes = fig.subplots(3, 3, sharex=True)
    for i, name in enumerate(AXIS_NAMES):
        ax = axes[i, 0]
        _line(ax, t, qm[:, i], color="tab:gray", lw=0.6, alpha=0.7, label="measured")
        _line(ax, t, q[:, i], color=AXIS_COLORS[i], lw=1.4, label="true")
        _line(ax, t, qd[:, i], "--", color=TRUE_COLOR, lw=1.0, label=r"$q_d$")
        ax.set_title(f"$q_{name}$")
        ax.set_ylabel(f"$q_{name}$ (m)")
        ax.legend(fontsize=7, loc="best")
        for col, (z, k) in enumerate(((z1, 1), (z2, 2)), start=1):
            ax = axes[i, col]
            sym = rf"$\zeta_{{{k}{name}}}$"
            _line(ax, t, z[:, i], color=AXIS_COLORS[i], lw=1.2, label=sym)
            ax.axhline(0.0, color="k", lw=0.6, ls=":")
            ax.set_title(sym)
            ax.set_ylabel(f"{sym} (m)")
    _finish_time_axes(axes, result=result)
    for ax in axes[-1]:
        ax.set_xlabel(r"$\tau$ (s)")
    return fig


def attitude(result: SimResult) -> Figure:
    """Fig. 8: attitude quaternion, actual vs commanded."""
    title = "Attitude quaternion: actual Q vs commanded Q_c (Fig. 8)"
    if not _has_data(result, "quaternion", "quaternion_cmd"):
        return _no_data(result, title)
    t = _sig(result, "time")
    qa = _sig(result, "quaternion")
    qc = _sig(result, "quaternion_cmd")
    qf = _sig(result, "quaternion_filtered") if _has_data(result, "quaternion_filtered") else None
    fig = _new_figure(result, title, (11.0, 7.5))
    axes = fig.subplots(2, 2, sharex=True).ravel()
    labels = (r"$\eta_0$", r"$\eta_1$", r"$\eta_2$", r"$\eta_3$")
    for k, ax in enumerate(axes):
        _line(ax, t, qc[:, k], color="tab:red", lw=0.6, alpha=0.35, label="commanded $Q_c$")
        _line(ax, t, _moving_mean(t, qc[:, k]), "--", color="darkred", lw=1.3,
              label="$Q_c$, 0.1 s mean")
        _line(ax, t, qa[:, k], color="tab:blue", lw=1.4, label="actual $Q$")
        if qf is not None:
            _line(ax, t, qf[:, k], ":", color="tab:gray", lw=1.0, label="filter $X_1$")
        ax.set_title(labels[k])
        ax.set_ylabel(f"{labels[k]} (-)")
        ax.legend(fontsize=7, loc="best")
        ax.grid(True, alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel(r"landing-phase time $\tau$ (s)")
    _phase_bands(axes, result)
    return fig


def uncertainty(result: SimResult) -> Figure:
    """Fig. 9: lumped uncertainty D and its estimate D_hat, per axis."""
    title = r"Translational uncertainty $D$ and estimate $\hat D$ (Fig. 9)"
    if not _has_data(result, "d_true", "d_hat"):
        return _no_data(result, title)
    t = _sig(result, "time")
    d = _sig(result, "d_true")
    dh = _sig(result, "d_hat")
    theta = result.config.controller.estimator.theta_d
    fig = _new_figure(result, title, (10.0, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        name = AXIS_NAMES[i]
        _line(ax, t, dh[:, i], color=AXIS_COLORS[i], lw=0.6, alpha=0.45, label=rf"$\hat D_{name}$")
        _line(ax, t, _moving_mean(t, dh[:, i]), color=AXIS_COLORS[i], lw=1.6,
              label=rf"$\hat D_{name}$, 0.1 s mean")
        _line(ax, t, d[:, i], color=TRUE_COLOR, lw=1.4, label=f"$D_{name}$ (true)")
        for s in (-1, 1):
            ax.axhline(s * theta[i], color="tab:red", lw=0.8, ls=":",
                       label=r"$\pm\Theta_D$" if s > 0 else None)
        ax.set_title(f"axis {name}")
        ax.set_ylabel(f"$D_{name}$ (m/s$^2$)")
        ax.legend(fontsize=7, loc="upper right", ncols=4)
    _finish_time_axes(axes, result=result)
    return fig


def torque_bound(result: SimResult) -> Figure:
    """Fig. 10: estimated upper bounds d_tau_hat of the torque disturbances."""
    title = r"Estimated torque-disturbance bounds $\hat d_\tau$ (Fig. 10)"
    if not _has_data(result, "d_tau_hat"):
        return _no_data(result, title)
    t = _sig(result, "time")
    dth = _sig(result, "d_tau_hat")
    dt = _sig(result, "d_tau") if _has_data(result, "d_tau") else None
    fig = _new_figure(result, title, (10.0, 4.8))
    ax = fig.add_subplot()
    for i, name in enumerate(AXIS_NAMES):
        _line(ax, t, dth[:, i], color=AXIS_COLORS[i], lw=1.4, label=rf"$\hat d_{{\tau {name}}}$")
        if dt is not None:
            _line(ax, t, np.abs(dt[:, i]), ":", color=AXIS_COLORS[i], lw=1.0,
                  label=rf"$|d_{{\tau {name}}}|$ (true)")
    ax.set_title(r"$\hat d_\tau$ per axis (dotted: true $|d_\tau|$ for reference)")
    ax.set_ylabel(r"$\hat d_\tau$ (N m)")
    ax.legend(fontsize=8, ncols=2, loc="best")
    _finish_time_axes([ax], result=result)
    return fig


def _envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The range of a chattering signal: the time, minimum and maximum of each of at most
    ``max_points / 2`` consecutive buckets of rows (every row when there are fewer)."""
    n = y.shape[0]
    buckets = max(max_points // 2, 1)
    if n <= buckets or not np.all(np.isfinite(y)):
        return t, y, y
    size = -(-n // buckets)
    full = n // size
    body = y[: full * size].reshape(full, size)
    times = t[: full * size].reshape(full, size)[:, size // 2]
    low, high = body.min(axis=1), body.max(axis=1)
    if full * size < n:
        times = np.r_[times, t[-1]]
        low, high = np.r_[low, y[full * size:].min()], np.r_[high, y[full * size:].max()]
    return times, low, high


#: Colours of Figs. 11 / 14: the applied input's range, the demand's range and the two means.
APPLIED_COLOR = "tab:blue"
DEMAND_COLOR = "tab:red"


def _input_panel(ax: Axes, t: np.ndarray, demand: np.ndarray, applied: np.ndarray,
                 limits: Sequence[float], limit_label: str) -> None:
    """One panel of Figs. 11 / 14. The chattering signals are drawn as their range in each
    bucket of rows: the applied input's as a band, the demand's as two thin opaque lines at
    its edges above it (where the actuator passes the demand on, they are the band's edges);
    above both the 0.1 s means, the demand's dashed. One translucent band, everything else
    opaque: every legend entry has the colour that its artist has on the plot."""
    tt, low, high = _envelope(t, applied)
    ax.fill_between(tt, low, high, color=APPLIED_COLOR, alpha=0.3, lw=0, zorder=1,
                    label="applied, range")
    td, dlow, dhigh = _envelope(t, demand)
    ax.plot(td, dlow, color=DEMAND_COLOR, lw=0.6, zorder=3, label="demand, range")
    ax.plot(td, dhigh, color=DEMAND_COLOR, lw=0.6, zorder=3)
    _line(ax, t, _moving_mean(t, applied), color="k", lw=1.2, zorder=4,
          label="applied, 0.1 s mean")
    _line(ax, t, _moving_mean(t, demand), "--", color="darkred", lw=1.0, zorder=5,
          label="demand, 0.1 s mean")
    for k, value in enumerate(limits):
        ax.axhline(value, color="k", lw=1.0, ls="-.", zorder=2,
                   label=limit_label if k == 0 else None)


def control_inputs(result: SimResult) -> Figure:
    """Figs. 11 / 14: thrust and torques, demanded and applied, with the actuator limits."""
    title = "Control inputs: thrust T and torques tau (Figs. 11, 14)"
    if not _has_data(result, "thrust_demand", "thrust", "torque_demand", "torque"):
        return _no_data(result, title)
    heli = result.config.helicopter
    t = _sig(result, "time")
    fig = _new_figure(result, title, (11.0, 7.5))
    axes = fig.subplots(2, 2, sharex=True).ravel()
    ax = axes[0]
    _input_panel(ax, t, _sig(result, "thrust_demand"), _sig(result, "thrust"),
                 [heli.thrust_max_n], f"limit {heli.thrust_max_n:g} N")
    ax.axhline(heli.mass_kg * heli.gravity_mps2, color="tab:gray", lw=0.8, ls=":", zorder=2,
               label=f"hover m g = {heli.mass_kg * heli.gravity_mps2:.1f} N")
    ax.set_title("thrust T")
    ax.set_ylabel("T (N)")
    ax.legend(fontsize=7, loc="best")
    tau_d = _sig(result, "torque_demand")
    tau = _sig(result, "torque")
    lim = heli.torque_max_nm
    for i, ax in enumerate(axes[1:]):
        name = AXIS_NAMES[i]
        _input_panel(ax, t, tau_d[:, i], tau[:, i], [lim, -lim], f"limit $\\pm${lim:g} N m")
        ax.set_title(rf"torque $\tau_{name}$")
        ax.set_ylabel(rf"$\tau_{name}$ (N m)")
        ax.legend(fontsize=7, loc="best")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel(r"landing-phase time $\tau$ (s)")
    _phase_bands(axes, result)
    return fig


def image_plane(result: SimResult) -> Figure:
    """Figs. 12 / 15: tracks of the 4 target points on the image plane with the field of view:
    the virtual plane for the gimbal camera, the real image for the strapdown camera."""
    cam = result.config.camera
    plane = "real image of the body-fixed camera" if cam.model == "strapdown" else (
        "virtual image plane")
    title = f"Projections of the visual points on the {plane} (Figs. 12, 15)"
    if not _has_data(result, "image_u", "image_n"):
        return _no_data(result, title)
    iota_mm = 1e3 * result.config.camera.fov_radius_m
    u = 1e3 * _sig(result, "image_u")
    n = 1e3 * _sig(result, "image_n")
    idx = _stride(u.shape[0])
    fig = _new_figure(result, title, (7.5, 7.5))
    ax = fig.add_subplot()
    for k in range(u.shape[1]):
        color = POINT_COLORS[k % len(POINT_COLORS)]
        ax.plot(u[idx, k], n[idx, k], color=color, lw=1.0, label=f"point {k + 1}")
        ax.plot(u[0, k], n[0, k], "s", ms=8, color=color, mec="k")
        ax.plot(u[-1, k], n[-1, k], "*", ms=14, color=color, mec="k")
    if cam.model == "strapdown" and cam.fov_shape == "rectangle":
        a_mm, b_mm = (1e3 * w for w in cam.fov_half_widths_m)
        ax.add_patch(Rectangle((-a_mm, -b_mm), 2 * a_mm, 2 * b_mm, fill=False, color="green",
                               lw=2.0, label=f"sensor {2 * a_mm:g} x {2 * b_mm:g} mm"))
    else:
        ax.add_patch(Circle((0.0, 0.0), iota_mm, fill=False, color="green", lw=2.0,
                            label=rf"FoV $\iota$ = {iota_mm:g} mm"))
    ax.plot([], [], "s", color="gray", mec="k", label="initial")
    ax.plot([], [], "*", ms=12, color="gray", mec="k", label="final")
    radius = np.hypot(u, n)
    finite = np.isfinite(radius)
    worst = float(np.max(radius[finite])) if finite.any() else float("nan")
    ax.set_title(f"max radius {worst:.2f} mm (FoV radius {iota_mm:g} mm)")
    ax.set_xlabel("u (mm)")
    ax.set_ylabel("n (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return fig


def barrier(result: SimResult) -> Figure:
    """Fig. 16: visibility barrier h of the worst point, shaded where h < 0."""
    title = "Visibility constraint function h (Fig. 16)"
    if not _has_data(result, "h"):
        return _no_data(result, title)
    t = _sig(result, "time")
    h = 1e6 * _sig(result, "h")  # mm^2
    idx = _decimate_index(h)
    th, hh = t[idx], h[idx]
    fig = _new_figure(result, title, (10.0, 4.8))
    ax = fig.add_subplot()
    ax.plot(th, hh, color="tab:blue", lw=1.2, label="h")
    ax.axhline(0.0, color="k", lw=1.0)
    ax.fill_between(th, hh, 0.0, where=hh < 0, interpolate=True, color="tab:red", alpha=0.35,
                    label="h < 0 (point outside FoV)")
    if _has_data(result, "qp_active"):
        active = _sig(result, "qp_active")
        ia = _stride(active.shape[0])
        if np.any(active[ia] > 0.5):
            ax.fill_between(t[ia], 0.0, 0.04, where=active[ia] > 0.5, step="mid",
                            transform=ax.get_xaxis_transform(), color="tab:green", alpha=0.5,
                            label="safety filter active")
    finite = np.isfinite(h)
    if finite.any():
        k = int(np.argmin(np.where(finite, h, np.inf)))
        dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
        neg = float(np.count_nonzero(h[finite] < 0)) * dt
        ax.plot(t[k], h[k], "v", color="tab:red", ms=8)
        ax.set_title(f"min h = {h[k]:.3f} mm$^2$ at $\\tau$ = {t[k]:.2f} s; "
                     f"h < 0 for {neg:.2f} s")
    else:
        ax.set_title("h not finite")
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo - 0.08 * (hi - lo), hi)  # room for the filter band along the bottom
    ax.set_ylabel(r"h = $\iota^2 - u^2 - n^2$ (mm$^2$)")
    ax.legend(fontsize=8, loc="best")
    _finish_time_axes([ax], result=result)
    return fig


def velocity(result: SimResult) -> Figure:
    """Fig. 17: true relative velocity V_a and the observer's estimate V_a_hat, per axis."""
    title = r"Relative velocity $V_a$ and observer estimate $\hat V_a$ (Fig. 17)"
    if not _has_data(result, "v_a", "v_a_hat"):
        return _no_data(result, title)
    t = _sig(result, "time")
    va = _sig(result, "v_a")
    vh = _sig(result, "v_a_hat")
    fig = _new_figure(result, title, (10.0, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        name = AXIS_NAMES[i]
        _line(ax, t, vh[:, i], color=AXIS_COLORS[i], lw=0.8, alpha=0.7,
              label=rf"$\hat V_{{a{name}}}$ (observer)")
        _line(ax, t, va[:, i], color=TRUE_COLOR, lw=1.2, label=f"$V_{{a{name}}}$ (true)")
        ax.set_title(f"axis {name}")
        ax.set_ylabel(f"$V_{{a{name}}}$ (m/s)")
        ax.legend(fontsize=7, loc="best")
    _finish_time_axes(axes, result=result)
    return fig


def recovery(result: SimResult) -> Figure:
    """The recovery manager's landing: the gear's height above the deck and the hover height,
    the deck's heave and inclination, and the thrust demand against the rotor's limit, with
    the manager's phases as bands."""
    title = "Recovery: phases, the gear above the deck, the deck, the thrust margin"
    if not _has_data(result, "gear_height", "ship_position", "ship_euler", "thrust_demand",
                     "recovery_phase"):
        return _no_data(result, title)
    cfg = result.config
    t = _sig(result, "time")
    fig = _new_figure(result, title, (11.0, 8.0))
    axes = fig.subplots(3, 1, sharex=True)
    ax = axes[0]
    _line(ax, t, _sig(result, "gear_height"), color="tab:blue", lw=1.2, label="gear height")
    ax.axhline(cfg.recovery.hover_height_m, color="tab:gray", lw=0.8, ls="--",
               label=f"hover {cfg.recovery.hover_height_m:g} m")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylabel("above the deck (m)")
    ax.set_title("gear height above the deck plane")
    ax = axes[1]
    heave = -_sig(result, "ship_position")[:, 2]
    _line(ax, t, heave - np.mean(heave), color="tab:purple", lw=1.0, label="deck heave (up)")
    ax.set_ylabel("heave (m)")
    twin = ax.twinx()
    euler = _sig(result, "ship_euler")
    inclination = np.degrees(np.arccos(np.clip(np.cos(euler[:, 0]) * np.cos(euler[:, 1]),
                                               -1.0, 1.0)))
    _line(twin, t, inclination, color="tab:orange", lw=1.0, label="deck inclination")
    twin.axhline(cfg.touchdown.max_deck_inclination_deg, color="tab:orange", lw=0.8, ls=":",
                 label=f"limit {cfg.touchdown.max_deck_inclination_deg:g} deg")
    twin.set_ylabel("inclination (deg)")
    twin.legend(fontsize=7, loc="upper right")
    ax.set_title("the deck")
    ax = axes[2]
    limit = cfg.helicopter.thrust_max_n
    _line(ax, t, 1.0 - _sig(result, "thrust_demand") / limit, color="tab:red", lw=0.8,
          label="thrust margin")
    ax.axhline(0.1, color="tab:gray", lw=0.8, ls="--", label="10 %")
    ax.set_ylabel(r"$1 - T / T_{max}$")
    ax.set_title(f"thrust margin (limit {limit:g} N)")
    for ax in axes:
        ax.legend(fontsize=7, loc="lower left")
    _finish_time_axes(axes, result=result)
    return fig


FIGURES: dict[str, Callable[[SimResult], Figure]] = {
    "trajectory": trajectory,
    "features": features,
    "attitude": attitude,
    "uncertainty": uncertainty,
    "torque_bound": torque_bound,
    "control_inputs": control_inputs,
    "image_plane": image_plane,
    "barrier": barrier,
    "velocity": velocity,
}

#: The paper's figure number of each figure (Scenario A's numbers, B's for 16 and 17).
FIGURE_NUMBERS: dict[str, int] = {
    "trajectory": 6,
    "features": 7,
    "attitude": 8,
    "uncertainty": 9,
    "torque_bound": 10,
    "control_inputs": 11,
    "image_plane": 12,
    "barrier": 16,
    "velocity": 17,
}


#: Figures that are not the paper's, for the runs that have what they show: name -> (the
#: figure, whether a run has it).
RUN_FIGURES: dict[str, tuple[Callable[[SimResult], Figure], Callable[[SimResult], bool]]] = {
    "recovery": (recovery, lambda result: bool(phase_spans(result))),
}


def figure_filename(name: str, fmt: str = "png") -> str:
    """``figNN_name.png`` (or another format) for a name of :data:`FIGURES`."""
    return f"{figure_stem(name)}.{fmt}"


def figure_stem(name: str) -> str:
    """``figNN_name``: the file name of a figure of :data:`FIGURES` without its format, NN the
    paper's figure number (a figure of :data:`RUN_FIGURES`: its name alone)."""
    if name not in FIGURE_NUMBERS:
        return name
    return f"fig{FIGURE_NUMBERS[name]:02d}_{name}"


def figure_jobs(result: SimResult, out_dir: Path,
                options: FigureOptions | None = None) -> list[Callable[[], list[Path]]]:
    """Each figure of :data:`FIGURES` (and of :data:`RUN_FIGURES` the run has) as a job that
    draws it into ``out_dir`` in the formats of ``options`` and returns its paths; none for a
    run with fewer than two logged rows."""
    if _n_rows(result) < 2:
        return []
    makers = [*FIGURES.items(), *((name, make) for name, (make, has) in RUN_FIGURES.items()
                                  if has(result))]
    return [partial(_draw, make, result, Path(out_dir), figure_stem(name), options)
            for name, make in makers]


def _draw(make: Callable[[SimResult], Figure], result: SimResult, out_dir: Path, stem: str,
          options: FigureOptions | None) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    fig = make(result)
    paths = save_figure(fig, out_dir, stem, options)
    fig.clear()  # a pyplot-free Figure has no manager to close; drop its artists
    return paths


def _draw_share(jobs: Sequence[Callable[[], list[Path]]], conn) -> None:
    try:
        conn.send([job() for job in jobs])
    finally:
        conn.close()


def draw_jobs(jobs: Sequence[Callable[[], list[Path]]]) -> list[Path]:
    """Run figure jobs (:func:`figure_jobs`) and return their paths, in the jobs' order.

    With two cores or more on Linux, and no other thread in this process, every other job is
    drawn in a forked child while this process draws the rest (matplotlib draws on one core:
    about half the time of ``shipland run``'s figures). The files are the same either way; a
    child that fails leaves its jobs to this process."""
    jobs = list(jobs)
    parallel = (len(jobs) >= 2 and (os.cpu_count() or 1) >= 2 and sys.platform == "linux"
                and threading.active_count() == 1)
    if not parallel:
        return [path for job in jobs for path in job()]
    import multiprocessing

    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    theirs, ours = jobs[1::2], jobs[0::2]
    child = context.Process(target=_draw_share, args=(theirs, send), daemon=True)
    child.start()
    send.close()
    drawn = [job() for job in ours]
    try:
        their_paths = receive.recv()
    except (EOFError, OSError):  # the child failed: its jobs are drawn here
        their_paths = [job() for job in theirs]
    child.join()
    by_job = [None] * len(jobs)
    by_job[0::2], by_job[1::2] = drawn, their_paths
    return [path for paths in by_job for path in paths]


def save_all_figures(result: SimResult, out_dir: Path,
                     options: FigureOptions | None = None) -> list[Path]:
    """Write every figure of :data:`FIGURES` into ``out_dir`` in the formats of ``options``
    (PNG at 110 dpi by default); returns the paths (:func:`draw_jobs`).

    A run with fewer than two logged rows writes nothing (an empty list).
    """
    return draw_jobs(figure_jobs(result, out_dir, options))
