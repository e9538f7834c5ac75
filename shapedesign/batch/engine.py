"""Where a batch runs: in this process, on an embedded local Dask cluster, or on yours.

The engine ships chunks of plain-data tasks to workers and hands back each chunk's rows as
soon as it finishes (``distributed.as_completed``). Choices and the measurements behind them
(2-core machine, ``benchmarks/batch.py``):

- **Local cluster**: ``distributed.LocalCluster(processes=True, threads_per_worker=1)``, one
  worker per core. The designer is pure-Python glue around small dense solves, so threads in one
  process would serialise on the GIL; processes do not. Nannies start workers with one BLAS
  thread (``OMP_NUM_THREADS=1`` and friends), so workers share the cores instead of
  oversubscribing them.
- **Warm-up**: a worker plugin (:class:`~shapedesign.batch.plugin.WarmUp`) imports the
  designer and solves one tiny problem when a worker joins (about 1 s per worker, in
  parallel), so no task pays it.
- **Chunks**: about :data:`CHUNKS_PER_THREAD` chunks per worker thread: few enough that task
  overhead (a few ms per task) is negligible against designs of 40 ms and more, enough that
  workers finishing early pick up more work and the progress bar moves.
- **In-process for small batches**: starting a local cluster and warming it up costs about
  :data:`CLUSTER_START_SECONDS` seconds. With no client and no worker count, the engine designs
  the first spec here, estimates the batch's work from it, and keeps going here unless the
  estimate exceeds :data:`IN_PROCESS_SECONDS` (where ``n`` workers break even: the work ``W``
  satisfies ``W / n + start = W``, i.e. ``W = 2 start`` for two workers). It also stays here
  when that first design got less than :data:`BUSY_SHARE` of a core (its CPU time over its
  wall time): the cores are taken by other work, and more local processes cannot design
  faster. On a shared machine whose kernel groups CPU time by session
  (``/proc/sys/kernel/sched_autogroup_enabled``) a session gets its share whatever number of
  processes it runs: measured there, the workers' CPU time per design equals this process's
  while their wall time only adds the cluster's overhead (``benchmarks/batch.py``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
import warnings
from collections.abc import Callable

__all__ = [
    "CHUNKS_PER_THREAD",
    "CLUSTER_START_SECONDS",
    "IN_PROCESS_SECONDS",
    "BUSY_SHARE",
    "machine_cores",
    "local_client",
    "chunked",
    "execute",
]

#: Chunks per worker thread when the caller gives no chunk size.
CHUNKS_PER_THREAD = 4
#: Start-up and warm-up of a 2-worker local cluster, seconds (measured 1.8-2.5 s on 2 cores).
CLUSTER_START_SECONDS = 2.0
#: Estimated work (seconds, in this process) below which a batch stays in-process.
IN_PROCESS_SECONDS = 2 * CLUSTER_START_SECONDS
#: Share of a core (CPU time / wall time of the first design) below which the machine counts
#: as busy and the batch stays in-process.
BUSY_SHARE = 0.5


def machine_cores() -> int:
    """Cores this process may run on (the affinity mask where the platform has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return max(1, os.cpu_count() or 1)


def chunked(items: list, threads: int, chunk_size: int | None = None) -> list[list]:
    """Split ``items`` into consecutive chunks, about :data:`CHUNKS_PER_THREAD` per thread.

    Parameters
    ----------
    items : list
        The tasks, kept in order (the chunks concatenate back to ``items``).
    threads : int
        Worker threads the chunks are shared among (at least one is counted).
    chunk_size : int, optional
        Items per chunk (the last may hold fewer); default
        ``ceil(len(items) / (threads * CHUNKS_PER_THREAD))``.

    Returns
    -------
    list of list
    """
    if chunk_size is None:
        chunk_size = max(1, math.ceil(len(items) / (max(1, threads) * CHUNKS_PER_THREAD)))
    return [items[i : i + chunk_size] for i in range(0, len(items), chunk_size)]


def _require_distributed():
    try:
        import distributed
    except ImportError:
        raise ImportError(
            "running a batch on Dask needs the [batch] extra: pip install 'shapedesign[batch]'"
        ) from None
    return distributed


@contextlib.contextmanager
def _client(client, workers: int):
    """A ``distributed.Client``: the caller's, one connected to an address, or a local cluster."""
    distributed = _require_distributed()
    if isinstance(client, distributed.Client):
        yield client
        return
    if isinstance(client, str):
        try:
            own = distributed.Client(client, timeout="10s")
        except OSError as exc:
            raise ConnectionError(
                f"client: cannot reach the scheduler at {client}: {exc}"
            ) from None
        with own:
            yield own
        return
    with local_client(workers) as own:
        yield own


# Dask settings of the local clusters this module starts (nannies pass them to their workers):
# no statistical profiler (it samples the task thread every 10 ms for a dashboard that is
# off) and a slower system monitor, so the workers' own bookkeeping takes less CPU.
_QUIET_WORKERS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.interval": "2s",
}


@contextlib.contextmanager
def local_client(workers: int):
    """A client of a new ``distributed.LocalCluster``: ``workers`` processes, 1 thread each.

    A context manager: the cluster and the client close when the ``with`` block ends.

    Parameters
    ----------
    workers : int
        Number of worker processes (each with one thread, and one BLAS thread).

    Yields
    ------
    distributed.Client
    """
    distributed = _require_distributed()
    import dask

    with warnings.catch_warnings(), dask.config.set(_QUIET_WORKERS):
        # With the dashboard off the scheduler still serves /health on a port; another
        # cluster on the machine makes it pick a free one, which is fine.
        warnings.filterwarnings("ignore", message="Port .* is already in use")
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    with cluster, distributed.Client(cluster) as client:
        yield client


def _threads(client) -> int:
    workers = client.scheduler_info().get("workers", {})
    return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))


def _run_in_process(chunks, work: Callable, done: Callable) -> None:
    from threadpoolctl import threadpool_limits

    # One BLAS thread, as on the workers: the same arithmetic, and faster on small problems.
    with threadpool_limits(limits=1, user_api="blas"):
        for chunk in chunks:
            done(chunk, work(chunk))


def _run_on_client(client, chunks, work: Callable, done: Callable, failed: Callable) -> None:
    distributed = _require_distributed()
    from .plugin import WarmUp

    client.register_plugin(WarmUp())
    futures = {
        client.submit(work, chunk, key=f"shapedesign-batch-{os.getpid()}-{time.time_ns()}-{i}"): i
        for i, chunk in enumerate(chunks)
    }
    try:
        for future in distributed.as_completed(futures):
            chunk = chunks[futures[future]]
            try:
                rows = future.result()
            except Exception as exc:  # a lost worker or a task that could not run
                done(chunk, failed(chunk, exc))
            else:
                done(chunk, rows)
            future.release()
    finally:
        client.cancel(list(futures))


def execute(
    items: list,
    work: Callable[[list], list],
    done: Callable[[list, list], None],
    failed: Callable[[list, BaseException], list],
    client=None,
    workers: int | None = None,
    chunk_size: int | None = None,
    probe: Callable[[], None] | None = None,
) -> str:
    """Run ``work`` over chunks of ``items``, calling ``done(chunk, results)`` as each ends.

    Parameters
    ----------
    items : list
        Plain-data tasks (picklable, small).
    work : callable
        ``work(chunk) -> list`` of one result per item; importable by the workers.
    done : callable
        Called in this process, in completion order, with each chunk and its results.
    failed : callable
        ``failed(chunk, exception) -> list`` of results for a chunk whose task died.
    client : distributed.Client or str, optional
        The cluster to use (a client or a scheduler address such as ``"tcp://host:8786"``).
    workers : int, optional
        Without a client: 0 runs in this process, ``n >= 1`` starts a local cluster of ``n``
        worker processes, None chooses (module documentation).
    chunk_size : int, optional
        Items per task; default about :data:`CHUNKS_PER_THREAD` chunks per worker thread.
    probe : callable, optional
        Warms this process up before the first item is timed (auto mode only).

    Returns
    -------
    str
        Where it ran: ``"in-process"``, ``"local-cluster"`` or the scheduler's address.
    """
    if workers is not None and (int(workers) != workers or workers < 0):
        raise ValueError(f"workers must be an integer >= 0, got {workers!r}")
    if chunk_size is not None and (int(chunk_size) != chunk_size or chunk_size < 1):
        raise ValueError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
    if not items:
        return "in-process"
    if client is None and workers is None:
        items = _probe(items, work, done, probe)
        if items is None:
            return "in-process"
        workers = machine_cores()
    if client is None and workers == 0:
        _run_in_process(chunked(items, 1, chunk_size), work, done)
        return "in-process"
    with _client(client, int(workers or 1)) as active:
        chunks = chunked(items, _threads(active), chunk_size)
        _run_on_client(active, chunks, work, done, failed)
        return "local-cluster" if client is None else str(active.scheduler.address)


def _probe(items, work, done, warm) -> list | None:
    """Design the first item here; the rest stay here too when they look cheap (None then)."""
    if machine_cores() < 2:
        _run_in_process(chunked(items, 1), work, done)
        return None
    if warm is not None:
        warm()
    start, cpu = time.perf_counter(), time.thread_time()
    _run_in_process([items[:1]], work, done)
    wall = time.perf_counter() - start
    estimate, share = wall * (len(items) - 1), (time.thread_time() - cpu) / max(wall, 1e-9)
    rest = items[1:]
    if estimate < IN_PROCESS_SECONDS or share < BUSY_SHARE or not rest:
        _run_in_process(chunked(rest, 1), work, done)
        return None
    return rest
