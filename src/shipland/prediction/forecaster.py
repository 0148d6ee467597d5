"""The deck forecasts of the recovery manager, made in Python when its update pauses the loop.

The ship's motion sensor samples the deck's roll, pitch and heave every ``prediction.
sample_period_s`` from ``t = 0``, with the attitude noise of docs/paper-corrections.md §4 on
roll and pitch and ``noise.heave_amplitude_m`` on the heave, from the run's ``deck_sensor``
stream. The record is made once per run (the truth and the noise of every sample up to the end
of the run and one horizon); a forecast at ``t`` reads only the samples strictly before ``t``,
as (16)-(21) do (docs/paper-corrections.md §5), and forecasts the samples from the first one at
or after ``t`` on, one horizon long (``recovery.horizon_s``). The heave's rate and acceleration
are the forecast's derivatives (second-order differences). The record is made in chunks of
:data:`RECORD_CHUNK_S` as the forecasts reach them, in order, so that a run that lands early does
not pay for the minutes it did not fly; the noise of each chunk is drawn in turn from the
stream, so the record is the same whichever forecasts asked for it.

Predictors (``recovery.predictor``), those ``shipland predict --evaluate`` scores:

``paper``
    The AR(AIC) of (16)-(20) on the last 80 s (N = 800 at 10 Hz), refitted at every forecast.
``decimated``
    The same AR on the last 300 s decimated 5 times (fewer before 300 s have passed).
``model``
    The linear predictor of the ship's response model on the last 60 s
    (:mod:`shipland.prediction.model`), whose coefficients are solved once per run.
"""

from __future__ import annotations

import math

import numpy as np

from shipland.control.recovery import FORECAST_ROWS
from shipland.numerics.noise import uniform_noise
from shipland.prediction.evaluate import EvaluationSettings, decimated_forecast, paper_forecast
from shipland.ship.deck import scenario_motion, spectral_components, spectral_motion
from shipland.streams import run_stream

#: History (s) of the ``model`` predictor.
MODEL_HISTORY_S = 60.0
#: The measured record is made this many seconds at a time.
RECORD_CHUNK_S = 60.0
#: The signals forecast, the rows of :data:`shipland.control.recovery.FORECAST_ROWS` they fill.
SIGNALS = ("roll", "pitch", "heave")


#: The model's predictors of the last sea states met in this process, by what defines them.
_MODEL_CACHE: dict[tuple, dict] = {}


def noise_variance(mode: str, amplitude: float) -> float:
    """Variance of the noise model ``mode`` of width ``amplitude`` (uniform: ``A^2 / 12``)."""
    return 0.0 if mode == "none" else amplitude * amplitude / 12.0


class DeckForecaster:
    """The deck forecasts of one run (module docstring).

    Parameters
    ----------
    cfg : ScenarioConfig
        A validated scenario with the recovery manager (a spectral or recorded ship).
    t0_s : float
        Absolute time of the landing phase's start (s): ``tau = t - t0``.
    duration_s : float
        Length of the landing phase (s).
    """

    def __init__(self, cfg, t0_s: float, duration_s: float) -> None:
        self.cfg = cfg
        self.t0_s = float(t0_s)
        self.ts = cfg.prediction.sample_period_s
        self.steps = int(math.ceil(cfg.recovery.horizon_s / self.ts - 1e-9)) + 1
        self.predictor = cfg.recovery.predictor
        self.n_record = int(math.floor((t0_s + duration_s) / self.ts + 1e-9)) + 2
        self._mode = cfg.simulation.noise
        self._amplitude = {"roll": cfg.noise.attitude_amplitude_rad,
                           "pitch": cfg.noise.attitude_amplitude_rad,
                           "heave": cfg.noise.heave_amplitude_m}
        self._rng = run_stream(cfg.simulation.seed, "deck_sensor")
        self._components = (spectral_components(cfg) if cfg.ship.model == "spectral"
                            else None)
        self.measured = {name: np.empty(0) for name in SIGNALS}
        self.settings = EvaluationSettings()
        self._linear: dict[int, dict] = {}
        self._variance = {name: noise_variance(self._mode, self._amplitude[name])
                          for name in SIGNALS}
        self.count = 0

    def _record_to(self, n: int) -> None:
        """Make the measured record up to sample ``n`` (exclusive), a chunk at a time."""
        chunk = int(round(RECORD_CHUNK_S / self.ts))
        while self.measured["roll"].size < min(n, self.n_record):
            i0 = self.measured["roll"].size
            i1 = min(i0 + chunk, self.n_record)
            time_s = np.arange(i0, i1) * self.ts
            motion = (spectral_motion(self.cfg, time_s, self._components)
                      if self._components is not None else scenario_motion(self.cfg, time_s))
            truth = {"roll": motion.euler_rad[:, 0], "pitch": motion.euler_rad[:, 1],
                     "heave": motion.position_m[:, 2]}
            for name in SIGNALS:
                noise = uniform_noise(self._rng, self._mode, self._amplitude[name], i1 - i0)
                self.measured[name] = np.concatenate((self.measured[name], truth[name] + noise))

    def _model(self, available: int) -> dict:
        """The model's linear predictors for a history of ``min(60 s, available)`` samples
        (the same for every run of a sea state: kept for the process's later runs)."""
        history = min(int(round(MODEL_HISTORY_S / self.ts)), available)
        if history not in self._linear:
            key = (self.cfg.ship.model_dump_json(), self.ts, history, self.steps,
                   tuple(sorted(self._variance.items())))
            if key not in _MODEL_CACHE:
                from shipland.prediction.model import model_predictors

                if len(_MODEL_CACHE) >= 8:
                    _MODEL_CACHE.pop(next(iter(_MODEL_CACHE)))
                _MODEL_CACHE[key] = model_predictors(self.cfg, self.ts, history * self.ts,
                                                     self.steps, self._variance)
            self._linear[history] = _MODEL_CACHE[key]
        return self._linear[history]

    def _series(self, name: str, p: int) -> np.ndarray:
        """The forecast of ``name`` at samples ``p .. p + steps - 1`` from those before ``p``."""
        y = self.measured[name][:p]
        st = self.settings
        if self.predictor == "paper":
            n = min(p, int(round(st.history_s / self.ts)))
            return paper_forecast(y[p - n:], self.steps)
        if self.predictor == "decimated":
            n = min(p, int(round(st.long_history_s / self.ts)))
            n -= n % st.decimation
            return decimated_forecast(y[p - n:], self.steps, st.decimation)
        return self._model(p)[name].forecast(y)

    def forecast(self, t_s: float) -> tuple[float, np.ndarray]:
        """The forecast at absolute time ``t_s`` (s): the absolute time of its first sample
        (s) and its rows (:data:`shipland.control.recovery.FORECAST_ROWS`, shape (5, steps))."""
        p = int(math.ceil(t_s / self.ts - 1e-9))
        self._record_to(p)
        rows = np.empty((len(FORECAST_ROWS), self.steps))
        for i, name in enumerate(SIGNALS):
            rows[i] = self._series(name, p)
        rows[3] = np.gradient(rows[2], self.ts, edge_order=2)
        rows[4] = np.gradient(rows[3], self.ts, edge_order=2)
        self.count += 1
        return p * self.ts, rows

    def fill(self, work, tau_s: float) -> None:
        """Write the forecast at landing-phase time ``tau_s`` (s) into the recovery block's
        work record (``fc``, ``fc_start`` in landing-phase time)."""
        start, rows = self.forecast(self.t0_s + tau_s)
        work.fc[:, :] = rows
        work.fc_start[0] = start - self.t0_s
