"""The predictor judged on long records: forecast errors by lead time, both predictors, the
window decisions, and ``shipland predict --evaluate``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shipland.prediction.evaluate import (
    EvaluationSettings,
    decimated_forecast,
    evaluate_predictors,
)


def test_thedecimated_forecast_is_aligned_with_the_fine_grid():
    """The interpolated forecast passes through the coarse AR forecast at the fine samples the
    coarse ones stand for (coarse sample j is fine sample 5 j), and continues the signal."""
    from scipy.signal import decimate

    from shipland.prediction.ar import fit_ar

    rng = np.random.default_rng(1)
    t = np.arange(0.0, 300.0, 0.1)
    y = np.sin(0.3 * t + 0.2) + 0.5 * np.sin(0.17 * t) + rng.uniform(-1e-3, 1e-3, t.size)
    forecast = decimated_forecast(y, 50, 5)
    coarse = decimate(y, 5, ftype="iir", zero_phase=True)
    coarse_forecast = fit_ar(coarse).forecast(coarse, 10)
    # the last history sample is fine index 2999, the last coarse one 2995: the coarse
    # forecasts fall at fine offsets 1, 6, 11, ... after the history
    np.testing.assert_allclose(forecast[0::5], coarse_forecast[:10], rtol=1e-10, atol=1e-12)
    ahead = t[-1] + 0.1 * np.arange(1, 51)
    truth = np.sin(0.3 * ahead + 0.2) + 0.5 * np.sin(0.17 * ahead)
    assert np.max(np.abs(forecast - truth)) < 0.05


def test_errors_by_lead_time_and_the_window_bookkeeping():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 900.0, 0.1)
    roll = 0.03 * np.sin(0.55 * t) * (1.0 + 0.8 * np.sin(0.013 * t))  # groups of waves
    pitch = 0.01 * np.sin(0.8 * t + 1.0)
    truth = {"roll": roll, "pitch": pitch}
    measured = {k: v + rng.uniform(-0.001, 0.001, v.size) for k, v in truth.items()}
    report = evaluate_predictors(t, measured, EvaluationSettings(origin_every_s=20.0),
                                 thresholds={"roll": 0.02, "pitch": 0.02}, truth=truth)
    assert report["n_origins"] == len(range(3000, t.size - 150 + 1, 200))
    for entry in report["signals"].values():
        for label in ("paper", "decimated"):
            normalised = np.array(entry[label]["normalised"])
            assert normalised.shape == (150,)
            assert normalised[9] < 0.2  # 1 s ahead: a few sinusoids are predictable
    for counts in report["windows"].values():
        # opened - false = correctly opened = quiet - missed
        assert counts["opened"] - counts["false_windows"] == counts["quiet"] - counts["missed"]
        assert 0 < counts["quiet"] < counts["origins"]
    json.dumps(report)


def test_a_record_too_short_is_refused():
    t = np.arange(0.0, 200.0, 0.1)
    with pytest.raises(ValueError, match="too short"):
        evaluate_predictors(t, {"roll": np.sin(t)})


def test_shipland_predict_evaluate_writes_its_report(tmp_path, capsys):
    from shipland.cli import main

    out = tmp_path / "ev"
    assert main(["predict", "SS4", "--evaluate", "--duration", "600", "--out", str(out)]) == 0
    report = json.loads((out / "evaluation.json").read_text())
    assert set(report["signals"]) == {"roll", "pitch", "heave"}
    assert report["windows"]["paper"]["origins"] == report["n_origins"]
    assert (out / "prediction_evaluation.png").stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "decimated" in text and "windows paper" in text
    assert main(["predict", "SS4", "--evaluate", "--duration", "100",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--duration" in err[0]
    assert math.isfinite(report["signals"]["roll"]["paper"]["normalised"][-1])
