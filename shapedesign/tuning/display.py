"""How a tune is shown: the comparison table, the console report, the figure's data.

Compute lives in :mod:`.core`, drawing in :func:`shapedesign.plotting.plot_tune`; this module
formats the console report and computes the curves the figure draws. It imports nothing of the
command line, which shows tunes through it.
"""

from __future__ import annotations

import numpy as np

from .score import vibration_curve

__all__ = ["tune_table", "print_tune", "tune_curves", "tune_figure"]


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
    from ..plotting.figures import plot_tune

    return plot_tune(result, *tune_curves(result))
