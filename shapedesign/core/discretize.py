"""Shapers on a controller's sample grid, as functions of the shaper.

A controller running at ``sample_time`` can only delay by whole samples, so a continuous-time
shaper's impulses must be moved onto the grid ``k * sample_time`` (:func:`discretize`) before it
shapes a sampled command (:func:`shape`). These are the function forms of
:meth:`Shaper.discretize <shapedesign.Shaper.discretize>` and
:meth:`Shaper.shape <shapedesign.Shaper.shape>`, which document the methods; this module depends
on the value type, never the other way round.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .sample_grid import DISCRETIZE_METHODS

if TYPE_CHECKING:
    import numpy as np

    from ..shaper import Shaper

__all__ = ["DISCRETIZE_METHODS", "discretize", "shape"]


def discretize(
    shaper: Shaper,
    sample_time: float,
    method: str = "linear",
    frequency: float | None = None,
    damping_ratio: float = 0.0,
) -> Shaper:
    """Move every impulse of ``shaper`` onto the sample grid ``k * sample_time``.

    Parameters
    ----------
    shaper : Shaper
        The continuous-time shaper.
    sample_time, method, frequency, damping_ratio
        As for :meth:`Shaper.discretize <shapedesign.Shaper.discretize>`: the sample period in
        seconds, ``"round"``, ``"linear"`` or ``"phase"``, and the mode a ``"phase"`` split keeps.

    Returns
    -------
    Shaper
        Aligned to the grid; impulses on the same sample are merged.
    """
    return shaper.discretize(sample_time, method, frequency, damping_ratio)


def shape(shaper: Shaper, command, sample_time: float, method: str = "linear") -> np.ndarray:
    """Convolve a sampled command with ``shaper`` (held at its last value afterwards).

    Parameters
    ----------
    shaper : Shaper
        The shaper; moved onto the sample grid with :func:`discretize` when it is not on it.
    command, sample_time, method
        As for :meth:`Shaper.shape <shapedesign.Shaper.shape>`: samples of shape ``(n,)`` or
        ``(n, n_axes)`` every ``sample_time`` seconds, and how off-grid impulses are moved.

    Returns
    -------
    ndarray, shape (n + d,) or (n + d, n_axes)
        The shaped command, ``d`` the shaper's delay in samples.
    """
    return shaper.shape(command, sample_time, method)
