"""Where the runs of a campaign execute: this process, local worker processes, a Dask cluster.

Every executor runs the same function, :func:`run_chunk`, on chunks of ``(index, overrides)``
tasks, and yields each chunk's results as it completes. A run's result depends only on the base
configuration and its own overrides, so the rows do not depend on the executor or the number of
workers.

Local workers are started with the ``spawn`` method (a fresh interpreter, safe with numba's
threads and compiled state) and initialised once by :func:`init_worker`, which imports the
simulator and runs a tiny landing so that numba loads its on-disk cache before the first real run;
entering an executor returns once every worker is ready, so its start-up can be timed apart.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import traceback
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from shipland.campaign.store import CampaignError
from shipland.config import ScenarioConfig

Task = tuple[int, dict[str, Any]]
#: One run's outcome: ``(index, flattened metrics, error text or None)``.
Outcome = tuple[int, dict[str, Any], str | None]
Chunks = Sequence[Sequence[Task]]

READY_TIMEOUT_S = 300.0
_WARMUP = {"simulation.t0_s": 0.0, "simulation.duration_s": 0.004, "simulation.dt_s": 0.002}


def init_worker(ignore_interrupt: bool = False, ready: Any = None) -> None:
    """Import the simulator and run a 2-step landing, so numba's compiled code is loaded once
    per worker process rather than inside the first run of the campaign.

    Parameters
    ----------
    ignore_interrupt : bool
        Ignore SIGINT (local workers: Ctrl-C is the parent's to handle; it then stops them).
    ready : multiprocessing.Barrier, optional
        Waited on once warm, so the parent knows when every worker is ready.
    """
    if ignore_interrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    from shipland.sim.simulate import simulate

    try:
        simulate("A", overrides=_WARMUP)
    except Exception:  # noqa: BLE001 - a failed warm-up only costs the first run its load time
        pass
    if ready is not None:
        with contextlib.suppress(threading.BrokenBarrierError):
            ready.wait(READY_TIMEOUT_S)


def run_one(base: ScenarioConfig, index: int, overrides: dict[str, Any]) -> Outcome:
    """Simulate one run; an exception becomes the run's error text, not the campaign's."""
    from shipland.campaign.store import flatten_metrics
    from shipland.sim.simulate import simulate

    try:
        result = simulate(base, overrides=overrides)
    except Exception as exc:  # noqa: BLE001 - recorded as a failed run, the campaign goes on
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        where = f" [{os.path.basename(frame.filename)}:{frame.lineno}]"
        return index, {}, f"{type(exc).__name__}: {exc}{where}"
    return index, flatten_metrics(result.metrics), None


def run_chunk(base: ScenarioConfig, tasks: Sequence[Task]) -> list[Outcome]:
    """Simulate the runs of one chunk, in order."""
    return [run_one(base, index, overrides) for index, overrides in tasks]


def default_workers() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


class SerialExecutor:
    """Runs the chunks in this process, one after the other (``--workers 0``)."""

    name = "serial"
    workers = 1

    def __enter__(self) -> SerialExecutor:
        init_worker()
        return self

    def __exit__(self, *exc) -> None:
        return None

    def run(self, base: ScenarioConfig, chunks: Chunks) -> Iterator[list[Outcome]]:
        for chunk in chunks:
            yield run_chunk(base, chunk)


class LocalExecutor:
    """A pool of ``workers`` local processes (``spawn``), each initialised once.

    Parameters
    ----------
    workers : int
        Number of processes.
    """

    name = "local"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> LocalExecutor:
        context = multiprocessing.get_context("spawn")
        ready = context.Barrier(self.workers + 1)
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context,
                                        initializer=init_worker, initargs=(True, ready))
        try:
            for _ in range(self.workers):  # a submit starts one more process while none is idle
                self.pool.submit(int)
            with contextlib.suppress(threading.BrokenBarrierError):
                ready.wait(READY_TIMEOUT_S)  # every worker started and warm
        except BaseException:
            self._terminate()
            raise
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.pool.shutdown(wait=True)
        else:
            self._terminate()

    def _terminate(self) -> None:
        """Interrupted or failed: drop the queued chunks and stop the running ones now."""
        processes = list((getattr(self.pool, "_processes", None) or {}).values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()

    def run(self, base: ScenarioConfig, chunks: Chunks) -> Iterator[list[Outcome]]:
        pending = {self.pool.submit(run_chunk, base, chunk) for chunk in chunks}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    yield future.result()
                except BrokenProcessPool as exc:
                    raise CampaignError(f"a worker process died ({exc}); the rows written so "
                                        "far are kept: finish with --resume") from None


class DaskExecutor:
    """The workers of an existing Dask distributed cluster.

    Start its workers with one thread each (``dask worker ADDRESS --nthreads 1 --nworkers K``):
    a run holds the GIL, so threads of one worker process would take turns. They need the same
    shipland (and its numba cache, or time to compile once per process) as this machine.

    Parameters
    ----------
    scheduler : str or distributed.Client
        The scheduler's address (``tcp://host:8786``), or a connected client (left open).
    """

    name = "dask"

    def __init__(self, scheduler: Any) -> None:
        self.scheduler = scheduler
        self.client = None
        self.owns_client = isinstance(scheduler, str)
        self.workers = 0

    def __enter__(self) -> DaskExecutor:
        from dask.distributed import Client

        try:
            self.client = Client(self.scheduler) if self.owns_client else self.scheduler
        except (OSError, ValueError) as exc:
            raise CampaignError(f"--scheduler {self.scheduler}: cannot connect to a Dask "
                                f"scheduler there ({exc})") from None
        self.client.run(init_worker)
        self.workers = sum(self.client.nthreads().values())
        return self

    def __exit__(self, *exc) -> None:
        if self.owns_client:
            self.client.close()

    def run(self, base: ScenarioConfig, chunks: Chunks) -> Iterator[list[Outcome]]:
        from dask.distributed import as_completed

        shared = self.client.scatter(base, broadcast=True)
        futures = [self.client.submit(run_chunk, shared, list(chunk), pure=False)
                   for chunk in chunks]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            self.client.cancel(futures)


def make_executor(workers: int | None = None, scheduler: Any = None,
                  n_tasks: int | None = None) -> SerialExecutor | LocalExecutor | DaskExecutor:
    """The executor for ``--workers`` / ``--scheduler``.

    Parameters
    ----------
    workers : int, optional
        Local processes; ``None``: all cores; ``0``: run in this process.
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster instead (``workers`` is then ignored).
    n_tasks : int, optional
        Runs to do: no more local processes than that are started.
    """
    if scheduler is not None:
        return DaskExecutor(scheduler)
    if workers == 0:
        return SerialExecutor()
    workers = workers or default_workers()
    return LocalExecutor(min(workers, n_tasks) if n_tasks else workers)
