"""Reading what a report shows: the signals of a run folder, cut down for the browser.

Every function here is pure (arrays and dicts in, arrays and dicts out) except the two readers,
:func:`load_signals` and :func:`load_config`.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

#: Replay rate of the 3-D view and the image plane (Hz): 20 s give 1,001 frames.
REPLAY_RATE_HZ = 50.0


def load_signals(path: str | Path, names: Iterable[str] | None = None) -> dict[str, np.ndarray]:
    """The signals of a ``timeseries.npz`` (written by :meth:`SimResult.save_timeseries`).

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file.
    names : iterable of str, optional
        Only these signals (those absent from the file are left out); default all of them.

    Returns
    -------
    dict of ndarray
        Arrays by signal name, first axis time; the ``__unit`` and ``__description`` side
        arrays are left out.
    """
    with np.load(path) as archive:
        keys = [k for k in archive.files if "__" not in k]
        wanted = keys if names is None else [k for k in names if k in keys]
        return {k: archive[k] for k in wanted}


def timeseries_path(folder: str | Path) -> Path | None:
    """The run's time-series file in ``folder``: ``timeseries.npz``, else ``timeseries.nc``
    (``shipland run --format netcdf``); None when there is neither."""
    for name in ("timeseries.npz", "timeseries.nc"):
        path = Path(folder) / name
        if path.is_file():
            return path
    return None


def load_run_signals(folder: str | Path, names: Iterable[str]) -> dict[str, np.ndarray]:
    """The signals ``names`` of the run in ``folder`` (those it has), from either time-series
    format; empty when it has no time series."""
    path = timeseries_path(folder)
    if path is None:
        return {}
    if path.suffix == ".nc":
        from shipland.sim.timeseries import read_timeseries

        signals = read_timeseries(path)
        return {k: signals[k] for k in names if k in signals}
    return load_signals(path, names)


def load_config(path: str | Path) -> tuple[dict[str, Any], str]:
    """A run's ``config.toml``: its content as a dict and as text (``({}, "")`` if absent)."""
    path = Path(path)
    if not path.is_file():
        return {}, ""
    text = path.read_text()
    return tomllib.loads(text), text


def decimation_indices(time: np.ndarray, rate_hz: float = REPLAY_RATE_HZ) -> np.ndarray:
    """Row indices that sample ``time`` at about ``rate_hz`` (every k-th row, the last row
    always kept).

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times (s), increasing.
    rate_hz : float
        Wanted rate; rows are kept as they are when the log is already slower.

    Returns
    -------
    ndarray of int
        Increasing indices into ``time``, first 0 and last ``n - 1`` (empty when ``n == 0``).
    """
    n = len(time)
    if n == 0:
        return np.zeros(0, dtype=int)
    period = float(np.median(np.diff(time))) if n > 1 else 0.0
    step = max(1, int(round(1.0 / (rate_hz * period)))) if period > 0 else 1
    index = np.arange(0, n, step)
    if index[-1] != n - 1:
        index = np.append(index, n - 1)
    return index


def series(values: np.ndarray, decimals: int, scale: float = 1.0) -> list[Any]:
    """``values * scale`` rounded to ``decimals`` as nested lists for JSON, NaN and inf as None.

    Parameters
    ----------
    values : ndarray
        Any shape; a 2-D array gives a list of rows.
    decimals : int
        Decimal places kept (the report's JSON size grows with them).
    scale : float
        Unit change before rounding (1e3: m to mm).

    Returns
    -------
    list
        Python floats (or None) in the shape of ``values``.
    """
    scaled = np.round(np.asarray(values, dtype=float) * scale, decimals)
    out = scaled.astype(object)
    out[~np.isfinite(scaled)] = None
    return out.tolist()


def histogram(values: np.ndarray, bins: int | None = None) -> dict[str, Any]:
    """Bin edges and counts of the finite ``values`` for a bar chart.

    Parameters
    ----------
    values : ndarray
        Samples (NaN and inf left out).
    bins : int, optional
        Number of bins; default ``sqrt(n) + 1`` between 5 and 40.

    Returns
    -------
    dict
        ``edges`` (bins + 1 floats), ``counts`` (bins ints) and ``n`` (finite samples); empty
        lists when there is none.
    """
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return {"edges": [], "counts": [], "n": 0}
    if bins is None:
        bins = min(40, max(5, int(np.sqrt(finite.size)) + 1))
    low, high = float(finite.min()), float(finite.max())
    if high <= low:
        pad = max(abs(low) * 0.05, 1e-9)
        low, high = low - pad, high + pad
    counts, edges = np.histogram(finite, bins=bins, range=(low, high))
    return {"edges": [float(e) for e in edges], "counts": [int(c) for c in counts],
            "n": int(finite.size)}
