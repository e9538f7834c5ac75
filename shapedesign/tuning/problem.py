"""``kind: tune`` problems solved: :func:`solve_tune` maps a :class:`TuneSpec` onto :func:`tune`.

The model itself (pure data) is :mod:`shapedesign.spec.tune`; its names are re-exported here.
"""

from __future__ import annotations

from ..spec.tune import TuneSpec, parse_tune_problem
from .core import TuneResult, tune

__all__ = ["TuneSpec", "parse_tune_problem", "solve_tune"]


def solve_tune(spec: TuneSpec, progress=None) -> TuneResult:
    """Run :func:`shapedesign.tuning.tune` on the spec; returns its result.

    Parameters
    ----------
    spec : TuneSpec
        The problem.
    progress : callable, optional
        Called with a short text at each stage.

    Raises
    ------
    shapedesign.measure.MeasurementError, shapedesign.tuning.TuneError
        For a measurement that cannot be read or tuned against (a time response, a flat
        spectrum, a missing series).
    """
    return tune(
        spec.measurement,
        firmware=spec.firmware,
        max_smoothing=spec.max_smoothing,
        scv=spec.scv,
        axis=spec.axis,
        progress=progress,
        max_vibrations=spec.max_vibrations,
    )
