"""The multi-input grid program: every input's amplitudes in one cone program (Pao 1999).

For impulse times fixed on the grid ``t_k = k dt``, shared by all inputs, mode ``i``'s joint
vibration vector ``sum_j w_ij sum_k A_jk exp(-zeta omega (t_N - t_k)) exp(j omega_d t_k)``
(:mod:`shapedesign.verify.multi`) is linear in the amplitudes: the kernel columns of
:func:`shapedesign.sensitivity.vibration_kernels`, scaled by ``w_ij = b_ij d_j / sum |b d|``,
side by side for the inputs. :func:`build_multi_program` writes the solver-neutral
:class:`~shapedesign.solvers.ConeProgram`; :class:`MultiGridSolver` solves it with a registered
backend, with the ``GridSolver`` interface :func:`.search.shortest` bisects over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..sensitivity import vibration_kernels
from ..solvers import ConeProgram
from .formulation import (
    MARGIN,
    Requirements,
    partial_sum_sides,
    requirements,
    zero_vibration_rows,
)
from .search import GENERATION_THRESHOLD, initial_subset

__all__ = [
    "MultiRequirements",
    "multi_requirements",
    "build_multi_program",
    "MultiGridSolution",
    "MultiGridSolver",
]

# Smallest last amplitude held away from zero, relative to the amplitude bound.
_LAST_FLOOR = 1e-3


@dataclass(frozen=True)
class MultiRequirements:
    """The numeric content of a multi-input spec.

    Attributes
    ----------
    req : Requirements
        Band points, limits, zero-vibration modes and bounds, as for a single input
        (:func:`.formulation.requirements`); the bounds hold for every input.
    weights : ndarray, shape (n_modes, n_inputs)
        ``w_ij = b_ij d_j / sum_j |b_ij d_j|`` of each mode (:meth:`ShaperSpec.input_weights`).
    zero_owner : tuple of int
        Mode index of each entry of ``req.zero_modes``.
    """

    req: Requirements
    weights: np.ndarray
    zero_owner: tuple

    @property
    def n_inputs(self) -> int:
        return int(self.weights.shape[1])

    @property
    def point_weights(self) -> np.ndarray:
        """Input weights of every band point, shape (K, n_inputs)."""
        return self.weights[self.req.mode_index]

    def with_points(self, points) -> MultiRequirements:
        """A copy with extra band points ``[(mode_index, frequency, damping_ratio), ...]``.

        Parameters
        ----------
        points : list of (mode_index, frequency, damping_ratio)
            Constraint points (Hz, ratio), each taking the limit of its mode.
        """
        return replace(self, req=self.req.with_points(points))


def multi_requirements(spec) -> MultiRequirements:
    """Collect the requirements and input weights of a (multi-input) spec.

    Parameters
    ----------
    spec : ShaperSpec
        The problem (``inputs`` and each mode's ``participation``).
    """
    weights = np.array([spec.input_weights(i) for i in range(len(spec.modes))], dtype=float)
    owner = tuple(i for i, m in enumerate(spec.modes) if m.zero_vibration)
    return MultiRequirements(requirements(spec), weights, owner)


@dataclass(frozen=True)
class _Layout:
    """Where each input's amplitudes sit in the variable vector of a grid program."""

    n_inputs: int
    n_a: int  # grid slots per input, N + 1
    n: int  # all variables
    times: np.ndarray

    @property
    def n_amp(self) -> int:
        return self.n_inputs * self.n_a

    def block(self, j: int) -> slice:
        return slice(j * self.n_a, (j + 1) * self.n_a)


def build_multi_program(
    mreq: MultiRequirements,
    n_steps: int,
    dt: float,
    kind: str,
    last=None,
    zero_mask=None,
    level: float = 1.0 - MARGIN,
) -> ConeProgram:
    """The cone program of all inputs' amplitudes on the grid ``t_k = k dt``, ``k = 0..N``.

    Variables ``x = [A_1 | A_2 | ... | A_J | aux]``, each block ``N + 1`` long (the program's
    ``times`` repeat the grid once per input).

    Parameters
    ----------
    mreq : MultiRequirements
    n_steps : int
        ``N``; the longest input's shaper spans at most ``N dt``.
    dt : float
        Grid spacing, s.
    kind : {"minimax", "sparse"}
        ``"minimax"``: minimise ``v`` with every band point's ``V_k <= v Vtol_k`` (the
        time-optimal oracle, feasible iff ``v* <= 1``). ``"sparse"``: the band as hard limits,
        minimise ``sum_j sum_k (t_k / t_N) |A_jk|``: a vertex with few, early impulses on every
        input (an input without a constraint gets one impulse at 0).
    last : (int, int), optional
        ``(input, sign)``: hold that input's last grid amplitude away from zero, so the grid's
        end is the last impulse (the damped normalisation of design.md §2).
    zero_mask : array_like of bool, shape (J, N + 1), optional
        Amplitudes fixed at zero (a re-solve on the support of an earlier solution).
    level : float
        ``"sparse"`` only: the band limits are ``level Vtol_k`` (a minimax solve's level keeps
        its optimum's structure on the inputs that the band binds).
    """
    if kind not in ("minimax", "sparse"):
        raise ValueError(f"kind must be 'minimax' or 'sparse', got {kind!r}")
    req, n_in = mreq.req, mreq.n_inputs
    n_a = int(n_steps) + 1
    n_amp = n_in * n_a
    index = {}
    if kind == "minimax":
        index["v"] = n_amp
    elif not req.positive:
        index["u"] = slice(n_amp, 2 * n_amp)
    n = n_amp + (1 if kind == "minimax" else (0 if req.positive else n_amp))
    lay = _Layout(n_in, n_a, n, np.arange(n_a) * float(dt))
    A_eq, b_eq = _equalities(mreq, lay)
    lower, upper = _bounds(req, lay, zero_mask, last)
    ub_rows, ub_rhs = _partial_sum_rows(req, lay)
    q = _objective(req, lay, index, lower, ub_rows, ub_rhs)
    head, offset, body = _cones(mreq, lay, kind, index, level)
    return ConeProgram(
        q=q,
        A_eq=A_eq,
        b_eq=b_eq,
        A_ub=np.vstack(ub_rows) if ub_rows else np.zeros((0, n)),
        b_ub=np.concatenate(ub_rhs) if ub_rhs else np.zeros(0),
        lower=lower,
        upper=upper,
        head=head,
        offset=offset,
        body=body,
        times=np.tile(lay.times, n_in),
        index=index,
        kind=kind,
    )


def _equalities(mreq, lay):
    """Each input's ``sum A = 1``, and the joint zero-vibration rows of each zero mode."""
    rows = [np.kron(np.eye(lay.n_inputs), np.ones((1, lay.n_a)))]
    for owner, (f0, z0, nd) in zip(mreq.zero_owner, mreq.req.zero_modes, strict=True):
        single = zero_vibration_rows(lay.times, f0, z0, nd)
        rows.append(np.hstack([w * single for w in mreq.weights[owner]]))
    stacked = np.vstack(rows)
    A_eq = np.zeros((stacked.shape[0], lay.n))
    A_eq[:, : lay.n_amp] = stacked
    b_eq = np.zeros(stacked.shape[0])
    b_eq[: lay.n_inputs] = 1.0
    return A_eq, b_eq


def _bounds(req, lay, zero_mask, last):
    """Amplitude bounds, slots fixed at zero, and the floor on one input's last slot."""
    lower, upper = np.full(lay.n, -np.inf), np.full(lay.n, np.inf)
    lower[: lay.n_amp], upper[: lay.n_amp] = req.amplitude_bounds
    if zero_mask is not None:
        mask = np.asarray(zero_mask, dtype=bool).ravel()
        lower[: lay.n_amp][mask] = upper[: lay.n_amp][mask] = 0.0
    if last is not None:
        j, sign = last
        k = lay.block(j).stop - 1
        if sign > 0:
            lower[k] = max(lower[k], _LAST_FLOOR * req.amplitude_bounds[1])
        else:
            upper[k] = min(upper[k], _LAST_FLOOR * req.amplitude_bounds[0])
    return lower, upper


def _partial_sum_rows(req, lay):
    """Each input's partial-sum bounds, the sides that can bind (:func:`partial_sum_sides`)."""
    rows, rhs = [], []
    upper_sums, lower_sums = partial_sum_sides(req)
    if not (upper_sums or lower_sums) or lay.n_a < 2:
        return rows, rhs
    tri = np.tril(np.ones((lay.n_a - 1, lay.n_a)))
    p_lo, p_hi = req.partial_sum_bounds
    for j in range(lay.n_inputs):
        block = np.zeros((lay.n_a - 1, lay.n))
        block[:, lay.block(j)] = tri
        if upper_sums:
            rows.append(block)
            rhs.append(np.full(lay.n_a - 1, p_hi))
        if lower_sums:
            rows.append(-block)
            rhs.append(np.full(lay.n_a - 1, -p_lo))
    return rows, rhs


def _objective(req, lay, index, lower, ub_rows, ub_rhs):
    """The minimax level, or the time-weighted magnitudes (``u >= |A|`` rows when signed)."""
    q = np.zeros(lay.n)
    t_end = float(lay.times[-1])
    weight = np.tile(lay.times / t_end if t_end > 0 else np.zeros(lay.n_a), lay.n_inputs)
    if "v" in index:
        q[index["v"]], lower[index["v"]] = 1.0, 0.0
    elif "u" in index:
        u = index["u"]
        q[u], lower[u] = weight, 0.0
        eye = np.eye(lay.n_amp)
        ub_rows += [np.hstack([eye, -eye]), np.hstack([-eye, -eye])]
        ub_rhs += [np.zeros(lay.n_amp), np.zeros(lay.n_amp)]
    else:
        q[: lay.n_amp] = weight
    return q


def _cones(mreq, lay, kind, index, level):
    """One cone per band point: the inputs' kernel columns side by side, weighted by ``w_ij``."""
    req = mreq.req
    sel = np.ones(req.frequency.size, bool) if kind == "minimax" else req.hard
    k_pts = int(sel.sum())
    head, offset, body = np.zeros((k_pts, lay.n)), np.zeros(k_pts), np.zeros((k_pts, 2, lay.n))
    if not k_pts:
        return head, offset, body
    t_end = float(lay.times[-1])
    c, s = vibration_kernels(lay.times, req.frequency[sel], req.damping_ratio[sel], t_end)
    w = mreq.point_weights[sel]
    for j in range(lay.n_inputs):
        body[:, 0, lay.block(j)] = w[:, j, None] * c
        body[:, 1, lay.block(j)] = w[:, j, None] * s
    if kind == "minimax":
        head[:, index["v"]] = req.scale[sel]
    else:
        offset[:] = req.scale[sel] * level
    return head, offset, body


@dataclass
class MultiGridSolution:
    """One solve on the grid ``k dt``, ``k = 0..n_steps``, for every input."""

    n_steps: int
    dt: float
    n_inputs: int
    status: str
    x: np.ndarray | None
    level: float

    @property
    def feasible(self) -> bool:
        return self.status == "optimal" and self.level <= 1.0 - MARGIN

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.n_steps + 1) * self.dt

    @property
    def amplitudes(self) -> np.ndarray:
        """Shape (n_inputs, N + 1)."""
        return np.asarray(self.x[: self.n_inputs * (self.n_steps + 1)]).reshape(
            self.n_inputs, self.n_steps + 1
        )

    @property
    def duration(self) -> float:
        return self.n_steps * self.dt


@dataclass
class MultiGridSolver:
    """Builds and solves multi-input grid programs, counting the work (the ``GridSolver`` API
    that :func:`.search.shortest` and :func:`.search.refine` use)."""

    mreq: MultiRequirements
    backend: object
    options: dict
    solves: int = 0
    iterations: int = 0
    solver_time: float = 0.0
    active: np.ndarray | None = None

    def solve(self, n_steps, dt, kind=None, exact=True, last=None, zero_mask=None, level=None):
        """Solve grid length ``n_steps``; ``kind`` defaults to the time-optimal oracle.

        With many band points the constraints are generated as in the single-input
        :class:`.search.GridSolver`: solve on an active subset, add the points the solution
        violates, repeat (the answer is the full program's); ``exact=False`` stops as soon as a
        subset proves the length infeasible.

        Parameters
        ----------
        n_steps : int
            Grid length ``N`` (``N + 1`` slots per input).
        dt : float
            Grid spacing, s.
        kind : {"minimax", "sparse"}, optional
            Program kind (:func:`build_multi_program`); default ``"minimax"`` with a band,
            else ``"sparse"``.
        exact : bool
            False: stop as soon as a subset proves the length infeasible.
        last : (int, int), optional
            ``(input, sign)``: hold that input's last grid amplitude away from zero.
        zero_mask : array_like of bool, shape (J, N + 1), optional
            Amplitudes fixed at zero.
        level : float, optional
            ``"sparse"`` only: band limits at ``level Vtol_k``; default ``1 - MARGIN``.
        """
        if kind is None:
            kind = "minimax" if self.mreq.req.has_band else "sparse"
        level = 1.0 - MARGIN if level is None else level
        req = self.mreq.req
        if req.frequency.size <= GENERATION_THRESHOLD:
            return self._once(self.mreq, n_steps, dt, kind, last, zero_mask, level)
        if self.active is None or self.active.size != req.frequency.size:
            old = self.active
            self.active = initial_subset(req)
            if old is not None:  # exchange points were added: keep the old subset and them
                self.active[: old.size] |= old
                self.active[old.size :] = True
        check = np.ones(req.frequency.size, bool) if kind == "minimax" else req.hard
        times = np.arange(int(n_steps) + 1) * float(dt)
        c, s = vibration_kernels(times, req.frequency, req.damping_ratio)
        w = self.mreq.point_weights
        while True:
            sub = replace(self.mreq, req=req.subset(self.active))
            sol = self._once(sub, n_steps, dt, kind, last, zero_mask, level)
            if sol.status != "optimal" or (not exact and kind == "minimax" and not sol.feasible):
                return sol
            a = sol.amplitudes
            re = np.einsum("kj,kj->k", w, c @ a.T)
            im = np.einsum("kj,kj->k", w, s @ a.T)
            ratio = np.hypot(re, im) / req.scale
            bound = sol.level if kind == "minimax" else level
            over = check & (ratio > bound * (1 + 1e-9) + 1e-12) & ~self.active
            if not over.any():
                if kind == "minimax":
                    sol.level = max(sol.level, float(ratio[check].max()))
                return sol
            self.active |= over

    def _once(self, mreq, n_steps, dt, kind, last, zero_mask, level):
        program = build_multi_program(mreq, n_steps, dt, kind, last, zero_mask, level)
        sol = self.backend(program, **self.options)
        self.solves += 1
        self.iterations += sol.iterations
        self.solver_time += sol.solve_time
        level = math.inf
        if sol.ok:
            level = float(sol.x[program.index["v"]]) if "v" in program.index else 0.0
        return MultiGridSolution(
            int(n_steps), float(dt), self.mreq.n_inputs, sol.status, sol.x, level
        )
