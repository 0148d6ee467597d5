"""The predictor judged on a long record: forecast error against the horizon, and the landing
window decisions against what the ship then did.

The predictors are compared on the same forecast origins (every ``origin_every_s`` after the
first full history):

* ``paper``: the paper's AR model (16)-(20), AIC order over ``1..N/3``, fitted on the last
  ``history_s`` of samples at the record's rate (80 s at 10 Hz: N = 800), refitted at every
  origin;
* ``decimated``: the same AR(AIC) on a longer history (``long_history_s``) decimated by
  ``decimation`` (scipy ``decimate``, an order-8 Chebyshev anti-alias filter run forward and
  backward), its forecast interpolated back to the record's rate (cubic spline through the last
  history sample and the decimated forecast). Ship motion is narrow-banded near the
  encounter frequencies, so a coarser sample keeps its information, and the same number of
  parameters spans several times the memory.

and, given the ship's response model (:mod:`shipland.prediction.model`, a spectral sea):

* ``model``: the linear predictor of that model on the last 60 s, its coefficients solved once.

Errors are the RMS over origins of forecast minus truth at each lead time, also divided by the
signal's standard deviation (1 means no better than forecasting zero). Window decisions: at each
origin, rule (21) on the forecast (mean |roll| and |pitch| over the window at most the
thresholds) against the same rule on what the ship did; ``false_windows`` are windows the
predictor opened that were not quiet, ``missed`` quiet windows it did not open.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import decimate

from shipland.prediction.ar import fit_ar


@dataclass(frozen=True)
class EvaluationSettings:
    """Where and how the predictors are judged (s, and the decimation factor)."""

    history_s: float = 80.0
    long_history_s: float = 300.0
    decimation: int = 5
    horizon_s: float = 15.0
    origin_every_s: float = 10.0
    window_s: float = 10.0


def paper_forecast(history: np.ndarray, steps: int) -> np.ndarray:
    """AR(AIC) forecast of (16)-(20): the ``steps`` samples after ``history``."""
    model = fit_ar(history)
    return model.forecast(history, steps)


def decimated_forecast(history: np.ndarray, steps: int, factor: int) -> np.ndarray:
    """AR(AIC) forecast of a decimated history, back at the original rate."""
    coarse = decimate(history, factor, ftype="iir", zero_phase=True)
    coarse_steps = int(np.ceil(steps / factor)) + 1
    model = fit_ar(coarse)
    forecast = model.forecast(coarse, coarse_steps)
    # knots: the last coarse sample (at lag 0 of the fine grid's last sample) and the forecast
    # knots on the fine grid, 0 = the last history sample: the last three coarse samples and
    # the forecast (coarse sample j is fine sample j * factor)
    last = (coarse.size - 1) * factor - (history.size - 1)
    knots_t = last + np.arange(-2, coarse_steps + 1) * factor
    knots_y = np.concatenate((coarse[-3:], forecast))
    return CubicSpline(knots_t, knots_y)(np.arange(1, steps + 1))


def evaluate_predictors(time_s: np.ndarray, signals: dict[str, np.ndarray],
                        settings: EvaluationSettings | None = None,
                        thresholds: dict[str, float] | None = None,
                        truth: dict[str, np.ndarray] | None = None,
                        model: dict | None = None) -> dict:
    """Forecast errors of the predictors (module docstring) for each signal of ``signals``
    (names to arrays sampled at ``time_s``, uniform: what is measured, noise included), scored
    against ``truth`` (the same names; default the signals themselves), and, with
    ``thresholds`` (rad, for ``roll`` and ``pitch``), the window decisions. ``model``: the
    response model's predictors by signal name (:func:`shipland.prediction.model.
    model_predictors`), scored as ``model`` where they are given. Returns a JSON-serialisable
    dictionary."""
    st = settings or EvaluationSettings()
    t = np.asarray(time_s, dtype=np.float64)
    ts = float(t[1] - t[0])
    n_hist = int(round(st.history_s / ts))
    n_long = int(round(st.long_history_s / ts))
    n_long -= n_long % st.decimation
    steps = int(round(st.horizon_s / ts))
    window = int(round(st.window_s / ts))
    every = int(round(st.origin_every_s / ts))
    first = max(n_hist, n_long)
    origins = list(range(first, t.size - max(steps, window) + 1, every))
    if not origins:
        raise ValueError(f"the record ({t[-1] - t[0]:g} s) is too short for a history of "
                         f"{max(st.history_s, st.long_history_s):g} s and a {st.horizon_s:g} s "
                         "horizon")
    lead_s = np.arange(1, steps + 1) * ts
    out: dict = {"settings": st.__dict__, "n_origins": len(origins),
                 "lead_time_s": lead_s.tolist(), "signals": {}}
    forecasts: dict[str, dict[str, np.ndarray]] = {}
    for name, series in signals.items():
        y = np.asarray(series, dtype=np.float64)
        y_true = np.asarray(truth[name] if truth else y, dtype=np.float64)
        future = np.stack([y_true[o:o + max(steps, window)] for o in origins])
        n_fc = max(steps, window)
        paper = np.stack([paper_forecast(y[o - n_hist:o], n_fc) for o in origins])
        dec = np.stack([decimated_forecast(y[o - n_long:o], n_fc, st.decimation)
                        for o in origins])
        forecasts[name] = {"paper": paper, "decimated": dec, "truth": future}
        if model is not None and name in model:  # the whole record so far (its mean)
            forecasts[name]["model"] = np.stack([model[name].forecast(y[:o])[:n_fc]
                                                 for o in origins])
        std = float(np.std(y_true))
        entry = {"std": std}
        for label, fc in forecasts[name].items():
            if label == "truth":
                continue
            rmse = np.sqrt(np.mean((fc[:, :steps] - future[:, :steps]) ** 2, axis=0))
            entry[label] = {"rmse": rmse.tolist(), "normalised": (rmse / std).tolist()}
        out["signals"][name] = entry
    if thresholds and "roll" in forecasts and "pitch" in forecasts:
        out["windows"] = {}
        labels = [k for k in forecasts["roll"] if k != "truth" and k in forecasts["pitch"]]
        for label in labels:
            predicted = np.ones(len(origins), dtype=bool)
            actual = np.ones(len(origins), dtype=bool)
            for name in ("roll", "pitch"):
                fc = forecasts[name][label][:, :window]
                tr = forecasts[name]["truth"][:, :window]
                predicted &= np.mean(np.abs(fc), axis=1) <= thresholds[name]
                actual &= np.mean(np.abs(tr), axis=1) <= thresholds[name]
            out["windows"][label] = {
                "opened": int(predicted.sum()), "quiet": int(actual.sum()),
                "false_windows": int((predicted & ~actual).sum()),
                "missed": int((~predicted & actual).sum()), "origins": len(origins)}
    return out
