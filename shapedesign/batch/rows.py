"""One design, one row: the worker side of :func:`shapedesign.batch.run`.

Everything here runs inside a Dask worker (or in the calling process for small batches), takes
plain data in and gives plain data out, so a task ships a few kilobytes of JSON-like dicts and
never a pickled solver object. A design that raises, or a spec that does not validate, becomes
a row with its status and error text: one bad spec never loses the rest of its chunk.
"""

from __future__ import annotations

import hashlib
import json
import time
import traceback

__all__ = ["ROW_COLUMNS", "spec_key", "design_row", "design_chunk", "failure_row", "warm_up"]

#: Result columns of every row, in table order (the spec's own parameters come before them).
ROW_COLUMNS = (
    "key",
    "status",
    "success",
    "passed",
    "duration",
    "n_impulses",
    "worst_vibration",
    "insensitivity",
    "solve_time",
    "wall_time",
    "cpu_time",
    "message",
    "error",
    "shaper",
)

#: Status of a row whose spec did not validate, and of one whose design raised.
INVALID, ERROR = "invalid", "error"
#: The one key of a spec that could not be built (a sweep point whose expression failed); its
#: value is the error text, and the row is ``"invalid"``.
UNBUILT = "unbuilt"


def spec_key(data: dict) -> str:
    """Content hash of a spec's plain data: the row's identity for resuming.

    The SHA-256 of the canonical JSON (sorted keys, no whitespace), first 16 hex digits: two
    specs share a key exactly when their data are equal, whatever order the keys came in.

    Parameters
    ----------
    data : dict
        The spec as JSON-like plain data (``ShaperSpec.model_dump(mode="json")`` or a problem
        file's mapping); other numbers, such as NumPy scalars, are hashed as floats.

    Returns
    -------
    str
        16 lowercase hex digits.
    """
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=float)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def failure_row(key: str, status: str, error: str) -> dict:
    """A row for a spec that has no design: ``status`` and the ``error`` text, no shaper.

    Parameters
    ----------
    key : str
        The spec's :func:`spec_key`.
    status : str
        :data:`INVALID` (the spec did not validate) or :data:`ERROR` (the design raised or its
        task died).
    error : str
        What went wrong, for the row's ``error`` column.

    Returns
    -------
    dict
        The :data:`ROW_COLUMNS`, ``success`` and ``passed`` False, the numbers None.
    """
    row = dict.fromkeys(ROW_COLUMNS)
    row.update(key=key, status=status, success=False, passed=False, error=error, message="")
    return row


def design_row(key: str, data: dict, label: str | None = None, insensitivity=False) -> dict:
    """Validate and design one spec; never raises for a bad spec or a failing design.

    Parameters
    ----------
    key : str
        The spec's :func:`spec_key`.
    data : dict
        The spec as plain data (``ShaperSpec.model_dump(mode="json")`` or a YAML mapping).
    label : str, optional
        Where the spec came from, for error messages (e.g. ``"crane_schedule.yaml point 7"``).
    insensitivity : bool or int
        Measure ``I(Vtol)`` of the first band mode (True) or of mode ``insensitivity`` (an
        index; None when that mode has no band). It costs more than the verification itself.

    Returns
    -------
    dict
        The :data:`ROW_COLUMNS`. ``insensitivity`` is the verifier's ``I(Vtol)`` of the first
        mode that has one (None without a band mode or when not asked for); ``shaper`` is
        ``{"amplitudes": [...], "times": [...]}``; ``wall_time`` the seconds this row took,
        ``cpu_time`` the CPU seconds of its thread (less than ``wall_time`` on a machine busy
        with other work).
    """
    from ..design import design
    from ..spec import ProblemError, parse_problem

    start, cpu = time.perf_counter(), time.thread_time()
    if set(data) == {UNBUILT}:
        return failure_row(key, INVALID, str(data[UNBUILT]))
    try:
        spec = parse_problem(data, path=label)
    except ProblemError as exc:
        return failure_row(key, INVALID, str(exc))
    try:
        result = design(spec)
    except Exception as exc:  # a bug or an unsupported combination: keep the batch going
        row = failure_row(key, ERROR, f"{type(exc).__name__}: {exc}")
        row["message"] = traceback.format_exc(limit=-3)
        row["wall_time"] = time.perf_counter() - start
        row["cpu_time"] = time.thread_time() - cpu
        return row
    report, shaper = result.verification, result.shaper
    measured = {}
    if report is not None and insensitivity is not False:
        measured = report.insensitivity
        if insensitivity is not True:
            measured = {k: v for k, v in measured.items() if k == int(insensitivity)}
    return {
        "key": key,
        "status": str(result.status),
        "success": bool(result.success),
        "passed": bool(report is not None and report.passed),
        "duration": None if shaper is None else float(shaper.duration),
        "n_impulses": None if shaper is None else int(shaper.n_impulses),
        "worst_vibration": None if report is None else float(report.worst_vibration),
        "insensitivity": float(measured[min(measured)]) if measured else None,
        "solve_time": float(result.solve_time),
        "wall_time": time.perf_counter() - start,
        "cpu_time": time.thread_time() - cpu,
        "message": str(result.message or ""),
        "error": None,
        "shaper": None if shaper is None else _shaper_dict(shaper),
    }


def _shaper_dict(shaper) -> dict:
    return {
        "amplitudes": [float(a) for a in shaper.amplitudes],
        "times": [float(t) for t in shaper.times],
    }


def design_chunk(tasks: list[tuple[str, dict, str | None]], insensitivity=False) -> list[dict]:
    """Design a chunk of ``(key, data, label)`` tasks; one row each, in order.

    Parameters
    ----------
    tasks : list of tuple of (str, dict, str or None)
        Per spec its :func:`spec_key`, its plain data and its label, as for :func:`design_row`.
    insensitivity : bool or int
        Measure ``I(Vtol)`` of each design, as for :func:`design_row`.

    Returns
    -------
    list of dict
        One :func:`design_row` row per task.
    """
    return [design_row(key, data, label, insensitivity) for key, data, label in tasks]


def warm_up() -> None:
    """Import the designer and solve one tiny problem, with one BLAS thread.

    Run once per worker process (:class:`~shapedesign.batch.engine.WarmUp`) so the first real
    task does not pay the imports of the solvers (about a second) and BLAS threads do not
    compete with the other workers for the cores.
    """
    from ..core.blas import limit_blas_threads
    from ..design import design
    from ..spec import ShaperSpec

    limit_blas_threads(1)
    design(ShaperSpec(modes=[{"frequency": 1.0, "tolerance": 0.05}]))
