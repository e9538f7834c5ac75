"""The worker plugin that warms Dask workers up (imported only when a cluster is used)."""

from __future__ import annotations

from distributed import WorkerPlugin

__all__ = ["WarmUp"]


class WarmUp(WorkerPlugin):
    """Import the designer once per worker, with one BLAS thread (:func:`.rows.warm_up`).

    Registered by :func:`shapedesign.batch.engine.execute` on every client it runs on; Dask
    runs ``setup`` on each worker that is there or joins later, so no task pays the imports.
    """

    name = "shapedesign-warm-up"

    def setup(self, worker=None):
        """Warm this worker's process up; Dask calls it once per worker.

        Parameters
        ----------
        worker : distributed.Worker, optional
            The worker being set up (unused: the warm-up acts on its process).
        """
        from .rows import warm_up

        warm_up()
