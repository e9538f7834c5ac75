"""Rows on disk while a batch runs, so an interrupted run resumes where it stopped.

A run with ``out="table.parquet"`` writes every finished chunk as its own Parquet part file in
``table.parquet.parts/``, each one atomically (a temporary file renamed into place,
:mod:`shapedesign.core.atomic`): a crash or Ctrl-C leaves whole parts and no half-written one. A new
run over the same specs reads the parts (and a finished table, if one is there), keeps the rows
whose spec key (:func:`~shapedesign.batch.rows.spec_key`) it finds and designs only the others.
At the end the rows are written, in spec order, as one Parquet file — again atomically — and
the parts are removed.
"""

from __future__ import annotations

import shutil
import uuid
from pathlib import Path

from ..core.atomic import atomic_path
from .rows import ROW_COLUMNS

__all__ = ["RowStore", "result_schema", "read_table"]


def result_schema():
    """Arrow types of the result columns (the spec parameters' types are inferred)."""
    import pyarrow as pa

    floats = pa.list_(pa.float64())
    types = {
        "key": pa.string(),
        "status": pa.string(),
        "success": pa.bool_(),
        "passed": pa.bool_(),
        "duration": pa.float64(),
        "n_impulses": pa.int64(),
        "worst_vibration": pa.float64(),
        "insensitivity": pa.float64(),
        "solve_time": pa.float64(),
        "wall_time": pa.float64(),
        "cpu_time": pa.float64(),
        "message": pa.string(),
        "error": pa.string(),
        "shaper": pa.struct([("amplitudes", floats), ("times", floats)]),
    }
    return pa.schema([(name, types[name]) for name in ROW_COLUMNS])


def _to_arrow(rows: list[dict]):
    """An Arrow table of rows: result columns typed by :func:`result_schema`, others inferred."""
    import pyarrow as pa

    schema = result_schema()
    extra = [c for c in (rows[0] if rows else {}) if c not in schema.names]
    arrays = [pa.array([r.get(c) for r in rows]) for c in extra]
    arrays += [pa.array([r.get(f.name) for r in rows], type=f.type) for f in schema]
    return pa.Table.from_arrays(arrays, names=extra + schema.names)


def read_table(path) -> list[dict]:
    """The rows of a Parquet file written by a batch run, as plain dicts (lists, not arrays).

    Parameters
    ----------
    path : str or os.PathLike
        A finished table or one part file of ``<table>.parts/``.

    Returns
    -------
    list of dict
        One per row, by column name; a shaper is ``{"amplitudes": [...], "times": [...]}``.
    """
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


def write_rows(path, rows: list[dict]) -> Path:
    """Write rows to one Parquet file atomically; returns the path."""
    import pyarrow.parquet as pq

    with atomic_path(path) as tmp:
        pq.write_table(_to_arrow(rows), tmp)
    return Path(path)


class RowStore:
    """Finished rows of a batch, kept on disk next to the final table.

    Parameters
    ----------
    path : str or os.PathLike
        The final Parquet file; its directory must exist. Parts go to ``<path>.parts/``.
    resume : bool
        Keep what an earlier run left (parts and a finished table). False starts afresh: the
        old parts are removed now, an old table is replaced at the end.
    """

    def __init__(self, path, resume: bool = True):
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise FileNotFoundError(f"out: directory {self.path.parent} does not exist")
        self.parts = self.path.with_name(self.path.name + ".parts")
        if not resume and self.parts.exists():
            shutil.rmtree(self.parts)
        self.resume = resume

    def finished(self) -> dict[str, dict]:
        """Rows already on disk, by spec key (parts win over an older finished table)."""
        if not self.resume:
            return {}
        rows = {}
        sources = [self.path] if self.path.is_file() else []
        if self.parts.is_dir():
            sources += sorted(self.parts.glob("part-*.parquet"))
        for source in sources:
            for row in read_table(source):
                rows[row["key"]] = {c: row.get(c) for c in ROW_COLUMNS}
        return rows

    def append(self, rows: list[dict]) -> None:
        """Write one chunk's rows as a new part file (atomically).

        Parameters
        ----------
        rows : list of dict
            The chunk's rows (:data:`~shapedesign.batch.rows.ROW_COLUMNS`); none writes no
            file.
        """
        if not rows:
            return
        self.parts.mkdir(exist_ok=True)
        write_rows(self.parts / f"part-{uuid.uuid4().hex}.parquet", rows)

    def finish(self, rows: list[dict]) -> Path:
        """Write the whole table atomically and remove the parts; returns the table's path.

        Parameters
        ----------
        rows : list of dict
            Every row in spec order, parameter columns (if any) before the
            :data:`~shapedesign.batch.rows.ROW_COLUMNS`.

        Returns
        -------
        pathlib.Path
        """
        write_rows(self.path, rows)
        if self.parts.exists():
            shutil.rmtree(self.parts)
        return self.path
