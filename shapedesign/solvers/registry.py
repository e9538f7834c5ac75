"""Solver backends for :class:`~shapedesign.solvers.ConeProgram`, found by name.

Each backend is one function ``solve(program, **options) -> Solution`` in its own module; the
registry maps names to them. Backend modules import their solver inside the function, so
importing :mod:`shapedesign.solvers` loads no solver.
"""

from __future__ import annotations

from collections.abc import Callable

from .program import Solution

__all__ = ["register", "get", "available", "solves_cones"]

_REGISTRY: dict[str, Callable[..., Solution]] = {}
#: Backends that solve linear programs only (no second-order cones, no quadratic term).
_LINEAR_ONLY: set[str] = set()


def register(name: str, solve: Callable[..., Solution], *, cones: bool = True) -> None:
    """Make ``solve`` available as backend ``name`` (replacing any previous one).

    ``cones=False`` declares a linear-programming backend: problems with second-order cones or
    a quadratic objective are refused before any solve (:func:`solves_cones`).

    Parameters
    ----------
    name : str
        Backend name.
    solve : callable
        ``solve(program, **options) -> Solution``.
    cones : bool
        Whether the backend solves second-order cones (``False``: linear programs only).
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty string, got {name!r}")
    if not callable(solve):
        raise ValueError(f"solve must be callable, got {type(solve).__name__}")
    _REGISTRY[name] = solve
    if cones:
        _LINEAR_ONLY.discard(name)
    else:
        _LINEAR_ONLY.add(name)


def solves_cones(name: str) -> bool:
    """True unless backend ``name`` was registered as linear-programming only.

    Parameters
    ----------
    name : str
        A backend name.
    """
    return name not in _LINEAR_ONLY


def get(name: str) -> Callable[..., Solution]:
    """The solve function of backend ``name``; ``ValueError`` naming ``backend`` otherwise.

    Parameters
    ----------
    name : str
        A registered backend name.
    """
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
    register("highs", highs.solve, cones=False)


_register_builtin()
