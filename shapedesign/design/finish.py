"""From a grid solution to a verified shaper: the grid exchange loop and the polish loop.

On a fixed grid (a ``sample_time``, or no polish) the exchange re-solves the cone program with
the verifier's worst points and settles the damped normalisation (design.md §2); otherwise the
merged grid impulses start the CasADi polish, whose equal-ripple optimum is re-solved with the
verifier's worst points until the dense check passes.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..objective import Objective, worst_ratio
from ..shaper import Shaper
from ..solvers import bisect
from ..spec import ShaperSpec
from .extract import grid_shaper, merge_runs, support
from .polish import RETRY_IMPULSES
from .resources import MAX_POLISH_IMPULSES

__all__ = [
    "Context",
    "finish",
    "polish_grid",
    "polish_exchange",
    "polish_points",
    "sparsify",
    "verify_shaper",
    "prune_weighted",
    "PRUNE_TOLERANCE",
    "tidy",
]

# Exchange rounds (worst points added, re-solved) before giving up on verification.
_EXCHANGE_ROUNDS = 10
# Polish solves allowed in one design, and split starts tried when the merged one fails: a
# structure the polish cannot find quickly falls back to the (verified) grid shaper.
_POLISH_BUDGET = 16
_SPLIT_TRIES = 3
# Exchange points a polish problem has room for before it is rebuilt larger.
_SLOTS = 24
# Pruning of a weighted-vibration optimum: support thresholds (relative to the largest
# amplitude) tried in turn, and how much the weighted objective may grow for a smaller support.
_PRUNE_LEVELS = (1e-4, 1e-3, 3e-3, 1e-2, 3e-2)
PRUNE_TOLERANCE = 1e-3
# Impulses below this fraction of the largest are dropped from a finished shaper when that
# costs nothing in verification (tidy).
TIDY_ZERO = 1e-5


def verify_shaper(shaper, spec):
    """The independent verification (:func:`shapedesign.verify.verify`), loaded on use.

    Parameters
    ----------
    shaper : Shaper
        The shaper to check.
    spec : ShaperSpec
        The problem.
    """
    from ..verify import verify

    return verify(shaper, spec)


@dataclass
class Context:
    """What one design needs and counts: the spec, the backend, whether to polish."""

    spec: ShaperSpec
    backend: object
    backend_options: dict
    polish: bool
    polish_rounds: int = 0
    polish_iterations: int = 0
    exchange_points: int = 0


def _violations(report):
    """Worst points above their tolerance, as ``(mode_index, frequency, damping_ratio)``."""
    out = []
    for p in report.worst_points:
        tol = p.tolerance
        if tol is not None and p.vibration > tol * (1.0 - 1e-7):
            out.append((p.mode_index, p.frequency, p.damping_ratio))
    return out


def _clean(shaper: Shaper) -> Shaper:
    """Drop round-off impulses of a polished shaper, keeping ``sum A``."""
    return grid_shaper(shaper.amplitudes, shaper.times, name=shaper.name, zero=1e-9)


# -- the grid path ------------------------------------------------------------------------------
def _grid_exchange(ctx, solver, sol, objective):
    """Exchange loop on a fixed grid: re-solve with the verifier's worst points until it passes.

    Also settles the damped normalisation (design.md §2): when the grid's end is not the
    shaper's last impulse, the grid constraint was optimistic, so the last grid amplitude is held
    away from zero (and, for the time-optimal search, the grid lengthened) until it holds.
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
    for _ in range(_EXCHANGE_ROUNDS + 1):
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
            return clean, report, sol
        if clean.n_impulses != shaper.n_impulses:
            report = verify_shaper(shaper, spec)
        if report.passed:
            return shaper, report, sol
        points = _violations(report)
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


def sparsify(solver, sol, last_sign=0, kind=None):
    """Re-solve on the support of ``sol`` so that round-off amplitudes become exact zeros.

    Interior-point solutions leave ~1e-9 on grid slots that are not impulses; dropping them
    would perturb ``V`` by as much, so the support is fixed and the program solved again.
    Returns ``sol`` itself when the restricted program is worse.

    Parameters
    ----------
    solver : GridSolver
        The grid solver of the problem (requirements, backend, statistics).
    sol : GridSolution
        A grid solution.
    last_sign : int
        Sign the last grid amplitude is held to (0: free).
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
        The grid solver of the problem (requirements, backend, statistics).
    sol : GridSolution
        A grid solution.
    last_sign : int
        Sign the last grid amplitude is held to (0: free).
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
    return _lengthen(solver, sol, last_sign, n_max)


# Longest lengthening (grid steps) of a time-optimal grid solution by the last-amplitude floor.
_LENGTHEN_STEPS = 50


def _lengthen(solver, sol, last_sign, n_max):
    """Shortest grid length above ``sol.n_steps`` feasible with the last-amplitude floor.

    The floor rarely costs more than a step or two, so the first lengths are tried in turn;
    beyond those the step doubles (``+1, +2, +3, +5, +9, ...``), and the bracket found is
    bisected, so a long lengthening costs ``O(log)`` solves rather than one a step. Returns the
    feasible solution, or ``None`` within ``_LENGTHEN_STEPS`` (and ``n_max``) steps.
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


# -- the polish path ----------------------------------------------------------------------------
def _collapse(shaper: Shaper) -> Shaper:
    """Merge impulses that the polish drove together and drop those it drove to zero.

    Two impulses at one time (or one of zero amplitude) make the polish degenerate; the same
    shaper with fewer impulses is a clean start for the next solve.
    """
    a, t = shaper.amplitudes.copy(), shaper.times
    small = np.abs(a) < 1e-6 * np.abs(a).max()
    if small.any() and not small.all():
        a[np.argmax(np.abs(a))] += a[small].sum()
        a, t = a[~small], t[~small]
    close = 1e-4 * max(shaper.duration, 1e-12)
    merged_a, merged_t = [a[0]], [t[0]]
    for ai, ti in zip(a[1:], t[1:], strict=True):
        if ti - merged_t[-1] < close and merged_a[-1] + ai != 0.0:
            total = merged_a[-1] + ai
            merged_t[-1] = (merged_a[-1] * merged_t[-1] + ai * ti) / total
            merged_a[-1] = total
        else:
            merged_a.append(ai)
            merged_t.append(ti)
    return Shaper.from_impulses(merged_a, merged_t, name=shaper.name)


def polish_exchange(ctx, req, start: Shaper, objective, max_duration, keep_signs=False):
    """Polish with times free and exchange worst points; ``(shaper, report)`` or ``None``.

    ``keep_signs``: every impulse keeps the sign it has in the start (per-impulse amplitude
    bounds, :mod:`.runs`).

    Parameters
    ----------
    ctx : Context
        The design's settings: the spec, the backend and whether to polish.
    req : Requirements
        The problem's numbers: constraint points, zero-vibration modes, bounds.
    start : Shaper
        The start (its impulse count is kept).
    objective : Objective or str
        What the design minimises.
    max_duration : float or None
        Longest shaper allowed, s.
    keep_signs : bool
        Every impulse keeps the sign it has in the start.
    """
    from .polish import Polisher

    spec = ctx.spec
    added: list = []
    polishers: dict = {}
    current = start
    fallback = None  # the start before a collapse, should the collapsed count fail
    floor = 0  # collapsing below this count was tried and failed
    for _ in range(_EXCHANGE_ROUNDS):
        m = current.n_impulses
        if m < 2 or m > MAX_POLISH_IMPULSES or ctx.polish_rounds >= _POLISH_BUDGET:
            return None
        if m not in polishers or len(added) > polishers[m].slots:
            # (Re)built with room for every exchange point so far and as many again.
            slots = max(_SLOTS, 2 * len(added))
            try:
                polishers[m] = Polisher(
                    req,
                    m,
                    objective,
                    max_duration,
                    reference_time=max(start.duration, 1e-9),
                    slots=slots,
                    signs=current.amplitudes if keep_signs else None,
                )
            except Exception:  # noqa: BLE001 - a failed model build falls back to the grid
                return None
        polisher = polishers[m]
        polisher.add_points([p for p in added if p not in polisher.added])
        try:
            result = polisher.solve(current)
        except RuntimeError:  # a CasADi evaluation error: fall back to the grid shaper
            return None
        ctx.polish_rounds += 1
        ctx.polish_iterations += result.iterations
        if not result.success or result.shaper is None:
            if fallback is None:
                return None
            # The merged impulses were needed (a band at the limit of the smaller count).
            floor = m + 1
            current, fallback = fallback, None
            continue
        collapsed = _collapse(result.shaper)
        if floor <= collapsed.n_impulses < m:
            # Should the smaller count fail, restart from this solve's (well separated) start.
            fallback = current
            current = collapsed
            continue
        shaper = _clean(result.shaper)
        report = verify_shaper(shaper, spec)
        if report.passed:
            return shaper, report
        points = _violations(report)
        if not points:
            return None
        ctx.exchange_points += len(points)
        added += points
        current = result.shaper
    return None


def _split(shaper: Shaper, dt: float):
    """Starts with one more impulse: each interior impulse split in two, ``dt`` apart."""
    a, t = shaper.amplitudes, shaper.times
    for i in range(1, a.size - 1):
        amps = np.r_[a[:i], a[i] / 2, a[i] / 2, a[i + 1 :]]
        times = np.r_[t[:i], t[i] - dt / 2, t[i] + dt / 2, t[i + 1 :]]
        yield Shaper(amps, times)


def polish_points(solver):
    """Requirements for the polish: the grid's generated (active) points when it has them.

    The points a grid solve needed are those that matter near the optimum; the exchange loop
    adds any others the verifier finds violated.

    Parameters
    ----------
    solver : GridSolver
        The grid solver of the problem (requirements, backend, statistics).
    """
    if solver.active is None or solver.active.size != solver.req.frequency.size:
        return solver.req
    return solver.req.subset(solver.active)


def polish_grid(ctx, req, grid, objective):
    """Polish from the merged grid solution; if that fails, from one impulse more.

    A grid too coarse to separate two close impulses merges them (four-impulse optima near
    the EI's insensitivity limit); splitting an interior impulse recovers the structure.

    Parameters
    ----------
    ctx : Context
        The design's settings: the spec, the backend and whether to polish.
    req : Requirements
        The problem's numbers: constraint points, zero-vibration modes, bounds.
    grid : GridSolution
        A grid optimum (amplitudes on the grid ``j dt``).
    objective : Objective or str
        What the design minimises.
    """
    start = merge_runs(grid.amplitudes, grid.times)
    if start.n_impulses < 2:
        return None
    a_lo, a_hi = req.amplitude_bounds
    slack = 1e-6 * max(1.0, abs(a_lo), abs(a_hi))
    if np.any(start.amplitudes > a_hi + slack) or np.any(start.amplitudes < a_lo - slack):
        # Runs of saturated amplitudes (bang-bang, signed shapers): the optimum is spread over
        # the grid, not a few impulses, and merging it would break the bounds.
        return None
    polished = polish_exchange(ctx, req, start, objective, ctx.spec.max_duration)
    if polished is not None:
        return polished
    best = None
    if start.n_impulses > RETRY_IMPULSES:
        return None  # fail fast: splits of a many-impulse start fail as it did
    for alt in itertools.islice(_split(start, grid.dt), _SPLIT_TRIES):
        got = polish_exchange(ctx, req, alt, objective, ctx.spec.max_duration)
        if got is not None and (best is None or got[0].duration < best[0].duration):
            best = got
    return best


def tidy(shaper, report, spec, zero=TIDY_ZERO):
    """Drop impulses below ``zero`` times the largest, if the verification does not suffer.

    The dropped amplitude goes to the largest impulse (``sum A`` kept). The clean shaper is
    kept when it passes (a passing shaper must stay passing), or, for a shaper that fails
    anyway (a best effort), when its worst vibration grows by less than ``1e-4`` relative.
    Returns ``(shaper, report)``.

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    report : VerificationReport
        The verifier's report on the shaper.
    spec : ShaperSpec
        The problem.
    zero : float
        Impulses of smaller magnitude are dropped.
    """
    a = shaper.amplitudes
    if shaper.n_impulses < 2 or not np.any(np.abs(a) < zero * np.abs(a).max()):
        return shaper, report
    clean = grid_shaper(a, shaper.times, name=shaper.name, zero=zero)
    new = verify_shaper(clean, spec)
    if new.passed:
        return clean, new
    if report.passed:
        return shaper, report
    if new.worst_vibration <= report.worst_vibration * (1 + 1e-4) + 1e-12:
        return clean, new
    return shaper, report


def finish(ctx, solver, grid, objective):
    """From a grid solution to a verified shaper: polish (if allowed), else grid exchange.

    Parameters
    ----------
    ctx : Context
        The design's settings: the spec, the backend and whether to polish.
    solver : GridSolver
        The grid solver of the problem (requirements, backend, statistics).
    grid : GridSolution
        A grid optimum (amplitudes on the grid ``j dt``).
    objective : Objective or str
        What the design minimises.
    """
    objective = Objective(objective)
    stats = {"grid_steps": grid.n_steps, "time_step": grid.dt, "polished": False}
    if objective.minimax and solver.req.hard.any() and grid.level > 1.0:
        # A tolerance no shaper within max_duration reaches: neither the polish nor the
        # exchange can make it pass, so the best effort is the grid optimum itself.
        sol = sparsify(solver, grid)
        shaper = grid_shaper(sol.amplitudes, sol.times)
        return (*tidy(shaper, verify_shaper(shaper, ctx.spec), ctx.spec), stats)
    if ctx.polish and objective.weighted:
        return _finish_weighted(ctx, solver, grid, stats)
    if ctx.polish:
        polished = polish_grid(ctx, polish_points(solver), grid, objective)
        if polished is not None:
            shaper, report = polished
            if objective.time_optimal:
                better = shaper.duration <= grid.duration * (1 + 1e-9) + 1e-12
            else:
                # The grid's level is its minimax value over every design point.
                better = worst_ratio(shaper, solver.req) <= grid.level * (1 + 1e-7) + 1e-12
            if better:
                stats["polished"] = True
                return shaper, report, stats
    shaper, report, final = _grid_exchange(ctx, solver, grid, objective)
    if final is not None:
        stats["grid_steps"] = final.n_steps
    return shaper, report, stats


def _finish_weighted(ctx, solver, grid, stats):
    """Weighted vibration: the pruned grid optimum, then its times freed by the polish.

    Pruning leaves pairs of adjacent grid amplitudes (one impulse between two grid times);
    merged, they start the polish, which is kept when it verifies and does not raise the
    weighted objective above the grid shaper's.
    """
    shaper, report, final = _grid_exchange(ctx, solver, grid, Objective.MIN_WEIGHTED_VIBRATION)
    if final is not None:
        stats["grid_steps"] = final.n_steps
    if not report.passed or final is None:
        return shaper, report, stats
    polished = polish_grid(ctx, polish_points(solver), final, Objective.MIN_WEIGHTED_VIBRATION)
    if polished is not None:
        value = Objective.MIN_WEIGHTED_VIBRATION.value(polished[0], solver.req)
        if value <= Objective.MIN_WEIGHTED_VIBRATION.value(shaper, solver.req) * (1 + 1e-9) + 1e-15:
            stats["polished"] = True
            return polished[0], polished[1], stats
    return shaper, report, stats
