"""``shapedesign tune`` and ``shapedesign identify``: measurements in, a firmware's best shaper
or a problem file out (:mod:`shapedesign.tuning`, :mod:`shapedesign.measure`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import Debug, JsonOut, PlotOut, app
from .errors import EXIT_FAILED, EXIT_OK, InputError, guard
from .output import err, out

__all__ = ["tune", "identify"]


@app.command()
def tune(
    data: Annotated[Path, typer.Argument(help="Measurement: Klipper PSD CSV, raw dump, spectrum.")],
    firmware: Annotated[
        str, typer.Option("--firmware", help="klipper, kalico, rrf-3.5, rrf-3.6 or marlin-ft.")
    ],
    max_smoothing: Annotated[
        float | None,
        typer.Option(help="Smoothing bound, mm (default: that of the calibration's pick)."),
    ] = None,
    scv: Annotated[float, typer.Option(help="Square-corner velocity, mm/s.")] = 5.0,
    axis: Annotated[str, typer.Option(help="Spectrum series: xyz (the sum), x, y or z.")] = "xyz",
    json_out: JsonOut = None,
    plot: PlotOut = None,
    debug: Debug = False,
):
    """The best shaper a printer firmware can load for a measured spectrum, vs its built-ins.

    The same work as ``shapedesign solve`` on a ``kind: tune`` problem file.
    """
    with guard(debug):
        from ..tuning.report import run_tune

        ok = run_tune(data, firmware, max_smoothing, scv, axis, json_out, plot, out, err)
        raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)


@app.command()
def identify(
    data: Annotated[
        Path, typer.Argument(help="Measurement: a spectrum or a time,value ring-down.")
    ],
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write the problem YAML here.")
    ] = None,
    axis: Annotated[str, typer.Option(help="Spectrum series: xyz (the sum), x, y or z.")] = "xyz",
    debug: Debug = False,
):
    """Vibration modes of a measurement, with ranges, written as a problem ready to solve."""
    with guard(debug):
        from ..measure import MeasurementError
        from ..measure.problem import run_identify

        try:
            ok = run_identify(data, output, axis, out, err)
        except MeasurementError as exc:
            raise InputError(str(exc)) from None
        raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)
