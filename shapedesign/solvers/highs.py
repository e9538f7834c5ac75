"""HiGHS (through :func:`scipy.optimize.linprog`) on cone programs that are linear programs.

A :class:`~shapedesign.solvers.ConeProgram` with no second-order cones and no
quadratic term is the LP ``min q'x  s.t.  A_eq x = b_eq, A_ub x <= b_ub, lower <= x <= upper``.
HiGHS' dual simplex (Huangfu & Hall 2018) returns a *vertex* of the feasible set, where an
interior-point method (Clarabel) returns a point in the relative interior of the optimal face.
Vertices matter to the time-optimal commands: a vertex of the rest-to-rest LP is saturated at
all but a few samples, which is what :mod:`shapedesign.command._switching` reads switch times
from.
"""

from __future__ import annotations

import time

import numpy as np

from .program import Solution

__all__ = ["solve", "linear_program", "METHODS"]

#: scipy's HiGHS methods: dual simplex (vertices, the default), interior point, automatic.
METHODS = ("highs-ds", "highs-ipm", "highs")

# linprog's status codes (scipy.optimize.OptimizeResult.status).
_INFEASIBLE = 2
_UNBOUNDED = 3


def linear_program(
    q,
    A_eq=None,
    b_eq=None,
    A_ub=None,
    b_ub=None,
    lower=0.0,
    upper=np.inf,
    times=None,
    index=None,
    kind="lp",
):
    """A :class:`~shapedesign.solvers.ConeProgram` without cones: the LP
    ``min q @ x  s.t.  A_eq x = b_eq, A_ub x <= b_ub, lower <= x <= upper``.

    Parameters
    ----------
    q : array_like, shape (n,)
    A_eq, A_ub : array_like, shape (m, n), optional
        Missing or ``None``: no rows.
    b_eq, b_ub : array_like, shape (m,), optional
    lower, upper : float or array_like, shape (n,)
        Bounds, possibly infinite; default ``x >= 0``.
    times : array_like, optional
        Sample times of the leading variables (``program.amplitudes``); default ``0..n-1``.
    index : dict, optional
        Positions of variable groups.
    kind : str

    Returns
    -------
    ConeProgram
    """
    from .program import ConeProgram

    q = np.asarray(q, dtype=float)
    n = q.size

    def rows(a, b):
        if a is None:
            return np.zeros((0, n)), np.zeros(0)
        return np.atleast_2d(np.asarray(a, dtype=float)), np.asarray(b, dtype=float).ravel()

    A_eq, b_eq = rows(A_eq, b_eq)
    A_ub, b_ub = rows(A_ub, b_ub)
    return ConeProgram(
        q=q,
        A_eq=A_eq,
        b_eq=b_eq,
        A_ub=A_ub,
        b_ub=b_ub,
        lower=np.broadcast_to(np.asarray(lower, dtype=float), (n,)).copy(),
        upper=np.broadcast_to(np.asarray(upper, dtype=float), (n,)).copy(),
        head=np.zeros((0, n)),
        offset=np.zeros(0),
        body=np.zeros((0, 2, n)),
        times=np.arange(n, dtype=float) if times is None else np.asarray(times, dtype=float),
        index=dict(index or {}),
        kind=kind,
    )


def _not_linear(program) -> str:
    """Why ``program`` is not a linear program ("" when it is)."""
    parts = []
    if program.head.shape[0]:
        parts.append(f"{program.head.shape[0]} second-order cones")
    if program.L is not None:
        parts.append("a quadratic objective term ||L x||^2")
    if not parts:
        return ""
    return (
        f"backend 'highs' solves linear programs only; this program has {' and '.join(parts)} "
        "(use backend 'clarabel' or 'cvxpy')"
    )


def solve(program, method: str = "highs-ds", time_limit: float | None = None, **options):
    """Solve a linear :class:`~shapedesign.solvers.ConeProgram` with HiGHS.

    Parameters
    ----------
    program : ConeProgram
        Must have no cones (``head`` of shape ``(0, n)``) and ``L is None``; otherwise the
        result has status ``"error"`` and says why.
    method : {"highs-ds", "highs-ipm", "highs"}
        ``linprog`` method; the dual simplex gives vertex solutions.
    time_limit : float, optional
        Seconds HiGHS may spend.
    **options
        Further :func:`scipy.optimize.linprog` HiGHS options (``presolve``,
        ``primal_feasibility_tolerance``, ...). cvxpy expressions (``constraints``,
        ``objective``) need backend ``"cvxpy"``.

    Returns
    -------
    Solution
        ``"optimal"`` with the vertex ``x`` and ``q @ x``; ``"infeasible"``; or ``"error"``
        (not a linear program, unbounded, iteration or time limit, rejected data).
    """
    for key in ("constraints", "objective"):
        if options.pop(key, None):
            raise ValueError(f"{key} (cvxpy expressions) needs backend='cvxpy'")
    options.pop("solver", None)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    reason = _not_linear(program)
    if reason:
        return Solution("error", None, float("nan"), 0, 0.0, reason)
    from scipy.optimize import linprog

    p = program
    if time_limit is not None:
        options["time_limit"] = float(time_limit)
    # linprog reads +-inf as "no bound".
    bounds = np.column_stack([p.lower, p.upper])
    has_eq, has_ub = p.A_eq.shape[0] > 0, p.A_ub.shape[0] > 0
    start = time.perf_counter()
    try:
        res = linprog(
            p.q,
            A_ub=p.A_ub if has_ub else None,
            b_ub=p.b_ub if has_ub else None,
            A_eq=p.A_eq if has_eq else None,
            b_eq=p.b_eq if has_eq else None,
            bounds=bounds,
            method=method,
            options=options or None,
        )
    except ValueError as exc:  # malformed data: a result, not an exception (design.md §4)
        return Solution(
            "error", None, float("nan"), 0, time.perf_counter() - start, f"linprog: {exc}"
        )
    elapsed = time.perf_counter() - start
    iterations = int(getattr(res, "nit", 0) or 0)
    if res.status == 0:
        x = np.asarray(res.x, dtype=float)
        return Solution("optimal", x, float(res.fun), iterations, elapsed, res.message)
    if res.status == _INFEASIBLE:
        return Solution("infeasible", None, float("nan"), iterations, elapsed, res.message)
    label = "unbounded" if res.status == _UNBOUNDED else f"HiGHS status {res.status}"
    return Solution("error", None, float("nan"), iterations, elapsed, f"{label}: {res.message}")
