"""Clarabel called directly on the cone program (the default backend).

Clarabel (Goulden, Goulart & Chen 2024) solves ``min 1/2 x'Px + q'x  s.t.  Ax + s = b,
s in K`` with ``K`` a product of zero, non-negative and second-order cones. The LDL
factorisation ``qdldl`` was 3-7x faster than the default on these small dense problems
(design.md §2).
"""

from __future__ import annotations

import time

import numpy as np

from .program import Solution

__all__ = ["solve", "to_clarabel"]

#: Gap and feasibility tolerance of the interior-point iteration.
TOLERANCE = 1e-10

_OPTIMAL = {"Solved", "AlmostSolved"}
_INFEASIBLE = {"PrimalInfeasible", "AlmostPrimalInfeasible"}


def to_clarabel(program):
    """Clarabel data ``(P, q, A, b, cone sizes)`` of a cone program.

    Parameters
    ----------
    program : ConeProgram
        The program.

    Returns
    -------
    P : scipy.sparse.csc_matrix, shape (n', n')
        Empty, or ``diag(0, 2 I)`` over ``n' = n + p`` variables when the objective has
        ``||L x||^2`` (``L`` of shape (p, n)): the extra variables are ``y = L x``.
    q : ndarray, shape (n',)
    A : scipy.sparse.csc_matrix, shape (m, n')
    b : ndarray, shape (m,)
    sizes : (n_zero, n_nonneg, n_soc)
        Rows of the zero cone, of the non-negative cone, and the number of 3-d cones.
    """
    from scipy import sparse

    p = program
    n = p.n_variables
    fixed = np.isfinite(p.lower) & (p.lower == p.upper)
    fix_rows = np.flatnonzero(fixed)
    # A variable with equal bounds is an equality: two opposite inequalities would leave the
    # interior-point method no interior.
    lo_rows = np.flatnonzero(np.isfinite(p.lower) & ~fixed)
    hi_rows = np.flatnonzero(np.isfinite(p.upper) & ~fixed)
    k = p.head.shape[0]
    # Cone k: s = b - A x = (head_k x + offset_k, body_k x) in SOC(3); rows interleaved
    # (head_0, body_0, head_1, body_1, ...) as Clarabel reads consecutive cones.
    soc = np.empty((k, 3, n))
    soc[:, 0, :] = -p.head
    soc[:, 1:, :] = -p.body
    soc_b = np.zeros((k, 3))
    soc_b[:, 0] = p.offset
    # One COO assembly of the stacked blocks: scipy's block stacking costs ~1 ms per call
    # whatever the size, which on small programs is most of a solve.
    A = _stack(
        [
            p.A_eq,
            _unit_rows(fix_rows, n),
            p.A_ub,
            -_unit_rows(lo_rows, n),
            _unit_rows(hi_rows, n),
            soc.reshape(3 * k, n),
        ],
        n,
    )
    b = np.concatenate(
        [p.b_eq, p.lower[fix_rows], p.b_ub, -p.lower[lo_rows], p.upper[hi_rows], soc_b.ravel()]
    )
    n_zero = p.A_eq.shape[0] + fix_rows.size
    n_nonneg = p.A_ub.shape[0] + lo_rows.size + hi_rows.size
    q = p.q.copy()
    if p.L is None:
        return sparse.csc_matrix((n, n)), q, A, b, (n_zero, n_nonneg, k)
    # ||L x||^2 through lifted variables y = L x: P = diag(0, 2 I) stays sparse, where
    # 2 L'L would be a dense n x n block in every factorisation.
    n_y = p.L.shape[0]
    lifted = sparse.hstack([sparse.csr_matrix(p.L), -sparse.identity(n_y)])
    A = sparse.vstack([lifted, sparse.hstack([A, sparse.csr_matrix((A.shape[0], n_y))])])
    b = np.concatenate([np.zeros(n_y), b])
    P = sparse.diags(np.r_[np.zeros(n), np.full(n_y, 2.0)], format="csc")
    return P, np.r_[q, np.zeros(n_y)], A.tocsc(), b, (n_zero + n_y, n_nonneg, k)


def _unit_rows(columns, n):
    """Rows of the ``n x n`` identity at ``columns``, sparse."""
    from scipy import sparse

    m = columns.size
    return sparse.coo_matrix((np.ones(m), (np.arange(m), columns)), shape=(m, n))


def _stack(blocks, n):
    """The blocks (dense arrays or scipy.sparse matrices, ``n`` columns each) stacked, CSC."""
    from scipy import sparse

    rows, cols, vals = [], [], []
    offset = 0
    for block in blocks:
        if sparse.issparse(block):
            coo = block.tocoo()
            r, c, v = coo.row, coo.col, coo.data
        else:
            block = np.asarray(block, dtype=float).reshape(-1, n)
            r, c = np.nonzero(block)
            v = block[r, c]
        rows.append(r + offset)
        cols.append(c)
        vals.append(v)
        offset += block.shape[0]
    shape = (offset, n)
    return sparse.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape
    )


def solve(program, max_iter: int = 200, **options) -> Solution:
    """Solve a :class:`~shapedesign.solvers.ConeProgram` with Clarabel.

    Parameters
    ----------
    program : ConeProgram
    max_iter : int
        Interior-point iteration limit.
    **options
        Extra :class:`clarabel.DefaultSettings` attributes (e.g. ``tol_gap_rel``). cvxpy
        expressions (``constraints``, ``objective``) need backend ``"cvxpy"``.

    Returns
    -------
    Solution
    """
    for key in ("constraints", "objective"):
        if options.pop(key, None):
            raise ValueError(f"{key} (cvxpy expressions) needs backend='cvxpy'")
    options.pop("solver", None)
    import clarabel

    start = time.perf_counter()
    P, q, A, b, (n_zero, n_nonneg, n_soc) = to_clarabel(program)
    cones = []
    if n_zero:
        cones.append(clarabel.ZeroConeT(n_zero))
    if n_nonneg:
        cones.append(clarabel.NonnegativeConeT(n_nonneg))
    cones += [clarabel.SecondOrderConeT(3)] * n_soc
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.direct_solve_method = "qdldl"
    settings.max_iter = int(max_iter)
    # Tighter than Clarabel's defaults (1e-8): off-support amplitudes then fall to ~1e-9, so
    # the support of a grid solution is unambiguous, for one or two more iterations.
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = TOLERANCE
    settings.tol_ktratio = 1e-7
    for key, value in options.items():
        if not hasattr(settings, key):
            raise ValueError(f"unknown Clarabel setting {key!r}")
        setattr(settings, key, value)
    try:
        result = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    except Exception as exc:  # a solver crash is a result, not an exception (design.md §4)
        return Solution("error", None, float("nan"), 0, time.perf_counter() - start, str(exc))
    elapsed = time.perf_counter() - start
    name = str(result.status).split(".")[-1]
    iterations = int(result.iterations)
    if name in _OPTIMAL:
        x = np.asarray(result.x, dtype=float)[: program.n_variables]
        z = np.asarray(result.z, dtype=float)
        return Solution("optimal", x, float(result.obj_val), iterations, elapsed, name, z)
    if name in _INFEASIBLE:
        # z is then Clarabel's certificate of infeasibility (A'z = 0, b'z < 0, z in K*).
        z = np.asarray(result.z, dtype=float)
        return Solution("infeasible", None, float("nan"), iterations, elapsed, name, z)
    return Solution("error", None, float("nan"), iterations, elapsed, name)
