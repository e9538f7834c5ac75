"""The page's background work: uploads kept in a temporary folder, and tunes run as jobs.

Each tune or trade-off runs on a worker thread as a :class:`Job` with an unguessable id; a page
polls its own jobs by id, so two browsers tuning at once each read their own results, and a tab
closed mid-run leaves its job to finish unread (the server keeps serving). Uploads are written
into one temporary folder (one sub-folder per upload, keeping the file's own name, which picks
the config's axis as on the command line), removed by :meth:`Uploads.close` when the server
stops; a rejected upload leaves nothing behind.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import threading
import time
import uuid
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["MAX_UPLOAD_BYTES", "Uploads", "Job", "JobStore"]

#: Largest upload the page accepts, bytes (50 MB).
MAX_UPLOAD_BYTES = 50 * 1024 * 1024

_SAFE_NAME = re.compile(r"[^A-Za-z0-9._-]+")


class Uploads:
    """Uploaded measurements in a temporary folder, each under its own random id.

    Parameters
    ----------
    max_bytes : int
        Largest upload accepted, bytes.
    """

    def __init__(self, max_bytes: int = MAX_UPLOAD_BYTES):
        self.max_bytes = int(max_bytes)
        self.root = Path(tempfile.mkdtemp(prefix="shapedesign-serve-"))
        self._paths: dict[str, Path] = {}
        self._lock = threading.Lock()

    @staticmethod
    def safe_name(name: str) -> str:
        """``name`` as a plain file name: its last path part, odd characters as ``_``.

        Parameters
        ----------
        name : str
            The name the browser sent.
        """
        base = re.split(r"[\\/]", str(name or ""))[-1]
        base = _SAFE_NAME.sub("_", base).lstrip(".")
        return base[:120] or "measurement.csv"

    def too_large(self, name: str, size: int) -> str:
        """The message for an upload of ``size`` bytes over :attr:`max_bytes`.

        Parameters
        ----------
        name : str
            The file's name.
        size : int
            Bytes (at least).
        """
        mb = 1024 * 1024
        return (
            f"error: {name}: {size / mb:.3g} MB or more; the page reads measurements up to "
            f"{self.max_bytes / mb:.3g} MB (run `shapedesign tune` on larger files)"
        )

    def save(self, name: str, chunks) -> tuple[str, Path]:
        """Write an upload; ``(id, path)``, or :class:`ValueError` with the page's message.

        Parameters
        ----------
        name : str
            The file's name as sent (made safe by :meth:`safe_name`).
        chunks : iterable of bytes
            The body; reading stops, and the partial file is removed, past :attr:`max_bytes`.
        """
        name = self.safe_name(name)
        key = uuid.uuid4().hex
        folder = self.root / key
        folder.mkdir()
        path = folder / name
        size = 0
        try:
            with path.open("wb") as fh:
                for chunk in chunks:
                    size += len(chunk)
                    if size > self.max_bytes:
                        raise ValueError(self.too_large(name, size))
                    fh.write(chunk)
        except BaseException:
            shutil.rmtree(folder, ignore_errors=True)
            raise
        with self._lock:
            self._paths[key] = path
        return key, path

    def path(self, key: str) -> Path | None:
        """The file of upload ``key``, or ``None`` for an unknown id.

        Parameters
        ----------
        key : str
            The id :meth:`save` returned.
        """
        with self._lock:
            return self._paths.get(key)

    def discard(self, key: str) -> None:
        """Remove upload ``key`` (a rejected file) and its folder.

        Parameters
        ----------
        key : str
            The id :meth:`save` returned.
        """
        with self._lock:
            path = self._paths.pop(key, None)
        if path is not None:
            shutil.rmtree(path.parent, ignore_errors=True)

    def close(self) -> None:
        """Remove the temporary folder and every upload in it."""
        with self._lock:
            self._paths.clear()
        shutil.rmtree(self.root, ignore_errors=True)


@dataclass
class Job:
    """One tune or trade-off run: its state, progress and result, as the page polls them.

    Attributes
    ----------
    id : str
        Random hex id.
    kind : str
        ``"tune"`` or ``"tradeoff"``.
    state : str
        ``"running"``, ``"done"`` or ``"error"`` (bad input: ``error`` holds the message).
    progress : str
        The last progress text.
    done, total : int
        Steps finished and planned (the trade-off's bounds; 0 and 1 for a tune).
    result : dict or None
        The payload (:mod:`shapedesign.web.work`).
    error : str
        The ``error: ...`` message shown in the page.
    started, elapsed : float
        ``time.perf_counter()`` at the start; seconds taken once finished.
    inputs : dict
        What the job was asked (a tune's measurement, release, axis, bound), for follow-ups.
    """

    id: str
    kind: str
    state: str = "running"
    progress: str = "queued"
    done: int = 0
    total: int = 1
    result: dict | None = None
    error: str = ""
    started: float = field(default_factory=time.perf_counter)
    elapsed: float = 0.0
    inputs: dict = field(default_factory=dict)

    def status(self) -> dict:
        """The job as the page polls it (without the result while it runs)."""
        running = self.state == "running"
        return {
            "id": self.id,
            "kind": self.kind,
            "state": self.state,
            "progress": self.progress,
            "done": self.done,
            "total": self.total,
            "error": self.error,
            "elapsed": (time.perf_counter() - self.started) if running else self.elapsed,
            "result": None if running else self.result,
        }


class JobStore:
    """Jobs on a small thread pool, found by id; the oldest finished ones are forgotten.

    Parameters
    ----------
    workers : int
        Jobs run at once (the others queue).
    keep : int
        Finished jobs kept for polling and download.
    """

    def __init__(self, workers: int = 2, keep: int = 64):
        self._pool = ThreadPoolExecutor(max_workers=int(workers), thread_name_prefix="tune")
        self._jobs: OrderedDict[str, Job] = OrderedDict()
        self._lock = threading.Lock()
        self.keep = int(keep)

    def submit(self, kind: str, work, total: int = 1, inputs: dict | None = None) -> Job:
        """Run ``work(job)`` in the background; it returns the result or raises.

        A :class:`ValueError` from ``work`` (bad input) ends the job in state ``error`` with
        its message; any other exception too, prefixed ``internal error``, as the command line
        reports it. Either way the server goes on.

        Parameters
        ----------
        kind : str
            ``"tune"`` or ``"tradeoff"``.
        work : callable
            Called with the :class:`Job`, on a worker thread.
        total : int
            Planned steps.
        inputs : dict, optional
            Kept as :attr:`Job.inputs`.
        """
        job = Job(id=uuid.uuid4().hex, kind=kind, total=int(total), inputs=dict(inputs or {}))
        with self._lock:
            self._jobs[job.id] = job
            finished = [k for k, j in self._jobs.items() if j.state != "running"]
            for k in finished[: max(0, len(finished) - self.keep)]:
                del self._jobs[k]
        self._pool.submit(self._run, job, work)
        return job

    @staticmethod
    def _run(job: Job, work) -> None:
        try:
            job.result = work(job)
            job.state = "done"
        except ValueError as exc:
            job.error, job.state = str(exc), "error"
        except Exception as exc:  # the server outlives any one tune
            job.error = f"internal error: {type(exc).__name__}: {exc}"
            job.state = "error"
        job.elapsed = time.perf_counter() - job.started
        job.done = job.total if job.state == "done" else job.done

    def get(self, key: str) -> Job | None:
        """The job of id ``key``, or ``None``.

        Parameters
        ----------
        key : str
            A :attr:`Job.id`.
        """
        with self._lock:
            return self._jobs.get(key)

    def close(self) -> None:
        """Stop taking jobs; running ones are left to end on their own."""
        self._pool.shutdown(wait=False, cancel_futures=True)
