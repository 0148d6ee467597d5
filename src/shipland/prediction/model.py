"""A model-based forecast of the deck: the linear predictor of the ship's response model.

The AR predictors of (16)-(20) learn the deck's dynamics from its own history. A ship knows more:
its response amplitude operators (RAOs) and, from its wave radar or the forecast, the sea's
spectrum. Through the RAOs the spectrum gives the deck motion's autocovariance exactly, and the
best linear forecast of a Gaussian process from noisy samples follows from it alone (the Wiener
predictor). For a signal ``x`` (deck roll, pitch or heave) measured as ``y_j = x_j + n_j`` with
white noise of variance ``sigma^2``:

    R(tau)  = sum_k |c_k|^2 / 2 cos(omega_e,k tau)                (the model's autocovariance)
    x_hat(t_p + h Ts) = a_h^T (y_hist - mean(y_hist)),   (R_p + sigma^2 I) a_h = r_h

where ``c_k`` is the deck's complex response to wave component ``k`` of the sea
(:func:`shipland.ship.sea.deck_coefficients`, the amplitude included), ``R_p`` the ``p x p``
Toeplitz matrix ``R(|i - j| Ts)`` of the last ``p`` samples and ``r_h[i] = R((h + p - 1 - i) Ts)``
their covariance with the sample ``h`` steps after the last. The history's mean is removed
first: the deck's motion has none, the sensor's noise may (``simulation.noise = "paper"``).
The coefficients of every lead are solved once per scenario (one Cholesky factor); a forecast
is then one matrix-vector product.

The model knows the scenario's wave spectrum, spreading, heading, speed and RAOs, not the
realisation: its components are its own draw (:data:`MODEL_SEED`) with the spectrum's mean
amplitudes, and the run's sea (its phases, its Rayleigh amplitudes, its frequencies) stays
unknown to it. It is the forecast of a ship that knows its sea state exactly, an upper bound of
what an estimated spectrum would give.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from shipland.ship.deck import KNOT_MPS, rao_model
from shipland.ship.sea import WaveSystem, deck_coefficients, sea_components

#: Seed of the model's own draw of the spectrum's components (not a run's sea).
MODEL_SEED = 2027
#: Rows of :func:`shipland.ship.sea.deck_coefficients` the predictor forecasts, by name: the
#: deck's heave (m, NED down), roll and pitch (rad).
MODEL_SIGNALS = {"heave": 2, "roll": 3, "pitch": 4}
#: Share of ``R(0)`` added to the diagonal as unexplained white variance: the run's sea is not the
#: model's (its amplitudes and frequencies are its own draw), and a predictor that trusts the
#: model's spectrum to the last line extrapolates the mismatch (SS5 heave, 60 s of history: the
#: RMS error over the signal's deviation at 10 s ahead is 2.3 with 1e-6, 0.86 with 1e-3).
JITTER = 1e-3


def response_autocovariance(cfg, lags_s: np.ndarray) -> dict[str, np.ndarray]:
    """The model's autocovariance of the deck's heave (m^2), roll and pitch (rad^2) at
    ``lags_s`` (s), from the scenario's spectral sea through its RAOs (module docstring).

    Parameters
    ----------
    cfg : ScenarioConfig
        A validated scenario with ``ship.model = "spectral"``.
    lags_s : ndarray
        Lags (s).
    """
    if cfg.ship.model != "spectral":
        raise ValueError("the response model needs ship.model = spectral (its wave spectrum)")
    spec = cfg.ship.spectral

    def system(w) -> WaveSystem:
        return WaveSystem(w.spectrum, w.hs_m, w.tp_s, w.gamma, w.from_direction_deg,
                          w.spreading_s)

    systems = [system(spec.wind_sea)] + ([system(spec.swell)] if spec.swell else [])
    components = sea_components(systems, spec.n_components, np.random.default_rng(MODEL_SEED),
                                random_amplitudes=False)
    omega_e, coeff = deck_coefficients(components, model=rao_model(cfg),
                                       speed_mps=spec.speed_kn * KNOT_MPS,
                                       heading_deg=spec.heading_deg,
                                       lever_arm_m=tuple(spec.deck_lever_arm_m))
    lags = np.asarray(lags_s, dtype=np.float64)
    phase = np.cos(np.outer(lags, omega_e))  # (L, N)
    return {name: phase @ (0.5 * np.abs(coeff[row]) ** 2) for name, row in MODEL_SIGNALS.items()}


@dataclass(frozen=True)
class LinearPredictor:
    """The Wiener predictor of one signal (module docstring).

    Attributes
    ----------
    coefficients : ndarray, shape (steps, p)
        Row ``h - 1``: the weights of the last ``p`` samples (oldest first) in the forecast
        ``h`` samples after the last.
    """

    coefficients: np.ndarray

    @property
    def history(self) -> int:
        """Samples it reads (``p``)."""
        return int(self.coefficients.shape[1])

    def forecast(self, history: np.ndarray) -> np.ndarray:
        """Forecast of the true signal at the ``steps`` samples after ``history``: the whole
        record so far, at least ``p`` samples (fewer raise ValueError). Its last ``p`` are
        weighted, after the mean of the whole record is removed (a sensor's bias; the mean of
        the last ``p`` alone would take a part of the motion's slow swell with it)."""
        y = np.asarray(history, dtype=np.float64)
        p = self.history
        if y.size < p:
            raise ValueError(f"the linear predictor needs {p} samples, got {y.size}")
        window = y[-p:]
        mean = float(np.mean(y))
        return self.coefficients @ (window - mean)


def linear_predictor(autocovariance: np.ndarray, noise_variance: float, history: int,
                     steps: int, jitter: float = JITTER) -> LinearPredictor:
    """The predictor of the forecasts 1..``steps`` samples ahead from ``history`` samples.

    Parameters
    ----------
    autocovariance : ndarray
        ``R(j Ts)`` for ``j = 0 .. history + steps - 1`` (the signal's unit squared).
    noise_variance : float
        ``sigma^2`` of the measurement noise.
    jitter : float
        Share of ``R(0)`` added to the noise's variance (:data:`JITTER`).
    """
    r = np.asarray(autocovariance, dtype=np.float64)
    if r.size < history + steps:
        raise ValueError(f"autocovariance: {history + steps} lags needed, got {r.size}")
    i = np.arange(history)
    toeplitz = r[np.abs(i[:, None] - i[None, :])]
    toeplitz[i, i] += noise_variance + jitter * r[0]
    # r_h[i] = R((h + p - 1 - i) Ts), for h = 1..steps (columns)
    lags = (history - 1 - i)[:, None] + np.arange(1, steps + 1)[None, :]
    rhs = r[lags]
    weights = cho_solve(cho_factor(toeplitz, lower=True), rhs)  # (p, steps)
    return LinearPredictor(np.ascontiguousarray(weights.T))


def model_predictors(cfg, sample_period_s: float, history_s: float, steps: int,
                     noise_variance: dict[str, float]) -> dict[str, LinearPredictor]:
    """The model's predictor of the deck's heave, roll and pitch from ``history_s`` of
    samples every ``sample_period_s`` (s), for ``steps`` samples ahead; ``noise_variance`` of
    each signal's measurement (m^2, rad^2)."""
    history = int(round(history_s / sample_period_s))
    lags = np.arange(history + steps) * sample_period_s
    acf = response_autocovariance(cfg, lags)
    return {name: linear_predictor(acf[name], noise_variance.get(name, 0.0), history, steps)
            for name in MODEL_SIGNALS}
