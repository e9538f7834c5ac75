"""The figure of a one-parameter robustness-duration sweep
(:func:`shapedesign.batch.parameter_sweep.run_sweep`): the data is the sweep's, the drawing is
here, with matplotlib imported only when drawing.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..batch.parameter_sweep import SweepResult

__all__ = ["plot_sweep"]

# Axis label of each swept parameter, and the legend names of the library shapers.
_PARAMETER_LABELS = {
    "insensitivity": "Insensitivity I = (f_high - f_low) / f_nominal",
    "tolerance": "Vibration tolerance Vtol",
    "damping_range": "Damping-ratio range width",
    "max_duration": "Maximum shaper duration (s)",
}

_LIBRARY_LABELS = {"zvd": "ZVD", "ei": "EI", "ei2": "two-hump EI", "ei3": "three-hump EI"}


def plot_sweep(result: SweepResult, ax=None):
    """Duration (or worst vibration) against the swept parameter, library shapers overlaid.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    ax : matplotlib Axes, optional
        Axes to draw on (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.5))
    else:
        fig = ax.figure
    x, y = result.series()
    ax.plot(x, y, "o-", label="optimal design")
    failed = [v for v, p in zip(result.values, result.points, strict=True) if not p["success"]]
    if failed:
        top = float(np.max(y)) if y.size else 1.0
        ax.plot(failed, [top] * len(failed), "x", color="C3", label="infeasible / failed")
    for k, lib in enumerate(result.library):
        label = _LIBRARY_LABELS.get(lib["name"], lib["name"])
        ax.plot(lib["insensitivity"], lib["duration"], "s", color=f"C{k + 2}", label=label)
    ax.set_xlabel(_PARAMETER_LABELS[result.parameter])
    ax.set_ylabel(
        "Worst residual vibration" if result.quantity == "worst_vibration" else "Duration (s)"
    )
    ax.set_title(f"Robustness-duration tradeoff: {result.problem}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    if math.isfinite(ax.get_ylim()[0]):
        ax.set_ylim(bottom=0.0)
    return fig
