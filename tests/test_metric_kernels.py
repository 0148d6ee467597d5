"""The fast forms of the metrics' row norms and command tilt against numpy's, bit for bit."""

from __future__ import annotations

import numpy as np

from shipland.analysis.metrics import command_tilt_deg, row_norms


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
