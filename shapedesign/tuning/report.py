"""How a tune is shown: the comparison table, the figure a printer user knows, the CLI run.

Compute lives in :mod:`.core`; this module only formats and draws (matplotlib imported lazily).
"""

from __future__ import annotations

import numpy as np

from .score import vibration_curve

__all__ = ["tune_table", "tune_figure", "run_tune"]


def tune_table(result):
    """A rich table: each candidate's vibrations %, smoothing, max_accel and impulses."""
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


def tune_figure(result):
    """The spectrum the calibration scores against, with each candidate's response over it.

    Left axis: the calibration PSD (divided by ``f + 0.1``, rolled off below 10 Hz); right
    axis: each shaper's residual vibration, worst over the test damping ratios — the layout of
    Klipper's ``calibrate_shaper.py`` graph.
    """
    import matplotlib.pyplot as plt

    sp = result.spectrum
    fig, ax = plt.subplots(figsize=(10, 5.5))
    ax.plot(sp.frequencies, sp.weights, color="black", lw=2, label=f"PSD ({result.axis})")
    ax.axhline(sp.threshold, color="grey", ls=":", lw=1, label="threshold (max / 20)")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("power spectral density / (f + 0.1)")
    ax.set_xlim(0, float(sp.frequencies.max()))
    right = ax.twinx()
    f = np.linspace(1.0, float(sp.frequencies.max()), 800)
    for c in result.candidates:
        designed = c.kind == "designed"
        right.plot(
            f,
            vibration_curve(c.shaper, f, sp.damping_ratios),
            lw=2.2 if designed else 1.0,
            ls="-" if designed else "--",
            label=f"{c.name}: vibr {100 * c.vibrations:.2f} %, sm {c.smoothing:.3f}, "
            f"accel<={c.max_accel:.0f}",
        )
    right.set_ylabel("shaper vibration (worst over damping)")
    right.set_ylim(0, 1.05)
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="upper right")
    name = result.source.rsplit("/", 1)[-1] or "spectrum"
    ax.set_title(f"{name}: {result.firmware} shapers at smoothing <= {result.max_smoothing:.3f} mm")
    fig.tight_layout()
    return fig


def run_tune(data, firmware, max_smoothing, scv, axis, json_out, plot, out, err) -> bool:
    """The ``shapedesign tune`` command: progress on stderr, table and config on stdout.

    Outputs are checked before any work and written together or not at all.

    Returns
    -------
    bool
        True when the firmware can load a shaper meeting the bound (exit 0).
    """
    from ..cli.output import output_plan, plot_formats, use_agg, write_outputs
    from .core import tune

    plan, to = output_plan([data], json=("--json", json_out), plot=("--plot", plot, plot_formats()))
    with err.status("tuning") as status:
        result = tune(
            data,
            firmware=firmware,
            max_smoothing=max_smoothing,
            scv=scv,
            axis=axis,
            progress=lambda text: status.update(text),
        )
    out.print(tune_table(result))
    out.print(f"solve time {result.solve_time:.1f} s")
    if result.message:
        err.print(f"error: {result.message}", markup=False)
    if result.config:
        out.print(f"config for {result.firmware}:", markup=False)
        out.print(result.config.rstrip(), markup=False)
    figure = None
    if plot is not None:
        use_agg()
        figure = tune_figure(result)
    write_outputs(plan, (to["json"], result.to_dict() if json_out else None), (to["plot"], figure))
    return result.success
