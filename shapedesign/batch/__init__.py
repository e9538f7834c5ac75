"""Many designs at once: sweeps, gain schedules and robustness studies on Dask.

:func:`run` designs a list of specs and returns one table row per spec (a pandas DataFrame,
optionally also a Parquet file written incrementally so an interrupted run resumes).
With no client it runs in this process for small batches and on an embedded
``distributed.LocalCluster`` otherwise (:mod:`.engine`); give it a ``distributed.Client`` (or a
scheduler address) and the same call runs on your cluster. Workers need ``shapedesign``
installed; they import it once (a worker plugin), and tasks ship plain data only.

Needs the ``[batch]`` extra: ``pip install 'shapedesign[batch]'`` (dask[distributed], pandas,
pyarrow).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

from .engine import CLUSTER_START_SECONDS, IN_PROCESS_SECONDS, machine_cores
from .rows import ERROR, INVALID, ROW_COLUMNS, design_chunk, failure_row, spec_key, warm_up

# Names of the submodules, loaded on first use (small robustness studies need no Dask).
_LAZY = {
    "robustness": "montecarlo",
    "PlantDistribution": "montecarlo",
    "RobustnessResult": "montecarlo",
    "load_sweep": "sweeps",
    "parse_sweep": "sweeps",
    "Sweep": "sweeps",
    "schedule_from_table": "schedule",
    "check_schedule": "schedule",
    "ScheduleCheck": "schedule",
}

__all__ = [
    "run",
    "design_rows",
    "ERROR",
    "INVALID",
    "spec_key",
    "ROW_COLUMNS",
    "machine_cores",
    "CLUSTER_START_SECONDS",
    "IN_PROCESS_SECONDS",
    "read_table",
    *_LAZY,
]


def read_table(path):
    """A table written by :func:`run` (``out=``) as a DataFrame, shapers as plain dicts.

    Parameters
    ----------
    path : str or os.PathLike
        The Parquet file :func:`run` wrote at the end (not its ``.parts/`` directory).

    Returns
    -------
    pandas.DataFrame
        The parameter columns, then :data:`ROW_COLUMNS` with the dtypes :func:`run` gives them.
    """
    from .store import read_table as _read

    return _frame(_read(path), [])


def _task_data(spec, index: int) -> dict:
    from ..spec import ShaperSpec

    if isinstance(spec, ShaperSpec):
        return spec.model_dump(mode="json")
    if isinstance(spec, dict):
        return spec
    raise TypeError(
        f"specs[{index}] must be a ShaperSpec or a dict of problem fields, "
        f"got {type(spec).__name__}"
    )


def _frame(rows: list[dict], params: Sequence[dict]):
    import pandas as pd

    if params:
        rows = [{**p, **r} for p, r in zip(params, rows, strict=True)]
    frame = pd.DataFrame(rows, columns=list(rows[0]) if rows else list(ROW_COLUMNS))
    # Fixed dtypes, whatever the rows hold (a column of None alone would be 'object').
    for column, dtype in _DTYPES.items():
        frame[column] = frame[column].astype(dtype)
    return frame


_DTYPES = {
    "key": "string",
    "status": "string",
    "success": bool,
    "passed": bool,
    "duration": float,
    "n_impulses": "Int64",
    "worst_vibration": float,
    "insensitivity": float,
    "solve_time": float,
    "wall_time": float,
    "cpu_time": float,
    "message": "string",
    "error": "string",
}


def _progress(progress, total: int):
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = progress if isinstance(progress, Console) else Console(stderr=True)
    bar = Progress(
        TextColumn("designing"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
        disable=not progress,
    )
    return bar, bar.add_task("designing", total=total)


def run(
    specs,
    client=None,
    *,
    workers: int | None = None,
    chunk_size: int | None = None,
    out=None,
    resume: bool = True,
    retry: Sequence[str] = (ERROR,),
    params: Sequence[dict] | None = None,
    labels: Sequence[str] | None = None,
    insensitivity: bool = False,
    progress=False,
):
    """Design every spec; one table row per spec, failures included.

    Parameters
    ----------
    specs : sequence of ShaperSpec or dict
        The problems (a dict is a problem file's mapping; it is validated on the worker, so
        an invalid one becomes a row with status ``"invalid"``).
    client : distributed.Client or str, optional
        Run on this cluster (or the scheduler at this address, e.g. ``"tcp://host:8786"``).
        None: in this process or an embedded local cluster (see ``workers``).
    workers : int, optional
        Without a client: 0 designs in this process, ``n`` starts a local cluster of ``n``
        worker processes (one thread each); None chooses — in-process when the first design
        suggests the batch takes less than :data:`IN_PROCESS_SECONDS` or the machine has no
        idle core (:data:`~shapedesign.batch.engine.BUSY_SHARE`), else one worker per core
        (:func:`machine_cores`).
    chunk_size : int, optional
        Specs per task (default: about four tasks per worker thread).
    out : str or os.PathLike, optional
        Also write the table here as Parquet, each finished chunk as it comes in
        (``<out>.parts/``), the whole table atomically at the end.
    resume : bool
        With ``out``: keep the rows an earlier, interrupted or finished run left there, by spec
        key (:func:`spec_key`), and design only the rest.
    retry : sequence of str
        Statuses of stored rows to design again when resuming (default: ``"error"``, a design
        that raised or a worker that died).
    params : sequence of dict, optional
        Per-spec parameter values (e.g. a sweep's variables), put before the result columns.
    labels : sequence of str, optional
        Per-spec names for error messages (default ``"specs[i]"``).
    insensitivity : bool
        Also measure ``I(Vtol)`` of each design's first band mode (column ``insensitivity``).
    progress : bool or rich.console.Console
        Show a progress bar (on this console, default standard error).

    Returns
    -------
    pandas.DataFrame
        Row ``i`` for ``specs[i]``: the ``params`` columns, then :data:`ROW_COLUMNS` —
        ``key``, ``status`` (a :class:`~shapedesign.DesignStatus` value, ``"invalid"`` or
        ``"error"``), ``success``, ``passed``, ``duration`` (s), ``n_impulses``,
        ``worst_vibration``, ``insensitivity``, ``solve_time`` (s, the designer's),
        ``wall_time`` (s, on the worker), ``cpu_time`` (CPU s of the design), ``message``,
        ``error`` and ``shaper``
        (``{"amplitudes": [...], "times": [...]}`` or None). ``df.attrs["engine"]`` says where
        it ran, ``df.attrs["designed"]`` how many rows this call designed.

    Raises
    ------
    TypeError
        Naming ``specs[i]`` when an item is neither a ShaperSpec nor a dict.
    ValueError
        For mismatched ``params``/``labels`` lengths or a bad ``workers``/``chunk_size``.
    ConnectionError
        When the scheduler at the ``client`` address cannot be reached.

    Examples
    --------
    >>> import shapedesign as sd
    >>> specs = [sd.ShaperSpec(modes=[{"frequency": {"min": f * 0.9, "max": f * 1.1},
    ...                                "tolerance": 0.05}]) for f in (1.0, 2.0)]
    >>> table = sd.batch.run(specs, workers=0)
    >>> table["status"].tolist()
    ['optimal', 'optimal']
    """
    rows, engine, designed = design_rows(
        specs,
        client,
        workers=workers,
        chunk_size=chunk_size,
        out=out,
        resume=resume,
        retry=retry,
        params=params,
        labels=labels,
        insensitivity=insensitivity,
        progress=progress,
    )
    frame = _frame(rows, list(params or []))
    frame.attrs.update(engine=engine, designed=designed)
    return frame


def design_rows(
    specs,
    client=None,
    *,
    workers=None,
    chunk_size=None,
    out=None,
    resume=True,
    retry=(ERROR,),
    params=None,
    labels=None,
    insensitivity=False,
    progress=False,
) -> tuple[list[dict], str, int]:
    """:func:`run` without pandas: ``(rows, engine, designed)``, rows as plain dicts.

    Dask is imported only when the batch goes to a cluster, pandas not at all (pyarrow only
    with ``out``), so in-process callers such as the one-parameter sweep need neither. The
    parameters are those of :func:`run`, which says more about each choice.

    Parameters
    ----------
    specs : sequence of ShaperSpec or dict
        The problems; a dict is validated on the worker (an invalid one becomes a row).
    client : distributed.Client or str, optional
        The cluster or a scheduler address; None runs here or on a local cluster.
    workers : int, optional
        Without a client: 0 in this process, ``n`` local worker processes, None chooses.
    chunk_size : int, optional
        Specs per task (default about four tasks per worker thread).
    out : str or os.PathLike, optional
        Parquet file the rows are also written to, chunk by chunk, then whole.
    resume : bool
        With ``out``: keep the rows already there (by spec key) instead of designing them.
    retry : sequence of str
        Statuses of kept rows to design again (default ``"error"``).
    params : sequence of dict, optional
        Per-spec parameter values; only the table written to ``out`` gets them as columns
        (the returned rows hold the result columns only).
    labels : sequence of str, optional
        Per-spec names for error messages (default ``"specs[i]"``).
    insensitivity : bool
        Also measure ``I(Vtol)`` of each design's first band mode.
    progress : bool or rich.console.Console
        Show a progress bar (on this console, default standard error).

    Returns
    -------
    rows : list of dict
        One per spec, in order, with the keys :data:`ROW_COLUMNS`.
    engine : str
        Where it ran: ``"in-process"``, ``"local-cluster"`` or the scheduler's address.
    designed : int
        How many rows this call designed (the others came from ``out``).
    """
    from .engine import execute

    specs = list(specs)
    data = [_task_data(s, i) for i, s in enumerate(specs)]
    for name, values in (("params", params), ("labels", labels)):
        if values is not None and len(values) != len(data):
            raise ValueError(
                f"{name} must have one entry per spec ({len(data)}), got {len(values)}"
            )
    keys = [spec_key(d) for d in data]
    labels = list(labels) if labels is not None else [f"specs[{i}]" for i in range(len(data))]
    store = None
    if out is not None:
        from .store import RowStore

        store = RowStore(out, resume=resume)
    finished = store.finished() if store is not None else {}
    finished = {k: r for k, r in finished.items() if r["status"] not in set(retry)}
    todo, seen = [], set(finished)
    for key, d, label in zip(keys, data, labels, strict=True):
        if key not in seen:
            seen.add(key)
            todo.append((key, d, label))
    bar, task = _progress(progress, len(todo))

    def done(chunk, rows):
        for row in rows:
            finished[row["key"]] = row
        if store is not None:
            store.append(rows)
        bar.advance(task, len(rows))

    def failed(chunk, exc):
        text = f"task failed on the cluster: {type(exc).__name__}: {exc}"
        return [failure_row(key, ERROR, text) for key, _, _ in chunk]

    work = functools.partial(design_chunk, insensitivity=insensitivity)
    with bar:
        engine = execute(todo, work, done, failed, client, workers, chunk_size, probe=warm_up)
    rows = [finished[k] for k in keys]
    if store is not None:
        store.finish([{**p, **r} for p, r in zip(params, rows, strict=True)] if params else rows)
    return rows, engine, len(todo)


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'shapedesign.batch' has no attribute {name!r}")
