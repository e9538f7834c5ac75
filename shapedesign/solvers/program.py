"""The solver-neutral cone program and what a backend returns.

Plain numpy data: the modelling side (:mod:`shapedesign.design.formulation`,
:mod:`shapedesign.command`) builds a :class:`ConeProgram`, a backend translates it for one
solver and returns a :class:`Solution`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .status import SolveStatus

__all__ = ["ConeProgram", "Solution"]


@dataclass
class ConeProgram:
    """A convex program in solver-neutral form::

        minimise    q @ x + ||L @ x||^2
        subject to  A_eq @ x == b_eq
                    A_ub @ x <= b_ub
                    lower <= x <= upper
                    ||body[k] @ x|| <= head[k] @ x + offset[k]      (3-dimensional cones)

    Attributes
    ----------
    q : ndarray, shape (n,)
    L : ndarray, shape (p, n) or None
    A_eq, b_eq : ndarray or scipy.sparse matrix, shape (m_eq, n); ndarray, shape (m_eq,)
    A_ub, b_ub : ndarray or scipy.sparse matrix, shape (m_ub, n); ndarray, shape (m_ub,)
        The designer's programs hold them sparse (CSR): on a fine grid their rows are a few
        non-zeros each, and a dense copy would be ``N`` times larger.
    lower, upper : ndarray, shape (n,), entries may be infinite
    head : ndarray, shape (K, n);  offset : shape (K,);  body : shape (K, 2, n)
    times : ndarray, shape (N + 1,)
        Grid times of the amplitude variables ``x[:N + 1]``, seconds.
    index : dict
        Positions of auxiliary variables, e.g. ``{"v": N + 1}`` (the minimax level) or
        ``{"u": slice(...)}`` (magnitudes of signed amplitudes).
    kind : str
        ``"minimax"``, ``"sparse"`` or ``"weighted"`` (see :func:`build_program`).
    cumulative : bool
        The leading variables are the partial sums ``P_j = sum_{i <= j} A_i`` rather than the
        amplitudes (``A_j = P_j - P_{j-1}``; see :func:`build_program`).
    """

    q: np.ndarray
    A_eq: np.ndarray
    b_eq: np.ndarray
    A_ub: np.ndarray
    b_ub: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    head: np.ndarray
    offset: np.ndarray
    body: np.ndarray
    times: np.ndarray
    L: np.ndarray | None = None
    index: dict = field(default_factory=dict)
    kind: str = "minimax"
    cumulative: bool = False

    @property
    def n_variables(self) -> int:
        return int(self.q.size)

    @property
    def n_amplitudes(self) -> int:
        return int(self.times.size)

    def amplitudes(self, x) -> np.ndarray:
        """The amplitude part of a solution vector.

        Parameters
        ----------
        x : ndarray, shape (n,)
            A solution vector.
        """
        lead = np.asarray(x, dtype=float)[: self.n_amplitudes]
        return np.diff(lead, prepend=0.0) if self.cumulative else lead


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
    dual : ndarray or None
        Multipliers of the constraints, when the backend gives them (``clarabel``: its ``z``,
        one per row of :func:`~shapedesign.solvers.clarabel_direct.to_clarabel`'s ``A``; for
        an infeasible program its certificate of infeasibility); column generation prices
        the grid slots left out of a program with them.
    """

    status: SolveStatus
    x: np.ndarray | None
    objective: float
    iterations: int
    solve_time: float
    message: str = ""
    dual: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "status", SolveStatus(self.status))

    @property
    def ok(self) -> bool:
        """True when the solve ended optimal."""
        return self.status is SolveStatus.OPTIMAL
