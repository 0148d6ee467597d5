"""Run status and the result object of one landing."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shipland.config.schema import ScenarioConfig
from shipland.jsonio import dumps
from shipland.sim.layout import SIGNAL_DESCRIPTIONS, SIGNAL_UNITS


class RunStatus(enum.StrEnum):
    """How a run ended (docs/paper-corrections.md §12)."""

    LANDED = "landed"  # the landing gear met the deck
    CONVERGED = "converged"  # within 5 cm of q_d at the end, without contact
    TIMEOUT = "timeout"  # neither, when the time ran out
    TARGET_LOST = "target_lost"  # a target point left the camera's view (or went behind it)
    DIVERGED = "diverged"  # NaN or runaway state
    NO_WINDOW = "no_window"  # the predictor found no landing window within its search limit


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

    units = SIGNAL_UNITS
    descriptions = SIGNAL_DESCRIPTIONS

    @property
    def time(self) -> np.ndarray:
        """Landing-phase time (s) of each logged row."""
        return self.signals["time"]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def save_timeseries(self, path: str | Path) -> Path:
        """Write every signal to one self-describing ``.npz``: arrays by name, plus
        ``<name>__unit`` and ``<name>__description`` strings."""
        path = Path(path)
        payload: dict[str, Any] = {}
        for name, values in self.signals.items():
            payload[name] = values
            payload[f"{name}__unit"] = np.array(SIGNAL_UNITS[name])
            payload[f"{name}__description"] = np.array(SIGNAL_DESCRIPTIONS[name])
        np.savez_compressed(path, **payload)
        return path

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

    def plot_all(self, out_dir: str | Path) -> list[Path]:
        """Write every figure as PNG into ``out_dir``; returns the paths."""
        from shipland.analysis.plots import save_all_figures

        return save_all_figures(self, Path(out_dir))
