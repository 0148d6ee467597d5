"""Figures of the ship-motion predictor: the paper's Fig. 4 (forecasts) and Fig. 5 (window rule).

Both functions build a :class:`matplotlib.figure.Figure` directly (no pyplot state, no GUI
backend needed) and return it; the caller saves it (``fig.savefig(path)``).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from shipland.prediction.window import WindowResult

__all__ = ["plot_prediction", "plot_window"]

_ACTUAL_STYLE = {"color": "black", "linewidth": 1.0}
_WINDOW_COLOUR = "tab:green"


def _t0_label(result: WindowResult) -> str:
    return f"t0 = {result.t0_s:g} s" if result.t0_s is not None else "no window found"


def _mark_t0(ax, result: WindowResult, *, shade: bool) -> None:
    """Vertical line at t0 and, if asked, the chosen window [t0, t0 + horizon) shaded."""
    if result.t0_s is None:
        return
    ax.axvline(result.t0_s, color=_WINDOW_COLOUR, linestyle="--", linewidth=1.2, label="t0")
    if shade:
        ax.axvspan(result.t0_s, result.t0_s + result.horizon_s, color=_WINDOW_COLOUR, alpha=0.12)


def plot_prediction(
    window_result: WindowResult,
    time_s: np.ndarray,
    roll_rad: np.ndarray,
    pitch_rad: np.ndarray,
) -> Figure:
    """Predicted vs actual ship roll and pitch, the paper's Fig. 4.

    Parameters
    ----------
    window_result : WindowResult
        Output of :func:`shipland.prediction.find_landing_window`.
    time_s : ndarray, shape (S,)
        Sample times (s).
    roll_rad, pitch_rad : ndarray, shape (S,)
        The actual (or measured) roll and pitch (rad), plotted in degrees.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes (roll, pitch) against time (s); every forecast segment over its window
        ``[t_p, t_p + horizon)`` on the actual signal; ``t0`` and the chosen window marked.
    """
    time = np.asarray(time_s, dtype=float)
    cycles = window_result.predictions
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    if cycles:
        start = max(0.0, cycles[0].t_pred_s - window_result.horizon_s)
        stop = cycles[-1].forecast_time_s[-1] + window_result.sample_period_s
    else:
        start, stop = (time[0], time[-1]) if time.size else (0.0, 1.0)
    shown = (time >= start) & (time <= stop)
    panels = (
        (axes[0], roll_rad, "roll_forecast_rad", "roll $\\phi_s$ (deg)"),
        (axes[1], pitch_rad, "pitch_forecast_rad", "pitch $\\theta_s$ (deg)"),
    )
    for ax, actual, attr, ylabel in panels:
        ax.plot(time[shown], np.degrees(np.asarray(actual)[shown]), label="actual", **_ACTUAL_STYLE)
        for i, cycle in enumerate(cycles):
            ax.plot(
                cycle.forecast_time_s,
                np.degrees(getattr(cycle, attr)),
                color=f"C{i % 10}",
                linestyle="--",
                linewidth=1.4,
                label="AR forecast (one per $t_p$)" if i == 0 else None,
            )
        _mark_t0(ax, window_result, shade=True)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[0].set_title("Roll")
    axes[1].set_title("Pitch")
    axes[1].set_xlabel("time t (s)")
    axes[1].set_xlim(start, stop)
    fig.suptitle(
        f"Ship-motion prediction, AR (16)-(20), {window_result.horizon_s:g} s horizon "
        f"({_t0_label(window_result)})"
    )
    return fig


def plot_window(
    window_result: WindowResult, roll_threshold_rad: float, pitch_threshold_rad: float
) -> Figure:
    """Window means of the forecast |roll| and |pitch| at each prediction time, the paper's Fig. 5.

    Parameters
    ----------
    window_result : WindowResult
        Output of :func:`shipland.prediction.find_landing_window`.
    roll_threshold_rad, pitch_threshold_rad : float
        Thresholds ``phi_bar``, ``theta_bar`` of (21) (rad), drawn in degrees.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes (roll, pitch): the mean over ``[t_p, t_p + horizon)`` against ``t_p`` (s),
        passing windows filled, failing ones hollow, the threshold and ``t0`` marked.
    """
    cycles = window_result.predictions
    t_pred = np.array([c.t_pred_s for c in cycles], dtype=float)
    passed = np.array([c.passed for c in cycles], dtype=bool)
    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    panels = (
        (axes[0], "mean_abs_roll_rad", roll_threshold_rad, "roll", "$\\bar\\phi$"),
        (axes[1], "mean_abs_pitch_rad", pitch_threshold_rad, "pitch", "$\\bar\\theta$"),
    )
    for ax, attr, threshold, name, symbol in panels:
        means = np.degrees(np.array([getattr(c, attr) for c in cycles], dtype=float))
        ax.plot(t_pred, means, color="tab:blue", linewidth=1.0)
        ax.plot(t_pred[passed], means[passed], "o", color="tab:blue", label="window passes")
        ax.plot(
            t_pred[~passed], means[~passed], "o", markerfacecolor="white", color="tab:blue",
            label="window fails",
        )
        ax.axhline(
            np.degrees(threshold), color="tab:red", linestyle=":",
            label=f"threshold {symbol} = {np.degrees(threshold):.3g} deg",
        )
        _mark_t0(ax, window_result, shade=False)
        ax.set_ylabel(f"mean |{name}| over window (deg)")
        ax.set_title(f"Predicted mean |{name}| over [t_p, t_p + {window_result.horizon_s:g} s)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[1].set_xlabel("prediction time $t_p$ (s)")
    fig.suptitle(f"Landing-window rule (21): {_t0_label(window_result)}")
    return fig


def plot_evaluation(report: dict) -> Figure:
    """Forecast error against lead time (``shipland predict --evaluate``): RMS error over the
    forecast origins divided by the signal's standard deviation, the paper's AR beside the
    decimated long-memory AR and the ship's response model (where scored), one panel per
    signal."""
    names = list(report["signals"])
    fig = Figure(figsize=(4.2 * len(names), 3.6), layout="constrained")
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    lead = np.asarray(report["lead_time_s"])
    for ax, name in zip(axes, names, strict=True):
        entry = report["signals"][name]
        for label, style, text in (("paper", "-", "paper AR(AIC)"),
                                   ("decimated", "--", "decimated AR(AIC)"),
                                   ("model", ":", "response model")):
            if label in entry:
                ax.plot(lead, entry[label]["normalised"], style, label=text)
        ax.axhline(1.0, color="0.6", lw=0.8)
        ax.set_ylim(0.0, 1.6)
        ax.set_xlabel("lead time (s)")
        ax.set_title(name)
    axes[0].set_ylabel("RMS error / std of the signal")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{report.get('scenario', '')}: forecasts over {report['n_origins']} origins")
    return fig
