"""``shapedesign tune`` and ``shapedesign identify``: measurements in, a firmware's best shaper
or a problem file out (:mod:`shapedesign.tuning`, :mod:`shapedesign.measure`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import Debug, JsonOut, PlotOut, app
from .errors import EXIT_FAILED, EXIT_OK, InputError, guard
from .output import err, out, output_plan, write_outputs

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

        try:
            ok = run_identify(data, output, axis, out, err)
        except MeasurementError as exc:
            raise InputError(str(exc)) from None
        raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)


def run_identify(data, output, axis, out, err) -> bool:
    """The ``shapedesign identify`` command: table on stdout, problem YAML to ``output``.

    Parameters
    ----------
    data : str or os.PathLike
        The measurement file (:func:`shapedesign.measure.read_measurement`).
    output : str or os.PathLike or None
        Where the problem YAML goes, checked before any work and written atomically; ``None``
        prints it on ``out``.
    axis : str
        Spectrum series (``xyz``, ``x``, ``y``, ``z``).
    out, err : rich.console.Console
        Where the table (and the YAML without ``output``) and the error go.

    Returns
    -------
    bool
        ``False`` when no mode was found (nothing written), else ``True``.
    """
    from rich.table import Table

    from ..measure.problem import identify, problem_text

    plan, to = output_plan([data], output=("-o", output))
    ident = identify(data, axis)
    table = Table(title=f"{data}: {ident.method}")
    for col in ("frequency Hz", "range", "damping", "range"):
        table.add_column(col, justify="right")
    for m in ident.modes:
        table.add_row(
            f"{m.frequency:.3f}",
            f"{m.frequency_range[0]:.3f} - {m.frequency_range[1]:.3f}",
            f"{m.damping_ratio:.4f}",
            f"{m.damping_range[0]:.4f} - {m.damping_range[1]:.4f}",
        )
    out.print(table)
    if not ident.modes:
        err.print(f"error: no vibration mode found in {data}", markup=False)
        return False
    text = problem_text(ident)
    if output is None:
        out.print(text, markup=False)
    write_outputs(plan, (to["output"], text))
    return True
