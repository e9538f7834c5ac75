"""Solver backends for :class:`~shapedesign.solvers.ConeProgram`, found by name.

Each backend is one function ``solve(program, **options) -> Solution`` in its own module; the
registry maps names to them. Backend modules import their solver inside the function, so
importing :mod:`shapedesign.solvers` loads no solver.
"""

from __future__ import annotations

from collections.abc import Callable

from .program import Solution

__all__ = ["register", "get", "available"]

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
