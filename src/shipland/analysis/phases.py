"""The recovery manager's phases as stretches of time, from its logged ``recovery_phase``
(the bands of the figures' time axes and the table of ``report.html``)."""

from __future__ import annotations

import numpy as np


def phase_stretches(time: np.ndarray, phase: np.ndarray) -> list[tuple[float, float, int]]:
    """``(start, end, phase)`` (s) of each stretch of the recovery manager's logged phase
    (``recovery_phase``, :data:`shipland.control.recovery_block.PHASE_NAMES`), each ending
    where the next begins (the last at the last row); none without the manager (a phase of 0
    throughout)."""
    time, phase = np.asarray(time, dtype=float), np.asarray(phase, dtype=float)
    if phase.size == 0 or not np.any(phase > 0):
        return []
    cuts = np.flatnonzero(np.diff(phase)) + 1
    starts = np.concatenate(([0], cuts))
    ends = np.concatenate((cuts, [time.size - 1]))
    return [(float(time[a]), float(time[b]), int(phase[a]))
            for a, b in zip(starts, ends, strict=True) if phase[a] > 0]
