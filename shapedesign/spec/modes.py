"""The modes of a problem: what the shaper must do to each vibration mode, and its band.

Frequencies in Hz, damping as the ratio ``damping_ratio``; a number or a ``{min, max}``
:class:`Range`.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field, field_validator, model_validator

from .base import FieldError, PositiveFinite, fraction
from .reader import ProblemModel
from .sections import Resolution

__all__ = ["Range", "Mode"]


class Range(ProblemModel):
    """A closed interval ``[min, max]``."""

    min: float
    max: float

    @model_validator(mode="after")
    def _ordered(self):
        if not (math.isfinite(self.min) and math.isfinite(self.max)):
            raise ValueError("min and max must be finite")
        if self.min > self.max:
            raise ValueError(f"min ({self.min}) must not exceed max ({self.max})")
        return self

    @property
    def mid(self) -> float:
        return 0.5 * (self.min + self.max)


def _as_range(value) -> tuple[float, float]:
    return (value.min, value.max) if isinstance(value, Range) else (float(value), float(value))


class Mode(ProblemModel):
    """One vibration mode and what the shaper must do to it.

    Either a vibration ``tolerance`` over the whole frequency x damping box (EI, multi-hump EI,
    specified insensitivity, damping ranges), or ``zero_vibration`` with ``derivatives`` zero
    derivatives at the nominal mode (ZV for 0, ZVD for 1, ...), or both.
    """

    frequency: PositiveFinite | Range = Field(
        description="Mode frequency in Hz: a number, or {min, max} for an uncertain band"
    )
    damping_ratio: Annotated[float, Field(ge=0, lt=1)] | Range = Field(
        default=0.0, description="Damping ratio in [0, 1): a number or {min, max}"
    )
    tolerance: Annotated[float, Field(gt=0, lt=1)] | None = Field(
        default=None, description="Largest residual vibration allowed over the box (0.05 = 5 %)"
    )
    zero_vibration: bool = Field(
        default=False, description="Exact zero residual vibration at the nominal mode"
    )
    derivatives: Annotated[int, Field(ge=0, le=8)] = Field(
        default=0, description="Number of zero derivatives at the nominal mode (1 = ZVD)"
    )
    nominal_frequency: PositiveFinite | None = Field(
        default=None, description="Nominal frequency in Hz for zero_vibration (default: mid-band)"
    )
    participation: list[Annotated[float, Field(allow_inf_nan=False)]] | None = Field(
        default=None,
        description="Modal input gains b_1..b_N, one per input (the mode's residue for each "
        "input; needed when inputs > 1)",
    )

    @field_validator("tolerance", mode="before")
    @classmethod
    def _tolerance_fraction(cls, value):
        return fraction(value, "tolerance")

    @field_validator("frequency")
    @classmethod
    def _positive_band(cls, value):
        if isinstance(value, Range) and value.min <= 0:
            raise ValueError(f"frequency min must be > 0 Hz, got {value.min}")
        return value

    @field_validator("damping_ratio")
    @classmethod
    def _damping_band(cls, value):
        if isinstance(value, Range) and not (0 <= value.min and value.max < 1):
            raise ValueError(
                f"damping_ratio range must lie in [0, 1), got [{value.min}, {value.max}]"
            )
        return value

    @model_validator(mode="after")
    def _consistent(self):
        if self.derivatives and not self.zero_vibration:
            raise FieldError(("derivatives",), "derivatives needs zero_vibration: true")
        if self.nominal_frequency is not None:
            lo, hi = self.frequency_range
            if not lo <= self.nominal_frequency <= hi:
                raise FieldError(
                    ("nominal_frequency",),
                    f"nominal_frequency must lie in the frequency band [{lo}, {hi}]",
                )
        return self

    @property
    def frequency_range(self) -> tuple[float, float]:
        """``(low, high)`` in Hz (equal for a single frequency)."""
        return _as_range(self.frequency)

    @property
    def damping_range(self) -> tuple[float, float]:
        """``(low, high)`` damping ratios (equal for a single value)."""
        return _as_range(self.damping_ratio)

    @property
    def nominal(self) -> tuple[float, float]:
        """Nominal ``(frequency in Hz, damping ratio)``: the given values or the box centre."""
        f = self.nominal_frequency
        if f is None:
            f = self.frequency.mid if isinstance(self.frequency, Range) else self.frequency
        z = self.damping_ratio.mid if isinstance(self.damping_ratio, Range) else self.damping_ratio
        return float(f), float(z)

    def grid_counts(self, resolution: Resolution | None = None) -> tuple[int, int]:
        """Constraint points ``(n_frequency, n_damping)`` of this mode's design grid.

        Defaults scale with the band's relative width (about 100 points per unit of
        ``(high - low) / high``, at least 12) and one point per 0.01 of damping range (3 to 11);
        the verifier checks ``resolution.verify_factor`` times more densely in each direction.

        Parameters
        ----------
        resolution : Resolution, optional
            Grid resolution; default ``Resolution()``.
        """
        resolution = resolution or Resolution()
        lo, hi = self.frequency_range
        z_lo, z_hi = self.damping_range
        n_f = resolution.frequency_points
        if n_f is None:
            n_f = 1 if hi == lo else int(min(200, max(12, math.ceil(100 * (hi - lo) / hi) + 8)))
        n_z = resolution.damping_points
        if n_z is None:
            n_z = 1 if z_hi == z_lo else int(min(11, max(3, math.ceil((z_hi - z_lo) / 0.01) + 1)))
        return (1 if hi == lo else n_f), (1 if z_hi == z_lo else n_z)

    @property
    def has_band(self) -> bool:
        """True when the mode carries a tolerance over its box."""
        return self.tolerance is not None
