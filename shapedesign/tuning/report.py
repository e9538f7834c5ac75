"""How a tune is shown: the comparison table, the data of the figure a printer user knows.

Compute lives in :mod:`.core`, drawing in :func:`shapedesign.plotting.plot_tune`; this module
formats the console report and computes the curves the figure draws.
"""

from __future__ import annotations

import numpy as np

from .score import vibration_curve

__all__ = ["tune_table", "print_tune", "tune_curves", "tune_figure", "run_tune"]


def tune_table(result):
    """A rich table: each candidate's vibrations %, smoothing, max_accel and impulses.

    Parameters
    ----------
    result : TuneResult
        The tune; the calibration's recommendation is marked ``*``.

    Returns
    -------
    rich.table.Table
    """
    from rich.table import Table

    table = Table(
        title=f"{result.firmware}: built-ins as its calibration fits them, and the best it loads "
        f"at smoothing <= {result.max_smoothing:.4f} mm (scv {result.scv:g} mm/s)"
    )
    for col in ("shaper", "frequency", "damping", "vibrations %", "smoothing mm", "max_accel"):
        table.add_column(col, justify="left" if col == "shaper" else "right")
    table.add_column("impulses", justify="right")
    for c in result.candidates:
        mark = " *" if c.kind == "built-in" and c.name == result.recommended else ""
        table.add_row(
            c.name + mark,
            "" if c.frequency is None else f"{c.frequency:.1f}",
            "" if c.damping_ratio is None else f"{c.damping_ratio:.3f}",
            f"{100 * c.vibrations:.3f}",
            f"{c.smoothing:.4f}",
            f"{c.max_accel:.0f}",
            str(c.shaper.n_impulses),
        )
    table.caption = "* the calibration's recommendation; vibrations: worst over damping 0.075-0.15"
    return table


def print_tune(result, out, err) -> None:
    """The console report of a tune: the table, the solve time, the config text to paste.

    Parameters
    ----------
    result : TuneResult
        The tune.
    out, err : rich.console.Console
        Where the report goes, and where the reason of a failure goes.
    """
    out.print(tune_table(result))
    out.print(f"solve time {result.solve_time:.1f} s")
    if result.message:
        err.print(f"error: {result.message}", markup=False)
    if result.config:
        out.print(f"config for {result.firmware}:", markup=False)
        out.print(result.config.rstrip(), markup=False)


def tune_curves(result, n_points: int = 800):
    """Each candidate's vibration over the spectrum's band: the data :func:`tune_figure` draws.

    Parameters
    ----------
    result : TuneResult
        The tune.
    n_points : int
        Frequencies from 1 Hz to the spectrum's top bin.

    Returns
    -------
    frequencies : ndarray, shape (n_points,)
        Hz.
    curves : list of ndarray, shape (n_points,)
        One per candidate (in ``result.candidates`` order): residual vibration, worst over the
        spectrum's test damping ratios.
    """
    sp = result.spectrum
    f = np.linspace(1.0, float(sp.frequencies.max()), int(n_points))
    return f, [vibration_curve(c.shaper, f, sp.damping_ratios) for c in result.candidates]


def tune_figure(result):
    """The spectrum the calibration scores against, with each candidate's response over it.

    The curves of :func:`tune_curves` drawn by :func:`shapedesign.plotting.plot_tune`.

    Parameters
    ----------
    result : TuneResult
        The tune.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..plotting import plot_tune

    return plot_tune(result, *tune_curves(result))


def run_tune(data, firmware, max_smoothing, scv, axis, json_out, plot, out, err) -> bool:
    """The ``shapedesign tune`` command: progress on ``err``, table and config on ``out``.

    Thin glue over the ``kind: tune`` problem handler (:mod:`shapedesign.cli.kinds`), so the
    command and ``shapedesign solve`` on a tune problem file give the same report, JSON and
    figure. Outputs are checked before any work and written together or not at all.

    Parameters
    ----------
    data : str or Path
        The measurement file.
    firmware : str
        The firmware target.
    max_smoothing : float or None
        Smoothing bound, mm (``None``: that of the calibration's pick).
    scv : float
        Square-corner velocity, mm/s.
    axis : {"xyz", "x", "y", "z"}
        Spectrum series.
    json_out, plot : Path or None
        Where to write the result's JSON and the figure.
    out, err : rich.console.Console
        Where the report goes, and the progress and error lines.

    Returns
    -------
    bool
        True when the firmware can load a shaper meeting the bound (exit 0).

    Raises
    ------
    shapedesign.cli.InputError, shapedesign.atomic.OutputError
        For bad input or an output that cannot be written, naming the option (exit 2).
    """
    from ..cli.kinds import KINDS
    from ..cli.output import output_plan, plot_formats, write_result

    kind = KINDS["tune"]
    plan, to = output_plan([data], json=("--json", json_out), plot=("--plot", plot, plot_formats()))
    spec = kind.from_options(data, firmware, max_smoothing, scv, axis)
    with err.status("tuning") as status:
        result = kind.solve(spec, progress=status.update)
    print_tune(result, out, err)
    write_result(kind, result, spec, None, plan, to)
    return kind.succeeded(result)
