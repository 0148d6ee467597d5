"""How the hot path is compiled.

``kernel`` compiles a function of the closed loop that never allocates: it only reads and writes
arrays it is given. Such functions are compiled without numba's reference counting (NRT), whose
atomic increments on every array passed, sliced or taken from a tuple cost about two thirds of a
closed-loop step otherwise (``benchmarks/bench_closed_loop.py``). A kernel that tried to allocate
would fail to compile, so the rule is enforced, not hoped for. Functions that allocate use
``numba.njit(cache=True)``. Both are cached on disk and both run uncompiled under
``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TextIO

from numba import njit

kernel = njit(cache=True, _nrt=False)


@contextmanager
def compile_notice(dispatchers: Sequence[Any], delay_s: float = 3.0,
                   stream: TextIO | None = None) -> Iterator[None]:
    """Say on ``stream`` (default stderr) that the hot path is being compiled, if the block
    takes longer than ``delay_s`` while none of ``dispatchers`` has been compiled or loaded in
    this process yet. On a fresh machine that is about a minute, once: numba's on-disk cache
    makes later runs load it in about a second, and say nothing."""
    if any(getattr(d, "signatures", ()) for d in dispatchers):
        yield
        return
    out = stream if stream is not None else sys.stderr

    def _say() -> None:
        print("shipland: compiling the closed loop for this machine (once; it is cached "
              "for later runs) ...", file=out, flush=True)

    timer = threading.Timer(delay_s, _say)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
