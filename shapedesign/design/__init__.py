"""Shaper design by convex optimisation (design.md §2).

``design(spec)`` turns a :class:`~shapedesign.spec.ShaperSpec` into a cone program on a time
grid (:mod:`.formulation`), solves it with a registered backend (:mod:`shapedesign.solvers`:
Clarabel directly, or cvxpy), searches the shortest feasible grid (:mod:`.search`), merges grid
impulses (:mod:`.extract`), polishes continuous times with CasADi + IPOPT (:mod:`.polish`) and
attaches the independent verification (:mod:`shapedesign.verify`); :mod:`.runs` reads the
amplitude bounds per impulse when a grid optimum saturates runs of slots. Importing this package
loads no solver; each backend imports its own on first use.
"""

from __future__ import annotations

from .core import design
from .result import DesignResult, DesignStatus

__all__ = ["design", "DesignResult", "DesignStatus"]
