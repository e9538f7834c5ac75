"""Problem specification: pydantic models of a shaper-design problem and the YAML loader.

Pure data. Nothing here imports a solver; the designer (:mod:`shapedesign.design`) turns a
:class:`ShaperSpec` into a cone program, the verifier (:mod:`shapedesign.verify`) checks a shaper
against it. Unknown keys are rejected everywhere so a misspelt field is an error, not a default.

Frequencies are in Hz, durations and sample times in seconds (design.md §1).

The parts: :mod:`.modes` (:class:`Mode` and its :class:`Range`), :mod:`.sections` (amplitude
bounds, spectrum, resolution, solver and resource sections), :mod:`.plant` (the linear model the
modes may come from), :mod:`.problem` (:class:`ShaperSpec` and its cross-field checks) and
:mod:`.loading` (plain data and YAML files in, the JSON Schema out).
"""

from __future__ import annotations

from .base import PositiveFinite  # noqa: F401  (public beside __all__, as the types below)
from .loading import (
    load_problem,
    parse_problem,
    problem_schema,
    read_problem_yaml,
    referenced_files,
)
from .modes import Mode, Range
from .plant import Coefficients, Matrix, PlantModel, StateSpaceModel, TransferFunctionModel  # noqa: F401
from .problem import Objective, ShaperSpec  # noqa: F401
from .reader import ProblemError
from .sections import Bounds, Resolution, Resources, SolverOptions, Spectrum

__all__ = [
    "Range",
    "Mode",
    "Bounds",
    "Spectrum",
    "Resolution",
    "SolverOptions",
    "TransferFunctionModel",
    "StateSpaceModel",
    "PlantModel",
    "Resources",
    "ShaperSpec",
    "ProblemError",
    "load_problem",
    "read_problem_yaml",
    "parse_problem",
    "problem_schema",
    "referenced_files",
]
