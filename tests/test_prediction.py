"""Ship-motion prediction (16)-(21): order scan, refit, forecast, landing window, figures."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from shipland.prediction import (
    PredictionError,
    find_landing_window,
    fit_ar,
    forecast_ar,
    lag_matrix,
    prediction_times,
    rss_by_order,
)
from shipland.prediction.ar import lag_gram

TS = 0.1  # s, sample period (docs/paper-corrections.md §5)
DEG = np.pi / 180.0


# ----------------------------------------------------------------------------------------------
# Ship motions of the paper's Section V (roll and pitch, absolute time t, rad)
# ----------------------------------------------------------------------------------------------

_MOTIONS = {
    "A": (
        1e-2 * np.array([2.1, 4.3, 2.9, 2.2]), np.array([0.46, 0.54, 0.62, 0.7]),
        1e-3 * np.array([0.5, 9.64, 7.25, 8.45]), np.array([0.46, 0.54, 0.7, 0.82]),
    ),
    "B": (
        1e-1 * np.array([1.02, 1.06, 0.58, 0.24]), np.array([0.4, 0.52, 0.6, 0.45]),
        1e-2 * np.array([0.18, 3.37, 2.19, 2.96]), np.array([0.44, 0.58, 0.7, 0.82]),
    ),
}
THRESHOLD = {"A": 1.0 * DEG, "B": 1.2 * DEG}


def ship_motion(scenario: str, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """True roll and pitch (rad) of scenario A or B at absolute times t (s)."""
    roll_amp, roll_w, pitch_amp, pitch_w = _MOTIONS[scenario]
    t = np.asarray(t, dtype=float)[:, None]
    return np.sin(t * roll_w) @ roll_amp, np.sin(t * pitch_w) @ pitch_amp


def measured(
    scenario: str, n_samples: int, noise: str = "none", seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples at j * Ts with the paper's noise: U(0, 0.01) ('paper'), U(-0.005, 0.005)
    ('centered') or none, drawn independently for roll and pitch."""
    t = TS * np.arange(n_samples)
    roll, pitch = ship_motion(scenario, t)
    rng = np.random.default_rng(seed)
    low, high = {"paper": (0.0, 0.01), "centered": (-0.005, 0.005), "none": (0.0, 0.0)}[noise]
    if noise != "none":
        roll = roll + rng.uniform(low, high, n_samples)
        pitch = pitch + rng.uniform(low, high, n_samples)
    return t, roll, pitch


def noisy_series(n_samples: int, seed: int, which: str = "roll", noise: str = "paper"):
    _t, roll, pitch = measured("A", n_samples, noise, seed)
    return roll if which == "roll" else pitch


def sm_reference(y: np.ndarray, steps: int = 100):
    """statsmodels: ar_select_order(..., ic='aic', trend='n'), fit, forecast."""
    ar_model = pytest.importorskip("statsmodels.tsa.ar_model")
    kmax = y.size // 3
    sel = ar_model.ar_select_order(y, maxlag=kmax, ic="aic", trend="n")
    res = sel.model.fit()
    order = 0 if sel.ar_lags is None else int(sel.ar_lags[-1])
    aic = np.array([sel.aic[tuple(range(1, k + 1))] for k in range(1, kmax + 1)])
    return order, np.asarray(res.params), float(res.sigma2), np.asarray(res.forecast(steps)), aic


# ----------------------------------------------------------------------------------------------
# Order scan: one factorization gives every order's RSS
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["householder", "cholesky"])
def test_rss_by_order_equals_explicit_lstsq_on_common_rows(method):
    y = noisy_series(400, seed=3)
    kmax = y.size // 3
    x = lag_matrix(y, kmax)
    rss = rss_by_order(y, kmax, method=method)
    assert rss.shape == (kmax + 1,)
    assert np.all(np.diff(rss) <= 1e-15 * rss[0])  # non-increasing
    target = x[:, -1]
    assert rss[0] == pytest.approx(target @ target, rel=1e-12)
    for k in (1, 2, 7, 20, 75, kmax):
        coef, *_ = np.linalg.lstsq(x[:, :k], target, rcond=None)
        resid = target - x[:, :k] @ coef
        assert rss[k] == pytest.approx(resid @ resid, rel=1e-9), k


def test_lag_matrix_layout_and_structured_gram():
    y = np.arange(1.0, 11.0)  # y[t] = t + 1
    x = lag_matrix(y, 3)
    # rows are targets y[3..9]; columns lag 1, 2, 3, then the target
    np.testing.assert_array_equal(x[0], [3.0, 2.0, 1.0, 4.0])
    np.testing.assert_array_equal(x[-1], [9.0, 8.0, 7.0, 10.0])
    z = noisy_series(300, seed=1)
    xz = lag_matrix(z, 100)
    np.testing.assert_allclose(lag_gram(z, 100), xz.T @ xz, rtol=1e-12, atol=1e-14)


def test_cholesky_scan_certified_on_noise_and_falls_back_without():
    noisy = fit_ar(noisy_series(400, seed=2))
    assert noisy.scan_method == "cholesky"
    reference = fit_ar(noisy_series(400, seed=2), method="householder")
    assert reference.scan_method == "householder"
    assert noisy.order == reference.order
    np.testing.assert_allclose(noisy.aic_by_order, reference.aic_by_order, rtol=1e-10)
    _t, roll, _pitch = measured("A", 400)
    assert fit_ar(roll).scan_method == "householder"  # rank 8 Gram: not positive definite


def test_inverse_norm_estimate_is_lapack_dtrcon():
    """The compiled 1-norm estimate of R^-1, read in place from the Cholesky factor, against
    LAPACK dtrcon on a contiguous copy: the same Hager-Higham iteration, so the same estimate
    (to rounding), on the lag Gram factors the scan uses and on random triangles (where the
    estimate is a lower bound of the exact norm)."""
    from scipy.linalg import lapack

    from shipland.prediction.ar import _inverse_norm1_estimate, _lag_gram_upper_kernel

    rng = np.random.default_rng(31)
    factors = []
    for seed, n in ((3, 400), (4, 900)):
        y = noisy_series(n, seed=seed)
        kmax = n // 3
        r, info = lapack.dpotrf(_lag_gram_upper_kernel(y, kmax), lower=0, clean=1)
        assert info == 0
        factors.append((r, kmax))
    for m in (1, 2, 7, 60):
        r = np.asfortranarray(np.triu(rng.normal(size=(m + 1, m + 1))) + 3.0 * np.eye(m + 1))
        factors.append((r, m))
    for r, m in factors:
        block = np.array(r[:m, :m], order="F")
        rcond, info = lapack.dtrcon(block, norm="1", uplo="U", diag="N")
        assert info == 0
        lapack_estimate = 1.0 / (rcond * lapack.dlantr("1", block, uplo="U"))
        estimate = _inverse_norm1_estimate(r, m)
        assert estimate == pytest.approx(lapack_estimate, rel=1e-9)
        exact = np.abs(np.linalg.inv(np.triu(block))).sum(axis=0).max()
        assert estimate <= exact * (1 + 1e-9)


# ----------------------------------------------------------------------------------------------
# Forecast (20) [fix]
# ----------------------------------------------------------------------------------------------


def test_forecast_recursion_uses_measured_then_predicted_lags():
    coef = np.array([0.5, -0.2])
    out = forecast_ar(coef, np.array([7.0, 1.0, 2.0, 3.0]), 3)
    first = 0.5 * 3.0 - 0.2 * 2.0  # c = 1: both lags measured
    second = 0.5 * first - 0.2 * 3.0  # c = 2: lag 1 predicted, lag 2 measured
    third = 0.5 * second - 0.2 * first  # c = 3: both predicted
    np.testing.assert_allclose(out, [first, second, third], rtol=1e-15)
    assert forecast_ar(coef, np.ones(2), 0).shape == (0,)


@pytest.mark.parametrize(
    ("omegas", "rtol"), [((0.54,), 1e-12), ((0.46, 0.82), 1e-10), ((0.4, 0.6, 0.82), 1e-8)]
)
def test_ar2_per_sinusoid_has_the_exact_coefficients(omegas, rtol):
    """K sinusoids obey an AR(2K) recursion with characteristic roots exp(+-i w Ts)."""
    omegas = np.asarray(omegas)
    y = 0.05 * np.sin(TS * np.arange(600)[:, None] * omegas).sum(axis=1)
    model = fit_ar(y, max_order=2 * omegas.size)
    assert model.order == 2 * omegas.size
    roots = np.concatenate([np.exp(1j * omegas * TS), np.exp(-1j * omegas * TS)])
    np.testing.assert_allclose(model.coefficients, -np.real(np.poly(roots))[1:], rtol=rtol)


def test_ar2k_reproduces_the_ship_signals():
    _t, roll, pitch = measured("A", 600)
    for index, series in enumerate((roll, pitch)):
        model = fit_ar(series, max_order=8)  # 4 sinusoids: AR(8)
        assert model.order == 8
        assert np.sqrt(model.sigma2) < 1e-13  # one-step residual at round-off
        # The four roots pairs cluster near z = 1 (w Ts <= 0.082), so this minimal-order B is
        # ill-conditioned: coefficients carry ~1e-4 relative error and the 10 s forecast
        # ~1e-5 rad, where the AIC-selected over-parameterized fit (next test) reaches 1e-13.
        truth = ship_motion("A", TS * np.arange(600, 700))[index]
        np.testing.assert_allclose(model.forecast(series, 100), truth, rtol=0, atol=1e-4)


@pytest.mark.parametrize("scenario", ["A", "B"])
def test_noise_free_forecast_error_below_1e6_rad(scenario):
    t, roll, pitch = measured(scenario, 900)
    for series, index in ((roll, 0), (pitch, 1)):
        history = series[:800]  # t < 80 s
        model = fit_ar(history)
        forecast = model.forecast(history, 100)
        truth = ship_motion(scenario, t[800:900])[index]
        assert np.max(np.abs(forecast - truth)) < 1e-6


# ----------------------------------------------------------------------------------------------
# Agreement with statsmodels and the printed criterion
# ----------------------------------------------------------------------------------------------

_SM_CASES = [
    (0, 300, "roll", "paper"),
    (1, 300, "pitch", "paper"),
    (3, 300, "roll", "centered"),  # AIC minimum at a high order (89)
]


def _assert_matches_statsmodels(y: np.ndarray, method: str = "auto"):
    order, params, sigma2, sm_forecast, sm_aic = sm_reference(y)
    model = fit_ar(y, method=method)
    assert model.order == order
    np.testing.assert_allclose(model.aic_by_order, sm_aic, rtol=1e-8)
    assert model.aic == pytest.approx(sm_aic[order - 1], rel=1e-8)
    scale = np.abs(params).max()
    np.testing.assert_allclose(model.coefficients, params, rtol=1e-8, atol=1e-8 * scale)
    assert model.sigma2 == pytest.approx(sigma2, rel=1e-8)
    forecast = model.forecast(y, 100)
    np.testing.assert_allclose(forecast, sm_forecast, rtol=0, atol=1e-8 * np.abs(sm_forecast).max())


@pytest.mark.parametrize(("seed", "n_samples", "which", "noise"), _SM_CASES)
def test_order_coefficients_forecast_match_statsmodels(seed, n_samples, which, noise):
    _assert_matches_statsmodels(noisy_series(n_samples, seed, which, noise))


def test_householder_scan_matches_statsmodels():
    _assert_matches_statsmodels(noisy_series(300, 5, "pitch", "centered"), method="householder")


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "n_samples"), [(10, 360), (11, 500), (12, 650), (13, 800)])
@pytest.mark.parametrize("which", ["roll", "pitch"])
@pytest.mark.parametrize("noise", ["paper", "centered"])
def test_match_statsmodels_long_series(seed, n_samples, which, noise):
    _assert_matches_statsmodels(noisy_series(n_samples, seed, which, noise))


@pytest.mark.parametrize("scenario", ["A", "B"])
@pytest.mark.parametrize("noise", ["paper", "centered"])
def test_paper_criterion_picks_order_one(scenario, noise):
    _t, roll, pitch = measured(scenario, 800, noise, seed=7)
    for series in (roll, pitch):
        model = fit_ar(series, criterion="paper")
        assert model.order == 1
        assert fit_ar(series).order > 1
        assert model.aic_by_order.shape == (266,)


# ----------------------------------------------------------------------------------------------
# Landing window (21) [fix]
# ----------------------------------------------------------------------------------------------


def true_window_means(scenario: str, t_pred_s: float) -> tuple[float, float]:
    """Sample means of |roll| and |pitch| (rad) over t_p, t_p + Ts, ..., t_p + 9.9 s."""
    roll, pitch = ship_motion(scenario, t_pred_s + TS * np.arange(100))
    return float(np.mean(np.abs(roll))), float(np.mean(np.abs(pitch)))


def test_prediction_schedule_and_sample_alignment():
    np.testing.assert_allclose(prediction_times(80.0, 5.0, 95.0), [80.0, 85.0, 90.0, 95.0])
    assert prediction_times(80.0, 5.0, 79.0).size == 0
    t, roll, pitch = measured("A", 850)  # samples at 0 .. 84.9 s
    result = find_landing_window(
        t, roll, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG, search_limit_s=95.0
    )
    first, second = result.predictions  # 90 s would need samples up to 89.9 s: not there
    assert first.n_history == 800  # samples at 0 .. 79.9 s
    assert first.forecast_time_s[0] == pytest.approx(80.0)
    assert first.forecast_time_s[-1] == pytest.approx(89.9)
    assert first.forecast_time_s.size == first.roll_forecast_rad.size == 100
    assert first.n_actual == 50  # the data end inside the window
    assert first.roll_rmse_rad < 1e-6 and first.pitch_rmse_rad < 1e-6
    assert second.n_history == 850 and second.n_actual == 0
    assert second.roll_rmse_rad is None and second.pitch_rmse_rad is None


def test_scenario_a_noise_free_switches_at_95s():
    t, roll, pitch = measured("A", 1200)
    result = find_landing_window(
        t, roll, pitch, roll_threshold_rad=THRESHOLD["A"], pitch_threshold_rad=THRESHOLD["A"]
    )
    assert result.t0_s == 95.0
    assert [c.t_pred_s for c in result.predictions] == [80.0, 85.0, 90.0, 95.0]
    assert [c.passed for c in result.predictions] == [False, False, False, True]
    for cycle in result.predictions:
        true_roll, true_pitch = true_window_means("A", cycle.t_pred_s)
        assert cycle.mean_abs_roll_rad == pytest.approx(true_roll, abs=1e-7)
        assert cycle.mean_abs_pitch_rad == pytest.approx(true_pitch, abs=1e-7)
        assert cycle.roll_rmse_rad < 1e-6 and cycle.pitch_rmse_rad < 1e-6
    summary = json.loads(json.dumps(result.to_dict(include_forecasts=True)))
    assert summary["t0_s"] == 95.0 and len(summary["predictions"]) == 4
    assert len(summary["predictions"][0]["roll_forecast_rad"]) == 100
    assert json.loads(json.dumps(result.summary()))["n_cycles"] == 4


def test_scenario_b_true_window_misses_the_paper_threshold():
    """docs/paper-corrections.md §5 (finding): the true [130, 140) s window of B has mean |roll|
    above 1.2 deg."""
    roll_mean, pitch_mean = true_window_means("B", 130.0)
    assert roll_mean / DEG == pytest.approx(1.2692, abs=1e-4)  # samples 130.0 .. 139.9 s
    assert pitch_mean / DEG == pytest.approx(1.1643, abs=1e-4)
    tt = np.linspace(130.0, 140.0, 200001)  # continuous mean over [130, 140]
    assert np.mean(np.abs(ship_motion("B", tt)[0])) / DEG == pytest.approx(1.2734, abs=1e-4)
    passes = [
        tp for tp in np.arange(80.0, 1000.0, 5.0)
        if max(true_window_means("B", tp)) <= THRESHOLD["B"]
    ]
    assert passes[0] == 600.0  # an exact predictor first switches at 600 s


def test_scenario_b_noise_free_does_not_switch_at_130s():
    t, roll, pitch = measured("B", 1500)
    result = find_landing_window(
        t, roll, pitch, roll_threshold_rad=THRESHOLD["B"], pitch_threshold_rad=THRESHOLD["B"],
        search_limit_s=140.0,
    )
    assert result.t0_s is None and not result.found
    assert [c.t_pred_s for c in result.predictions] == list(np.arange(80.0, 141.0, 5.0))
    for cycle in result.predictions:
        true_roll, true_pitch = true_window_means("B", cycle.t_pred_s)
        assert cycle.mean_abs_roll_rad == pytest.approx(true_roll, abs=1e-7)
        assert cycle.mean_abs_pitch_rad == pytest.approx(true_pitch, abs=1e-7)
    at_130 = result.predictions[10]
    assert at_130.t_pred_s == 130.0
    assert at_130.mean_abs_roll_rad > THRESHOLD["B"] >= at_130.mean_abs_pitch_rad
    # A threshold of 1.28 deg would give the paper's 130 s: the first cycle under it.
    raised = [c.t_pred_s for c in result.predictions
              if max(c.mean_abs_roll_rad, c.mean_abs_pitch_rad) <= 1.28 * DEG]
    assert raised[0] == 130.0


def test_search_limit_too_short_keeps_predictions():
    t, roll, pitch = measured("A", 1200)
    result = find_landing_window(
        t, roll, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG, search_limit_s=90.0
    )
    assert result.t0_s is None
    assert [c.passed for c in result.predictions] == [False, False, False]
    assert result.to_dict()["found"] is False
    empty = find_landing_window(
        t, roll, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG, search_limit_s=60.0
    )
    assert empty.t0_s is None and empty.predictions == []
    assert empty.summary()["n_cycles"] == 0


def test_stop_at_first_false_runs_every_cycle():
    t, roll, pitch = measured("A", 1200, "centered", seed=4)
    result = find_landing_window(
        t, roll, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG, search_limit_s=105.0,
        stop_at_first=False,
    )
    assert len(result.predictions) == 6
    first_pass = next(c.t_pred_s for c in result.predictions if c.passed)
    assert result.t0_s == first_pass


# ----------------------------------------------------------------------------------------------
# Bad input
# ----------------------------------------------------------------------------------------------


def test_too_short_series_raises_with_message():
    with pytest.raises(PredictionError, match=r"roll series has 2 samples; at least 4"):
        fit_ar(np.array([0.1, 0.2]), name="roll")
    with pytest.raises(PredictionError, match="3 samples"):
        fit_ar(np.array([0.1, 0.2, 0.4]))
    assert fit_ar(np.array([0.1, 0.3, -0.2, 0.25])).order == 1
    with pytest.raises(PredictionError, match=r"at least 22 are needed for an AR\(10\)"):
        fit_ar(noisy_series(21, 0), max_order=10)
    with pytest.raises(PredictionError, match="max_order"):
        fit_ar(noisy_series(50, 0), max_order=0)
    with pytest.raises(PredictionError, match="needs 3"):
        forecast_ar(np.ones(3), np.ones(2), 5)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_samples_raise(bad):
    y = noisy_series(100, 0)
    y[[17, 40]] = bad
    with pytest.raises(PredictionError, match=r"pitch series has 2 non-finite .* index 17, 40"):
        fit_ar(y, name="pitch")


@pytest.mark.parametrize("value", [0.0, 0.02])
def test_constant_series_raises(value):
    with pytest.raises(PredictionError, match="constant"):
        fit_ar(np.full(200, value))


def test_invalid_arguments():
    y = noisy_series(100, 0)
    with pytest.raises(PredictionError, match="1-D"):
        fit_ar(y.reshape(10, 10))
    with pytest.raises(ValueError, match="criterion"):
        fit_ar(y, criterion="bic")
    t, roll, pitch = measured("A", 900)
    with pytest.raises(PredictionError, match="uniform"):
        find_landing_window(1.01 * t, roll, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG)
    with pytest.raises(PredictionError, match="one length"):
        find_landing_window(t, roll[:-1], pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG)
    roll_nan = roll.copy()
    roll_nan[5] = np.nan
    with pytest.raises(PredictionError, match="roll series has 1 non-finite"):
        find_landing_window(t, roll_nan, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG)


# ----------------------------------------------------------------------------------------------
# Figures (headless)
# ----------------------------------------------------------------------------------------------


def test_plots_return_figures_headless():
    from shipland.analysis.prediction_plots import plot_prediction, plot_window

    t, roll, pitch = measured("A", 1200)
    found = find_landing_window(
        t, roll, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG, search_limit_s=100.0,
        stop_at_first=False,
    )
    fig4 = plot_prediction(found, t, roll, pitch)
    fig5 = plot_window(found, DEG, DEG)
    for fig in (fig4, fig5):
        assert isinstance(fig, Figure)
        assert len(fig.axes) == 2
        assert "t0 = 95 s" in fig.get_suptitle()
        assert all(ax.get_title() and ax.get_ylabel() for ax in fig.axes)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png")  # renders without a display or pyplot
        assert buffer.getvalue()[:4] == b"\x89PNG"
    # one actual line plus one forecast segment per cycle on each axis
    assert len(fig4.axes[0].get_lines()) >= 1 + len(found.predictions)
    none = find_landing_window(
        t, roll, pitch, roll_threshold_rad=DEG, pitch_threshold_rad=DEG, search_limit_s=85.0
    )
    assert "no window found" in plot_window(none, DEG, DEG).get_suptitle()
    assert len(plot_prediction(none, t, roll, pitch).axes) == 2


@pytest.mark.parametrize("scenario", ["A", "B"])
def test_decision_only_search_gives_the_same_t0_with_fewer_fits(scenario):
    """Campaigns skip the pitch fit of a cycle whose roll window already failed, as (21) needs
    both windows: t0 and every roll result are those of the full search, the passing cycle's
    pitch too, and the skipped cycles say so (None) instead of holding stale numbers."""
    from shipland.config import load_scenario
    from shipland.prediction.schedule import predict_landing_window

    skipped = 0
    for seed in (3, 4, 5):
        cfg = load_scenario(scenario, {"simulation.seed": seed})
        full = predict_landing_window(cfg)
        lean = predict_landing_window(cfg, decision_only=True)
        assert lean.t0_s == full.t0_s  # B often finds no window by 150 s: None alike
        assert len(lean.predictions) == len(full.predictions)
        for a, b in zip(full.predictions, lean.predictions, strict=True):
            assert (b.roll_order, b.mean_abs_roll_rad, b.roll_rmse_rad) == (
                a.roll_order, a.mean_abs_roll_rad, a.roll_rmse_rad)
            np.testing.assert_array_equal(b.roll_forecast_rad, a.roll_forecast_rad)
            assert b.passed == a.passed
            if a.mean_abs_roll_rad <= lean.roll_threshold_rad:
                assert (b.pitch_order, b.mean_abs_pitch_rad) == (a.pitch_order,
                                                                  a.mean_abs_pitch_rad)
            else:
                assert b.pitch_order is None and b.mean_abs_pitch_rad is None
                assert b.pitch_forecast_rad.size == 0
                skipped += 1
        json.dumps(lean.to_dict())  # the skipped fields serialise as null
    assert skipped >= 3  # the roll window fails first in these scenarios: fits were saved
    if scenario == "A":
        assert full.t0_s is not None


def test_compiled_triangular_solves_against_scipy():
    """The in-place solves of the norm estimate and the certificate against scipy's
    ``solve_triangular`` on a leading block of a larger Fortran array (as the scan reads R)."""
    import scipy.linalg

    from shipland.prediction.ar import _upper_solve_into, _upper_transpose_solve_into

    rng = np.random.default_rng(7)
    for m in (1, 3, 4, 5, 37, 300):
        r = np.asfortranarray(np.triu(rng.normal(size=(m + 1, m + 1))) + 4.0 * np.eye(m + 1))
        block = np.triu(r[:m, :m])
        rhs = rng.normal(size=m)
        forward = rhs.copy()
        _upper_solve_into(r, m, forward)
        np.testing.assert_allclose(forward, scipy.linalg.solve_triangular(block, rhs),
                                   rtol=1e-12, atol=1e-14)
        backward = rhs.copy()
        _upper_transpose_solve_into(r, m, backward)
        np.testing.assert_allclose(backward,
                                   scipy.linalg.solve_triangular(block, rhs, trans="T"),
                                   rtol=1e-12, atol=1e-14)


def _criterion_numpy(rss, n_rows, n_samples, criterion):
    """Criterion (18) written with numpy's arrays and log, as the reference of the compiled one."""
    rss = np.maximum(rss, np.finfo(np.float64).tiny)
    orders = np.arange(1, rss.size + 1, dtype=np.float64)
    if criterion == "aic":
        return n_rows * (np.log(2.0 * np.pi * rss / n_rows) + 1.0) + 2.0 * (orders + 1.0)
    return np.log(rss / n_samples + 2.0 * orders / n_samples)


def _certified_reference(scan, n_rows, n_samples, criterion):
    """The certificate written with numpy arrays throughout."""
    from shipland.prediction.ar import _candidate_coef_l1

    rss = scan.rss[1:]

    def crit(values):
        return _criterion_numpy(np.maximum(values, 0.0), n_rows, n_samples, criterion)

    best = int(np.argmin(crit(rss)))
    error = np.full(rss.size, scan.unit_error * (1.0 + scan.coef_l1_bound) ** 2)
    candidates = np.flatnonzero(crit(rss - error) <= crit(rss + error)[best])
    coef_l1 = _candidate_coef_l1(scan.r_factor, candidates)
    if coef_l1 is None or np.any(coef_l1 > scan.coef_l1_bound):
        return False, candidates
    error[candidates] = scan.unit_error * (1.0 + coef_l1) ** 2
    low = crit(rss - error)[candidates]
    return bool(np.all(low[candidates != best] > crit(rss + error)[best])), candidates


@pytest.mark.parametrize("criterion", ["aic", "paper"])
def test_compiled_certificate_matches_numpy_reference(criterion):
    """The compiled coarse pass and refined test give the numpy version's candidates and
    decision, on scans that pass and on scans made into near ties (which must fail)."""
    from dataclasses import replace

    from shipland.prediction.ar import (
        _certified_choice,
        _coarse_candidates,
        _criterion_value,
        _rss_cholesky,
        information_criterion,
    )

    decisions = []
    for seed, n in ((2, 400), (5, 600), (8, 900)):
        y = noisy_series(n, seed=seed)
        kmax = n // 3
        scan = _rss_cholesky(y, kmax)
        assert scan is not None
        n_rows = n - kmax
        ic = _criterion_numpy(scan.rss[1:], n_rows, n, criterion)
        compiled = [_criterion_value(v, k + 1, n_rows, n, criterion == "aic")
                    for k, v in enumerate(scan.rss[1:])]
        np.testing.assert_allclose(compiled, ic, rtol=1e-13)
        np.testing.assert_allclose(information_criterion(scan.rss[1:], n_rows, n, criterion),
                                   ic, rtol=1e-13)
        cases = [scan]
        if criterion == "aic":
            # a near tie: the second-best order's RSS set so that its criterion equals the
            # best one's (RSS ratio exp(2 (k_best - k_second) / n)). The paper's criterion
            # ln(RSS/N + 2k/N) is decided by its penalty on these signals: no tie to make.
            rss = scan.rss.copy()
            best, second = np.argsort(ic)[:2] + 1
            rss[second] = rss[best] * np.exp(2.0 * (best - second) / n_rows)
            cases.append(replace(scan, rss=rss))
        for case in cases:
            want, want_candidates = _certified_reference(case, n_rows, n, criterion)
            coarse = case.unit_error * (1.0 + case.coef_l1_bound) ** 2
            _best, got_candidates = _coarse_candidates(case.rss[1:], coarse, n_rows, n,
                                                       criterion == "aic")
            np.testing.assert_array_equal(got_candidates, want_candidates)
            assert _certified_choice(case, n_rows, n, criterion) == want
            decisions.append(want)
    if criterion == "aic":
        assert decisions[1::2] == [False] * 3  # every near tie fails
        assert all(decisions[0::2])  # and the noisy scans pass
    else:
        assert all(decisions)
