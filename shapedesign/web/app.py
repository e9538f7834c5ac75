"""The tuning page's server: a FastAPI application over :mod:`.work` and :mod:`.jobs`.

Routes: ``/`` the page; ``/static/...`` its script and style, and Plotly's JavaScript served
from the installed ``plotly`` package (no network needed); ``/api/options`` the firmware
targets (read from :data:`shapedesign.firmware.TARGETS` at each call), axes and shipped
measurements; ``POST /api/upload`` a measurement as the request body; ``POST /api/tune`` and
``POST /api/tradeoff`` start jobs; ``/api/jobs/{id}`` polls one, ``/api/jobs/{id}/json`` the
JSON ``shapedesign tune --json`` writes for it.
"""

from __future__ import annotations

import contextlib
import functools
import gzip
import importlib.util
import json
from pathlib import Path

from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import FileResponse, JSONResponse, Response
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool

from ..core.blas import limit_blas_threads
from .jobs import MAX_UPLOAD_BYTES, JobStore, Uploads
from .work import (
    TRADEOFF_FACTORS,
    PageInputError,
    firmware_choices,
    measurement_choices,
    tradeoff_bounds,
    tradeoff_payload,
    tune_payload,
)

__all__ = ["TuneRequest", "TradeoffRequest", "create_app", "plotly_js"]

STATIC = Path(__file__).resolve().parent / "static"
_AXES = ("xyz", "x", "y", "z")


def plotly_js() -> Path:
    """The ``plotly.min.js`` bundled with the installed ``plotly`` package.

    Raises
    ------
    RuntimeError
        When ``plotly`` (the ``web`` extra) is not installed.
    """
    spec = importlib.util.find_spec("plotly")
    path = None if spec is None else Path(spec.origin).parent / "package_data" / "plotly.min.js"
    if path is None or not path.is_file():
        raise RuntimeError("plotly is not installed: pip install 'shapedesign[web]'")
    return path


class TuneRequest(BaseModel):
    """A tune asked for by the page: the measurement, the release, the axis, the bound.

    Attributes
    ----------
    source : str
        ``"upload:<id>"`` or ``"shipped:<file name>"``.
    firmware : str
        A key of :data:`shapedesign.firmware.TARGETS` (checked by the tune itself).
    axis : str
    max_smoothing : float or None
        mm; ``None``, the calibration pick's smoothing.
    scv : float
        mm/s.
    """

    source: str
    firmware: str
    axis: str = "xyz"
    max_smoothing: float | None = None
    scv: float = 5.0


class TradeoffRequest(BaseModel):
    """A trade-off curve asked for by the page, around a finished tune.

    Attributes
    ----------
    base : str
        The tune job's id; the curve uses its measurement, release, axis and scv.
    factors : list of float
        The bounds as multiples of the tune's (default
        :data:`~shapedesign.web.work.TRADEOFF_FACTORS`).
    """

    base: str
    factors: list[float] = list(TRADEOFF_FACTORS)


def _json_download(payload: dict, name: str) -> Response:
    """The CLI's ``--json`` text (indent 2, NaN as null) as a file download."""
    text = json.dumps(payload, indent=2, allow_nan=False) + "\n"
    headers = {"Content-Disposition": f'attachment; filename="{name}"'}
    return Response(text, media_type="application/json", headers=headers)


def create_app(
    preload: dict | None = None, workers: int = 2, max_upload_bytes: int = MAX_UPLOAD_BYTES
) -> FastAPI:
    """The page's application, with its own upload folder and job pool.

    Parameters
    ----------
    preload : dict, optional
        What the page opens with: ``{"path": measurement file, "firmware", "axis",
        "max_smoothing", "scv"}`` (from a ``kind: tune`` problem file); the page tunes it at
        once.
    workers : int
        Tunes run at once.
    max_upload_bytes : int
        Largest upload accepted, bytes (50 MB).

    Returns
    -------
    fastapi.FastAPI
        ``app.state.uploads`` (:class:`~.jobs.Uploads`) and ``app.state.jobs``
        (:class:`~.jobs.JobStore`) are removed and stopped when the application shuts down.
    """
    # One BLAS thread for the whole process, as the command line sets it: the tunes overlap on
    # worker threads, and each tune's own one-thread block would restore another's count.
    limit_blas_threads(1)
    uploads, jobs = Uploads(max_upload_bytes), JobStore(workers=workers)
    shipped = measurement_choices()
    opening = None
    if preload is not None:
        path = Path(preload["path"])
        shipped = {**shipped, path.name: path}
        opening = {k: v for k, v in preload.items() if k != "path"}
        opening["source"] = f"shipped:{path.name}"

    @contextlib.asynccontextmanager
    async def lifespan(app):
        try:
            yield
        finally:
            jobs.close()
            uploads.close()

    app = FastAPI(title="shapedesign tune", lifespan=lifespan, docs_url=None, redoc_url=None)
    app.state.uploads, app.state.jobs = uploads, jobs

    def resolve(source: str) -> tuple[Path, str]:
        kind, _, key = source.partition(":")
        lookup = {"upload": uploads.path, "shipped": shipped.get}.get(kind)
        path = None if lookup is None else lookup(key)
        if path is None:
            raise HTTPException(404, f"error: no measurement {source!r}; upload it again")
        return path, path.name

    _routes_static(app)

    @app.get("/api/options")
    def options():
        return {
            "targets": firmware_choices(),
            "axes": list(_AXES),
            "measurements": list(shipped),
            "tradeoff_factors": list(TRADEOFF_FACTORS),
            "max_upload_bytes": uploads.max_bytes,
            "preload": opening,
        }

    @app.post("/api/upload")
    async def upload(request: Request, name: str = "measurement.csv", axis: str = "xyz"):
        return await _receive(request, uploads, name, axis)

    _routes_tune(app, jobs, resolve)
    _routes_jobs(app, jobs)
    return app


def _routes_tune(app: FastAPI, jobs: JobStore, resolve) -> None:
    """Starting a tune (``resolve`` turns its ``source`` into a file) and a trade-off curve."""

    @app.post("/api/tune")
    def start_tune(req: TuneRequest):
        path, shown = resolve(req.source)
        inputs = dict(path=path, firmware=req.firmware, axis=req.axis, scv=req.scv)
        inputs["display_name"] = shown

        def work(job):
            def say(text):
                job.progress = text

            return tune_payload(**inputs, max_smoothing=req.max_smoothing, progress=say)

        return {"job": jobs.submit("tune", work, inputs=inputs).id}

    @app.post("/api/tradeoff")
    def start_tradeoff(req: TradeoffRequest):
        base = jobs.get(req.base)
        if base is None or base.kind != "tune" or base.state != "done":
            raise HTTPException(409, "error: tune first; the trade-off starts from that tune")

        centre = float(base.result["result"]["max_smoothing"])
        try:
            tradeoff_bounds(centre, req.factors)
        except PageInputError as exc:
            raise HTTPException(400, str(exc)) from None

        def work(job):
            def say(text, done, total):
                job.progress, job.done, job.total = text, done, total

            return tradeoff_payload(base.result, base.inputs, say, req.factors)

        total = len(req.factors)
        return {"job": jobs.submit("tradeoff", work, total=total, inputs=base.inputs).id}


@functools.lru_cache(maxsize=1)
def _plotly_bytes() -> tuple[bytes, bytes]:
    """Plotly's JavaScript as it is and gzipped, read and packed once (1.4 MB of 4.8 MB)."""
    raw = plotly_js().read_bytes()
    return raw, gzip.compress(raw, compresslevel=6)


def _routes_static(app: FastAPI) -> None:
    """The page, its script and style, and Plotly's JavaScript from the installed package."""
    files = {"page.js": "text/javascript", "page.css": "text/css"}

    @app.get("/")
    def page():
        return FileResponse(STATIC / "page.html", media_type="text/html")

    @app.get("/static/plotly.min.js")
    def plotly(request: Request):
        raw, packed = _plotly_bytes()
        headers = {"Cache-Control": "max-age=86400", "Vary": "Accept-Encoding"}
        if "gzip" in request.headers.get("accept-encoding", ""):
            headers["Content-Encoding"] = "gzip"
            return Response(packed, media_type="text/javascript", headers=headers)
        return Response(raw, media_type="text/javascript", headers=headers)

    @app.get("/static/{name}")
    def static(name: str):
        if name not in files:
            raise HTTPException(404, f"no file {name}")
        return FileResponse(STATIC / name, media_type=files[name])


def _routes_jobs(app: FastAPI, jobs: JobStore) -> None:
    """Polling a job, and downloading a finished tune's JSON (a trade-off point's by index)."""

    def found(key: str):
        job = jobs.get(key)
        if job is None:
            raise HTTPException(404, f"error: no job {key!r} (the server forgets old ones)")
        return job

    @app.get("/api/jobs/{key}")
    def poll(key: str):
        return found(key).status()

    @app.get("/api/jobs/{key}/json")
    def download(key: str, point: int | None = None):
        job = found(key)
        if job.state != "done":
            raise HTTPException(409, f"error: job {key} has no result ({job.state})")
        payload = job.result
        if job.kind == "tradeoff":
            points = payload["points"]
            if point is None or not 0 <= point < len(points):
                raise HTTPException(400, f"error: point: expected 0 to {len(points) - 1}")
            payload = points[point]["payload"]
        res = payload["result"]
        stem = Path(res.get("source") or "tune").stem
        return _json_download(res, f"{stem}-{res['firmware']}-tune.json")


async def _receive(request: Request, uploads: Uploads, name: str, axis: str):
    """Store an upload (the request body) and read it as the tune will; a bad file is removed.

    Returns ``{"id", "name"}``, or a 400 with the command line's message (a file over the size
    limit, an empty one, one that is no spectrum), nothing left on disk.
    """
    from ..measure import MeasurementError
    from ..tuning import TuneError, printer_spectrum

    safe = uploads.safe_name(name)
    length = request.headers.get("content-length") or "0"
    declared = int(length) if length.isdigit() else 0  # a bad header: count while reading
    if declared > uploads.max_bytes:
        return JSONResponse({"error": uploads.too_large(safe, declared)}, status_code=413)
    body, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > uploads.max_bytes:
            return JSONResponse({"error": uploads.too_large(safe, size)}, status_code=413)
        body.append(chunk)
    key, path = uploads.save(safe, body)
    try:
        await run_in_threadpool(printer_spectrum, path, axis if axis in _AXES else "xyz")
    except (MeasurementError, TuneError) as exc:
        uploads.discard(key)
        message = f"error: {exc}".replace(str(path), safe)
        return JSONResponse({"error": message}, status_code=400)
    return {"id": key, "name": safe}
