"""From a problem spec and a time grid to one solver-neutral cone program.

Once the candidate impulse times ``t_j = j dt`` are fixed, every requirement of a shaper is
linear or second-order-cone in the amplitudes (design.md §2):

* zero vibration and ``n`` zero derivatives at a nominal mode: ``sum_j A_j t_j^k e^{s t_j} = 0``
  (Singer & Seering 1990), real and imaginary parts, in the equivalent, well-conditioned
  Chebyshev form of :func:`zero_vibration_rows`;
* a tolerance over a frequency x damping box: one 3-dimensional cone
  ``||(c_k A, s_k A)|| <= Vtol`` per grid point (Singhose, Seering & Singer 1994), with the
  kernels ``(c, s)`` of :func:`shapedesign.sensitivity.vibration_kernels` -- the same numbers
  the verifier evaluates;
* amplitude bounds, partial-sum bounds and unity DC gain: linear.

The program is plain numpy data (:class:`~shapedesign.solvers.ConeProgram`); the backends in
:mod:`shapedesign.solvers` translate it for one solver each.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from ..sensitivity import vibration_kernels
from ..solvers import ConeProgram
from .partial_sums import in_partial_sums, partial_sum_rows
from .requirements import Requirements, requirements

__all__ = [
    "Requirements",
    "requirements",
    "build_program",
    "base_time_step",
    "zero_vibration_rows",
    "partial_sum_sides",
]

# Design target below the tolerance, relative: the verifier accepts 1e-6 above it, so designing
# 1e-6 below leaves the solvers' round-off (~1e-9) and the exchange loop's refinements room.
MARGIN = 1e-6

# Smallest magnitude of a last grid amplitude held away from zero, relative to the bound.
_LAST_FLOOR = 1e-3


def base_time_step(spec) -> float:
    """Design-grid spacing in seconds.

    The controller's ``sample_time`` when given (impulses then lie on its grid exactly), else
    ``resolution.time_step``, else a 200th of the shortest undamped period in the spec
    (design.md §2: finer grids cost much more than they give).

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    """
    if spec.sample_time is not None:
        return float(spec.sample_time)
    if spec.resolution.time_step is not None:
        return float(spec.resolution.time_step)
    return 1.0 / (200.0 * spec.highest_frequency)


def partial_sum_sides(req: Requirements) -> tuple[bool, bool]:
    """Whether the upper and the lower partial-sum bound can bind: ``(upper, lower)``.

    With non-negative amplitudes and unity DC gain (``sum A = 1``) every partial sum lies in
    ``[0, 1]``: an upper bound ``>= 1`` or a lower bound ``<= 0`` is implied by the other
    constraints, and leaving its rows out changes no solution (it only removes ``N^2 / 2``
    non-zeros from every solve).

    Parameters
    ----------
    req : Requirements
        The problem's numbers: constraint points, zero-vibration modes, bounds.
    """
    if req.partial_sum_bounds is None:
        return False, False
    p_lo, p_hi = req.partial_sum_bounds
    if not req.positive:
        return True, True
    return bool(p_hi < 1.0), bool(p_lo > 0.0)


def zero_vibration_rows(times, frequency, damping_ratio, derivatives, end_time=None):
    """Coefficient rows of the zero-vibration (and derivative) conditions.

    Row ``k`` holds the coefficients of ``A`` in ``sum_j A_j T_k(u_j) K_j``, with ``K_j`` the
    vibration kernel at the nominal mode (:func:`shapedesign.sensitivity.vibration_kernels`,
    normalised at the grid's end ``t_N``), ``T_k`` the Chebyshev polynomial of degree ``k``
    and ``u_j = 2 t_j / t_N - 1`` (no ``N x N`` identity is pushed through the moments).
    ``T_0 .. T_n`` span the same polynomials as ``t^0 .. t^n``, so the rows vanish exactly
    when the moments ``M_k`` of :func:`shapedesign.sensitivity.mode_moments` do (and since
    every ``(t/t_N)^k`` is a combination of the ``T_k`` with coefficients summing to at most 1,
    ``|M_k|`` never exceeds the largest row residual). The monomial rows themselves become
    nearly parallel as ``k`` grows (a Vandermonde matrix): at 7-8 derivatives a solver's
    round-off on them let grids shorter than the ``(n + 1) / 2`` periods of ZVD^n pass as
    feasible, and the extracted shaper missed the verifier's 1e-6 limit. The Chebyshev rows
    stay of order one and well apart.

    ``end_time`` (s, default ``max(times)``) is the ``t_N`` of the scaling: the grid's end when
    ``times`` are some of its slots.

    Parameters
    ----------
    times : array_like, shape (n,)
        Impulse (grid) times, s.
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    derivatives : int
        Highest derivative order.
    end_time : float, optional
        The ``t_N`` of the scaling; default ``max(times)``.

    Returns
    -------
    ndarray, shape (2 (derivatives + 1), n)
        Real parts, then imaginary parts.
    """
    t = np.asarray(times, dtype=float)
    t_end = float(t.max()) if t.size else 1.0
    t_end = t_end if end_time is None else float(end_time)
    c, s = vibration_kernels(t, float(frequency), float(damping_ratio), t_end)
    u = 2.0 * t / (t_end if t_end > 0 else 1.0) - 1.0
    basis = np.polynomial.chebyshev.chebvander(u, int(derivatives)).T
    return np.vstack([basis * c, basis * s])


def build_program(
    req: Requirements,
    n_steps: int,
    dt: float,
    kind: str,
    last_sign: int = 0,
    zero_mask=None,
    cumulative: bool = False,
    columns=None,
):
    """Build the cone program for the grid ``t_j = j dt``, ``j = 0..n_steps``.

    Parameters
    ----------
    req : Requirements
    n_steps : int
        Grid length ``N`` (``N + 1`` candidate impulses).
    dt : float
        Grid spacing, seconds.
    kind : {"minimax", "sparse", "weighted"}
        ``"minimax"``: minimise the level ``v`` with ``V_k <= v * scale_k`` at every band point
        (the time-optimal search's oracle: feasible iff ``v* <= 1``; design.md §2).
        ``"sparse"``: no band; minimise the time-weighted magnitude ``sum_j (t_j / t_N) |A_j|``
        so the solution is a vertex with few, early impulses rather than an interior point.
        ``"weighted"``: minimise ``sum_k w_k V_k^2`` over the spectrum with the band as hard
        limits.
    last_sign : {0, 1, -1}
        Keep the last grid amplitude away from zero with this sign, so that the grid's end is
        the shaper's last impulse (the damped-normalisation pitfall of design.md §2).
    zero_mask : array_like of bool, shape (N + 1,), optional
        Grid amplitudes fixed to zero (a re-solve on the support of an earlier solution).
    cumulative : bool
        When partial-sum bounds can bind (:func:`partial_sum_sides`), make the leading
        variables the partial sums ``P_j`` (so ``A = D P`` with ``D`` the bidiagonal
        difference): the partial-sum bounds become simple bounds and the amplitude bounds
        two-non-zero rows, where in the amplitudes they are dense lower-triangular rows
        (``N^2 / 2`` non-zeros each side, which make a fine-grid solve cost seconds to minutes).
        Leave it off when callers address the amplitudes as ``x[:N + 1]`` (cvxpy callables).
    columns : array_like of int, optional
        Grid indices (increasing, within ``0..N``) of the amplitude variables: the program
        over those slots only, the others held at zero (a restricted master of column
        generation, :class:`~shapedesign.design.search.GridSolver`). The grid's end stays
        ``N dt``; ``zero_mask`` is still over the whole grid; ``last_sign`` applies when the
        last slot ``N`` is a column. Not with ``cumulative``.

    Returns
    -------
    ConeProgram
    """
    n_steps = int(n_steps)
    times = np.arange(n_steps + 1) * float(dt)
    t_end = float(times[-1])
    if columns is not None:
        times, zero_mask, last_sign = _restrict(times, columns, zero_mask, last_sign)
        cumulative = False
    n_a = times.size
    n, index = _variables(kind, n_a, signed=not req.positive)
    A_eq, b_eq = _equalities(req, times, t_end, n)
    lower, upper = _bounds(req, n, n_a, zero_mask, last_sign)
    upper_sums, lower_sums = partial_sum_sides(req)
    cumulative = bool(cumulative and (upper_sums or lower_sums) and n_a > 1)
    ub_rows, ub_rhs = [], []
    if (upper_sums or lower_sums) and n_a > 1 and not cumulative:
        _add_partial_sum_rows(req, n_a, upper_sums, lower_sums, ub_rows, ub_rhs)
    q, L = _objective(req, kind, times, t_end, n, index, lower, ub_rows, ub_rhs)
    if ub_rows:
        A_ub = sparse.vstack([_widen(r, n) for r in ub_rows], format="csr")
        b_ub = np.concatenate(ub_rhs)
    else:
        A_ub, b_ub = sparse.csr_matrix((0, n)), np.zeros(0)
    cones = _cones(req, times, t_end, kind, n, index)  # (head, offset, body)
    # In the order of ConeProgram's fields: objective, equalities, inequalities, bounds, cones.
    program = ConeProgram(
        q, A_eq, b_eq, A_ub, b_ub, lower, upper, *cones, times=times, L=L, index=index, kind=kind
    )
    return in_partial_sums(program, req) if cumulative else program


def _restrict(times, columns, zero_mask, last_sign):
    """The grid times, zero mask and last-amplitude sign of a program over ``columns`` only.

    ``last_sign`` applies only when the grid's last slot is a column.
    """
    columns = np.asarray(columns, dtype=int)
    if zero_mask is not None:
        zero_mask = np.asarray(zero_mask, dtype=bool)[columns]
    if columns[-1] != times.size - 1:
        last_sign = 0
    return times[columns], zero_mask, last_sign


def _variables(kind, n_a, signed):
    """``(n, index)``: the variable count and where the extra variables sit after the ``n_a``
    amplitudes (the level ``v`` of a minimax program, the magnitudes ``u`` of a signed sparse
    one)."""
    n = n_a
    index = {}
    if kind == "minimax":
        index["v"] = n
        n += 1
    elif kind == "sparse" and signed:
        index["u"] = slice(n, n + n_a)
        n += n_a
    if kind not in ("minimax", "sparse", "weighted"):
        raise ValueError(f"kind must be 'minimax', 'sparse' or 'weighted', got {kind!r}")
    return n, index


def _widen(mat, n):
    """A sparse block over the amplitudes (or the leading columns), widened to ``n``."""
    mat = sparse.csr_matrix(mat)
    return sparse.hstack([mat, sparse.csr_matrix((mat.shape[0], n - mat.shape[1]))])


def _equalities(req, times, t_end, n):
    """``(A_eq, b_eq)``: unity DC gain and zero vibration (+ derivatives) at each nominal mode."""
    eq_rows = [np.ones((1, times.size))]
    for f0, z0, nd in req.zero_modes:
        eq_rows.append(zero_vibration_rows(times, f0, z0, nd, t_end))
    A_eq = _widen(np.vstack(eq_rows), n).tocsr()
    b_eq = np.zeros(A_eq.shape[0])
    b_eq[0] = 1.0
    return A_eq, b_eq


def _bounds(req, n, n_a, zero_mask, last_sign):
    """``(lower, upper)`` of every variable: the amplitude bounds, the slots held at zero and
    the last amplitude held away from zero with ``last_sign``; the others free."""
    lower = np.full(n, -np.inf)
    upper = np.full(n, np.inf)
    lower[:n_a], upper[:n_a] = req.amplitude_bounds
    if zero_mask is not None:
        mask = np.asarray(zero_mask, dtype=bool)
        lower[:n_a][mask] = 0.0
        upper[:n_a][mask] = 0.0
    if last_sign > 0:
        lower[n_a - 1] = max(lower[n_a - 1], _LAST_FLOOR * req.amplitude_bounds[1])
    elif last_sign < 0:
        upper[n_a - 1] = min(upper[n_a - 1], _LAST_FLOOR * req.amplitude_bounds[0])
    return lower, upper


def _add_partial_sum_rows(req, n_a, upper_sums, lower_sums, ub_rows, ub_rhs):
    """Append the partial-sum bounds as rows over the amplitudes to ``ub_rows`` / ``ub_rhs``.

    Lower-triangular rows: ``N^2 / 2`` non-zeros each side, which dominate the factorisation on
    a fine grid -- hence only the sides that can bind, and the partial-sum variables
    (``cumulative``) wherever the caller allows them.
    """
    tri = partial_sum_rows(n_a)
    p_lo, p_hi = req.partial_sum_bounds
    if upper_sums:
        ub_rows.append(tri)
        ub_rhs.append(np.full(n_a - 1, p_hi))
    if lower_sums:
        ub_rows.append(-tri)
        ub_rhs.append(np.full(n_a - 1, -p_lo))


def _objective(req, kind, times, t_end, n, index, lower, ub_rows, ub_rhs):
    """``(q, L)``: the linear objective and the weighted-vibration factor (or ``None``).

    A signed sparse program appends ``u >= |A|`` to ``ub_rows`` / ``ub_rhs``; the level and the
    magnitudes get their lower bound 0 in ``lower``.
    """
    n_a = times.size
    q = np.zeros(n)
    L = None
    if kind == "minimax":
        q[index["v"]] = 1.0
        lower[index["v"]] = 0.0
    elif kind == "sparse":
        weight = times / t_end if t_end > 0 else np.zeros(n_a)
        if "u" in index:
            u = index["u"]
            q[u] = weight
            lower[u] = 0.0
            eye = sparse.identity(n_a, format="csr")
            # u >= A and u >= -A
            ub_rows += [sparse.hstack([eye, -eye]), sparse.hstack([-eye, -eye])]
            ub_rhs += [np.zeros(n_a), np.zeros(n_a)]
        else:
            q[:n_a] = weight
    else:
        c, s = vibration_kernels(times, req.weights_frequency, 0.0, t_end)
        root = np.sqrt(req.weights)[:, None]
        L = np.zeros((2 * root.size, n))
        L[:, :n_a] = np.vstack([root * c, root * s])
    return q, L


def _cones(req, times, t_end, kind, n, index):
    """``(head, offset, body)``: ``||(c_k A, s_k A)|| <= v scale_k`` (minimax) or ``<= scale_k``.

    The kernel block is dense by nature (every amplitude moves every point's vibration):
    ``K x (N + 1)`` numbers each of ``c`` and ``s``, the one block that grows with both.
    """
    sel = np.ones(req.frequency.size, dtype=bool) if kind == "minimax" else req.hard
    f, z, scale = req.frequency[sel], req.damping_ratio[sel], req.scale[sel]
    k, n_a = f.size, times.size
    head = np.zeros((k, n))
    offset = np.zeros(k)
    body = np.zeros((k, 2, n))
    if k:
        c, s = vibration_kernels(times, f, z, t_end)
        body[:, 0, :n_a] = c
        body[:, 1, :n_a] = s
        if kind == "minimax":
            head[:, index["v"]] = scale
        else:
            offset[:] = scale * (1.0 - MARGIN)
    return head, offset, body
