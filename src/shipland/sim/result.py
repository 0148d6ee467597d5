"""Run status and the result object of one landing."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shipland.config.schema import ScenarioConfig
from shipland.jsonio import dumps
from shipland.sim.layout import SIGNAL_DESCRIPTIONS, SIGNAL_UNITS

if TYPE_CHECKING:
    import xarray


class RunStatus(enum.StrEnum):
    """How a run ended (docs/paper-corrections.md §12)."""

    LANDED = "landed"  # the landing gear met the deck within its outline
    MISSED_DECK = "missed_deck"  # the gear crossed the deck's plane outside the flight deck
    CONVERGED = "converged"  # within 5 cm of q_d at the end, without contact
    TIMEOUT = "timeout"  # neither, when the time ran out
    TARGET_LOST = "target_lost"  # a target point left the camera's view (or went behind it)
    DIVERGED = "diverged"  # NaN or runaway state
    NO_WINDOW = "no_window"  # the predictor found no landing window within its search limit
    UNSAFE_TOUCHDOWN = "unsafe_touchdown"  # the gear met the deck beyond the touchdown limits
    NO_SAFE_WINDOW = "no_safe_window"  # the recovery manager found no safe descent in time


@dataclass
class SimResult:
    """One landing: configuration, labelled signals with units, metrics and how it ended.

    Attributes
    ----------
    config : ScenarioConfig
        The resolved configuration (``simulation.t0_s`` as used).
    status : RunStatus
    message : str
        One line on how the run ended.
    metrics : dict
        The ``metrics.json`` content.
    signals : dict of ndarray
        Logged signals by name, first axis time (``signals["time"]``, s, landing-phase time).
    prediction : object or None
        The predictor's result when t0 was predicted.
    """

    config: ScenarioConfig
    status: RunStatus
    message: str
    metrics: dict[str, Any]
    signals: dict[str, np.ndarray] = field(repr=False)
    prediction: Any = field(default=None, repr=False)
    #: rendered perception (camera.perception = "rendered"): per-frame arrays of
    #: :class:`shipland.perception.perception.PerceptionLog`, and the frames kept for the contact
    #: sheet as (time s, image, detected corners px or None)
    perception: dict[str, np.ndarray] | None = field(default=None, repr=False)
    frames: list | None = field(default=None, repr=False)
    #: every frame at half size when ``simulate(..., keep_frames=True)``: (time s, image,
    #: detected corners px at half size or None)
    video_frames: list | None = field(default=None, repr=False)

    units = SIGNAL_UNITS
    descriptions = SIGNAL_DESCRIPTIONS

    @property
    def time(self) -> np.ndarray:
        """Landing-phase time (s) of each logged row."""
        return self.signals["time"]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def save_timeseries(self, path: str | Path, format: str | None = None) -> Path:
        """Write every signal to one self-describing file.

        ``npz`` (the default, and for any suffix but ``.nc``): arrays by name, plus
        ``<name>__unit`` and ``<name>__description`` strings. ``netcdf``: :meth:`to_xarray`
        as a netCDF-3 file (needs the ``analysis`` extra).
        """
        path = Path(path)
        if format is None:
            format = "netcdf" if path.suffix == ".nc" else "npz"
        if format != "npz":
            from shipland.sim.timeseries import write_netcdf

            if format != "netcdf":
                raise ValueError(f"format: {format!r} is not a time-series format "
                                 "(allowed: npz, netcdf)")
            return write_netcdf(self, path)
        payload: dict[str, Any] = {}
        for name, values in self.signals.items():
            payload[name] = values
            payload[f"{name}__unit"] = np.array(SIGNAL_UNITS[name])
            payload[f"{name}__description"] = np.array(SIGNAL_DESCRIPTIONS[name])
        np.savez_compressed(path, **payload)
        return path

    def to_xarray(self) -> xarray.Dataset:
        """The signals as an :class:`xarray.Dataset`: dimensions ``time``, ``axis``, ``point``,
        ``component``, ``units`` and ``description`` on each variable, the run's version,
        scenario, profile, seed and status as global attributes
        (:func:`shipland.sim.timeseries.to_xarray`; needs the ``analysis`` extra)."""
        from shipland.sim.timeseries import to_xarray

        return to_xarray(self)

    def save(self, out_dir: str | Path, *, timeseries_format: str = "npz") -> list[Path]:
        """Write the run folder: ``config.toml``, ``metrics.json``, ``timeseries.npz`` (or
        ``.nc`` with ``timeseries_format="netcdf"``) and ``prediction.json`` when the predictor
        chose t0; returns the paths. :meth:`load` reads it back."""
        from shipland.sim.timeseries import save_run

        return save_run(self, out_dir, timeseries_format)

    @classmethod
    def load(cls, directory: str | Path) -> SimResult:
        """Read a run folder written by :meth:`save` (or ``shipland run``): the same
        configuration, metrics and signals, bit for bit, so its figures can be made again
        (:func:`shipland.sim.timeseries.read_run`); ``prediction`` is None (the
        predictor's record is ``metrics["prediction"]``, its forecasts ``prediction.json``)."""
        from shipland.config import ConfigError
        from shipland.sim.timeseries import read_run

        config, metrics, signals = read_run(directory)
        try:
            status = RunStatus(metrics["status"])
        except (KeyError, ValueError):
            raise ConfigError(f"{Path(directory) / 'metrics.json'}: no valid status (got "
                              f"{metrics.get('status')!r})") from None
        return cls(config, status, metrics.get("message", ""), metrics, signals)

    def save_metrics(self, path: str | Path) -> Path:
        """Write ``metrics.json`` (strict JSON: a metric the run could not give is null)."""
        path = Path(path)
        path.write_text(dumps(self.metrics, indent=2) + "\n")
        return path

    def plot(self, name: str):
        """One figure by name (see :data:`shipland.analysis.plots.FIGURES`); returns it."""
        from shipland.analysis.plots import FIGURES

        if name not in FIGURES:
            raise KeyError(f"figure {name!r}: choose one of {', '.join(FIGURES)}")
        return FIGURES[name](self)

    def plot_all(self, out_dir: str | Path, options: Any = None) -> list[Path]:
        """Write every figure into ``out_dir``, as PNG by default (``options``: a
        :class:`shipland.analysis.plots.FigureOptions` of formats, dpi and style); returns
        the paths."""
        from shipland.analysis.plots import save_all_figures

        return save_all_figures(self, Path(out_dir), options)
