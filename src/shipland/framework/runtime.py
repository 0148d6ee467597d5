"""What every generated loop shares (:mod:`shipland.framework.diagram`): the end codes, the
finiteness test of the state, and the schedule of periodic updates.

**End codes.** How a run ended, as the compiled loop returns it; the Python side turns them into a
status and a reason (``shipland.sim.simulate.END_REASONS``). A block's check returns one of them
(0: the run goes on).

**Schedule.** A periodic update runs at the first step at or after each sample time
``j * period``: it is due at ``tau`` when ``tau >= next * period - tol`` (``next`` the index of the
next sample time, kept by the loop), and after it runs ``next`` moves past ``tau``.
"""

from __future__ import annotations

import numpy as np

from shipland.jit import kernel

RUN_COMPLETED = 0
RUN_LANDED = 1
RUN_DIVERGED = 2  # the state or its rate became non-finite
RUN_TARGET_LOST = 3  # a point left the view (camera.stop_when_target_lost)
RUN_RAN_AWAY = 4  # farther than simulation.divergence_distance_m from the deck
RUN_SPUN_UP = 5  # a body rate above simulation.divergence_rate_radps
RUN_TARGET_BEHIND = 6  # a target point at or behind the camera (depth <= MIN_DEPTH_M)
RUN_PAUSED = 7  # paused for Python: a block's update is made there (a rendered camera's frame)

#: The exponent bits of a float64: all set for inf and nan alone.
_EXPONENT_BITS = np.int64(0x7FF0000000000000)


@kernel
def finite_all(v: np.ndarray) -> bool:
    """Whether every element of ``v`` (contiguous float64) is finite: none has all its exponent
    bits set. A maximum over the integer bits, which the compiler vectorises, where a float test
    with an early exit runs element by element (for the state and its rate, every step, about
    a tenth of the integrator's own time)."""
    bits = v.view(np.int64)
    worst = np.int64(0)
    for i in range(bits.shape[0]):
        worst = max(worst, bits[i] & _EXPONENT_BITS)
    return worst < _EXPONENT_BITS


@kernel
def schedule_due(clock: np.ndarray, slot: int, tau: float, period_s: float,
                 tol_s: float) -> bool:
    """Whether the periodic update of ``clock[slot]`` (the index of its next sample time) is due
    at ``tau`` (s)."""
    return tau >= clock[slot] * period_s - tol_s


@kernel
def schedule_advance(clock: np.ndarray, slot: int, tau: float, period_s: float,
                     tol_s: float) -> None:
    """Move ``clock[slot]`` to the first sample time after ``tau`` (s)."""
    while clock[slot] * period_s <= tau + tol_s:
        clock[slot] += 1.0


# --------------------------------------------------------------------------------------------
# A sampled block's queue: values captured at their sample time, released one latency later
# --------------------------------------------------------------------------------------------

#: Fields of a queue's state array: the head of the queue, the values in the queue.
QUEUE_HEAD, QUEUE_COUNT = 0, 1


def queue_capacity(period_s: float, latency_s: float) -> int:
    """Captures that can wait at once: those made within one latency, and one more."""
    return int(np.floor(latency_s / period_s)) + 2


@kernel
def queue_push(state: np.ndarray, queue: np.ndarray, release_s: np.ndarray,
               values: np.ndarray, tau: float, latency_s: float) -> None:
    """Queue ``values`` captured at ``tau`` (s) for release at ``tau + latency_s`` (a full
    queue drops its oldest entry)."""
    capacity = queue.shape[0]
    if state[QUEUE_COUNT] >= capacity:
        state[QUEUE_HEAD] = (state[QUEUE_HEAD] + 1) % capacity
        state[QUEUE_COUNT] -= 1
    slot = int(state[QUEUE_HEAD] + state[QUEUE_COUNT]) % capacity
    for i in range(values.shape[0]):
        queue[slot, i] = values[i]
    release_s[slot] = tau + latency_s
    state[QUEUE_COUNT] += 1


@kernel
def queue_release_into(state: np.ndarray, queue: np.ndarray, release_s: np.ndarray,
                       tau: float, tol_s: float, held: np.ndarray) -> bool:
    """Move every entry whose release time has come into ``held`` (the newest wins); returns
    whether ``held`` changed."""
    changed = False
    capacity = queue.shape[0]
    while state[QUEUE_COUNT] > 0 and release_s[int(state[QUEUE_HEAD])] <= tau + tol_s:
        head = int(state[QUEUE_HEAD])
        for i in range(held.shape[0]):
            held[i] = queue[head, i]
        state[QUEUE_HEAD] = (head + 1) % capacity
        state[QUEUE_COUNT] -= 1
        changed = True
    return changed


def steps_of(duration_s: float, dt_s: float) -> int:
    """Steps from a capture to its release: the first step at or after ``duration_s`` (s)
    later, as :func:`queue_release_into` releases with steps of ``dt_s`` (s)."""
    return int(np.ceil(duration_s / dt_s - 1e-6))
