"""The cone program over the partial sums ``P_j = sum_{i <= j} A_i`` instead of the amplitudes.

With partial-sum bounds that can bind, the program in the amplitudes carries dense
lower-triangular rows (``N^2 / 2`` non-zeros each side); over the partial sums (``A = D P``,
``D`` the bidiagonal difference) those bounds are simple bounds and the amplitude bounds rows of
two non-zeros. :func:`in_partial_sums` rewrites a built program so; :func:`partial_sum_rows`
gives the rows for a program that stays in the amplitudes.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import sparse

from ..solvers import ConeProgram

__all__ = ["partial_sum_rows", "in_partial_sums"]


def partial_sum_rows(n_a):
    """Rows ``j = 0..N-1`` of the partial sums ``P_j = sum_{i <= j} A_i``, sparse.

    Parameters
    ----------
    n_a : int
        Number of amplitudes ``N + 1``.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (N, N + 1)
    """
    rows = np.repeat(np.arange(n_a - 1), np.arange(1, n_a))
    cols = np.concatenate([np.arange(j + 1) for j in range(n_a - 1)])
    return sparse.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n_a - 1, n_a))


def _difference(n_a, n):
    """``D`` widened to ``n`` columns: ``A = D P`` on the leading ``n_a``, identity elsewhere."""
    main = np.ones(n)
    off = np.zeros(n - 1)
    off[: n_a - 1] = -1.0
    return sparse.diags([main, off], [0, -1], shape=(n, n), format="csr")


def _times_difference(mat, n_a):
    """``mat`` with its first ``n_a`` columns multiplied by ``D`` (``A = D P``).

    ``(M D)[:, j] = M[:, j] - M[:, j + 1]`` for ``j < N`` and ``M[:, N]`` for the last; dense
    arrays (also the ``(K, 2, n)`` cone bodies) in place, sparse matrices as a product.
    """
    if mat is None or not mat.shape[0]:
        return mat
    if sparse.issparse(mat):
        return (mat @ _difference(n_a, mat.shape[1])).tocsr()
    lead = mat[..., :n_a]
    lead[..., :-1] -= lead[..., 1:].copy()
    return mat


def in_partial_sums(program: ConeProgram, req) -> ConeProgram:
    """The same program over the partial sums ``P`` instead of the amplitudes ``A = D P``.

    Every row acting on the amplitudes is multiplied by ``D``; the amplitude bounds (with any
    zero mask and last-amplitude floor) become rows ``lower <= D P <= upper``, two non-zeros
    each; the partial-sum bounds become bounds on ``P_0 .. P_{N-1}`` (``P_N = 1`` is the DC
    gain row, which ``D`` turns into ``e_N``).

    Parameters
    ----------
    program : ConeProgram
        A program over the amplitudes (its dense blocks are rewritten in place).
    req : Requirements
        The problem's numbers; its ``partial_sum_bounds`` become the bounds on ``P``.
    """
    p = program
    n_a, n = p.n_amplitudes, p.n_variables
    for mat in (p.head, p.body, p.L):
        _times_difference(mat, n_a)
    q = _times_difference(p.q[None, :].copy(), n_a)[0]
    lo, hi = p.lower[:n_a], p.upper[:n_a]
    diff = _difference(n_a, n)[:n_a]
    fixed = np.isfinite(lo) & (lo == hi)
    has_lo = np.isfinite(lo) & ~fixed
    has_hi = np.isfinite(hi) & ~fixed
    A_eq = sparse.vstack([_times_difference(p.A_eq, n_a), diff[fixed]], format="csr")
    b_eq = np.concatenate([p.b_eq, lo[fixed]])
    A_ub = sparse.vstack(
        [_times_difference(p.A_ub, n_a), -diff[has_lo], diff[has_hi]], format="csr"
    )
    b_ub = np.concatenate([p.b_ub, -lo[has_lo], hi[has_hi]])
    lower, upper = p.lower.copy(), p.upper.copy()
    lower[:n_a], upper[:n_a] = -np.inf, np.inf
    lower[: n_a - 1], upper[: n_a - 1] = req.partial_sum_bounds
    return replace(
        p,
        q=q,
        A_eq=A_eq,
        b_eq=b_eq,
        A_ub=A_ub,
        b_ub=b_ub,
        lower=lower,
        upper=upper,
        cumulative=True,
    )
