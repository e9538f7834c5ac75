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

from dataclasses import dataclass, replace

import numpy as np
from scipy import sparse

from ..objective import Objective
from ..sensitivity import vibration_kernels
from ..solvers import ConeProgram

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


@dataclass(frozen=True)
class Requirements:
    """The numeric content of a spec: constraint points, zero-vibration modes, bounds.

    Attributes
    ----------
    frequency, damping_ratio : ndarray, shape (K,)
        Band constraint points (Hz, ratio).
    scale : ndarray, shape (K,)
        Vibration limit of each point (its mode's tolerance; 1 for a mode without one, whose
        points only enter a minimax objective).
    hard : ndarray of bool, shape (K,)
        True where the point carries a tolerance (a hard limit for every objective).
    mode_index : ndarray of int, shape (K,)
        Index into ``spec.modes`` of each point.
    zero_modes : tuple of (frequency, damping_ratio, derivatives)
        Nominal modes with exact zero vibration and ``derivatives`` zero derivatives.
    amplitude_bounds, partial_sum_bounds : (float, float) or None
    weights_frequency, weights : ndarray or None
        Spectrum for ``min-weighted-vibration`` (Hz, normalised to sum 1).
    """

    frequency: np.ndarray
    damping_ratio: np.ndarray
    scale: np.ndarray
    hard: np.ndarray
    mode_index: np.ndarray
    zero_modes: tuple = ()
    amplitude_bounds: tuple = (0.0, 1.0)
    partial_sum_bounds: tuple | None = None
    weights_frequency: np.ndarray | None = None
    weights: np.ndarray | None = None

    @property
    def has_band(self) -> bool:
        return self.frequency.size > 0

    @property
    def positive(self) -> bool:
        return self.amplitude_bounds[0] >= 0.0

    def subset(self, mask) -> Requirements:
        """A copy with only the band points where ``mask`` is true.

        Parameters
        ----------
        mask : ndarray of bool, shape (K,)
            The points to keep.
        """
        mask = np.asarray(mask, dtype=bool)
        return Requirements(
            frequency=self.frequency[mask],
            damping_ratio=self.damping_ratio[mask],
            scale=self.scale[mask],
            hard=self.hard[mask],
            mode_index=self.mode_index[mask],
            zero_modes=self.zero_modes,
            amplitude_bounds=self.amplitude_bounds,
            partial_sum_bounds=self.partial_sum_bounds,
            weights_frequency=self.weights_frequency,
            weights=self.weights,
        )

    def with_points(self, points) -> Requirements:
        """A copy with extra constraint points ``[(mode_index, frequency, damping_ratio), ...]``.

        The extra points take the limit of their mode (the exchange loop's worst points).

        Parameters
        ----------
        points : list of (mode_index, frequency, damping_ratio)
            Constraint points (Hz, ratio).
        """
        if not points:
            return self
        idx = np.array([int(p[0]) for p in points])
        f = np.array([float(p[1]) for p in points])
        z = np.array([float(p[2]) for p in points])
        # Each extra point inherits the limit of an existing point of the same mode.
        first = {int(m): k for k, m in reversed(list(enumerate(self.mode_index)))}
        keep = np.array([int(m) in first for m in idx], dtype=bool)
        idx, f, z = idx[keep], f[keep], z[keep]
        src = np.array([first[int(m)] for m in idx], dtype=int)
        return Requirements(
            frequency=np.concatenate([self.frequency, f]),
            damping_ratio=np.concatenate([self.damping_ratio, z]),
            scale=np.concatenate([self.scale, self.scale[src]]),
            hard=np.concatenate([self.hard, self.hard[src]]),
            mode_index=np.concatenate([self.mode_index, idx]),
            zero_modes=self.zero_modes,
            amplitude_bounds=self.amplitude_bounds,
            partial_sum_bounds=self.partial_sum_bounds,
            weights_frequency=self.weights_frequency,
            weights=self.weights,
        )


def _mode_points(mode, resolution):
    n_f, n_z = mode.grid_counts(resolution)
    lo, hi = mode.frequency_range
    z_lo, z_hi = mode.damping_range
    f = np.linspace(lo, hi, n_f) if n_f > 1 else np.array([mode.nominal[0]])
    z = np.linspace(z_lo, z_hi, n_z) if n_z > 1 else np.array([mode.nominal[1]])
    ff, zz = np.meshgrid(f, z, indexing="ij")
    return ff.ravel(), zz.ravel()


def requirements(spec, mode_indices=None) -> Requirements:
    """Collect the numeric requirements of ``spec`` (optionally of some of its modes only).

    A mode enters the band constraints when it has a ``tolerance``, or, for the
    ``min-vibration`` objective, when it does not ask for exact zero vibration (its box is then
    what the minimax objective reduces).

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    mode_indices : sequence of int, optional
        Only these modes; default all.
    """
    indices = range(len(spec.modes)) if mode_indices is None else mode_indices
    fs, zs, scales, hards, owners, zero = [], [], [], [], [], []
    for i in indices:
        mode = spec.modes[i]
        if mode.zero_vibration:
            f0, z0 = mode.nominal
            zero.append((f0, z0, int(mode.derivatives)))
        minimax_only = Objective(spec.objective).minimax and not mode.zero_vibration
        if mode.has_band or minimax_only:
            f, z = _mode_points(mode, spec.resolution)
            fs.append(f)
            zs.append(z)
            limit = mode.tolerance if mode.has_band else 1.0
            scales.append(np.full(f.size, limit))
            hards.append(np.full(f.size, mode.has_band))
            owners.append(np.full(f.size, i))
    wf = w = None
    if Objective(spec.objective).weighted:
        # Undamped, as the verifier reports it: the spectrum carries no damping ratio.
        wf = np.asarray(spec.spectrum.frequencies, dtype=float)
        w = np.asarray(spec.spectrum.weights, dtype=float)
        w = w / w.sum()
        keep = w > 0
        wf, w = wf[keep], w[keep]

    def cat(parts, dtype=float):
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype=dtype)

    ps = spec.partial_sums
    return Requirements(
        frequency=cat(fs),
        damping_ratio=cat(zs),
        scale=cat(scales),
        hard=cat(hards, bool),
        mode_index=cat(owners, int),
        zero_modes=tuple(zero),
        amplitude_bounds=(float(spec.amplitudes.min), float(spec.amplitudes.max)),
        partial_sum_bounds=None if ps is None else (float(ps.min), float(ps.max)),
        weights_frequency=wf,
        weights=w,
    )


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
        columns = np.asarray(columns, dtype=int)
        if zero_mask is not None:
            zero_mask = np.asarray(zero_mask, dtype=bool)[columns]
        if columns[-1] != n_steps:
            last_sign = 0
        times = times[columns]
        cumulative = False
    n_a = times.size
    signed = not req.positive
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

    def pad(mat):
        """A sparse block over the amplitudes (or the leading columns), widened to ``n``."""
        mat = sparse.csr_matrix(mat)
        return sparse.hstack([mat, sparse.csr_matrix((mat.shape[0], n - mat.shape[1]))])

    # Equalities: unity DC gain and zero vibration (+ derivatives) at each nominal mode.
    eq_rows = [np.ones((1, n_a))]
    for f0, z0, nd in req.zero_modes:
        eq_rows.append(zero_vibration_rows(times, f0, z0, nd, t_end))
    A_eq = pad(np.vstack(eq_rows)).tocsr()
    b_eq = np.zeros(A_eq.shape[0])
    b_eq[0] = 1.0

    lower = np.full(n, -np.inf)
    upper = np.full(n, np.inf)
    lower[:n_a], upper[:n_a] = req.amplitude_bounds
    ub_rows, ub_rhs = [], []
    upper_sums, lower_sums = partial_sum_sides(req)
    cumulative = bool(cumulative and (upper_sums or lower_sums) and n_a > 1)
    if (upper_sums or lower_sums) and n_a > 1 and not cumulative:
        # Lower-triangular rows over the amplitudes: (N^2 / 2) non-zeros each side, which
        # dominate the factorisation on a fine grid -- hence only the sides that can bind, and
        # the partial-sum variables (cumulative) wherever the caller allows them.
        tri = _ones_lower(n_a)
        p_lo, p_hi = req.partial_sum_bounds
        if upper_sums:
            ub_rows.append(tri)
            ub_rhs.append(np.full(n_a - 1, p_hi))
        if lower_sums:
            ub_rows.append(-tri)
            ub_rhs.append(np.full(n_a - 1, -p_lo))
    if zero_mask is not None:
        mask = np.asarray(zero_mask, dtype=bool)
        lower[:n_a][mask] = 0.0
        upper[:n_a][mask] = 0.0
    if last_sign > 0:
        lower[n_a - 1] = max(lower[n_a - 1], _LAST_FLOOR * req.amplitude_bounds[1])
    elif last_sign < 0:
        upper[n_a - 1] = min(upper[n_a - 1], _LAST_FLOOR * req.amplitude_bounds[0])

    q = np.zeros(n)
    L = None
    if kind == "minimax":
        q[index["v"]] = 1.0
        lower[index["v"]] = 0.0
    elif kind == "sparse":
        weight = times / t_end if t_end > 0 else np.zeros(n_a)
        if signed:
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

    if ub_rows:
        A_ub = sparse.vstack([pad(r) for r in ub_rows], format="csr")
        b_ub = np.concatenate(ub_rhs)
    else:
        A_ub, b_ub = sparse.csr_matrix((0, n)), np.zeros(0)
    head, offset, body = _cones(req, times, t_end, kind, n, index)
    program = ConeProgram(
        q=q,
        A_eq=A_eq,
        b_eq=b_eq,
        A_ub=A_ub,
        b_ub=b_ub,
        lower=lower,
        upper=upper,
        head=head,
        offset=offset,
        body=body,
        times=times,
        L=L,
        index=index,
        kind=kind,
    )
    return _in_partial_sums(program, req) if cumulative else program


def _ones_lower(n_a):
    """Rows ``j = 0..N-1`` of the partial sums ``P_j = sum_{i <= j} A_i``, sparse."""
    rows = np.repeat(np.arange(n_a - 1), np.arange(1, n_a))
    cols = np.concatenate([np.arange(j + 1) for j in range(n_a - 1)])
    return sparse.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n_a - 1, n_a))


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


def _in_partial_sums(program: ConeProgram, req: Requirements) -> ConeProgram:
    """The same program over the partial sums ``P`` instead of the amplitudes ``A = D P``.

    Every row acting on the amplitudes is multiplied by ``D``; the amplitude bounds (with any
    zero mask and last-amplitude floor) become rows ``lower <= D P <= upper``, two non-zeros
    each; the partial-sum bounds become bounds on ``P_0 .. P_{N-1}`` (``P_N = 1`` is the DC
    gain row, which ``D`` turns into ``e_N``).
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
