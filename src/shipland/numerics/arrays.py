"""Array helpers for compiled code that must not allocate."""

from __future__ import annotations

import numpy as np

from shipland.jit import inline_kernel, kernel


@inline_kernel  # tiny and called at dozens of sites of the closed loop, which LLVM left as calls
def put(dst: np.ndarray, start: int, src: np.ndarray) -> None:
    """``dst[start:start + len(src)] = src`` as a plain loop (no temporary copy)."""
    for i in range(src.shape[0]):
        dst[start + i] = src[i]


@kernel
def column_rms_into(values: np.ndarray, reference: np.ndarray, start: int, subtract: bool,
                    out: np.ndarray) -> None:
    """Root mean square of each column of ``values - reference`` (or of ``values`` alone
    without ``subtract``) over the rows ``start:``, into ``out``: the sum of squares runs down
    the rows in order, as numpy's ``np.sqrt(np.mean(err**2, axis=0))`` sums them, so the
    result is the same bit for bit, in one pass over the rows instead of four over temporary
    copies (the columns of a log row are far apart in memory).

    Parameters
    ----------
    values, reference : ndarray, shape (n, m)
        Signals in the same unit (``reference`` unread without ``subtract``).
    start : int
        First row, ``0 <= start < n``.
    subtract : bool
        Whether to take ``values - reference``.
    out : ndarray, shape (m,)
        RMS per column, the signals' unit.
    """
    n_rows, n_cols = values.shape
    for j in range(n_cols):
        out[j] = 0.0
    for i in range(start, n_rows):
        for j in range(n_cols):
            error = values[i, j] - reference[i, j] if subtract else values[i, j]
            out[j] += error * error
    count = n_rows - start
    for j in range(n_cols):
        out[j] = np.sqrt(out[j] / count)
