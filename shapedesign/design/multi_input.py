"""Multi-input shaping: one shaper per actuator, all designed in one cone program (Pao 1999).

Several inputs drive the same modes through modal gains ``b_ij`` (``participation``); the move
commands a step ``d_j`` on each (``directions``). For impulse times fixed on the grid
``t_k = k dt``, shared by all inputs, mode ``i``'s residual vibration (seed §9.2.8;
L. Y. Pao, Automatica 35, 1999; :mod:`shapedesign.verify.multi`)::

    V_i = | sum_j w_ij sum_k A_jk exp(-zeta omega (t_N - t_k)) exp(j omega_d t_k) |,
    w_ij = b_ij d_j / sum_j |b_ij d_j|

is the norm of a vector *linear* in all inputs' amplitudes (the grid program of
:mod:`.multi_program`). So the single-input machinery carries over unchanged: a 3-dimensional
cone per band point, zero-vibration (and derivative) rows, per-input unity DC gain, amplitude
and partial-sum bounds; the shortest grid (the longest input's shaper) found by the same
bisection (:func:`.search.shortest`); a structure solve that pushes every input's impulses
early (an input no mode needs to shape gets the unshaped single impulse); and the continuous
polish with every input's times free (:mod:`.multi_polish`), checked by the multi-input
verifier, which also simulates the modal state-space model.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..shaper import Shaper
from ..verify.multi import verify_inputs
from .context import PolishWork, violations
from .extract import merge_runs, support
from .formulation import MARGIN, base_time_step
from .multi_program import MultiGridSolution, MultiGridSolver, multi_requirements
from .outcome import Outcome, design_result
from .result import DesignResult, DesignStatus
from .runs import fit_bounds
from .search import COARSE_STEPS_PER_PERIOD, max_steps, refine, shortest

__all__ = ["design_inputs", "independent_specs", "input_shapers", "shared_shapers"]

# Without max_duration the search gives up beyond this many longest periods (as single-input).
_CAP_PERIODS = 40.0
# Exchange rounds (the verifier's worst points added, re-solved) before giving up.
_EXCHANGE_ROUNDS = 8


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

    Parameters
    ----------
    sol : MultiGridSolution
        A multi-input grid solution (amplitudes of shape ``(J, N + 1)``).
    merge : bool
        Join runs of adjacent grid impulses into one impulse each.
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
        points = violations(report)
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

    Two starts in turn: the sparse structure (every input's impulses early; an input without a
    constraint keeps one impulse), then the minimax solution itself, which sits inside the
    constraints where the sparse vertex sits on them (IPOPT can fail from a vertex it would
    reach from inside). The first polished result no longer than the grid is taken; else the
    shortest verified one.

    Returns ``(shapers or None, slotted)``. ``slotted``: the grid optimum's runs of adjacent
    slots add up past the amplitude bounds (signed bounds without ``partial_sums``, see
    :mod:`.runs`); the starts are then fitted into the bounds and the polish holds every impulse
    within them.
    """
    from .multi_polish import polish_inputs

    lo, hi = solver.mreq.req.amplitude_bounds
    slack = 1e-9 * max(1.0, abs(lo), abs(hi))
    best, slotted = None, False
    for grid in (_sparsify(solver, sol), sol):
        start = input_shapers(grid, merge=True)
        broken = any(
            np.any(s.amplitudes > hi + slack) or np.any(s.amplitudes < lo - slack) for s in start
        )
        slotted = slotted or broken
        if broken:
            start = [Shaper(fit_bounds(s.amplitudes, lo, hi), s.times) for s in start]
        got = polish_inputs(ctx, solver.mreq, start, _EXCHANGE_ROUNDS)
        if got is None:
            continue
        if best is None or _longest(got) < _longest(best):
            best = got
        if _longest(best) <= sol.duration + 1e-12:
            break
    return best, slotted


def _longest(shapers) -> float:
    return max(s.duration for s in shapers)


def shared_shapers(shapers, spec):
    """Give inputs whose shapers have the same impulse times one shaper, if the spec allows.

    A joint optimum is seldom unique: where the inputs' excitations cancel (the racking mode of
    a gantry moved straight) the design is free to make the inputs' shapers differ a little.
    Identical shapers keep the commands in step during the move too; the mean of a group's
    amplitudes at their common times is tried, and kept when the verification still passes.

    Parameters
    ----------
    shapers : sequence of Shaper
        One shaper per input.
    spec : ShaperSpec
        The multi-input problem the shared shapers must still pass.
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
class _Context(PolishWork):
    spec: object
    objective: str
    max_duration: float | None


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
    stats.update(solves=solver.solves, iterations=solver.iterations, solver_time=solver.solver_time)
    if shapers is None:
        stats.pop("infeasible", None)
        outcome = Outcome(DesignStatus.INFEASIBLE, None, None, text, stats=stats)
        return design_result(outcome, ctx, backend_name, begin)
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
    outcome = Outcome(status, shapers[0], report, message, value, stats)
    return design_result(outcome, ctx, backend_name, begin, shapers=tuple(shapers))


def independent_specs(spec) -> list:
    """One single-input spec per input: the modes that input excites, each on its own.

    The classical alternative to a joint design: every input is shaped as if it alone drove the
    machine (each mode it excites held to its limits by its own shaper). The independent shapers
    also meet the joint spec (``|sum_j w_j z_j| <= sum_j |w_j| |z_j|``, ``sum_j |w_j| = 1``), so
    a joint design is never longer.

    Parameters
    ----------
    spec : ShaperSpec
        A multi-input problem (``inputs > 1``).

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
