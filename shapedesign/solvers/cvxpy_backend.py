"""cvxpy backend: the cone program as a cvxpy problem, solved by any installed cvxpy solver.

It is also the Python API's way to custom specs: ``constraints`` and ``objective`` are callables
that receive the cvxpy amplitude :class:`cvxpy.Variable` (shape ``(N + 1,)``, on the grid
``times``) and return cvxpy constraints or an expression to add to the objective::

    sd.design(spec, backend="cvxpy", constraints=[lambda a: a[0] <= 0.3])

A callable that takes two arguments is also given the grid times (numpy, seconds).
"""

from __future__ import annotations

import inspect
import time
import warnings

import numpy as np

from .program import Solution

__all__ = ["solve", "to_cvxpy"]


def _call(fn, amplitudes, times):
    try:
        n_args = len(inspect.signature(fn).parameters)
    except (TypeError, ValueError):
        n_args = 1
    return fn(amplitudes, times) if n_args >= 2 else fn(amplitudes)


def _as_list(value):
    if value is None:
        return []
    if callable(value):
        return [value]
    return list(value)


def to_cvxpy(program, constraints=None, objective=None):
    """cvxpy ``(problem, x)`` of a cone program, with optional user callables.

    Parameters
    ----------
    program : ConeProgram
    constraints : callable or sequence of callables, optional
        Each maps the amplitude variable (and optionally the grid times) to a cvxpy constraint
        or a list of them.
    objective : callable or sequence of callables, optional
        Each maps the amplitude variable to a scalar cvxpy expression added to the objective.
    """
    import cvxpy as cp

    p = program
    n = p.n_variables
    x = cp.Variable(n)
    amps = x[: p.n_amplitudes]
    cons = []
    if p.A_eq.shape[0]:
        cons.append(p.A_eq @ x == p.b_eq)
    if p.A_ub.shape[0]:
        cons.append(p.A_ub @ x <= p.b_ub)
    lo = np.flatnonzero(np.isfinite(p.lower))
    hi = np.flatnonzero(np.isfinite(p.upper))
    if lo.size:
        cons.append(x[lo] >= p.lower[lo])
    if hi.size:
        cons.append(x[hi] <= p.upper[hi])
    if p.head.shape[0]:
        body = np.vstack([p.body[:, 0, :], p.body[:, 1, :]])
        k = p.head.shape[0]
        stacked = cp.reshape(body @ x, (2, k), order="C")
        cons.append(cp.SOC(p.head @ x + p.offset, stacked, axis=0))
    for fn in _as_list(constraints):
        out = _call(fn, amps, p.times)
        cons += out if isinstance(out, (list, tuple)) else [out]
    expr = p.q @ x
    if p.L is not None:
        expr = expr + cp.sum_squares(p.L @ x)
    for fn in _as_list(objective):
        expr = expr + _call(fn, amps, p.times)
    return cp.Problem(cp.Minimize(expr), cons), x


def solve(program, solver=None, constraints=None, objective=None, **options) -> Solution:
    """Solve a cone program with cvxpy.

    Parameters
    ----------
    program : ConeProgram
    solver : str, optional
        Any installed cvxpy solver (``cvxpy.installed_solvers()``); default ``"CLARABEL"``.
    constraints, objective : callables, optional
        User additions, see :func:`to_cvxpy`.
    **options
        Passed to :meth:`cvxpy.Problem.solve`.

    Returns
    -------
    Solution
        The objective includes any user terms.
    """
    import cvxpy as cp

    start = time.perf_counter()
    name = (solver or "CLARABEL").upper()
    if name not in cp.installed_solvers():
        raise ValueError(f"solver must be one of {cp.installed_solvers()}, got {solver!r}")
    problem, x = to_cvxpy(program, constraints, objective)
    if name == "CLARABEL":
        from .clarabel_direct import TOLERANCE

        # The same accuracy as the direct backend, so both agree to well below 1e-6.
        for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
            options.setdefault(key, TOLERANCE)
        options.setdefault("tol_ktratio", 1e-7)
    try:
        with warnings.catch_warnings():
            # "Solution may be inaccurate" is kept as the status instead (optimal_inaccurate).
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=name, **options)
    except cp.error.SolverError as exc:
        return Solution("error", None, float("nan"), 0, time.perf_counter() - start, str(exc))
    elapsed = time.perf_counter() - start
    stats = problem.solver_stats
    iterations = int(stats.num_iters or 0) if stats is not None else 0
    status = problem.status
    if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and x.value is not None:
        value = float(problem.value)
        return Solution(
            "optimal", np.asarray(x.value, dtype=float), value, iterations, elapsed, status
        )
    kind = "infeasible" if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) else "error"
    return Solution(kind, None, float("nan"), iterations, elapsed, str(status))
