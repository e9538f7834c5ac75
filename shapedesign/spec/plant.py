"""The plant section of a problem: a linear model (transfer function or state space) whose
lightly damped, excited modes become the problem's modes.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from .base import FieldError, PositiveFinite
from .modes import Mode
from .reader import ProblemModel

__all__ = ["TransferFunctionModel", "StateSpaceModel", "PlantModel"]

Matrix = list[list[Annotated[float, Field(allow_inf_nan=False)]]]
Coefficients = list[Annotated[float, Field(allow_inf_nan=False)]]


class TransferFunctionModel(ProblemModel):
    """A single-input single-output transfer function ``num(s) / den(s)`` (or of ``z``)."""

    num: Coefficients = Field(description="Numerator coefficients, highest power first")
    den: Coefficients = Field(description="Denominator coefficients, highest power first")

    @model_validator(mode="after")
    def _proper(self):
        den = list(self.den)
        while den and den[0] == 0:
            den.pop(0)
        if not den:
            raise FieldError(("den",), "den must have a non-zero coefficient")
        num = list(self.num)
        while num and num[0] == 0:
            num.pop(0)
        if len(num) > len(den):
            raise FieldError(("num",), "the transfer function must be proper (deg num <= deg den)")
        return self


class StateSpaceModel(ProblemModel):
    """A state-space model ``x' = A x + B u``, ``y = C x + D u`` (matrices as lists of rows)."""

    A: Matrix = Field(description="State matrix, n x n")
    B: Matrix = Field(description="Input matrix, n x m")
    C: Matrix = Field(description="Output matrix, p x n")
    D: Matrix | None = Field(default=None, description="Feedthrough, p x m (default zeros)")

    @model_validator(mode="after")
    def _shapes(self):
        n = len(self.A)
        if n == 0 or any(len(row) != n for row in self.A):
            raise FieldError(("A",), f"A must be a non-empty square matrix, got {n} rows")
        widths = {len(row) for row in self.B}
        if len(self.B) != n or len(widths) != 1 or 0 in widths:
            raise FieldError(("B",), f"B must have {n} rows of equal, non-zero length")
        if not self.C or any(len(row) != n for row in self.C):
            raise FieldError(("C",), f"C must have rows of length {n}")
        m, p = widths.pop(), len(self.C)
        if self.D is not None and (len(self.D) != p or any(len(row) != m for row in self.D)):
            raise FieldError(("D",), f"D must be {p} x {m}")
        return self


class PlantModel(ProblemModel):
    """A linear plant model; the problem's modes are derived from it (``modes_from``).

    Give ``tf`` or ``ss``; ``dt`` makes it a discrete model with that sample time. Each
    lightly damped, excited mode (the inclusion rule of :func:`shapedesign.modes_from`) becomes
    a mode with the ``tolerance`` over ``frequency * (1 -+ uncertainty)``; rigid-body modes and
    heavily damped poles are skipped.
    """

    tf: TransferFunctionModel | None = None
    ss: StateSpaceModel | None = None
    dt: PositiveFinite | None = Field(
        default=None, description="Sample time in s of a discrete model (default continuous)"
    )
    tolerance: Annotated[float, Field(gt=0, lt=1)] | None = Field(
        default=0.05, description="Residual vibration allowed over each derived mode's band"
    )
    uncertainty: Annotated[float, Field(ge=0, lt=1)] = Field(
        default=0.0, description="Relative half-width of each derived frequency band"
    )
    zero_vibration: bool = Field(default=False, description="Exact zeros at the derived modes")
    max_damping_ratio: Annotated[float, Field(ge=0, lt=1)] = Field(
        default=0.3, description="Largest damping ratio counted as lightly damped"
    )
    min_participation: Annotated[float, Field(ge=0, le=1)] = Field(
        default=0.01, description="Smallest relative step-response oscillation counted"
    )

    @model_validator(mode="after")
    def _one_model(self):
        if (self.tf is None) == (self.ss is None):
            raise ValueError("give exactly one of tf or ss")
        if self.tolerance is None and not self.zero_vibration:
            raise FieldError(("tolerance",), "tolerance: null needs zero_vibration: true")
        return self

    def system(self):
        """The model as ``scipy.signal.lti`` (or ``dlti`` with ``dt``)."""
        from scipy import signal

        if self.tf is not None:
            # Leading zeros carry no information (and scipy warns about them).
            num = list(self.tf.num)
            while len(num) > 1 and num[0] == 0:
                num.pop(0)
            args = (num, self.tf.den)
        else:
            ss = self.ss
            m, p = len(ss.B[0]), len(ss.C)
            args = (ss.A, ss.B, ss.C, ss.D if ss.D is not None else [[0.0] * m] * p)
        return signal.lti(*args) if self.dt is None else signal.dlti(*args, dt=self.dt)

    def modes(self) -> list[Mode]:
        """The spec modes derived from the model (see :func:`shapedesign.modes_from`)."""
        from ..plants.interop import modes_from

        return modes_from(
            self.system(),
            tolerance=self.tolerance,
            uncertainty=self.uncertainty,
            zero_vibration=self.zero_vibration,
            max_damping_ratio=self.max_damping_ratio,
            min_participation=self.min_participation,
        )
