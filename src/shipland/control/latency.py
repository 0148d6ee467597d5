"""Latency compensation for a camera whose frames arrive ``d`` after their capture
(``camera.latency_compensation``): the velocity observer (65) runs on the frames' own time, and
a predictor carries its estimate over the latency (a Smith predictor built on the observer's
model).

A frame captured at ``t - d`` is used from ``t`` on. Fed such frames as if they were of now, the
observer's innovation compares the features of ``t - d`` with its estimate of ``t``: the
estimate is biased by about ``d`` times the relative velocity, and the output injection acts
through a delay, which the observer's gains (50 rad/s in the improved profile) do not tolerate
beyond about 30 ms. Instead:

1. **Observer on the capture time.** The observer integrates its model with the inputs of
   ``t - d`` (the applied ``U`` and ``D_hat`` of ``L = d / dt`` steps ago, held over each step),
   so its state ``q_hat, V_a_hat`` estimates the features and the relative velocity at
   ``t - d``, the time of the frame it is fed. Its error dynamics are those of a camera without
   latency.
2. **Prediction over the latency.** With the model acceleration ``a = -U + g e3 - D_hat`` of
   the observer (65) (``q_dot = -V_a``, ``V_a_dot = a``), piecewise constant over each step
   ``j`` of the window ``t - d .. t``::

       V_a(t) = V_a_hat(t - d) + dt sum_j a_j
       q(t)   = q_hat(t - d) - d V_a_hat(t - d) - dt^2 sum_j (L - m_j - 1/2) a_j

   where ``m_j = 0..L-1`` counts the window's steps from its oldest. The controller then gets
   the measured (or low-passed) features shifted by the predicted displacement, and the
   visibility filter the predicted velocity. What the prediction misses is the model's error
   over ``d``: ``D - D_hat`` integrated twice over 50 ms, under a millimetre here.

The inputs are kept in a ring of ``L + 1`` steps, each row ``[U (3), D_hat (3)]`` (m/s^2); before
the landing phase the helicopter is taken to hover with the deck (``U = g e3``, ``D_hat = 0``).
"""

from __future__ import annotations

import numpy as np

from shipland.jit import kernel

#: Columns of a row of the input ring: the applied input U (0:3), then D_hat (3:6), m/s^2.
RING_COLUMNS = 6


def make_input_ring(latency_steps: int, gravity: float) -> np.ndarray:
    """The ring of observer inputs of a run, ``(L + 1, 6)``, filled with hover (module
    docstring)."""
    ring = np.zeros((latency_steps + 1, RING_COLUMNS))
    ring[:, 2] = gravity
    return ring


@kernel
def _slot(step: int, capacity: int) -> int:
    return ((step % capacity) + capacity) % capacity


@kernel
def record_input(ring: np.ndarray, step: int, u_applied: np.ndarray,
                 d_hat: np.ndarray) -> None:
    """Store the observer's inputs of step ``step`` (``U`` and ``D_hat``, m/s^2)."""
    slot = _slot(step, ring.shape[0])
    for i in range(3):
        ring[slot, i] = u_applied[i]
        ring[slot, 3 + i] = d_hat[i]


@kernel
def latency_window_into(ring: np.ndarray, step: int, dt: float, gravity: float,
                        u_delayed: np.ndarray, d_delayed: np.ndarray, dq: np.ndarray,
                        dv: np.ndarray) -> None:
    """At the start of step ``step``: the observer's inputs of ``L`` steps ago (``u_delayed``,
    ``d_delayed``, m/s^2) and the prediction terms over the window of the ``L`` steps before
    (``dv = dt sum a_j`` in m/s, ``dq = dt^2 sum (L - m - 1/2) a_j`` in m; module docstring)."""
    capacity = ring.shape[0]
    latency_steps = capacity - 1
    oldest = _slot(step - latency_steps, capacity)
    for i in range(3):
        u_delayed[i] = ring[oldest, i]
        d_delayed[i] = ring[oldest, 3 + i]
        dq[i] = 0.0
        dv[i] = 0.0
    for m in range(latency_steps):
        slot = _slot(step - latency_steps + m, capacity)
        weight = latency_steps - m - 0.5
        for i in range(3):
            accel = -ring[slot, i] - ring[slot, 3 + i] + (gravity if i == 2 else 0.0)
            dv[i] += accel
            dq[i] += weight * accel
    for i in range(3):
        dv[i] *= dt
        dq[i] *= dt * dt


@kernel
def predict_over_latency_into(q_observed: np.ndarray, v_delayed: np.ndarray,
                              latency_s: float, dq: np.ndarray, dv: np.ndarray,
                              q_now: np.ndarray, v_now: np.ndarray) -> None:
    """Features (m) and relative velocity (m/s) of now from those of the frames' time:
    ``q_now = q_observed - d v_delayed - dq``, ``v_now = v_delayed + dv``, with ``d`` the latency
    in whole steps (s)."""
    for i in range(3):
        q_now[i] = q_observed[i] - latency_s * v_delayed[i] - dq[i]
        v_now[i] = v_delayed[i] + dv[i]
