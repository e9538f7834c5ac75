"""Time-optimal designs: the shortest shaper that meets a spec, and why none does.

:func:`min_duration` searches the shortest feasible grid (:mod:`.search`), then polishes and
verifies (:mod:`.finish`); :func:`convolved` designs each mode alone and convolves the shapers.
An infeasible spec comes back with what is reachable: the best shaper within the limit and the
duration that would be needed.
"""

from __future__ import annotations

import math

from ..shaper import Shaper
from ..spec.objective import Objective, worst_ratio
from . import resources
from .admissible import admissible_seeds
from .context import Context, verify_shaper
from .extract import grid_shaper
from .finish import finish, polish_grid, polish_points, sparsify
from .formulation import base_time_step, requirements
from .outcome import Outcome, optimal_text, solve_stats, tolerance_text
from .result import DesignStatus
from .runs import (
    best_effort,
    per_impulse_outcome,
    positive_bound,
    runs_break_bounds,
    unbounded_outcome,
)
from .search import (
    COARSE_STEPS_PER_PERIOD,
    GridSolver,
    duration_lower_bound,
    max_steps,
    peak_points,
    search,
    shortest,
)

__all__ = ["min_duration", "convolved"]

# Without max_duration the time-optimal search gives up beyond this many longest periods.
_CAP_PERIODS = resources.CAP_PERIODS
# Coarse-grid steps of slack in the time-optimal search when the polish follows.
_COARSE_SLACK = 2


def _time_step_factor(spec, dt):
    """Coarse-grid multiple of ``dt``: about 25 steps per shortest period."""
    coarse = 1.0 / (COARSE_STEPS_PER_PERIOD * spec.highest_frequency)
    return max(1, int(round(coarse / dt)))


def _only_unit_impulse(spec) -> bool:
    """Partial sums pinned to 1: every partial sum is 1, so the shaper is one unit impulse."""
    ps = spec.partial_sums
    return ps is not None and ps.min >= 1.0 and ps.max <= 1.0


def _unit_impulse(spec) -> Outcome:
    shaper = Shaper([1.0], [0.0])
    report = verify_shaper(shaper, spec)
    status = DesignStatus.OPTIMAL if report.passed else DesignStatus.INFEASIBLE
    text = "partial_sums min = max = 1 leave one shaper, the unit impulse (no shaping)"
    if not report.passed:
        text = f"no shaper meets the spec: {text}, worst vibration {report.worst_vibration:.4g}"
    return Outcome(status, shaper, report, text, 0.0)


def min_duration(ctx, spec) -> Outcome:
    """The time-optimal shaper of ``spec``: the shortest grid, polished and verified.

    A coarse grid finds the impulse structure first; when its polish certifies (no design-grid
    shaper a step shorter exists) it is the answer, else the fine-grid search follows. Runs of
    slots that break the amplitude bounds go to the per-impulse polish (:mod:`.runs`).

    Parameters
    ----------
    ctx : Context
        The design's settings and counters.
    spec : ShaperSpec
        The problem (objective ``min-duration``).
    """
    if _only_unit_impulse(spec):
        return _unit_impulse(spec)
    req = requirements(spec)
    solver = GridSolver(req, ctx.backend, ctx.backend_options)
    dt = base_time_step(spec)
    cap = _CAP_PERIODS / spec.lowest_frequency
    k = _time_step_factor(spec, dt)
    n_max = max(1, min(max_steps(dt, spec.max_duration, cap), resources.slot_limit(spec) - 1))
    coarse = first = None
    slotted = False  # the grid optimum saturates runs of slots (see .runs)
    seeds = lambda: admissible_seeds(ctx, spec, min_duration)  # noqa: E731 - used lazily
    if k > 1 and n_max // k >= 2:
        # With the polish to follow, the coarse length need not be exact: a step or two of
        # slack saves solves, and a slightly longer start is strictly feasible for IPOPT.
        slack = _COARSE_SLACK if ctx.polish else 0
        coarse = shortest(solver, k * dt, n_max // k, duration_lower_bound(req), slack)
        if ctx.polish and coarse.best is not None and runs_break_bounds(coarse.best, req):
            out = per_impulse_outcome(ctx, solver, coarse.best, Objective.MIN_DURATION, seeds)
            if out is not None:
                return out
            slotted = True
        elif ctx.polish and coarse.best is not None:
            # The polish frees the times, so a coarse grid that finds the impulse structure is
            # enough; the fine grid is the fallback.
            polished = polish_grid(ctx, polish_points(solver), coarse.best, Objective.MIN_DURATION)
            # The polish may end a little longer than the coarse start: the exchange adds the
            # points between the grid's, at which the grid shaper was optimistic. The
            # certificate, not the start's length, decides.
            if polished is not None:
                shaper, report = polished
                # Certificate: no design-grid shaper a step shorter exists, so the polished one
                # is the global optimum to within a design-grid step (the polish alone is
                # only a local optimum of its impulse count).
                n_check = int(math.floor(shaper.duration / dt + 1e-9)) - 1
                if n_check < 1 or solver.infeasible(n_check, dt, peak_points(shaper, solver.req)):
                    stats = {
                        "grid_steps": coarse.best.n_steps,
                        "time_step": coarse.best.dt,
                        "polished": True,
                        "certified_steps": n_check,
                    }
                    return Outcome(
                        DesignStatus.OPTIMAL,
                        shaper,
                        report,
                        optimal_text(shaper),
                        shaper.duration,
                        solve_stats(solver, stats),
                    )
                first = polished
    found = search(solver, dt, n_max * dt, cap, k, coarse=coarse)
    if found.best is None:
        return _infeasible(ctx, spec, solver, found, dt, cap)
    if ctx.polish and not slotted and runs_break_bounds(found.best, req):
        out = per_impulse_outcome(ctx, solver, found.best, Objective.MIN_DURATION, seeds)
        if out is not None:
            return out
        slotted = True
    if slotted:
        out = unbounded_outcome(
            ctx, solver, found.best, 1.7 * found.best.duration, Objective.MIN_DURATION
        )
        shorter = positive_bound(ctx, spec, out, min_duration)  # never longer than positive
        return out if shorter is None else Outcome(DesignStatus.OPTIMAL, *shorter)
    shaper, report, stats = finish(ctx, solver, found.best, Objective.MIN_DURATION)
    if first is not None and report.passed and first[0].duration < shaper.duration:
        shaper, report = first
        stats["polished"] = True
    status = DesignStatus.OPTIMAL if report.passed else DesignStatus.VERIFICATION_FAILED
    message = (
        optimal_text(shaper)
        if report.passed
        else "the shaper did not pass verification: " + "; ".join(c.name for c in report.failed)
    )
    if report.passed and not stats.get("polished") and spec.sample_time is not None:
        message += _grid_text(found.best.n_steps, stats.get("grid_steps"), dt)
    return Outcome(status, shaper, report, message, shaper.duration, solve_stats(solver, stats))


def _grid_text(n_found, n_final, dt):
    """What the sample-grid search guarantees about the finished length.

    The bisection ends with ``n_found - 1`` infeasible at the design points, so no shaper on
    the grid one sample shorter meets them; the exchange and the damped-normalisation floor may
    have lengthened the grid since (``n_final``).
    """
    extra = (n_final or n_found) - n_found
    text = f" on the {dt:g} s sample grid"
    if extra <= 0:
        return text + " (optimal there: no grid shaper a sample shorter meets the design points)"
    return text + f" (within {extra} sample(s) of optimal there: lengthened to pass verification)"


def _infeasible(ctx, spec, solver, found, dt, cap):
    last = found.longest
    stats = solve_stats(solver, {"grid_steps": last.n_steps if last else 0, "time_step": dt})
    if last is not None and last.status == "error":
        msg = "; ".join(dict.fromkeys(solver.errors)) or last.status
        return Outcome(DesignStatus.SOLVER_ERROR, None, None, f"solver failed: {msg}", stats=stats)
    limit = spec.max_duration if spec.max_duration is not None else cap
    parts = [f"no shaper meets the spec within {limit:.6g} s"]
    shaper = report = None
    per_impulse = False
    if last is not None and last.status == "optimal" and solver.req.has_band:
        per_impulse = ctx.polish and runs_break_bounds(last, solver.req)
        last = sparsify(solver, last)
        shaper = grid_shaper(last.amplitudes, last.times)
        report = verify_shaper(shaper, spec)
        level = last.level
        polished = None
        if ctx.polish:
            polished = best_effort(ctx, polish_points(solver), last, per_impulse)
        if polished is not None and (
            per_impulse or polished[1].worst_vibration <= report.worst_vibration * (1 + 1e-3)
        ):
            # Merged and polished: a few impulses, each within the bounds, nearly as good as
            # (or, per impulse, the honest version of) the grid optimum.
            shaper, report = polished
            level = worst_ratio(shaper, solver.req)
        if per_impulse and polished is None:
            parts.append("amplitude bounds held per grid slot only (no per-impulse shaper found)")
        parts.append(tolerance_text(solver.req, level))
    elif last is not None and last.status == "infeasible":
        parts.append("the equality and bound constraints cannot be met there")
    if spec.max_duration is not None and per_impulse:
        # How long would it have to be, with the bounds per impulse? The design without limit.
        sub = spec.model_copy(update={"max_duration": None})
        sub_ctx = Context(sub, ctx.backend, ctx.backend_options, ctx.polish)
        longer = min_duration(sub_ctx, sub)
        ctx.polish_rounds += sub_ctx.polish_rounds
        if longer.shaper is not None and longer.status is DesignStatus.OPTIMAL:
            parts.append(f"a duration of about {longer.shaper.duration:.4g} s would be needed")
    elif spec.max_duration is not None:
        # How long would it have to be? A coarse search without the limit answers cheaply.
        k = _time_step_factor(spec, dt)
        probe = GridSolver(solver.req, ctx.backend, ctx.backend_options)
        longer = search(probe, k * dt, None, max(cap, 4 * spec.max_duration))
        solver.solves += probe.solves
        solver.iterations += probe.iterations
        stats.update(solve_stats(solver, {}))
        if longer.best is not None:
            parts.append(f"a duration of about {longer.best.duration:.4g} s would be needed")
    return Outcome(DesignStatus.INFEASIBLE, shaper, report, "; ".join(parts), stats=stats)


def convolved(ctx, spec) -> Outcome:
    """Design each mode alone (time-optimal), then convolve the shapers (seed §9.2.5).

    Parameters
    ----------
    ctx : Context
        The design's settings; its counters gain every mode's.
    spec : ShaperSpec
        The problem (``multimode: convolved``).
    """
    parts, totals = [], {"solves": 0, "iterations": 0, "solver_time": 0.0}
    steps, polished = [], []
    for i, mode in enumerate(spec.modes):
        sub = spec.model_copy(
            update={"modes": [mode], "multimode": "concurrent", "max_duration": None}
        )
        sub_ctx = Context(sub, ctx.backend, ctx.backend_options, ctx.polish)
        out = min_duration(sub_ctx, sub)
        ctx.polish_rounds += sub_ctx.polish_rounds
        ctx.polish_iterations += sub_ctx.polish_iterations
        ctx.exchange_points += sub_ctx.exchange_points
        for key in totals:
            totals[key] += out.stats.get(key, 0)
        steps.append(out.stats.get("grid_steps"))
        polished.append(bool(out.stats.get("polished")))
        if out.shaper is None or out.status is not DesignStatus.OPTIMAL:
            return Outcome(out.status, None, None, f"mode {i}: {out.message}", stats=totals)
        parts.append(out.shaper)
    shaper = parts[0]
    for other in parts[1:]:
        shaper = shaper.convolve(other)
    report = verify_shaper(shaper, spec)
    totals["grid_steps"] = steps
    totals["polished"] = all(polished)
    status = DesignStatus.OPTIMAL if report.passed else DesignStatus.VERIFICATION_FAILED
    message = (
        f"convolution of {len(parts)} time-optimal shapers: {shaper.n_impulses} impulses, "
        f"duration {shaper.duration:.6g} s"
    )
    if not report.passed:
        message += "; failed: " + ", ".join(c.name for c in report.failed)
        if spec.max_duration is not None and shaper.duration > spec.max_duration:
            status = DesignStatus.INFEASIBLE
    return Outcome(status, shaper, report, message, shaper.duration, totals)
