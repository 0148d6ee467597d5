"""Same configuration and seed, same numbers, bit for bit: every logged signal of the reference
runs of ``tests/signal_digests.py`` against the digests recorded from the code before a change."""

from __future__ import annotations

import json

import pytest
from signal_digests import DIGEST_PATH, REFERENCE_RUNS, run_digests

RECORDED = json.loads(DIGEST_PATH.read_text())


def test_every_reference_run_is_recorded():
    assert sorted(RECORDED) == sorted(REFERENCE_RUNS)


@pytest.mark.parametrize("name", sorted(REFERENCE_RUNS))
def test_signals_bit_identical(name):
    scenario, overrides = REFERENCE_RUNS[name]
    got = run_digests(scenario, overrides)
    assert sorted(got) == sorted(RECORDED[name]), "the set of logged signals changed"
    changed = [signal for signal in got if got[signal] != RECORDED[name][signal]]
    assert not changed, f"{name}: signals differ from the recorded digests: {changed}"
