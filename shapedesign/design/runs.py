"""Amplitude bounds as per-impulse bounds, when the grid optimum is runs of saturated slots.

On a design grid the amplitude bounds ``[a_min, a_max]`` hold for every *slot*. Without
partial-sum bounds that tie runs together, a signed (or ``a_max < 1``) time-optimal grid optimum
saturates long runs of adjacent slots, e.g. ``+1, +1, +1, +0.2, -0.25, -0.25, ...``: each run
emulates one impulse larger than the bound, and as the grid refines the run shortens while its
sum stays, so the per-slot bound limits nothing physical (a fine grid of 0.2 ms "impulses" of
amplitude 1 is a 4-unit impulse to any mode below a few hundred Hz).

So, with continuous times (the polish), the designer reads the bounds as bounds on each
*impulse*, an impulse being a maximal run of adjacent grid slots of one sign (what
:func:`~shapedesign.design.extract.merge_runs` merges). The runs of the grid optimum give the
impulse count and sign pattern; their merged amplitudes, clipped to the bounds, start the CasADi
polish, which enforces the bounds on every impulse and frees the times. For zero vibration with
amplitudes in ``[-P, 1]`` the grid runs are ``+, -, +`` and the polish returns the
specified-negative-amplitude shaper of Singhose, Singer & Seering (1997), the time-optimal
three-impulse shaper with its negative impulse at ``-P``. The result is optimal for its impulse
count and sign pattern (a local optimum of the polish), not over every impulse count: with more
impulses allowed, coincident ones would again add up past the bound.

With a ``sample_time`` (or ``polish=False``) every impulse is a grid slot and the bounds stay
per slot, which is what a sampled command applies.
"""

from __future__ import annotations

import numpy as np

from ..shaper import Shaper
from ..spec.objective import Objective, worst_ratio
from .context import Context, verify_shaper
from .extract import grid_shaper, merge_runs
from .grid_exchange import sparsify
from .outcome import Outcome, solve_stats
from .polish_loop import polish_exchange, polish_points
from .resources import MAX_POLISH_IMPULSES
from .result import DesignStatus

__all__ = [
    "runs_break_bounds",
    "fit_bounds",
    "per_impulse_starts",
    "alternating_starts",
    "polish_per_impulse",
    "best_effort",
    "positive_bound",
    "per_impulse_outcome",
    "unbounded_outcome",
]

# Time stretches of the start: a grid optimum that saturates runs is shorter than the
# per-impulse optimum, so longer starts are also tried.
_STRETCHES = (1.0, 1.5, 2.5)
# Impulse counts of the alternating starts, and their durations relative to the grid optimum.
_COUNTS = (3, 5, 7, 9)
_LONGER = (1.2, 1.4, 1.7)


def runs_break_bounds(grid, req) -> bool:
    """True when merging the grid optimum's runs gives impulses outside the amplitude bounds.

    Parameters
    ----------
    grid : GridSolution
        The grid optimum whose runs of adjacent slots are merged.
    req : Requirements
        Its ``amplitude_bounds`` are the limits each merged run is held to.
    """
    return req.outside_bounds(merge_runs(grid.amplitudes, grid.times).amplitudes)


def fit_bounds(amplitudes, lo, hi):
    """Clip to ``[lo, hi]`` and restore ``sum A = 1`` on the impulses with room to move.

    Parameters
    ----------
    amplitudes : array_like
        Impulse amplitudes.
    lo : float
        Lower amplitude bound.
    hi : float
        Upper amplitude bound.
    """
    a = np.clip(np.asarray(amplitudes, dtype=float), lo, hi)
    for _ in range(a.size):
        gap = 1.0 - a.sum()
        room = (hi - a) if gap > 0 else (a - lo)
        free = room > 1e-12
        if abs(gap) < 1e-12 or not free.any():
            break
        share = np.minimum(room[free], abs(gap) / free.sum())
        a[free] += np.sign(gap) * share
    return a


def per_impulse_starts(grid, req):
    """Polish starts from the grid's runs: merged, fitted into the bounds, then stretched.

    Yields shapers with one impulse per run (the run's sign pattern), amplitudes within
    ``req.amplitude_bounds`` summing to 1, at the runs' mean times scaled by each stretch; for
    positive bounds also the runs split into as many impulses as the bound needs.

    Parameters
    ----------
    grid : GridSolution
        The grid optimum whose runs give the starts' count, signs and times.
    req : Requirements
        Its ``amplitude_bounds`` are fitted (and, for positive bounds, split) into.
    """
    merged = merge_runs(grid.amplitudes, grid.times)
    if merged.n_impulses < 2:
        return
    lo, hi = req.amplitude_bounds
    amps = fit_bounds(merged.amplitudes, lo, hi)
    keep = np.abs(amps) > 1e-9
    if keep.sum() < 2:
        return
    for stretch in _STRETCHES:
        yield Shaper(amps[keep], merged.times[keep] * stretch)
    if req.positive and hi > 0:
        # Positive with a_max < 1: clipping may leave too little amplitude to sum to 1; split
        # each run past the bound into enough equal impulses, a grid step apart.
        parts = np.maximum(1, np.ceil(merged.amplitudes / hi - 1e-9)).astype(int)
        if np.any(parts > 1):
            a = np.repeat(merged.amplitudes / parts, parts)
            offsets = np.concatenate([np.arange(k) - 0.5 * (k - 1) for k in parts]) * grid.dt
            t = np.repeat(merged.times, parts) + offsets
            yield Shaper.from_impulses(a, t - t.min())
        # And the fewest impulses the bound admits, equal and evenly spread: the split runs
        # can converge to coincident pairs (one impulse past the bound) instead.
        fewest = int(np.ceil(1.0 / hi - 1e-9))
        if 2 <= fewest <= MAX_POLISH_IMPULSES and hi < 1.0:
            yield Shaper(np.full(fewest, 1.0 / fewest), np.linspace(0.0, merged.duration, fewest))


def alternating_starts(duration, req, counts=_COUNTS):
    """Impulse sequences ``+, -, +, ..., +`` of each count, negatives at half the bound.

    The structure of the negative-impulse shapers of Singhose, Singer & Seering (1997): equal
    positive impulses, evenly spread over ``duration`` (s), summing to 1.

    Parameters
    ----------
    duration : float
        Span of the starts, s.
    req : Requirements
        The problem's numbers: constraint points, zero-vibration modes, bounds.
    counts : sequence of int
        Impulse counts to try.
    """
    lo, hi = req.amplitude_bounds
    for m in counts:
        n_neg = m // 2
        neg = 0.5 * lo
        pos = (1.0 - n_neg * neg) / (m - n_neg)
        if lo >= 0.0 or pos > hi:
            continue
        amps = np.where(np.arange(m) % 2 == 0, pos, neg)
        yield Shaper(amps, np.linspace(0.0, duration, m))


def polish_per_impulse(ctx, req, grid, objective, polish, seeds=None):
    """The best verified per-impulse polish, or ``None``.

    ``polish(ctx, req, start, objective, max_duration, keep_signs)`` is the exchange-loop
    polish of :mod:`.finish`. First the grid's own runs start it (:func:`per_impulse_starts`, in
    turn until one verifies); when none does, alternating sequences of 3, 5, 7 and 9 impulses
    do (:func:`alternating_starts`), each first spread to a feasible point by a min-vibration
    polish over a duration somewhat longer than the grid optimum (which, with bounds per slot,
    is a lower bound), then shortened. The shortest (``min-duration``) or least-vibration
    result that passes verification, per-impulse amplitude bounds included, wins.

    Parameters
    ----------
    ctx : Context
        The design's settings (``spec.max_duration`` limits the polish) and counters.
    req : Requirements
        The points and bounds the polish enforces, the bounds per impulse.
    grid : GridSolution
        The grid optimum whose runs start the polish (and set the starts' durations).
    objective : Objective
        ``min-duration``: the shortest result wins; otherwise the least vibration.
    polish : callable
        The exchange-loop polish, ``polish(ctx, req, start, objective, max_duration, keep_signs)``.
    seeds : callable, optional
        ``seeds() -> list of Shaper``: shapers the problem admits
        (:func:`~.admissible.admissible_seeds`), each with its polish within the bounds
        competing with the grid's own starts; the alternating starts run only when none of
        them verifies.
    """
    best = None
    limit = ctx.spec.max_duration
    for start in per_impulse_starts(grid, req):
        got = polish(ctx, req, start, objective, limit, True)
        if got is not None and got[1].passed:
            # The later starts (stretched, split) are for a grid structure the first cannot
            # settle; from a settled one they cost up to 360 IPOPT iterations each, in vain.
            best = got
            break
    if req.positive:
        return best
    for seed in seeds() if seeds is not None and objective.time_optimal else []:
        # The seed itself qualifies (verified against this problem); its polish may be shorter.
        sub = Context(ctx.spec, ctx.backend, ctx.backend_options, ctx.polish)
        for got in (
            (seed, verify_shaper(seed, ctx.spec)),
            polish(sub, req, seed, objective, limit, True),
        ):
            if got is not None and got[1].passed and objective.better(got, best):
                best = got
    if best is not None:
        return best
    lengths = [grid.duration * f for f in _LONGER]
    if not objective.time_optimal:
        lengths = [limit]  # least vibration: all the time there is
    elif limit is not None:
        lengths = sorted({min(t, limit) for t in lengths})
    for count in _COUNTS:
        # Each count with the polish budget of a design of its own: the grid's starts and the
        # first count's exchange rounds spent the shared one, so a band of I = 0.6 within
        # [-1, 1] never tried 5, 7 or 9 impulses and fell back to the positive 1.367 s.
        sub = Context(ctx.spec, ctx.backend, ctx.backend_options, ctx.polish)
        found = None
        for length in lengths:
            for start in alternating_starts(length, req, (count,)):
                spread = polish(sub, req, start, Objective.MIN_VIBRATION, length, True)
                if spread is None and objective.time_optimal:
                    continue
                if objective.time_optimal:
                    found = polish(sub, req, spread[0], objective, limit, True)
                else:
                    found = spread
            if found is not None and found[1].passed:
                break
        ctx.polish_rounds += sub.polish_rounds
        ctx.polish_iterations += sub.polish_iterations
        ctx.exchange_points += sub.exchange_points
        if found is None or not found[1].passed:
            continue
        if not objective.better(found, best):
            break  # one more pair of impulses no longer helps
        best = found
    return best


def best_effort(ctx, req, grid, per_impulse, limit=None):
    """Least-vibration polish within ``max_duration`` for a spec no shaper meets, or ``None``.

    ``limit`` (s) replaces ``max_duration``: how long the shaper may be.

    An infeasible spec still gets its best shaper (design.md §3): from the grid optimum's
    merged runs (per-impulse bounds: also from alternating starts), one min-vibration polish
    without exchange; the candidate with the smallest verified worst vibration that keeps the
    amplitude bounds wins. ``(shaper, report)``; the report fails (the spec is infeasible).

    Parameters
    ----------
    ctx : Context
        The design's settings (``spec``, ``max_duration``) and polish counters.
    req : Requirements
        The points and bounds of the min-vibration polish.
    grid : GridSolution
        The grid optimum of the infeasible spec, whose runs start the polish.
    per_impulse : bool
        Keep each impulse's sign (per-impulse bounds).
    limit : float, optional
        How long the shaper may be, s (default ``max_duration``).
    """
    from .polish import Polisher

    limit = ctx.spec.max_duration if limit is None else limit
    if limit is None:
        return None
    if per_impulse:
        starts = list(per_impulse_starts(grid, req))[:1]
        if not req.positive:
            starts += list(alternating_starts(0.9 * limit, req))
    else:
        starts = [merge_runs(grid.amplitudes, grid.times)]
    best = None
    for start in starts:
        if not 2 <= start.n_impulses <= MAX_POLISH_IMPULSES:
            continue
        try:
            polisher = Polisher(
                req,
                start.n_impulses,
                Objective.MIN_VIBRATION,
                limit,
                reference_time=limit,
                signs=start.amplitudes if per_impulse else None,
            )
            got = polisher.solve(start)
        except (RuntimeError, ValueError):
            continue
        ctx.polish_rounds += 1
        ctx.polish_iterations += got.iterations
        shaper = got.shaper
        if shaper is None or shaper.duration > limit * (1 + 1e-9):
            continue
        if abs(float(shaper.amplitudes.sum()) - 1.0) > 1e-6:
            continue  # IPOPT stopped short of the unity-gain constraint
        if req.outside_bounds(shaper.amplitudes):
            continue
        report = verify_shaper(shaper, ctx.spec)
        if best is None or report.worst_vibration < best[1].worst_vibration:
            best = (shaper, report)
    return best


def positive_bound(ctx, spec, out, min_duration):
    """The positive optimum when it is shorter than ``out`` and meets ``spec``, else ``None``.

    With ``amplitudes.min <= 0`` and ``amplitudes.max >= 1`` every positive shaper (amplitudes
    in ``[0, 1]`` summing to 1) has each impulse within the bounds, so the positive time-optimal
    shaper bounds the signed one from above. When the per-impulse search falls back to a
    least-vibration shaper that bound may be the better answer; the verifier, run against the
    signed spec (partial sums included), decides whether it qualifies.

    Parameters
    ----------
    ctx : Context
        The design's settings; its polish counters gain the positive design's.
    spec : ShaperSpec
        The signed problem.
    out : object
        The signed design's outcome (``status``, ``shaper``).
    min_duration : callable
        The time-optimal designer, ``min_duration(ctx, spec) -> outcome``.

    Returns
    -------
    tuple or None
        ``(shaper, report, message, duration, stats)`` of the positive optimum, or ``None``.
    """
    lo, hi = spec.amplitudes.min, spec.amplitudes.max
    if not (lo <= 0.0 and hi >= 1.0) or (lo == 0.0 and hi == 1.0):
        return None
    fields = {**spec.model_dump(), "amplitudes": {"min": 0.0, "max": 1.0}}
    ps = spec.partial_sums
    if ps is not None and ps.min <= 0.0 and ps.max >= 1.0:
        fields["partial_sums"] = None  # a positive shaper's partial sums rise within [0, 1]
    positive = type(spec).model_validate(fields)  # validated anew: derived fields follow
    fresh = Context(positive, ctx.backend, ctx.backend_options, ctx.polish)  # its own budgets
    candidate = min_duration(fresh, positive)
    ctx.polish_rounds += fresh.polish_rounds
    ctx.polish_iterations += fresh.polish_iterations
    if candidate.shaper is None or candidate.status is not DesignStatus.OPTIMAL:
        return None
    shaper = candidate.shaper
    report = verify_shaper(shaper, spec)
    longer = out.status is DesignStatus.OPTIMAL and shaper.duration >= out.shaper.duration
    if not report.passed or longer:
        return None
    text = (
        f"time-optimal shaper: {shaper.n_impulses} impulses, duration {shaper.duration:.6g} s: "
        f"the positive optimum, every impulse within the bounds [{lo:g}, {hi:g}]; no shorter "
        "signed shaper with every impulse within them was found"
    )
    return shaper, report, text, shaper.duration, {**candidate.stats, "per_impulse": True}


def per_impulse_outcome(ctx, solver, grid, objective, seeds=None):
    """The grid optimum's runs as single impulses within the amplitude bounds, polished.

    An :class:`Outcome` for ``min-duration``, else ``(shaper, report, stats, text)``;
    ``None`` when no polish from the runs verifies (the caller then keeps the per-slot grid
    shaper). See the module docstring for why the bounds hold per impulse here.

    Parameters
    ----------
    ctx : Context
        The design's settings and its polish counters.
    solver : GridSolver
        Its polish points and bounds; its work goes into the statistics.
    grid : GridSolution
        The grid optimum whose runs start the per-impulse polish.
    objective : Objective
        ``min-duration`` gives an :class:`Outcome`, a minimax objective the tuple.
    seeds : callable, optional
        As for :func:`polish_per_impulse`.
    """
    got = polish_per_impulse(ctx, polish_points(solver), grid, objective, polish_exchange, seeds)
    if got is None:
        return None
    shaper, report = got
    stats = solve_stats(
        solver,
        {"grid_steps": grid.n_steps, "time_step": grid.dt, "polished": True, "per_impulse": True},
    )
    lo, hi = solver.req.amplitude_bounds
    text = (
        f"{shaper.n_impulses} impulses, each within the amplitude bounds [{lo:g}, {hi:g}] "
        "(optimal for its impulse count and sign pattern)"
    )
    if objective.time_optimal:
        return Outcome(
            DesignStatus.OPTIMAL,
            shaper,
            report,
            f"time-optimal shaper: {text}, duration {shaper.duration:.6g} s",
            shaper.duration,
            stats,
        )
    return shaper, report, stats, text


_ADVICE = "add partial_sums bounds, or a sample_time (bounds per sample), see design.runs"


def unbounded_outcome(ctx, solver, grid, limit, objective) -> Outcome:
    """No shaper with every impulse within the amplitude bounds: a failure, never a success.

    The grid optimum's runs of adjacent slots add up past the bounds (see the module docstring)
    and no per-impulse polish verified. The result carries the best shaper found whose impulses
    are each within the bounds (a least-vibration polish within ``limit`` s) and its vibration,
    or, when there is none, the per-slot grid shaper; its status is ``INFEASIBLE``.

    Parameters
    ----------
    ctx : Context
        The design's settings and counters (the best-effort polish adds to them).
    solver : GridSolver
        Bounds and points of the problem; its work goes into the statistics.
    grid : GridSolution
        The grid optimum whose runs add up past the bounds.
    limit : float
        How long the best-effort shaper may be, s.
    objective : Objective
        What the design minimises (the outcome's value: duration or worst vibration ratio).
    """
    lo, hi = solver.req.amplitude_bounds
    runs = merge_runs(grid.amplitudes, grid.times)
    text = (
        f"no shaper with every impulse within the amplitude bounds [{lo:g}, {hi:g}] was found: "
        f"the grid optimum's runs of adjacent slots add up to impulses of "
        f"{runs.amplitudes.min():.4g} to {runs.amplitudes.max():.4g}"
    )
    best = best_effort(ctx, polish_points(solver), grid, True, limit)
    stats = {"grid_steps": grid.n_steps, "time_step": grid.dt, "per_impulse": best is not None}
    if best is not None:
        shaper, report = best
        text += (
            f"; the best shaper found with every impulse within them ({shaper.n_impulses} "
            f"impulses, {shaper.duration:.6g} s) leaves worst vibration "
            f"{report.worst_vibration:.4g}"
        )
        status = DesignStatus.OPTIMAL if report.passed else DesignStatus.INFEASIBLE
        if report.passed:
            text = f"{shaper.n_impulses} impulses within the bounds, {shaper.duration:.6g} s "
            text += "(a least-vibration shaper: shorter ones were not found)"
    else:
        sol = sparsify(solver, grid)
        shaper = grid_shaper(sol.amplitudes, sol.times)
        report = verify_shaper(shaper, ctx.spec)
        text += "; returned: the per-slot grid shaper, whose runs break the bounds; " + _ADVICE
        status = DesignStatus.INFEASIBLE
    value = (
        shaper.duration if Objective(objective).time_optimal else worst_ratio(shaper, solver.req)
    )
    return Outcome(status, shaper, report, text, value, solve_stats(solver, stats))
