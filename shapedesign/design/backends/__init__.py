"""Solver backends for :class:`~shapedesign.design.formulation.ConeProgram`, found by name.

Each backend is one function ``solve(program, **options) -> Solution`` in its own module; the
registry maps names to them. Backend modules import their solver inside the function, so
importing :mod:`shapedesign.design` loads no solver.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["Solution", "register", "get", "available"]

#: Statuses a backend may report.
STATUSES = ("optimal", "infeasible", "error")


@dataclass(frozen=True)
class Solution:
    """What a backend returns.

    Attributes
    ----------
    status : {"optimal", "infeasible", "error"}
    x : ndarray, shape (n,) or None
        Primal solution (``None`` unless optimal).
    objective : float
        Objective value (``nan`` unless optimal).
    iterations : int
    solve_time : float
        Seconds spent inside the solver call (including model building for cvxpy).
    message : str
        The solver's own status text.
    """

    status: str
    x: np.ndarray | None
    objective: float
    iterations: int
    solve_time: float
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "optimal"


_REGISTRY: dict[str, Callable[..., Solution]] = {}


def register(name: str, solve: Callable[..., Solution]) -> None:
    """Make ``solve`` available as backend ``name`` (replacing any previous one)."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty string, got {name!r}")
    if not callable(solve):
        raise ValueError(f"solve must be callable, got {type(solve).__name__}")
    _REGISTRY[name] = solve


def get(name: str) -> Callable[..., Solution]:
    """The solve function of backend ``name``; ``ValueError`` naming ``backend`` otherwise."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"backend must be one of {available()}, got {name!r}") from None


def available() -> list[str]:
    """Names of the registered backends."""
    return sorted(_REGISTRY)


def _register_builtin():
    from . import clarabel_direct, cvxpy_backend, highs

    register("clarabel", clarabel_direct.solve)
    register("cvxpy", cvxpy_backend.solve)
    # Linear programs only (no cones, no quadratic term); vertex solutions.
    register("highs", highs.solve)


_register_builtin()
