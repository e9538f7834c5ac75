"""``shapedesign serve``: the tuning page in the browser (:mod:`shapedesign.web`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import Debug, app
from .errors import InputError, guard
from .output import err

__all__ = ["serve"]


@app.command()
def serve(
    problem: Annotated[
        Path | None,
        typer.Argument(help="A kind: tune problem file: the page opens with it loaded."),
    ] = None,
    host: Annotated[
        str, typer.Option(help="Interface to bind; another than loopback prints a warning.")
    ] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="TCP port (0: any free one).")] = 8000,
    open_browser: Annotated[
        bool, typer.Option("--open", help="Open the page in the default browser.")
    ] = False,
    debug: Debug = False,
):
    """A local page: drop a resonance measurement, pick the firmware, copy the config line.

    The same tune as ``shapedesign tune``; needs the ``web`` extra.
    """
    with guard(debug):
        if not 0 <= port <= 65535:
            raise InputError(f"--port {port}: expected 0 to 65535")
        try:
            from ..web import create_app, run
        except ImportError as exc:
            raise InputError(
                f"serve needs the web extra ({exc.name} is missing): pip install 'shapedesign[web]'"
            ) from None
        preload = None if problem is None else _preload(problem)
        try:
            run(create_app(preload), host, port, open_browser, say=lambda t: err.print(t))
        except OSError as exc:
            reason = exc.strerror or str(exc)
            raise InputError(
                f"--host {host} --port {port}: cannot listen there ({reason})"
            ) from None


def _preload(problem: Path) -> dict:
    """What the page opens with, from a ``kind: tune`` problem file (its errors name it)."""
    from .kinds import load_problem_file

    kind, spec = load_problem_file(problem)
    if kind.name != "tune":
        raise InputError(f"{problem}: a {kind.name} problem; serve opens kind: tune problems")
    return {
        "path": spec.measurement,
        "firmware": spec.firmware,
        "axis": spec.axis,
        "max_smoothing": spec.max_smoothing,
        "scv": spec.scv,
    }
