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
        str,
        typer.Option(
            "--firmware",
            help="klipper, klipper-0.13, kalico, kalico-bleeding-edge, rrf-3.5, rrf-3.6 or "
            "marlin-ft.",
        ),
    ],
    max_smoothing: Annotated[
        float | None,
        typer.Option(help="Smoothing bound, mm (default: that of the calibration's pick)."),
    ] = None,
    max_vibrations: Annotated[
        float | None,
        typer.Option(
            help="Vibrations bound, a fraction (0.05 = 5 %): the least smoothing within it "
            "(the highest max_accel). Not with --max-smoothing."
        ),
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
        ok = _run_tune(data, firmware, max_smoothing, max_vibrations, scv, axis, json_out, plot)
        raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)


def _run_tune(data, firmware, max_smoothing, max_vibrations, scv, axis, json_out, plot) -> bool:
    """Thin glue over the ``kind: tune`` handler, so the command and ``shapedesign solve`` on a
    tune problem file give the same report, JSON and figure; outputs are checked before any
    work and written together or not at all. True when the firmware loads a shaper within the
    bound (exit 0)."""
    from pydantic import ValidationError

    from ..spec.reader import problem_error
    from ..tuning.display import print_tune
    from .kinds import KINDS
    from .output import plot_formats, write_result

    kind = KINDS["tune"]
    plan, to = output_plan([data], json=("--json", json_out), plot=("--plot", plot, plot_formats()))
    spec = kind.from_options(data, firmware, max_smoothing, scv, axis)
    if max_vibrations is not None:
        try:
            values = {**spec.model_dump(), "max_vibrations": max_vibrations}
            spec = type(spec).model_validate(values)
        except ValidationError as exc:
            message = problem_error(exc).message
            raise InputError(f"--max-vibrations {max_vibrations}: {message}") from None
    with err.status("tuning") as status:
        result = kind.solve(spec, progress=status.update)
    print_tune(result, out, err)
    write_result(kind, result, spec, None, plan, to)
    return kind.succeeded(result)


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
