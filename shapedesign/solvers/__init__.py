"""The solver layer shared by shaper design and command design.

* :mod:`.program` — :class:`ConeProgram` (solver-neutral data) and :class:`Solution`;
* :mod:`.status` — :class:`SolveStatus` (one backend call) and :class:`Status` (the outcome of
  a design or a command search);
* :mod:`.registry` — backends found by name (:func:`get`, :func:`available`, :func:`register`):
  ``clarabel`` (:mod:`.clarabel_direct`, the default), ``cvxpy`` (:mod:`.cvxpy_backend`) and
  ``highs`` (:mod:`.highs`, linear programs only);
* :mod:`.bisection` — the smallest feasible length of a monotone family of programs.

Importing this package loads no solver; each backend imports its own on first use.
"""

from __future__ import annotations

from .bisection import bisect
from .program import ConeProgram, Solution
from .registry import available, get, register, solves_cones
from .status import SolveStatus, Status

__all__ = [
    "ConeProgram",
    "Solution",
    "SolveStatus",
    "Status",
    "register",
    "get",
    "available",
    "solves_cones",
    "bisect",
]
