"""The Dask worker plugin of :class:`~shipland.campaign.executors.DaskExecutor` (a module of its
own: it imports ``distributed``, which only Dask campaigns need)."""

from __future__ import annotations

from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin


class InitWorker(WorkerPlugin):
    """Runs :func:`~shipland.campaign.worker.init_worker` on every worker of the cluster, on
    those that join or restart later too (a worker killed for its memory comes back without it):
    BLAS/OpenMP pools pinned to one thread, numba's cache loaded."""

    name = "shipland-init-worker"
    idempotent = True

    def __init__(self, config: Any = None) -> None:
        self.config = config  # the campaign's scenario, whose compiled loop the worker loads

    def setup(self, worker: Any) -> None:
        """Called by the worker once, when the plugin is registered or the worker starts."""
        from shipland.campaign.worker import init_worker

        init_worker(config=self.config)
