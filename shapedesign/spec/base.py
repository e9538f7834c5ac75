"""What every part of the problem specification shares: the cross-field error, the number types.

The models themselves derive from :class:`~shapedesign.spec.reader.ProblemModel` (unknown keys
refused, frozen, booleans never read as numbers).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

__all__ = ["FieldError", "PositiveFinite"]

#: A number > 0 that is not infinite or NaN.
PositiveFinite = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class FieldError(ValueError):
    """A cross-field check's failure, naming the field to blame (relative to the model).

    pydantic reports a model validator's error at the model itself;
    :func:`~shapedesign.spec.parse_problem` appends ``field`` so the message and
    ``ProblemError.field`` name the key the user must fix.

    Parameters
    ----------
    field : tuple
        Location of the field inside the model, e.g. ``("modes", 0, "participation")``.
    message : str
        What is wrong and what was expected.
    """

    def __init__(self, field: tuple, message: str):
        super().__init__(message)
        self.field = tuple(field)
