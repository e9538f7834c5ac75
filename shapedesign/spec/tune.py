"""``kind: tune`` problem files: a measured printer spectrum, a firmware and a bound.

Pure data, like :mod:`shapedesign.spec.command`: a pydantic model with unknown keys refused,
and a loader whose errors name the file, the field and its line (a
:class:`~shapedesign.spec.ProblemError`). :func:`shapedesign.tuning.problem.solve_tune` maps
the fields one by one onto :func:`shapedesign.tuning.tune`.

Example::

    kind: tune
    name: ender3-x-klipper
    measurement: ../data/ender3_x.csv   # relative to this file
    firmware: klipper
    max_smoothing: 0.12                 # mm; optional (default: the calibration's pick's)
    # max_vibrations: 0.05              # or: the least smoothing at vibrations <= 5 %
    scv: 5.0                            # mm/s
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from ..firmware import get_target
from .reader import ProblemError, ProblemModel, node_line, problem_error

__all__ = ["TuneSpec", "parse_tune_problem"]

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
    firmware: str = Field(
        description="klipper, klipper-0.13, kalico, kalico-bleeding-edge, rrf-3.5, rrf-3.6 or "
        "marlin-ft"
    )
    axis: Literal["xyz", "x", "y", "z"] = Field(
        default="xyz", description="Spectrum series: xyz (the sum, what the calibration uses)"
    )
    max_smoothing: Positive | None = Field(
        default=None, description="Smoothing bound, mm (default: that of the calibration's pick)"
    )
    max_vibrations: Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False)] | None = Field(
        default=None,
        description="Vibrations bound, a fraction (0.05 = 5 %): the least smoothing within it "
        "(not with max_smoothing)",
    )
    scv: Positive = Field(default=5.0, description="Square-corner velocity, mm/s")

    @field_validator("firmware")
    @classmethod
    def _known_firmware(cls, value):
        return get_target(value).name

    @model_validator(mode="after")
    def _one_bound(self):
        if self.max_smoothing is not None and self.max_vibrations is not None:
            raise ValueError("give max_smoothing or max_vibrations, not both")
        return self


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
