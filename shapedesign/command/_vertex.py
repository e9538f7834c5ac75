"""Solving the command LPs to a vertex through the solver registry.

The switch extraction of :mod:`._switching` expects a vertex solution (bang-bang except at a few
samples). HiGHS' dual simplex returns one; an interior-point backend returns the relative
interior of the optimal face, which :func:`solve_program` moves to a vertex.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..solvers.status import Status

__all__ = ["DEFAULT_BACKEND", "LPSolution", "is_vertex", "solve_program"]

#: Backend of the grid LPs: HiGHS' dual simplex gives vertex solutions.
DEFAULT_BACKEND = "highs"

# A variable within this fraction of its bound interval is at the bound (the switch
# extraction's saturation test uses 1e-6 of u_max; Clarabel's vertices sit ~1e-9 off).
_VERTEX_TOL = 1e-7

# Relative slack on the optimal objective while moving an interior optimum to a vertex.
_FACE_SLACK = 1e-9

# Feasibility tolerance (relative) of the basic solution snapped from an interior point.
_SNAP_TOL = 1e-8


@dataclass(frozen=True)
class LPSolution:
    """Outcome of :func:`solve_program`.

    Attributes
    ----------
    status : shapedesign.solvers.Status
        ``"optimal"``, ``"infeasible"`` or ``"solver-error"``.
    x : ndarray or None
        The solution (a vertex; see :func:`solve_program`), ``None`` unless optimal.
    message : str
    objective : float
        ``q @ x`` of the program (NaN unless optimal).
    backend : str
        Registry name of the backend that solved it.
    solve_time : float
        Seconds inside the backend, summed over its solves.
    solves : int
        Backend calls: 1, or 2-3 when an interior solution was moved to a vertex.
    """

    status: Status
    x: np.ndarray | None
    message: str
    objective: float = float("nan")
    backend: str = DEFAULT_BACKEND
    solve_time: float = 0.0
    solves: int = 1

    def __post_init__(self):
        object.__setattr__(self, "status", Status(self.status))

    @property
    def feasible(self) -> bool:
        """Optimal (the LP has a solution), as :func:`shapedesign.solvers.bisect` reads it."""
        return self.status is Status.OPTIMAL


def _bound_gaps(program, x):
    """Distance of each variable to its nearer bound, relative to the bound interval (infinite
    for a free variable), and that bound."""
    lo, hi = program.lower, program.upper
    width = hi - lo
    span = np.where(np.isfinite(width), np.maximum(width, 1e-300), 1.0)
    gap_lo, gap_hi = np.abs(x - lo), np.abs(hi - x)
    nearest = np.where(gap_lo <= gap_hi, lo, hi)
    return np.minimum(gap_lo, gap_hi) / span, nearest


def _active_rows(program, x, tol):
    """Mask of the inequality rows that hold with equality (relative ``tol``)."""
    if not program.A_ub.shape[0]:
        return np.zeros(0, dtype=bool)
    slack = program.b_ub - program.A_ub @ x
    row_scale = np.abs(program.A_ub).max(axis=1) * max(1.0, float(np.abs(x).max()))
    return slack <= tol * np.maximum(row_scale, 1e-300)


def _free_and_active(program, x, tol=_VERTEX_TOL):
    """Variables strictly inside their bounds, and inequality rows that hold with equality."""
    gap, _ = _bound_gaps(program, x)
    return int(np.sum(gap > tol)), int(np.sum(_active_rows(program, x, tol)))


def is_vertex(program, x, tol: float = _VERTEX_TOL) -> bool:
    """Necessary condition for ``x`` to be a vertex of the LP's feasible set.

    At a vertex ``n`` linearly independent constraints are active, so at most
    ``m_eq + (active inequality rows)`` variables lie strictly inside their bounds. A
    simplex (HiGHS) solution passes; an interior-point solution of a problem with a
    non-trivial optimal face (Clarabel on the feasibility LP: every sample inside ``|u| <
    u_max``) does not. ``tol`` is relative to each bound interval.
    """
    free, active = _free_and_active(program, np.asarray(x, dtype=float), tol)
    return free <= program.A_eq.shape[0] + active


def _toward_bounds(program, x):
    """Linear objective whose minimiser over the optimal face is the vertex most aligned with
    ``x``: each bounded variable is weighted by its offset from the middle of its bounds (in
    half-widths), so a sample the interior point holds near a bound is pushed hard to it, and
    one it holds near the middle (around a switch) stays free to move. Weighting by the sign
    alone gives vertices that chatter (14 instead of 6 stretches for the robust floating
    oscillator)."""
    lo, hi = program.lower, program.upper
    both = np.isfinite(lo) & np.isfinite(hi)
    weight = np.zeros(x.size)
    half = 0.5 * (hi[both] - lo[both])
    weight[both] = (x[both] - 0.5 * (lo[both] + hi[both])) / np.where(half > 0, half, 1.0)
    weight[np.isfinite(lo) & ~np.isfinite(hi)] = -1.0
    weight[~np.isfinite(lo) & np.isfinite(hi)] = 1.0
    return -weight / max(1, x.size)


def _tie_break(program):
    """A fixed generic direction over the bounded variables (a lexicographic perturbation):
    on a face that is not a vertex (a symmetric program whose interior point sits at the
    middle of an edge) it picks one end."""
    rng = np.random.default_rng(0)
    bounded = np.isfinite(program.lower) | np.isfinite(program.upper)
    return rng.uniform(-1.0, 1.0, program.n_variables) * bounded / max(1, program.n_variables)


def _snap(program, x, tol=_SNAP_TOL):
    """The basic solution next to a near-vertex ``x`` (a crossover step), or ``None``.

    An interior-point method only approaches a vertex: variables with a small reduced cost stay
    visibly off their bounds. Take as basic the variables farthest from their bounds, as many
    as the rank of the equalities and active inequalities; fix the others at their nearer
    bounds and solve for the basic ones. Accepted only if it is feasible and no worse.
    """
    gap, nearest = _bound_gaps(program, x)
    active = _active_rows(program, x, tol)
    rows = np.vstack([program.A_eq, program.A_ub[active]])
    rhs = np.concatenate([program.b_eq, program.b_ub[active]])
    order = np.argsort(-gap, kind="stable")
    k = int(np.linalg.matrix_rank(rows)) if rows.size else 0
    basic, fixed = order[:k], order[k:]
    if fixed.size and not np.all(np.isfinite(nearest[fixed])):
        return None  # a variable without bounds cannot leave the basis
    out = nearest.astype(float).copy()
    if k:
        sub = rows[:, basic]
        if np.linalg.matrix_rank(sub) < k:
            return None
        out[basic] = np.linalg.lstsq(sub, rhs - rows[:, fixed] @ out[fixed], rcond=None)[0]
    size = max(1.0, float(np.abs(out).max()))
    lo, hi = program.lower, program.upper
    ok = bool(np.all(out >= lo - tol * size) and np.all(out <= hi + tol * size))
    if rows.size:
        ok = ok and np.abs(rows @ out - rhs).max() <= tol * size * max(1.0, np.abs(rows).max())
    if program.A_ub.shape[0]:
        ok = ok and bool(np.all(program.A_ub @ out <= program.b_ub + tol * size))
    level = float(program.q @ x)
    ok = ok and float(program.q @ out) <= level + _FACE_SLACK * max(1.0, abs(level))
    return np.clip(out, lo, hi) if ok else None


def _to_vertex(program, x, solve, options):
    """Move an interior optimum to a vertex of the optimal face (purification, Megiddo 1991):
    on the face ``q @ x <= q @ x* (1 + slack)`` minimise :func:`_toward_bounds` and
    :func:`_snap` to the basic solution; if that is not a vertex either, the same with a
    :func:`_tie_break` on the face reached.

    Returns
    -------
    x : ndarray
        The vertex (or the last point reached when a solve fails).
    solves : int
    seconds : float
    """
    face, solves, seconds = program, 0, 0.0
    for objective in (_toward_bounds(program, x), _tie_break(program)):
        rows, rhs = face.A_ub, face.b_ub
        if np.any(face.q != 0):
            level = float(face.q @ x)
            rows = np.vstack([rows, face.q[None, :]])
            rhs = np.concatenate([rhs, [level + _FACE_SLACK * max(1.0, abs(level))]])
        face = replace(face, q=objective, A_ub=rows, b_ub=rhs)
        again = solve(face, **options)
        solves, seconds = solves + 1, seconds + again.solve_time
        if again.status != "optimal":
            break
        x = np.asarray(again.x, dtype=float)
        snapped = _snap(program, x)
        if snapped is not None and is_vertex(program, snapped):
            return snapped, solves, seconds
        if is_vertex(program, x):
            break
    return x, solves, seconds


def solve_program(program, backend: str = DEFAULT_BACKEND, **options) -> LPSolution:
    """Solve a linear :class:`~shapedesign.solvers.ConeProgram` through the
    designer's backend registry (:func:`shapedesign.solvers.get`).

    The switch extraction expects a vertex (bang-bang except at a few samples). HiGHS' dual
    simplex returns one; an interior-point backend (``"clarabel"``, ``"cvxpy"``) returns the
    relative interior of the optimal face, so when :func:`is_vertex` fails the solution is
    moved to a vertex by one or two more solves on the optimal face (:func:`_to_vertex`).

    Parameters
    ----------
    program : ConeProgram
        No cones (``head`` of shape ``(0, n)``) and no quadratic term.
    backend : str
        Registry name; ``ValueError`` naming ``backend`` if unknown.
    **options
        Passed to the backend.

    Returns
    -------
    LPSolution
        Failures come back as a status, never as an exception.
    """
    from .. import solvers as backends

    solve = backends.get(backend)
    sol = solve(program, **options)
    spent, solves = sol.solve_time, 1
    if sol.status == "infeasible":
        return LPSolution(Status.INFEASIBLE, None, sol.message, backend=backend, solve_time=spent)
    if sol.status != "optimal":
        message = f"backend {backend!r}: {sol.status}: {sol.message}"
        return LPSolution(Status.SOLVER_ERROR, None, message, backend=backend, solve_time=spent)
    x, message = np.asarray(sol.x, dtype=float), sol.message
    if not is_vertex(program, x):
        x, more, seconds = _to_vertex(program, x, solve, options)
        solves, spent = solves + more, spent + seconds
        at_vertex = is_vertex(program, x)
        message = f"{message}; {'moved to a vertex' if at_vertex else 'not at a vertex'}"
    objective = float(program.q @ x)
    return LPSolution(Status.OPTIMAL, x, message, objective, backend, spent, solves)
