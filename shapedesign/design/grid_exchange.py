"""The exchange loop on a fixed grid: re-solve with the verifier's worst points until it passes.

On a fixed grid (a ``sample_time``, or no polish) the grid solution is re-solved on its support
(:func:`sparsify`, :func:`prune_weighted`), checked by the verifier and re-solved with its worst
points until it passes; the loop also settles the damped normalisation (design.md §2), holding
the last grid amplitude away from zero and lengthening the grid when that needs it.
"""

from __future__ import annotations

import math

import numpy as np

from ..solvers import bisect
from ..spec.objective import Objective
from .context import EXCHANGE_ROUNDS, TIDY_ZERO, verify_shaper, violations
from .extract import grid_shaper, support

__all__ = ["grid_exchange", "condense", "sparsify", "prune_weighted", "lengthen", "PRUNE_TOLERANCE"]

# Pruning of a weighted-vibration optimum: support thresholds (relative to the largest
# amplitude) tried in turn, and how much the weighted objective may grow for a smaller support.
_PRUNE_LEVELS = (1e-4, 1e-3, 3e-3, 1e-2, 3e-2)
PRUNE_TOLERANCE = 1e-3


def grid_exchange(ctx, solver, sol, objective):
    """Exchange loop on a fixed grid: re-solve with the verifier's worst points until it passes.

    Also settles the damped normalisation (design.md §2): when the grid's end is not the
    shaper's last impulse, the grid constraint was optimistic, so the last grid amplitude is held
    away from zero (and, for the time-optimal search, the grid lengthened) until it holds.
    Returns ``(shaper, report, solution)``; the solution is ``None`` when a re-solve failed.

    Parameters
    ----------
    ctx : Context
        The design's settings and counters (``exchange_points`` grows).
    solver : GridSolver
        The grid solver of the problem; its requirements gain the exchanged points.
    sol : GridSolution
        A grid solution (amplitudes on the grid ``j dt``).
    objective : Objective
        What the design minimises.
    """
    spec = ctx.spec
    damped = bool(np.any(solver.req.damping_ratio > 0))
    time_optimal = objective.time_optimal
    n_max = None
    if spec.max_duration is not None:
        n_max = int(math.floor(spec.max_duration / sol.dt + 1e-9))
    last_sign = 0
    shaper = report = None
    kind = "weighted" if objective.weighted else None
    for _ in range(EXCHANGE_ROUNDS + 1):
        pruned = prune_weighted(solver, sol, last_sign) if kind == "weighted" else sol
        # A pruned solution has its support re-solved already.
        sol = pruned if pruned is not sol else sparsify(solver, sol, last_sign, kind)
        amps = sol.amplitudes
        shaper = grid_shaper(amps, sol.times)
        nz = np.flatnonzero(np.abs(amps) > 1e-7 * np.abs(amps).max())
        if damped and nz[-1] < amps.size - 1 and last_sign == 0 and solver.req.has_band:
            last_sign = 1 if amps[nz[-1]] > 0 else -1
            sol = _resolve(solver, sol, last_sign, time_optimal, n_max, objective)
            if sol is None:
                break
            continue
        # Tidy first: verifying a grid shaper costs its impulse count, and round-off slots
        # (thousands on a fine sample grid) would make that the slowest step of the design.
        clean = grid_shaper(amps, sol.times, zero=TIDY_ZERO)
        report = verify_shaper(clean, spec)
        if report.passed:
            if time_optimal:
                return condense(ctx, solver, sol, last_sign) or (clean, report, sol)
            return clean, report, sol
        if clean.n_impulses != shaper.n_impulses:
            report = verify_shaper(shaper, spec)
        if report.passed:
            return shaper, report, sol
        points = violations(report)
        if not points:
            break
        ctx.exchange_points += len(points)
        solver.req = solver.req.with_points(points)
        sol = _resolve(solver, sol, last_sign, time_optimal, n_max, objective)
        if sol is None:
            break
    if report is None or report.shaper is not shaper:
        report = verify_shaper(shaper, spec)
    return shaper, report, sol


def condense(ctx, solver, sol, last_sign=0):
    """The same grid length with each run of adjacent impulses narrowed to two slots, or None.

    A run of adjacent grid impulses of one sign is the program's picture of one impulse
    between grid times, and the two slots around the run's centre of amplitude place such an
    impulse as well, to first order in the time step, with fewer samples (on a 1 ms grid a
    crane shaper's runs of 4-5 slots become pairs: 11 impulses to 6). The narrowed support is
    re-solved; ``(shaper, report, solution)`` when it is still feasible and verifies, else
    ``None`` (and the caller keeps the wider runs).

    Parameters
    ----------
    ctx : Context
        The design's settings (the spec the shaper is verified against).
    solver : GridSolver
        Runs the re-solve and counts it.
    sol : GridSolution
        A verified time-optimal grid solution.
    last_sign : int
        Sign the last grid amplitude is held to in the re-solve (0: free).
    """
    amps = sol.amplitudes
    slots = np.flatnonzero(support(amps, 1e-6))
    runs = np.split(slots, np.flatnonzero(np.diff(slots) > 1) + 1)
    keep = np.zeros(amps.size, dtype=bool)
    narrowed = False
    for run in runs:
        if run.size <= 2 or np.ptp(np.sign(amps[run])) != 0:
            keep[run] = True  # already a pair, or a signed run that is not one impulse
            continue
        centre = float(np.dot(amps[run], run) / amps[run].sum())
        # The grid's last slot stays an impulse (the damped normalisation, design.md §2).
        first = amps.size - 2 if run[-1] == amps.size - 1 else int(math.floor(centre))
        first = min(max(first, int(run[0])), int(run[-1]) - 1)
        keep[first : first + 2] = True
        narrowed = True
    if not narrowed:
        return None
    new = solver.solve(sol.n_steps, sol.dt, last_sign=last_sign, zero_mask=~keep)
    if not new.feasible:
        return None
    shaper = grid_shaper(new.amplitudes, new.times, zero=TIDY_ZERO)
    report = verify_shaper(shaper, ctx.spec)
    return (shaper, report, new) if report.passed else None


def sparsify(solver, sol, last_sign=0, kind=None):
    """Re-solve on the support of ``sol`` so that round-off amplitudes become exact zeros.

    Interior-point solutions leave ~1e-9 on grid slots that are not impulses; dropping them
    would perturb ``V`` by as much, so the support is fixed and the program solved again.
    Returns ``sol`` itself when the restricted program is worse.

    Parameters
    ----------
    solver : GridSolver
        Runs the re-solve (requirements, backend) and counts it.
    sol : GridSolution
        The grid solution whose support is fixed.
    last_sign : int
        Sign the last grid amplitude is held to in the re-solve (0: free).
    kind : str, optional
        Program kind of the re-solve (default: the time-optimal oracle).
    """
    amps = sol.amplitudes
    mask = ~support(amps, 1e-6)
    if not mask.any():
        return sol
    new = solver.solve(sol.n_steps, sol.dt, kind=kind, last_sign=last_sign, zero_mask=mask)
    if new.status != "optimal" or new.level > max(sol.level, 0.0) * (1 + 1e-7) + 1e-12:
        return sol
    if kind == "weighted" and new.objective > sol.objective * (1 + 1e-6) + 1e-12:
        return sol
    if "v" not in sol.program.index and not new.feasible:
        return sol
    return new


def prune_weighted(solver, sol, last_sign=0, tolerance=PRUNE_TOLERANCE):
    """Shrink the support of a weighted-vibration grid optimum, the objective nearly kept.

    A quadratic objective has no vertex optimum: the grid solution spreads small amplitudes
    (1e-6 and up) over many slots. The support is cut at the largest threshold (relative to the
    largest amplitude) whose re-solve, with the dropped slots fixed at zero, keeps the weighted
    objective within ``(1 + tolerance)`` of the full grid optimum (the hard band points remain
    constraints of every re-solve); ``sol`` itself when none does.

    Parameters
    ----------
    solver : GridSolver
        Runs the re-solve of each cut support.
    sol : GridSolution
        A weighted-vibration grid optimum.
    last_sign : int
        As for :func:`sparsify`.
    tolerance : float
        Relative growth of the weighted objective allowed.
    """
    req = solver.req
    base = Objective.MIN_WEIGHTED_VIBRATION.value(grid_shaper(sol.amplitudes, sol.times), req)
    tried = set()
    # Boldest cut first: usually the first or second re-solve is accepted.
    for level in sorted(_PRUNE_LEVELS, reverse=True):
        mask = ~support(sol.amplitudes, level)
        if not mask.any() or mask.tobytes() in tried:
            continue
        tried.add(mask.tobytes())
        new = solver.solve(
            sol.n_steps, sol.dt, kind="weighted", last_sign=last_sign, zero_mask=mask
        )
        if new.status != "optimal":
            continue
        value = Objective.MIN_WEIGHTED_VIBRATION.value(grid_shaper(new.amplitudes, new.times), req)
        if value <= base * (1.0 + tolerance) + 1e-15:
            return new
    return sol


def _resolve(solver, sol, last_sign, time_optimal, n_max, objective):
    kind = "weighted" if objective.weighted else None
    new = solver.solve(sol.n_steps, sol.dt, kind=kind, last_sign=last_sign)
    if not time_optimal:
        return new if new.status == "optimal" else None
    if new.feasible:
        return new
    return lengthen(solver, sol, last_sign, n_max)


# Longest lengthening (grid steps) of a time-optimal grid solution by the last-amplitude floor.
_LENGTHEN_STEPS = 50


def lengthen(solver, sol, last_sign, n_max):
    """Shortest grid length above ``sol.n_steps`` feasible with the last-amplitude floor.

    The floor rarely costs more than a step or two, so the first lengths are tried in turn;
    beyond those the step doubles (``+1, +2, +3, +5, +9, ...``), and the bracket found is
    bisected, so a long lengthening costs ``O(log)`` solves rather than one a step. Returns the
    feasible solution, or ``None`` within ``_LENGTHEN_STEPS`` (and ``n_max``) steps.

    Parameters
    ----------
    solver : GridSolver
        Solves each longer grid (requirements, backend, statistics).
    sol : GridSolution
        The time-optimal grid solution, infeasible once its last amplitude is held.
    last_sign : {1, -1}
        Sign the last grid amplitude is held to.
    n_max : int or None
        Longest grid length allowed (``max_duration``), steps.
    """
    base = sol.n_steps
    limit = base + _LENGTHEN_STEPS if n_max is None else min(n_max, base + _LENGTHEN_STEPS)
    lo, hi, hi_sol, offset = base, None, None, 1
    while hi is None and lo < limit:
        n = min(base + offset, limit)
        new = solver.solve(n, sol.dt, last_sign=last_sign)
        if new.feasible:
            hi, hi_sol = n, new
        else:
            lo = n
            offset = offset + 1 if offset < 3 else 2 * offset - 1
    if hi is None:
        return None

    def probe(n):
        return solver.solve(n, sol.dt, last_sign=last_sign)

    return bisect(probe, lo, hi, hi_sol, interpolate=False)[1]
