"""The sections of a problem besides its modes: amplitude bounds, the spectrum, the design
grid's resolution, the solver and the resource budget.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from .base import PositiveFinite
from .reader import ProblemModel

__all__ = ["Bounds", "Spectrum", "Resolution", "Resources", "SolverOptions"]


class Bounds(ProblemModel):
    """Lower and upper bounds ``[min, max]`` (amplitudes or partial sums)."""

    min: float = Field(allow_inf_nan=False)
    max: float = Field(allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered(self):
        if self.min > self.max:
            raise ValueError(f"min ({self.min}) must not exceed max ({self.max})")
        return self


class Spectrum(ProblemModel):
    """Weights for ``min-weighted-vibration``: a measured spectrum (e.g. a PSD).

    Give ``frequencies`` and ``weights`` inline, or a CSV ``file`` (resolved relative to the
    problem file) with a header row; ``frequency_column`` and ``column`` name the columns (the
    layout of a printer's resonance-measurement CSV: ``freq, psd_x, psd_y, psd_z, psd_xyz``).
    """

    frequencies: list[PositiveFinite] | None = None
    weights: list[Annotated[float, Field(ge=0, allow_inf_nan=False)]] | None = None
    file: str | None = None
    column: str = "psd_xyz"
    frequency_column: str = "freq"

    @model_validator(mode="after")
    def _one_source(self):
        inline = self.frequencies is not None or self.weights is not None
        if inline == (self.file is not None):
            raise ValueError("give either frequencies and weights, or file")
        if inline:
            if self.frequencies is None or self.weights is None:
                raise ValueError("frequencies and weights must be given together")
            if len(self.frequencies) != len(self.weights):
                raise ValueError(
                    f"frequencies ({len(self.frequencies)}) and weights ({len(self.weights)}) "
                    "must have equal lengths"
                )
            if len(self.frequencies) == 0:
                raise ValueError("frequencies must not be empty")
            if not any(w > 0 for w in self.weights):
                raise ValueError("weights must not all be zero")
        return self


class Resolution(ProblemModel):
    """Design-grid resolution; ``None`` means choose automatically."""

    time_step: PositiveFinite | None = Field(
        default=None, description="Design grid spacing in s (default: shortest period / 200)"
    )
    frequency_points: Annotated[int, Field(ge=2, le=2000)] | None = Field(
        default=None, description="Constraint points across each frequency band"
    )
    damping_points: Annotated[int, Field(ge=1, le=200)] | None = Field(
        default=None, description="Constraint points across each damping range"
    )
    verify_factor: Annotated[int, Field(ge=10, le=1000)] = Field(
        default=20, description="Verifier grid density relative to the design grid (>= 10)"
    )


class Resources(ProblemModel):
    """Resource budget of one design (the designer's resource model checks it before work)."""

    memory_limit: PositiveFinite | None = Field(
        default=None,
        description="Memory budget of one design in MB (default 3072: fits a 2-core, 8 GB "
        "machine); a spec estimated above it is refused before any work",
    )


class SolverOptions(ProblemModel):
    """Which backend solves the cone program, and whether continuous times are polished."""

    backend: str = Field(default="clarabel", description="Backend name (see `shapedesign list`)")
    cvxpy_solver: str | None = Field(
        default=None, description="cvxpy solver name for backend 'cvxpy' (default CLARABEL)"
    )
    polish: bool = Field(
        default=True, description="Polish impulse times with CasADi + IPOPT (no sample_time)"
    )
