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

from numba import njit

kernel = njit(cache=True, _nrt=False)
