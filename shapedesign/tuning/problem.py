"""``kind: tune`` problem files: a measured printer spectrum, a firmware and a smoothing bound.

Pure data, like :mod:`shapedesign.spec.command`: a pydantic model with unknown keys refused,
and a loader whose errors name the file, the field and its line (a
:class:`~shapedesign.spec.ProblemError`). :func:`solve_tune` maps the fields one by one onto
:func:`shapedesign.tuning.tune`.

Example::

    kind: tune
    name: ender3-x-kalico
    measurement: ../data/ender3_x.csv   # relative to this file
    firmware: kalico
    max_smoothing: 0.12                 # mm; optional (default: the calibration's pick's)
    scv: 5.0                            # mm/s
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, ValidationError, field_validator

from ..firmware import get_target
from ..spec.reader import ProblemError, ProblemModel, node_line, problem_error
from .core import TuneResult, tune

__all__ = ["TuneSpec", "parse_tune_problem", "solve_tune"]

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class TuneSpec(ProblemModel):
    """A printer tune: :func:`~shapedesign.tuning.tune`'s arguments as a problem file."""

    kind: Literal["tune"]
    name: str = ""
    description: str = ""
    measurement: str = Field(
        description="Resonance measurement: a Klipper PSD CSV, a raw accelerometer dump or a "
        "two-column spectrum (a path relative to the problem file)"
    )
    firmware: str = Field(description="klipper, kalico, rrf-3.5, rrf-3.6 or marlin-ft")
    axis: Literal["xyz", "x", "y", "z"] = Field(
        default="xyz", description="Spectrum series: xyz (the sum, what the calibration uses)"
    )
    max_smoothing: Positive | None = Field(
        default=None, description="Smoothing bound, mm (default: that of the calibration's pick)"
    )
    scv: Positive = Field(default=5.0, description="Square-corner velocity, mm/s")

    @field_validator("firmware")
    @classmethod
    def _known_firmware(cls, value):
        return get_target(value).name


def parse_tune_problem(data, path=None, node=None) -> TuneSpec:
    """Validate a parsed YAML mapping; :class:`ProblemError` names the field and line.

    Parameters
    ----------
    data : dict
        The parsed YAML mapping.
    path : str or Path, optional
        The file, for messages; ``measurement`` is resolved relative to its folder (to the
        working directory without one).
    node : yaml.Node, optional
        The YAML node tree, for line numbers in messages.

    Returns
    -------
    TuneSpec
        With ``measurement`` an absolute path to a file that exists.
    """
    if not isinstance(data, dict):
        raise ProblemError(f"expected a mapping, got {type(data).__name__}", path=path)
    try:
        spec = TuneSpec.model_validate(data)
    except ValidationError as exc:
        raise problem_error(exc, path, node) from None
    base = Path(path).parent if path is not None else Path.cwd()
    measurement = (base / spec.measurement).resolve()
    if not measurement.is_file():
        line = node_line(node, ("measurement",))
        message = f"no measurement file {measurement}"
        raise ProblemError(message, path=path, field="measurement", line=line)
    return spec.model_copy(update={"measurement": str(measurement)})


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
    )
