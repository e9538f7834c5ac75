"""Multi-input shaping: one shaper per actuator, all designed in one cone program (Pao 1999).

Several inputs drive the same modes through modal gains ``b_ij`` (``participation``); the move
commands a step ``d_j`` on each (``directions``). For impulse times fixed on the grid
``t_k = k dt``, shared by all inputs, mode ``i``'s residual vibration (seed §9.2.8;
L. Y. Pao, Automatica 35, 1999; :mod:`shapedesign.verify_multi`)::

    V_i = | sum_j w_ij sum_k A_jk exp(-zeta omega (t_N - t_k)) exp(j omega_d t_k) |,
    w_ij = b_ij d_j / sum_j |b_ij d_j|

is the norm of a vector *linear* in all inputs' amplitudes: the kernel columns of
:func:`shapedesign.sensitivity.vibration_kernels`, scaled by ``w_ij``, side by side for the
inputs. So the single-input machinery carries over unchanged: a 3-dimensional cone per band
point, zero-vibration (and derivative) rows, per-input unity DC gain, amplitude and partial-sum
bounds; the shortest grid (the longest input's shaper) found by the same bisection
(:func:`.search.shortest`); a structure solve that pushes every input's impulses early (an input
no mode needs to shape gets the unshaped single impulse); and the continuous polish with every
input's times free (:mod:`.multi_polish`), checked by the multi-input verifier, which also
simulates the modal state-space model.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..sensitivity import vibration_kernels
from ..shaper import Shaper
from ..solvers import ConeProgram
from ..verify_multi import verify_inputs
from .extract import merge_runs, support
from .formulation import (
    MARGIN,
    Requirements,
    base_time_step,
    partial_sum_sides,
    requirements,
    zero_vibration_rows,
)
from .result import DesignResult, DesignStatus
from .runs import fit_bounds
from .search import (
    COARSE_STEPS_PER_PERIOD,
    GENERATION_THRESHOLD,
    _initial_subset,
    max_steps,
    refine,
    shortest,
)

__all__ = [
    "MultiRequirements",
    "multi_requirements",
    "build_multi_program",
    "MultiGridSolver",
    "design_inputs",
    "independent_specs",
]

# Without max_duration the search gives up beyond this many longest periods (as single-input).
_CAP_PERIODS = 40.0
# Exchange rounds (the verifier's worst points added, re-solved) before giving up.
_EXCHANGE_ROUNDS = 8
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
        """A copy with extra band points ``[(mode_index, frequency, damping_ratio), ...]``."""
        return replace(self, req=self.req.with_points(points))


def multi_requirements(spec) -> MultiRequirements:
    """Collect the requirements and input weights of a (multi-input) spec."""
    weights = np.array([spec.input_weights(i) for i in range(len(spec.modes))], dtype=float)
    owner = tuple(i for i, m in enumerate(spec.modes) if m.zero_vibration)
    return MultiRequirements(requirements(spec), weights, owner)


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
    req, n_in = mreq.req, mreq.n_inputs
    n_a = int(n_steps) + 1
    times = np.arange(n_a) * float(dt)
    t_end = float(times[-1])
    n_amp = n_in * n_a
    signed = not req.positive
    index, n = {}, n_amp
    if kind == "minimax":
        index["v"], n = n, n + 1
    elif kind == "sparse" and signed:
        index["u"], n = slice(n, n + n_amp), n + n_amp
    elif kind != "sparse":
        raise ValueError(f"kind must be 'minimax' or 'sparse', got {kind!r}")

    def blocks(rows_of_input):
        """Rows acting on every input: one column block per input, padded to ``n``."""
        parts = [rows_of_input(j) for j in range(n_in)]
        out = np.zeros((parts[0].shape[0], n))
        for j, part in enumerate(parts):
            out[:, j * n_a : (j + 1) * n_a] = part
        return out

    eq = [np.kron(np.eye(n_in), np.ones((1, n_a)))]  # each input's sum A = 1
    for owner, (f0, z0, nd) in zip(mreq.zero_owner, req.zero_modes, strict=True):
        rows = zero_vibration_rows(times, f0, z0, nd)
        eq.append(blocks(lambda j, rows=rows, w=mreq.weights[owner]: w[j] * rows)[:, :n_amp])
    A_eq = np.zeros((sum(r.shape[0] for r in eq), n))
    A_eq[:, :n_amp] = np.vstack(eq)
    b_eq = np.zeros(A_eq.shape[0])
    b_eq[:n_in] = 1.0

    lower, upper = np.full(n, -np.inf), np.full(n, np.inf)
    lower[:n_amp], upper[:n_amp] = req.amplitude_bounds
    ub_rows, ub_rhs = [], []
    upper_sums, lower_sums = partial_sum_sides(req)
    if (upper_sums or lower_sums) and n_a > 1:
        tri = np.tril(np.ones((n_a - 1, n_a)))
        p_lo, p_hi = req.partial_sum_bounds
        for j in range(n_in):
            rows = np.zeros((n_a - 1, n))
            rows[:, j * n_a : (j + 1) * n_a] = tri
            if upper_sums:
                ub_rows.append(rows)
                ub_rhs.append(np.full(n_a - 1, p_hi))
            if lower_sums:
                ub_rows.append(-rows)
                ub_rhs.append(np.full(n_a - 1, -p_lo))
    if zero_mask is not None:
        mask = np.asarray(zero_mask, dtype=bool).ravel()
        lower[:n_amp][mask] = upper[:n_amp][mask] = 0.0
    if last is not None:
        j, sign = last
        k = (j + 1) * n_a - 1
        if sign > 0:
            lower[k] = max(lower[k], _LAST_FLOOR * req.amplitude_bounds[1])
        else:
            upper[k] = min(upper[k], _LAST_FLOOR * req.amplitude_bounds[0])

    q = np.zeros(n)
    weight = np.tile(times / t_end if t_end > 0 else np.zeros(n_a), n_in)
    if kind == "minimax":
        q[index["v"]], lower[index["v"]] = 1.0, 0.0
    elif signed:
        u = index["u"]
        q[u], lower[u] = weight, 0.0
        eye = np.eye(n_amp)
        ub_rows += [np.hstack([eye, -eye]), np.hstack([-eye, -eye])]
        ub_rhs += [np.zeros(n_amp), np.zeros(n_amp)]
    else:
        q[:n_amp] = weight
    A_ub = np.vstack(ub_rows) if ub_rows else np.zeros((0, n))
    b_ub = np.concatenate(ub_rhs) if ub_rhs else np.zeros(0)

    sel = np.ones(req.frequency.size, bool) if kind == "minimax" else req.hard
    k_pts = int(sel.sum())
    head, offset, body = np.zeros((k_pts, n)), np.zeros(k_pts), np.zeros((k_pts, 2, n))
    if k_pts:
        c, s = vibration_kernels(times, req.frequency[sel], req.damping_ratio[sel], t_end)
        w = mreq.point_weights[sel]
        for j in range(n_in):
            body[:, 0, j * n_a : (j + 1) * n_a] = w[:, j, None] * c
            body[:, 1, j * n_a : (j + 1) * n_a] = w[:, j, None] * s
        if kind == "minimax":
            head[:, index["v"]] = req.scale[sel]
        else:
            offset[:] = req.scale[sel] * level
    return ConeProgram(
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
        times=np.tile(times, n_in),
        index=index,
        kind=kind,
    )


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
        """
        if kind is None:
            kind = "minimax" if self.mreq.req.has_band else "sparse"
        level = 1.0 - MARGIN if level is None else level
        req = self.mreq.req
        if req.frequency.size <= GENERATION_THRESHOLD:
            return self._once(self.mreq, n_steps, dt, kind, last, zero_mask, level)
        if self.active is None or self.active.size != req.frequency.size:
            old = self.active
            self.active = _initial_subset(req)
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


# -- from grid amplitudes to one shaper per input ------------------------------------------------
def _anchored(shaper: Shaper, start: float) -> Shaper:
    """``shaper`` delayed by ``start`` s, as a shaper from 0 (a zero-amplitude first impulse)."""
    if start <= 0:
        return shaper
    return Shaper(np.r_[0.0, shaper.amplitudes], np.r_[0.0, shaper.times + start])


def input_shapers(sol: MultiGridSolution, merge: bool) -> list[Shaper]:
    """One shaper per input from a grid solution, at the grid's absolute times.

    ``merge`` joins runs of adjacent grid impulses (the polish's start, :func:`.merge_runs`);
    otherwise every non-zero grid amplitude is an impulse (a sample-grid shaper). An input whose
    first impulse is late keeps the delay as a zero-amplitude impulse at 0.
    """
    out = []
    t = sol.times
    for a in sol.amplitudes:
        keep = support(a, 1e-4 if merge else 1e-9)
        start = float(t[np.argmax(keep)])
        if merge:
            shaper = merge_runs(a, t)
        else:
            clean = np.where(keep, a, 0.0)
            clean[np.argmax(np.abs(clean))] += a.sum() - clean.sum()
            shaper = Shaper(clean[keep], t[keep] - start)
        out.append(_anchored(shaper, start))
    return out


def _sparsify(solver, sol, last=None):
    """The sparse structure at ``sol``'s length, re-solved on its support (exact zeros).

    The band limits are held at the minimax solution's level (a little above, for the solver's
    round-off): where the band binds an input, the structure is the minimax optimum's, which
    the polish starts best from; inputs it leaves free get their impulses as early as possible.
    """
    level = 1.0 - MARGIN
    if solver.mreq.req.has_band and math.isfinite(sol.level):
        level = min(max(sol.level, 0.0) * (1.0 + 1e-6) + 1e-9, level)
    sparse = solver.solve(sol.n_steps, sol.dt, kind="sparse", last=last, level=level)
    if sparse.status != "optimal":
        return sol
    mask = ~support(sparse.amplitudes.ravel(), 1e-6).reshape(sparse.amplitudes.shape)
    again = solver.solve(sol.n_steps, sol.dt, kind="sparse", last=last, zero_mask=mask, level=level)
    return again if again.status == "optimal" else sparse


def _violations(report):
    return [
        (p.mode_index, p.frequency, p.damping_ratio)
        for p in report.worst_points
        if p.tolerance is not None and p.vibration > p.tolerance * (1.0 - 1e-7)
    ]


def _last_input(shapers) -> int:
    return int(np.argmax([s.duration for s in shapers]))


# -- the two paths: continuous polish, or a fixed (sample) grid ----------------------------------
def _grid_path(ctx, solver, sol, n_max):
    """Exchange on the fixed grid until the dense check passes; lengthen when it cannot."""
    damped = bool(np.any(solver.mreq.req.damping_ratio > 0))
    last = None
    for _ in range(_EXCHANGE_ROUNDS):
        cur = _sparsify(solver, sol, last)
        shapers = input_shapers(cur, merge=False)
        report = verify_inputs(shapers, ctx.spec, simulate=False)
        if report.passed:
            return shapers, cur
        points = _violations(report)
        end = max(s.duration for s in shapers)
        if damped and last is None and end < cur.duration - 1e-12:
            # The grid's end hid empty trailing slots (optimistic for damped modes): hold the
            # longest input's last slot away from zero, with the sign of its last impulse.
            j = _last_input(shapers)
            last = (j, 1 if shapers[j].amplitudes[-1] > 0 else -1)
        elif points:
            solver.mreq = solver.mreq.with_points(points)
        else:
            break
        sol = solver.solve(sol.n_steps, sol.dt, last=last)
        while not sol.feasible and sol.n_steps < n_max:
            sol = solver.solve(sol.n_steps + 1, sol.dt, last=last)
        if not sol.feasible:
            break
    return input_shapers(_sparsify(solver, sol, last), merge=False), sol


def _polish_path(ctx, solver, sol):
    """Polish the grid structure with every input's times free; exchange until it verifies.

    Returns ``(shapers or None, slotted)``. ``slotted``: the grid optimum's runs of adjacent
    slots add up past the amplitude bounds (signed bounds without ``partial_sums``, see
    :mod:`.runs`); the start is then fitted into the bounds and the polish holds every impulse
    within them.
    """
    from .multi_polish import polish_inputs

    start = input_shapers(_sparsify(solver, sol), merge=True)
    lo, hi = solver.mreq.req.amplitude_bounds
    slack = 1e-9 * max(1.0, abs(lo), abs(hi))
    slotted = any(
        np.any(s.amplitudes > hi + slack) or np.any(s.amplitudes < lo - slack) for s in start
    )
    if slotted:
        start = [Shaper(fit_bounds(s.amplitudes, lo, hi), s.times) for s in start]
    return polish_inputs(ctx, solver.mreq, start, _EXCHANGE_ROUNDS), slotted


def shared_shapers(shapers, spec):
    """Give inputs whose shapers have the same impulse times one shaper, if the spec allows.

    A joint optimum is seldom unique: where the inputs' excitations cancel (the racking mode of
    a gantry moved straight) the design is free to make the inputs' shapers differ a little.
    Identical shapers keep the commands in step during the move too; the mean of a group's
    amplitudes at their common times is tried, and kept when the verification still passes.
    """
    out = list(shapers)
    groups: dict = {}
    for j, s in enumerate(shapers):
        groups.setdefault(tuple(s.times), []).append(j)
    for times, members in groups.items():
        if len(members) < 2:
            continue
        mean = np.mean([shapers[j].amplitudes for j in members], axis=0)
        trial = list(out)
        for j in members:
            trial[j] = Shaper(mean, np.asarray(times))
        if verify_inputs(trial, spec, simulate=False).passed:
            out = trial
    return out


@dataclass
class _Context:
    spec: object
    objective: str
    max_duration: float | None
    polish_rounds: int = 0
    polish_iterations: int = 0
    exchange_points: int = 0


def _identity_passes(spec):
    identity = [Shaper([1.0], [0.0])] * spec.inputs
    report = verify_inputs(identity, spec, simulate=False)
    return identity if report.passed else None


def _time_optimal(ctx, solver, spec, polish):
    """The shortest joint shapers; ``(shapers, stats, message)`` or ``(None, stats, why)``."""
    dt = base_time_step(spec)
    cap = _CAP_PERIODS / spec.lowest_frequency
    n_max = max_steps(dt, spec.max_duration, cap)
    identity = _identity_passes(spec)
    if identity is not None:
        return identity, {"grid_steps": 0, "time_step": dt}, "the unshaped inputs already meet it"
    k = max(1, int(round(1.0 / (COARSE_STEPS_PER_PERIOD * spec.highest_frequency * dt))))
    if k > 1 and n_max // k >= 2:
        found = shortest(solver, k * dt, n_max // k)
        if found.best is not None and not polish:
            found = refine(solver, dt, found.best, n_max)
    else:
        found = shortest(solver, dt, n_max)
    if found.best is None:
        return _infeasible(solver, spec, found.longest, dt, cap, k)
    best = found.best
    stats = {"grid_steps": best.n_steps, "time_step": best.dt}
    slotted = False
    if polish:
        got, slotted = _polish_path(ctx, solver, best)
        if got is not None and slotted:
            stats.update(polished=True, per_impulse=True)
            return got, stats, _PER_IMPULSE
        if got is not None and max(s.duration for s in got) <= best.duration + 1e-12:
            stats["polished"] = True
            return got, stats, "time-optimal joint shapers"
        if best.dt > dt:  # the polish did not verify: refine the grid instead
            best = refine(solver, dt, best, n_max).best
    shapers, sol = _grid_path(ctx, solver, best, n_max)
    stats.update(grid_steps=sol.n_steps, time_step=sol.dt, polished=False)
    text = "time-optimal joint shapers on the design grid"
    if spec.sample_time is not None:
        text = f"time-optimal joint shapers on the {spec.sample_time:g} s sample grid"
    if slotted:
        stats["per_impulse"] = False
        text += " (amplitude bounds held per grid slot only: add partial_sums bounds)"
    return shapers, stats, text


_PER_IMPULSE = (
    "joint shapers with every impulse within the amplitude bounds (the grid optimum's runs of "
    "slots add up past them; optimal for each input's impulse count and sign pattern)"
)


def _infeasible(solver, spec, longest, dt, cap, k):
    """Nothing within the limit: the best effort there, and how long it would have to be.

    Returns ``(shapers or None, stats, message)`` with ``stats["infeasible"]``: the grid
    optimum at the longest allowed length (it fails verification) when the solver found one.
    """
    limit = spec.max_duration if spec.max_duration is not None else cap
    stats = {"time_step": dt, "infeasible": True}
    why = f"no joint shapers meet the spec within {limit:.6g} s"
    shapers = None
    if longest is not None and longest.status == "optimal" and math.isfinite(longest.level):
        why += (
            f"; the smallest reachable vibration there is {longest.level:.4g} times each tolerance"
        )
        shapers = input_shapers(longest, merge=False)
        stats["grid_steps"] = longest.n_steps
    elif longest is not None and longest.status == "infeasible":
        why += "; the zero-vibration and bound constraints cannot be met there"
    if spec.max_duration is not None:
        # A coarse search without the limit says how long the shapers would have to be.
        free = MultiGridSolver(solver.mreq, solver.backend, solver.options)
        longer = shortest(free, k * dt, max_steps(k * dt, None, max(cap, 4 * limit)))
        solver.solves += free.solves
        if longer.best is not None:
            why += f"; a duration of about {longer.best.duration:.4g} s would be needed"
    return shapers, stats, why


def _min_vibration(ctx, solver, spec, polish):
    """Joint shapers within ``max_duration`` minimising the worst band ratio."""
    dt = base_time_step(spec)
    n = max(1, int(math.floor(spec.max_duration / dt + 1e-9)))
    sol = solver.solve(n, dt, kind="minimax")
    stats = {"grid_steps": n, "time_step": dt, "polished": False}
    if sol.status != "optimal":
        return None, stats, f"the solver found no shapers within {spec.max_duration:g} s"
    if polish:
        from .multi_polish import polish_inputs

        got = polish_inputs(ctx, solver.mreq, input_shapers(sol, merge=True), _EXCHANGE_ROUNDS)
        if got is not None:
            stats["polished"] = True
            return got, stats, "minimax joint shapers"
    return input_shapers(sol, merge=False), stats, "minimax joint shapers on the design grid"


def design_inputs(spec, backend_name: str, solve, options: dict, polish: bool) -> DesignResult:
    """Design one shaper per input of a multi-input spec and verify them (``sd.design``'s path).

    Parameters
    ----------
    spec : ShaperSpec
        With ``inputs`` and each mode's ``participation``.
    backend_name : str
    solve : callable
        The backend's ``solve(program, **options)``.
    options : dict
        Backend options.
    polish : bool
        Free the impulse times with CasADi + IPOPT (no ``sample_time``).

    Returns
    -------
    DesignResult
        ``shapers`` one per input, ``shaper`` the first; ``verification`` the multi-input report
        (with the simulated modal model); ``objective_value`` the longest input's duration for
        ``min-duration``, the worst vibration ratio for ``min-vibration``.
    """
    begin = time.perf_counter()
    solver = MultiGridSolver(multi_requirements(spec), solve, dict(options))
    ctx = _Context(spec, spec.objective, spec.max_duration)
    if spec.objective == "min-duration":
        shapers, stats, text = _time_optimal(ctx, solver, spec, polish)
    else:
        shapers, stats, text = _min_vibration(ctx, solver, spec, polish)
    stats.update(
        solves=solver.solves,
        iterations=solver.iterations,
        solver_time=solver.solver_time,
        polish_rounds=ctx.polish_rounds,
        polish_iterations=ctx.polish_iterations,
        exchange_points=ctx.exchange_points,
    )
    stats.setdefault("polished", False)
    if shapers is None:
        stats.pop("infeasible", None)
        return DesignResult(
            status=DesignStatus.INFEASIBLE,
            shaper=None,
            verification=None,
            solve_time=time.perf_counter() - begin,
            backend=backend_name,
            message=text,
            statistics=stats,
        )
    shapers = shared_shapers(shapers, spec)
    report = verify_inputs(shapers, spec)
    duration = max(s.duration for s in shapers)
    if spec.objective == "min-duration":
        value = duration
    else:
        # The worst vibration ratio: V over the mode's tolerance (over 1 without one).
        value = max((p.vibration / (p.tolerance or 1.0) for p in report.worst_points), default=0.0)
    per_input = ", ".join(f"{s.n_impulses}" for s in shapers)
    message = f"{text}: impulses per input {per_input}, duration {duration:.6g} s"
    status = DesignStatus.OPTIMAL
    if stats.pop("infeasible", False):
        status, message, value = DesignStatus.INFEASIBLE, text, math.nan
    elif not report.passed:
        status = DesignStatus.VERIFICATION_FAILED
        message += "; failed: " + ", ".join(c.name for c in report.failed)
    return DesignResult(
        status=status,
        shaper=shapers[0],
        verification=report,
        solve_time=time.perf_counter() - begin,
        backend=backend_name,
        message=message,
        objective_value=value,
        statistics=stats,
        shapers=tuple(shapers),
    )


def independent_specs(spec) -> list:
    """One single-input spec per input: the modes that input excites, each on its own.

    The classical alternative to a joint design: every input is shaped as if it alone drove the
    machine (each mode it excites held to its limits by its own shaper). The independent shapers
    also meet the joint spec (``|sum_j w_j z_j| <= sum_j |w_j| |z_j|``, ``sum_j |w_j| = 1``), so
    a joint design is never longer.

    Returns
    -------
    list of ShaperSpec or None
        ``None`` for an input that excites no mode (it needs no shaper).
    """
    out = []
    for j in range(spec.inputs):
        modes = [
            m.model_copy(update={"participation": None})
            for i, m in enumerate(spec.modes)
            if spec.input_weights(i)[j] != 0
        ]
        update = {"inputs": 1, "directions": None, "modes": modes}
        out.append(spec.model_copy(update=update) if modes else None)
    return out
