"""Array helpers for compiled code that must not allocate."""

from __future__ import annotations

import numpy as np

from shipland.jit import inline_kernel


@inline_kernel  # tiny and called at dozens of sites of the closed loop, which LLVM left as calls
def put(dst: np.ndarray, start: int, src: np.ndarray) -> None:
    """``dst[start:start + len(src)] = src`` as a plain loop (no temporary copy)."""
    for i in range(src.shape[0]):
        dst[start + i] = src[i]
