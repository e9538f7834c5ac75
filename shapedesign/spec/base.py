"""What every part of the problem specification shares: the cross-field error, the number types.

The models themselves derive from :class:`~shapedesign.spec.reader.ProblemModel` (unknown keys
refused, frozen, booleans never read as numbers).
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field

__all__ = ["FieldError", "PositiveFinite", "fraction"]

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


def fraction(value, name: str, *, zero: bool = False, one: bool = False):
    """Refuse a number outside ``(0, 1)`` with a message saying the field is a fraction.

    For a field's ``mode="before"`` validator: ``tolerance: 5`` meant 5 %, and the message
    says to write 0.05 rather than pydantic's "less than 1". Anything but a number (text, a
    boolean, ``None``) is returned unchanged, for the field's own type check.

    Parameters
    ----------
    value : object
        The raw value.
    name : str
        The field's name, for the message.
    zero, one : bool
        Whether 0 and 1 themselves are allowed.

    Returns
    -------
    object
        ``value`` unchanged.

    Raises
    ------
    ValueError
        For a number that is not finite or lies outside the interval.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return value
    v = float(value)
    inside = math.isfinite(v) and (0.0 <= v if zero else 0.0 < v) and (v <= 1.0 if one else v < 1.0)
    if inside:
        return value
    interval = (
        f"{'at least' if zero else 'greater than'} 0 and {'at most' if one else 'less than'} 1"
    )
    text = f"{name} is a fraction, {interval} (0.05 means 5 %), got {value!r}"
    if math.isfinite(v) and 1.0 < v <= 100.0:
        text += f"; for {v:g} % write {v / 100:g}"
    raise ValueError(text)
