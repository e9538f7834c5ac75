"""A certificate for the objective-only problems: a lower bound on the objective, and the check.

A ``min-vibration`` or ``min-weighted-vibration`` problem sets no limit on the value it
minimises, so a verifier that only measured that value would pass any shaper. This module
solves a convex relaxation of the problem itself -- its own program, built here from the
problem and the one residual-vibration kernel (:mod:`shapedesign.sensitivity`) and handed to
the solver layer (:mod:`shapedesign.solvers`, imported on first use); never the designer's
program or its claim -- and bounds from below the objective *any* shaper of the problem can
reach. :func:`shapedesign.verify.optimality.optimality_check` fails a shaper whose objective
lies more than the margin (``optimality_margin``, default 5 %) above that bound.

What the bound certifies
------------------------
Write ``T`` for ``max_duration``. The objective ``F`` is

* ``min-weighted-vibration``: the weighted mean square ``sum_k w_k V(f_k)^2`` over the spectrum
  (undamped, weights normalised to sum 1), reported as its root (the weighted RMS vibration),
  with the tolerance bands of the modes as constraints;
* ``min-vibration``: the worst ``V / s`` over the dense boxes of the band modes (``s`` the
  mode's tolerance, or 1 for a mode without one), as the designer minimises it.

The bound takes a subset of the verifier's own dense points, with ``V`` measured from ``T``
instead of from the last impulse ``t_n``; for a shaper ending at ``t_n <= T`` that is smaller
by the factor ``exp(-zeta omega (T - t_n)) <= 1`` (design.md §2), so both only lower it.

**Positive amplitudes** (``amplitudes.min >= 0``): a shaper is then a probability measure
``mu`` on ``[0, T]`` (amplitudes >= 0 summing to 1), and the relaxed problem is convex in
``mu``. Weak Lagrangian duality with the multipliers ``z`` of the problem's cone program on a
grid of ``[0, T]`` (any multipliers in the dual cone give a valid bound; the solver's make it
tight) turns every term into one linear in ``mu``: a cone ``||K_p mu|| <= v`` or ``<= tol``
contributes ``-z_p . K_p mu`` (at most ``z_p0 ||K_p mu||``), and the weighted square its tangent
at the grid solution ``a`` (a convex function lies above its tangents; Frank-Wolfe duality gap,
Jaggi, ICML 2013). A linear function of a probability measure is least at one impulse, so::

    F(mu) >= constant + min_{t in [0, T]} phi(t)

``phi`` a sum of the kernels' cosines and sines. Its minimum over the continuum is the least of
``phi`` on a fine grid of step ``h`` less ``h^2 max|phi''| / 8`` (the most a function of that
curvature dips between two samples; ``|phi''|`` is bounded term by term with ``omega^2``). So
the bound holds for every positive shaper within ``T``, whatever the number and times of its
impulses: the grid's discretisation is accounted for, not assumed small, and the grid solve
(its solver, its accuracy) only decides how tight the bound is. With a ``sample_time`` the
impulses sit on the sample grid and the minimum is over its times.

With several inputs (Pao 1999) each input's shaper is a probability measure of its own and
a mode's joint ``V`` is linear in all of them: the minimum of the linear function is the sum
of each input's least ``phi_j``, its terms weighted by the input's share of the mode.

**Signed amplitudes** on a ``sample_time`` grid: the bound is the optimum of the grid program
(amplitude bounds and partial sums per sample, ``sum A = 1``), exact up to the solver's 1e-10
tolerance. **Signed amplitudes with continuous times** have no bound: per-impulse bounds do
not bound the number of impulses, and no convex relaxation bounds what they reach; the check
then reports the objective for information and says that it is not certified.

Zero-vibration conditions (``M_k = sum A t^k exp(s t) = 0``, joint over the inputs) are
equalities of the program and their multipliers terms of ``phi``; when the grid cannot meet
them exactly the bound is computed without them. Left out of the relaxation (they can only
raise the optimum, so the bound stays a bound, but a shaper that meets them sits above it by
what they cost): for positive shapers ``amplitudes.max < 1`` and ``partial_sums``, and the
firmware and ``max_impulses`` limits (the impulse count is not convex). A problem where one
binds widens its ``optimality_margin`` (``printer_y_axis_rrf``: five impulses cost 5.6 %).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..spec import ShaperSpec
from ..spec.objective import Objective
from .checks import dense_grid, is_objective_mode
from .duality import KernelPoints, dual_bound

__all__ = [
    "GRID_SLOTS_PER_PERIOD",
    "ObjectiveBound",
    "BoundError",
    "NotCertified",
    "objective_points",
    "objective_bound",
]

#: Slots of the bound's grid over ``[0, max_duration]`` without a sample time: this many per
#: period of the highest frequency, within ``GRID_SLOTS_RANGE``. The grid only makes the bound
#: tight (on the shipped problems 100 slots leave it within 0.01 % of 400 slots' bound).
GRID_SLOTS_PER_PERIOD = 20
GRID_SLOTS_RANGE = (100, 400)
#: Longest sample grid solved as such; a longer one (positive amplitudes) uses the continuous
#: relaxation, which also bounds the shapers on it.
MAX_SAMPLE_SLOTS = 1000
# Points per mode of the minimax bound: the design grid's count times this, within the dense
# grid, at most _MAX_POINTS frequencies.
_POINT_FACTOR = 2
_MAX_POINTS = 160
# The minimax's exchange: points of the first solve, added per round, rounds.
_START_POINTS, _ADD_POINTS, _ROUNDS = 48, 32, 12
# Bounds kept per process, keyed by the problem's JSON: the designer verifies many candidates
# of one problem.
_CACHE: dict[str, ObjectiveBound] = {}
# Fields the bound does not read (the designer's limits search verifies without the firmware).
_NOT_IN_BOUND = {"name", "description", "firmware", "max_impulses", "optimality_margin"}
_NOT_IN_BOUND |= {"max_weighted_vibration", "solver", "resources"}
_CACHE_SIZE = 32


class BoundError(ValueError):
    """The bound's program could not be solved (the check then fails, saying why)."""


@dataclass(frozen=True)
class ObjectiveBound:
    """A lower bound on a problem's objective and how it was obtained.

    Attributes
    ----------
    lower : float
        The bound, in the verifier's units: the weighted RMS vibration, or the worst ``V / s``.
    grid_value : float
        The relaxed objective of the grid solution (a value some grid shaper reaches).
    kind : {"continuous", "sample grid"}
        What it bounds (see the module docstring): every positive shaper within
        ``max_duration``, or every shaper on the sample grid within it.
    slots : int
        Grid slots of the program.
    time_step : float
        Their spacing, s.
    points : int
        Spectrum frequencies or band points of the objective.
    solve_time : float
        Seconds to build, solve and certify.
    what : str
        The objective in words.
    """

    lower: float
    grid_value: float
    kind: str
    slots: int
    time_step: float
    points: int
    solve_time: float
    what: str

    def describe(self) -> str:
        """The bound's provenance in a few words, for the check's detail."""
        scope = {
            "continuous": "any positive shaper within max_duration",
            "sample grid": "any shaper on the sample grid within max_duration",
        }[self.kind]
        return (
            f"convex bound over {scope}; {self.slots} slots of {self.time_step:.3g} s, "
            f"{self.points} points"
        )


def objective_points(spec: ShaperSpec):
    """The points of the objective: ``(frequency Hz, damping ratio, scale, weights)``.

    Parameters
    ----------
    spec : ShaperSpec
        An objective-only problem.

    Returns
    -------
    frequency, damping_ratio, scale : ndarray, shape (P,)
        Weighted: the spectrum, undamped, scale 1. Minimax: a subset of each minimised mode's
        dense grid (:func:`~shapedesign.verify.checks.dense_grid`), ``scale`` its tolerance or 1.
    weights : ndarray, shape (P,) or None
        The spectrum's weights normalised to sum 1; ``None`` for the minimax.
    """
    if Objective(spec.objective).weighted:
        f = np.asarray(spec.spectrum.frequencies, dtype=float)
        w = np.asarray(spec.spectrum.weights, dtype=float)
        return f, np.zeros_like(f), np.ones_like(f), w / w.sum()
    parts = []
    for mode in spec.modes:
        if mode.has_band or is_objective_mode(mode, spec):
            f, z = _mode_points(mode, spec)
            scale = float(mode.tolerance) if mode.has_band else 1.0
            parts.append((f, z, np.full(f.size, scale)))
    f, z, s = (np.concatenate(p) for p in zip(*parts, strict=True))
    return f, z, s, None


def _input_weights(spec: ShaperSpec) -> np.ndarray:
    """Each minimax point's input weights ``w_j`` (Pao 1999), shape ``(P, inputs)``."""
    rows = [
        np.tile(spec.input_weights(i), (_mode_points(mode, spec)[0].size, 1))
        for i, mode in enumerate(spec.modes)
        if mode.has_band or is_objective_mode(mode, spec)
    ]
    return np.vstack(rows)


def _mode_points(mode, spec: ShaperSpec) -> tuple[np.ndarray, np.ndarray]:
    """A mode's bound points: an even subset of its dense grid, flattened ``(f, zeta)``."""
    freqs, zetas = dense_grid(mode, spec)
    n_f, n_z = mode.grid_counts(spec.resolution)
    freqs = _subset(freqs, min(_MAX_POINTS, _POINT_FACTOR * n_f))
    zetas = _subset(zetas, _POINT_FACTOR * n_z)
    return tuple(a.ravel() for a in np.meshgrid(freqs, zetas))


def _subset(values: np.ndarray, count: int) -> np.ndarray:
    """``count`` of ``values`` evenly spread, both ends included (all of them if fewer)."""
    if values.size <= count:
        return values
    return values[np.unique(np.linspace(0, values.size - 1, count).round().astype(int))]


def objective_bound(spec: ShaperSpec) -> ObjectiveBound:
    """The lower bound on the objective of an objective-only problem (computed once per spec).

    Parameters
    ----------
    spec : ShaperSpec
        A ``min-vibration`` (one or several inputs) or ``min-weighted-vibration`` problem.

    Returns
    -------
    ObjectiveBound

    Raises
    ------
    BoundError
        When the bound's program does not solve.
    """
    key = spec.model_dump_json(exclude=_NOT_IN_BOUND)
    bound = _CACHE.get(key)
    if bound is None:
        bound = _compute_bound(spec)
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = bound
    return bound


def _bound_grid(spec: ShaperSpec) -> tuple[np.ndarray, bool]:
    """The bound's grid times over ``[0, max_duration]`` and whether they are the sample grid."""
    t_max = float(spec.max_duration)
    if spec.sample_time is not None:
        n = int(math.floor(t_max / spec.sample_time * (1.0 + 1e-12)))
        if 1 <= n <= MAX_SAMPLE_SLOTS or (n >= 1 and spec.allows_negative):
            return spec.sample_time * np.arange(n + 1), True
    lo, hi = GRID_SLOTS_RANGE
    n = int(np.clip(math.ceil(GRID_SLOTS_PER_PERIOD * t_max * spec.highest_frequency), lo, hi))
    return np.linspace(0.0, t_max, n + 1), False


def _compute_bound(spec: ShaperSpec) -> ObjectiveBound:
    start = time.perf_counter()
    times, on_samples = _bound_grid(spec)
    positive = not spec.allows_negative
    if not (positive or on_samples):
        raise NotCertified(
            "signed amplitudes with continuous impulse times: no convex relaxation bounds "
            "them (per-impulse bounds do not bound the number of impulses)"
        )
    groups = [KernelPoints(*objective_points(spec), times)]
    weights = groups[0].weights
    if spec.inputs > 1:
        groups[0].inputs = _input_weights(spec)
    if weights is not None:
        groups += [KernelPoints(*hard, None, times) for hard in _hard_points(spec)]
    zeros = list(_zero_points(spec, times))
    groups, program, solution = _solve(groups, zeros, times, spec, positive)
    if not solution.ok and zeros:  # exact zeros out of the grid's reach: a looser bound
        zeros = []
        groups, program, solution = _solve(groups, zeros, times, spec, positive)
    if not solution.ok:
        raise BoundError(f"the bound's grid program ended {solution.status.value}")
    minimax = weights is None
    value = float(solution.objective) if minimax else math.sqrt(max(solution.objective, 0.0))
    lower = value
    if positive:
        a, dual = program.amplitudes(solution.x), solution.dual
        # Clarabel's rows: the lifted L x (weighted), then the unit sums, then the zero rows.
        first_zero = (0 if program.L is None else program.L.shape[0]) + spec.inputs
        # The scale of the between-samples allowance, floored far below the check's absolute
        # allowance (a level near 0 would ask for a needlessly fine grid).
        reference = max(value, 1e-4) if minimax else max(value * value, 1e-8)
        square = dual_bound(a, dual, groups, zeros, first_zero, on_samples, reference)
        lower = square if minimax else math.sqrt(max(square, 0.0))
    return ObjectiveBound(
        lower=max(lower, 0.0),
        grid_value=value,
        kind=("sample grid" if on_samples else "continuous"),
        slots=times.size,
        time_step=float(times[1] - times[0]) if times.size > 1 else float(times[-1]),
        points=int(groups[0].frequency.size),
        solve_time=time.perf_counter() - start,
        what=_what(minimax, groups[0].scale),
    )


class NotCertified(ValueError):
    """The problem admits no lower bound this module can certify (the check says why)."""


def _solve(groups, zeros, times, spec, positive):
    """``(groups, program, solution)``: the bound's program and its Clarabel solution.

    A minimax over many points is solved on a subset first and the worst of the others added
    until none is above the level (an exchange, as the designer's): a subset's program is a
    relaxation, so its bound is valid at every round, and the returned ``groups`` hold the
    points solved.
    """
    from ..solvers import get  # the solver layer, loaded only when a bound is needed

    full = groups[0]
    if full.weights is not None or full.size <= _START_POINTS:
        program = _program(groups, zeros, times, spec, relaxed=positive)
        return groups, program, get("clarabel")(program)
    index = _subset(np.arange(full.size), _START_POINTS)
    joint = [_joint(full, (kernel,)) for kernel in ("c", "s")]
    for _ in range(_ROUNDS):
        part = full.subset(index)
        program = _program([part], zeros, times, spec, relaxed=positive)
        solution = get("clarabel")(program)
        if not solution.ok:
            break
        a = np.asarray(solution.x)[: joint[0].shape[1]]
        v = np.hypot(joint[0] @ a, joint[1] @ a)
        level = solution.objective * (1.0 + 1e-6) + 1e-7  # below the check's allowance
        above = np.setdiff1d(np.flatnonzero(v > level), index)
        if above.size == 0:
            break
        index = np.union1d(index, above[np.argsort(-v[above])][:_ADD_POINTS])
    return [part], program, solution


def _zero_points(spec: ShaperSpec, times):
    """The zero-vibration moments ``k = 0..derivatives`` of each such mode, one point each."""
    for i, mode in enumerate(spec.modes):
        if mode.zero_vibration:
            f, z = mode.nominal
            weights = np.array([spec.input_weights(i)])
            for k in range(mode.derivatives + 1):
                yield KernelPoints(
                    np.array([f]), np.array([z]), np.ones(1), None, times, weights, power=k
                )


def _hard_points(spec: ShaperSpec):
    """``(frequency, damping ratio, tolerance)`` of each band mode, limits of the weighted
    objective: a subset of the dense grid, as :func:`objective_points`."""
    for mode in spec.modes:
        if mode.has_band:
            f, z = _mode_points(mode, spec)
            yield f, z, np.full(f.size, float(mode.tolerance))


def _what(minimax: bool, scale: np.ndarray) -> str:
    if not minimax:
        return "weighted RMS vibration"
    return "worst vibration" if np.all(scale == 1.0) else "worst V / tolerance"


def _program(groups, zeros, times, spec: ShaperSpec, relaxed: bool):
    """The grid program, a :class:`~shapedesign.solvers.ConeProgram` over ``(a, [v])``.

    Minimax (the objective's ``weights`` None): ``min v`` with ``||K_p a|| <= v`` at its
    points. Weighted: ``min sum_p w_p ||K_p a||^2`` with ``||K_q a|| <= 1`` at the band points
    (kernels divided by the tolerance). ``relaxed`` keeps only ``a >= 0, sum a = 1`` (the
    probability vectors of the continuous bound); otherwise the problem's amplitude bounds and
    partial sums hold on the grid. The equalities are each input's unit sum, then the real
    and imaginary row of each zero-vibration moment in ``zeros`` (joint over the inputs); the
    cones come last, in ``groups`` order (for the duals).
    """
    from scipy import sparse

    from ..solvers import ConeProgram

    objective, inputs = groups[0], groups[0].inputs.shape[1]
    n_a = times.size * inputs  # input j's amplitudes at [j n, (j + 1) n)
    minimax = objective.weights is None
    m = n_a + 1 if minimax else n_a
    lo, hi = (0.0, np.inf) if relaxed else (spec.amplitudes.min, spec.amplitudes.max)
    lower, upper, q = np.full(m, lo), np.full(m, hi), np.zeros(m)
    a_eq = np.zeros((inputs + 2 * len(zeros), m))
    a_eq[:inputs, :n_a] = np.kron(np.eye(inputs), np.ones(times.size))
    for i, g in enumerate(zeros):
        a_eq[inputs + 2 * i : inputs + 2 * i + 2, :n_a] = _joint(g, ("c", "s"))
    cones = groups if minimax else groups[1:]
    k = sum(g.size for g in cones)
    head, offset, body = np.zeros((k, m)), np.zeros(k), np.zeros((k, 2, m))
    if cones:
        for part, kernel in enumerate(("c", "s")):
            body[:, part, :n_a] = np.vstack([_joint(g, (kernel,)) for g in cones])
    matrix, index = None, {}
    if minimax:
        lower[n_a], upper[n_a], q[n_a], index = 0.0, np.inf, 1.0, {"v": n_a}
        head[:, n_a] = 1.0
    else:
        offset[:] = 1.0
        root = np.sqrt(objective.weights)[:, None]
        matrix = np.vstack([root * objective.c, root * objective.s])
    a_ub, b_ub = sparse.csr_matrix((0, m)), np.zeros(0)
    if not relaxed and spec.partial_sums is not None:
        tril = sparse.kron(sparse.identity(inputs), sparse.tril(np.ones((times.size,) * 2)))
        sums = sparse.hstack([tril, sparse.csr_matrix((n_a, m - n_a))])
        a_ub = sparse.vstack([sums, -sums]).tocsr()
        b_ub = np.r_[np.full(n_a, spec.partial_sums.max), np.full(n_a, -spec.partial_sums.min)]
    b_eq = np.r_[np.ones(inputs), np.zeros(2 * len(zeros))]
    return ConeProgram(
        q=q, A_eq=a_eq, b_eq=b_eq, A_ub=a_ub, b_ub=b_ub, lower=lower, upper=upper, head=head,
        offset=offset, body=body, times=np.tile(times, inputs), L=matrix, index=index,
        kind="minimax" if minimax else "weighted",
    )  # fmt: skip


def _joint(points, kernels) -> np.ndarray:
    """Rows over every input's amplitudes: each named kernel times the input's weight."""
    rows = []
    for name in kernels:
        block = getattr(points, name)  # (P, n)
        rows.append((points.inputs[:, :, None] * block[:, None, :]).reshape(block.shape[0], -1))
    return np.vstack(rows)
