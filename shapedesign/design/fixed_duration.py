"""Designs of a fixed duration: the least (weighted) vibration within ``max_duration``."""

from __future__ import annotations

import math

from .finish import finish
from .formulation import base_time_step, requirements
from .outcome import Outcome, solve_stats, tolerance_text
from .result import DesignStatus
from .runs import per_impulse_outcome, runs_break_bounds, unbounded_outcome
from .search import GridSolver

__all__ = ["fixed_duration"]


def fixed_duration(ctx, spec, objective) -> Outcome:
    """The best shaper within ``max_duration``: least (weighted) vibration, verified.

    One grid solve over the whole duration, then the per-impulse polish when the optimum's runs
    break the amplitude bounds (:mod:`.runs`), else :func:`~.finish.finish`.

    Parameters
    ----------
    ctx : Context
        The design's settings (backend, polish) and counters.
    spec : ShaperSpec
        The problem (with ``max_duration``).
    objective : Objective
        ``min-vibration`` or ``min-weighted-vibration``.
    """
    req = requirements(spec)
    solver = GridSolver(req, ctx.backend, ctx.backend_options)
    dt = base_time_step(spec)
    n = max(1, int(math.floor(spec.max_duration / dt + 1e-9)))
    grid = solver.solve(n, dt, kind=objective.grid_kind)
    if grid.status != "optimal":
        stats = solve_stats(solver, {"grid_steps": n, "time_step": dt})
        if grid.status == "infeasible":
            return Outcome(
                DesignStatus.INFEASIBLE,
                None,
                None,
                f"no shaper within {spec.max_duration:g} s meets the constraints",
                stats=stats,
            )
        return Outcome(
            DesignStatus.SOLVER_ERROR,
            None,
            None,
            f"solver failed: {grid.status} ({'; '.join(solver.errors)})",
            stats=stats,
        )
    got = None
    slotted = ctx.polish and objective.minimax and runs_break_bounds(grid, req)
    if slotted:
        got = per_impulse_outcome(ctx, solver, grid, objective)
        if got is None:
            return unbounded_outcome(ctx, solver, grid, spec.max_duration, objective)
    shaper, report, stats = got[:3] if got else finish(ctx, solver, grid, objective)
    value = objective.value(shaper, solver.req)
    if objective.weighted:
        what = f"weighted mean square vibration {value:.4g}"
    else:
        what = f"worst vibration {report.worst_vibration:.4g}"
    stats = solve_stats(solver, stats)
    if not report.passed:
        hard = [c.name for c in report.failed]
        status = DesignStatus.VERIFICATION_FAILED
        if objective.minimax and solver.req.hard.any() and value > 1.0:
            status = DesignStatus.INFEASIBLE
            what += "; " + tolerance_text(solver.req, value)
        return Outcome(status, shaper, report, f"{what}; failed: {', '.join(hard)}", value, stats)
    return Outcome(
        DesignStatus.OPTIMAL,
        shaper,
        report,
        f"{shaper.n_impulses} impulses over {shaper.duration:.6g} s, {what}",
        value,
        stats,
    )
