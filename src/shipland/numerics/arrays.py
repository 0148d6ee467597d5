"""Array helpers for compiled code that must not allocate."""

from __future__ import annotations

import numpy as np

from shipland.jit import kernel


@kernel
def put(dst: np.ndarray, start: int, src: np.ndarray) -> None:
    """``dst[start:start + len(src)] = src`` as a plain loop (no temporary copy)."""
    for i in range(src.shape[0]):
        dst[start + i] = src[i]
