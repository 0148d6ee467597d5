"""The fast forms of the metrics' row norms, command tilt and RMS errors against numpy's, bit for
bit."""

from __future__ import annotations

import numpy as np

from shipland.sim.metrics import command_tilt_deg, row_norms


def _strided(rng, n):
    log = rng.normal(size=(n, 17)) * rng.choice([1e-3, 1.0, 1e3], size=(n, 1))
    return log[:, 5:8]  # a strided (n, 3) view, as a signal of the log is


def test_row_norms_are_numpys_bit_for_bit():
    rng = np.random.default_rng(5)
    vectors = _strided(rng, 5000)
    np.testing.assert_array_equal(row_norms(vectors), np.linalg.norm(vectors, axis=1))


def test_command_tilt_is_the_largest_angle_of_every_row():
    rng = np.random.default_rng(6)
    u = _strided(rng, 5000)
    u[:, 2] = np.abs(u[:, 2]) + 9.0
    u[17] = np.nan  # a NaN row is ignored
    u[18] = 0.0  # a zero command has no direction
    norm = np.linalg.norm(u, axis=1)
    with np.errstate(invalid="ignore"):
        angles = np.degrees(np.arccos(np.clip(u[:, 2] / np.where(norm > 0, norm, np.nan),
                                              -1.0, 1.0)))
    assert command_tilt_deg(u) == np.nanmax(angles)
    assert np.isnan(command_tilt_deg(np.full((3, 3), np.nan)))
    level = np.tile([0.0, 0.0, 9.81], (4, 1))
    assert command_tilt_deg(level) == 0.0


def test_rms_errors_are_numpys_bit_for_bit():
    """``_rmse_after`` against numpy's mean of squares on strided log columns, with and
    without an estimate, from several start rows, and with a diverged run's inf and NaN."""
    from shipland.sim.metrics import _rmse_after

    rng = np.random.default_rng(8)
    time = np.arange(4001) * 1e-3
    estimate, truth = _strided(rng, 4001), _strided(rng, 4001)
    diverged = estimate.copy()
    diverged[3000, 0] = np.inf
    diverged[3500, 1] = np.nan
    for after_s in (0.0, 0.5, 1.0, 3.9995, 4.0):
        start = int(np.searchsorted(time, after_s))
        with np.errstate(over="ignore", invalid="ignore"):
            for est in (estimate, diverged):
                want = np.sqrt(np.mean((est[start:] - truth[start:]) ** 2, axis=0))
                np.testing.assert_array_equal(_rmse_after(est, truth, time, after_s), want)
            want = np.sqrt(np.mean((np.zeros_like(truth) - truth)[start:] ** 2, axis=0))
            np.testing.assert_array_equal(_rmse_after(None, truth, time, after_s), want)
    assert _rmse_after(estimate, truth, time, 4.1) is None  # no row at or after 4.1 s


def test_a_diverged_run_s_rows_give_inf_and_nan_without_a_warning():
    import warnings

    from shipland.sim.metrics import command_tilt_deg, row_norms

    rows = np.array([[1e200, 1e200, 1e200], [0.0, 0.0, 9.81], [np.inf, 0.0, np.inf]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        norms = row_norms(rows)
        tilt = command_tilt_deg(rows[1:])
    assert np.isinf(norms[0]) and norms[1] == 9.81 and np.isinf(norms[2])
    assert tilt == 0.0  # inf / inf is NaN and ignored: the finite row alone, straight up
