"""The contact rule: the first step at which the gear height reaches zero from above."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.dynamics.contact import first_touchdown


def _reference(heights):
    for k in range(len(heights) - 1):
        if heights[k + 1] <= 0.0 < heights[k]:
            return k
    return None


@pytest.mark.parametrize("heights", [
    [1.0, 0.5, 0.0, -0.1],  # reaches zero exactly: contact at the step into 0
    [-0.2, -0.1, 0.3, -0.1],  # starts below the deck: only the later crossing counts
    [0.4, np.nan, -0.1, 0.2, -0.3],  # nan breaks a crossing, the next one counts
    [0.3, 0.2, 0.1],  # no contact
    [0.0, -1.0],  # starts on the deck: not a crossing from above
    [],
    [0.5],
])
def test_first_touchdown_is_the_first_crossing_from_above(heights):
    assert first_touchdown(np.array(heights, dtype=float)) == _reference(heights)


def test_first_touchdown_of_a_long_random_record_matches_the_rule():
    rng = np.random.default_rng(12)
    heights = np.linspace(0.3, -0.3, 20_000) + rng.normal(0.0, 1e-3, 20_000)  # noisy descent
    expected = _reference(heights)
    assert expected is not None
    assert first_touchdown(heights) == expected
    assert first_touchdown(heights[::2]) == _reference(heights[::2])  # strided input
