"""One thread for BLAS while a run computes: the same bits on any machine.

numpy's BLAS (OpenBLAS) splits a matrix product over its threads, and a sum split in other
places rounds in other ways. A spectral sea's deck motion and the recovery manager's forecasts
are such products, so a landing of SS5 computed with one thread and with two differed in the
last bits (a contact time 74.09606060372096 s against 74.09606060372161 s): a campaign's
workers, which hold their pools at one thread, and ``shipland run`` or ``replay`` in a
process with a thread per core did not give the same run. :func:`one_blas_thread` holds the
pools of the BLAS libraries numpy and scipy load at one thread for the duration of a run (a
campaign runs a landing per core anyway; the products of one landing are small).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import lru_cache, wraps
from typing import Any, TypeVar

from threadpoolctl import ThreadpoolController

F = TypeVar("F", bound=Callable[..., Any])


@lru_cache(maxsize=1)
def _controller() -> ThreadpoolController:
    """The thread pools of the BLAS libraries of numpy and scipy (found once: 1 ms)."""
    import scipy.linalg  # noqa: F401  (scipy's own OpenBLAS, loaded before the pools are listed)

    return ThreadpoolController()


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Hold the BLAS and OpenMP pools at one thread inside the ``with`` block (module
    docstring); the caller's settings come back after it."""
    with _controller().limit(limits=1):
        yield


def in_one_blas_thread(function: F) -> F:
    """``function`` called inside :func:`one_blas_thread` (a decorator)."""
    @wraps(function)
    def call(*args: Any, **kwargs: Any) -> Any:
        with one_blas_thread():
            return function(*args, **kwargs)
    return call  # type: ignore[return-value]
