"""The tuning page in the browser: ``shapedesign serve`` (issue 28).

A local page over the command line's own tune: drop a resonance measurement (or pick a shipped
one), choose the firmware release and the axis, and read the measured spectrum with each
candidate's response, the candidates' table, the trade-off of vibrations against the smoothing
bound, and the config text to paste. FastAPI and uvicorn serve it; Plotly's JavaScript comes
from the installed ``plotly`` package, so the page needs no network (``pip install
'shapedesign[web]'``).

* :mod:`.work` — the computation: :func:`~.work.tune_payload` is ``shapedesign tune --json``;
* :mod:`.jobs` — uploads in a temporary folder, tunes on worker threads, found by id;
* :mod:`.app` — the routes; :mod:`.server` — running it (loopback unless asked otherwise).
* :mod:`.browser` — Debian's headless Chromium and its flags, to drive the page from scripts.
"""

from __future__ import annotations

from .app import create_app
from .server import run, serving
from .work import firmware_choices, tradeoff_payload, tune_payload

__all__ = ["create_app", "run", "serving", "tune_payload", "tradeoff_payload", "firmware_choices"]
