"""How a tune is shown: the comparison table, the console report, the figure's data.

Compute lives in :mod:`.core`, drawing in :func:`shapedesign.plotting.plot_tune`; this module
formats the console report and computes the curves the figure draws. It imports nothing of the
command line, which shows tunes through it.
"""

from __future__ import annotations

import textwrap

import numpy as np

from .score import vibration_curve

__all__ = ["tune_table", "print_tune", "tune_curves", "tune_figure"]

# The report fits an 80-column terminal.
_WIDTH = 80


def _bound_text(result) -> str:
    if result.max_vibrations is not None:
        return f"vibrations <= {100 * result.max_vibrations:.3g} %"
    return f"smoothing <= {result.max_smoothing:.4f} mm"


def tune_table(result):
    """A rich table within 80 columns: each candidate's figures, the answer last.

    Parameters
    ----------
    result : TuneResult
        The tune; the calibration's recommendation is marked ``*``, the answer ``>``.

    Returns
    -------
    rich.table.Table
    """
    from rich.table import Table

    rules = result.extra.get("calibration", "its calibration")
    title = (
        f"{result.firmware}: built-ins as {rules} fits them; best loadable at "
        f"{_bound_text(result)} (scv {result.scv:g} mm/s)"
    )
    table = Table(
        title=textwrap.fill(title, _WIDTH),
        width=_WIDTH,
    )
    for col in ("shaper", "Hz", "damping", "vibr %", "smooth mm", "max_accel", "n"):
        table.add_column(
            col, justify="left" if col == "shaper" else "right", no_wrap=col != "shaper"
        )
    for c in result.candidates:
        mark = " *" if c.kind == "built-in" and c.name == result.recommended else ""
        chosen = result.best is not None and c is result.best
        table.add_row(
            ("> " if chosen else "") + c.name + mark,
            "" if c.frequency is None else f"{c.frequency:.1f}",
            "" if c.damping_ratio is None else f"{c.damping_ratio:.3f}",
            f"{100 * c.vibrations:.3f}",
            f"{c.smoothing:.4f}",
            f"{c.max_accel:.0f}",
            str(c.shaper.n_impulses),
        )
    caption = "* the calibration's pick; > the answer; vibrations: worst over damping 0.075-0.15"
    if result.extra.get("note"):
        caption += f". {result.extra['note']}"
    table.caption = textwrap.fill(caption, _WIDTH)
    return table


def print_tune(result, out, err) -> None:
    """The console report of a tune: the table, the gain, the time, the config text to paste.

    A failed tune's reason goes to ``err`` as ``error: ...`` (the exit code is 1); a tune that
    succeeded with a built-in instead of the design says why as ``note: ...``.

    Parameters
    ----------
    result : TuneResult
        The tune.
    out, err : rich.console.Console
        Where the report goes, and where the reason of a failure goes.
    """
    out.print(tune_table(result))
    if "max_accel_gain" in result.extra:
        out.print(
            f"max_accel {result.max_accel:.0f} mm/s^2: {result.extra['max_accel_gain']:.3f} x "
            f"the best built-in at the same vibrations ({result.extra['reference']}, "
            f"{result.extra['reference_max_accel']:.0f} mm/s^2)",
            markup=False,
        )
    out.print(f"solve time {result.solve_time:.1f} s")
    if result.message:
        if result.success:
            out.print(f"note: {result.message}", markup=False)
        else:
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
