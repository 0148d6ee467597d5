"""Setting up a worker process of a campaign: one thread per BLAS and OpenMP pool, and the
simulator's compiled code loaded before the first run. Used by every executor
(:mod:`shipland.campaign.executors`) and by the Dask worker plugin
(:mod:`shipland.campaign.dask_plugin`)."""

from __future__ import annotations

import os
import signal
from typing import Any

#: Environment of the local worker processes: one thread per BLAS / OpenMP pool.
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def pin_threads() -> None:
    """Limit every BLAS and OpenMP thread pool loaded in this process to one thread, for good
    (``threadpoolctl.threadpool_limits(1)``, not as a context), and set ``OMP_NUM_THREADS``,
    ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS`` to 1 for the libraries loaded later. For
    worker processes only: it changes the process it runs in."""
    from threadpoolctl import threadpool_limits

    os.environ.update(SINGLE_THREAD_ENV)
    threadpool_limits(1)


def init_worker(ignore_interrupt: bool = False, ready: Any = None, config: Any = None, *,
                warm_up: bool = True, pin: bool = True) -> None:
    """Prepare a worker process: pin its BLAS/OpenMP pools to one thread, import the simulator
    and load the compiled loop of the campaign's scenario (``config``; Scenario A without one),
    so numba's compiled code is loaded once per worker process rather than inside the first run
    of the campaign.

    Parameters
    ----------
    ignore_interrupt : bool
        Ignore SIGINT (local workers: Ctrl-C is the parent's to handle; it then stops them).
    ready : multiprocessing.Semaphore, optional
        Released once warm, so the parent knows when every worker is ready.
    config : ScenarioConfig, optional
        The campaign's scenario, whose loop is loaded (:func:`shipland.sim.simulate.warm_loop`).
    warm_up : bool
        Load the loop (off for a process that runs one run and exits).
    pin : bool
        Call :func:`pin_threads` (off when this is the campaign's own process, ``--workers 0``,
        whose thread pools the serial executor limits only while it runs).
    """
    if ignore_interrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    from shipland.sim.simulate import warm_loop

    if warm_up:
        try:
            warm_loop("A" if config is None else config)
        except Exception:  # noqa: BLE001 - a failed warm-up only costs the first run its load time
            pass
    if pin:  # after the imports and the warm-up: every library that will run is loaded by now
        pin_threads()
    if ready is not None:
        ready.release()


