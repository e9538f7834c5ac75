"""The ``shapedesign tune`` run, and the tune's table and figure (from :mod:`.display`).

:func:`run_tune` is the command's glue over the ``kind: tune`` handler of the command line, so
this module imports the command line (when the run starts); the display imports nothing of it.
"""

from __future__ import annotations

from .display import print_tune, tune_figure, tune_table

__all__ = ["tune_table", "tune_figure", "run_tune"]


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
    shapedesign.cli.InputError, shapedesign.core.atomic.OutputError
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
