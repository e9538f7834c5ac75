"""From a grid solution to a verified shaper: the polish (:mod:`.polish_loop`) when the times
may move, else the exchange loop on the grid (:mod:`.grid_exchange`).

The names of both loops and of :mod:`.context` stay importable from here.
"""

from __future__ import annotations

from ..spec.objective import Objective, worst_ratio
from .context import TIDY_ZERO, Context, tidy, verify_shaper
from .extract import grid_shaper
from .grid_exchange import PRUNE_TOLERANCE, grid_exchange, prune_weighted, sparsify
from .grid_exchange import lengthen as _lengthen  # noqa: F401 - importable here, as before
from .polish_loop import collapse as _collapse  # noqa: F401 - importable here, as before
from .polish_loop import polish_exchange, polish_grid, polish_points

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
    "TIDY_ZERO",
]


def finish(ctx, solver, grid, objective):
    """From a grid solution to a verified shaper: polish (if allowed), else grid exchange.

    Parameters
    ----------
    ctx : Context
        The design's settings (``polish`` chooses the polish or the grid exchange).
    solver : GridSolver
        The grid solver of the problem; its requirements gain any exchanged points.
    grid : GridSolution
        The grid optimum to finish.
    objective : Objective or str
        ``min-duration``, ``min-vibration`` or ``min-weighted-vibration``.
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
    polished = None
    req = solver.req
    if ctx.polish:
        polished = polish_grid(ctx, polish_points(solver), grid, objective)
        no_worse = polished is not None and _no_worse(
            polished[0], grid.duration, grid.level, req, objective
        )
        if no_worse:
            stats["polished"] = True
            return (*polished, stats)
    shaper, report, final = grid_exchange(ctx, solver, grid, objective)
    if final is not None:
        stats["grid_steps"] = final.n_steps
    # The grid optimum is optimistic between its points: its exchange may end worse than the
    # (verified) polish that was not better than the grid optimum itself.
    if polished is not None and (
        not report.passed
        or _no_worse(polished[0], shaper.duration, worst_ratio(shaper, req), req, objective)
    ):
        stats["polished"] = True
        return (*polished, stats)
    return shaper, report, stats


def _no_worse(shaper, duration, level, req, objective) -> bool:
    """A polished shaper no longer (time-optimal) or no worse (minimax) than a grid one."""
    if objective.time_optimal:
        return shaper.duration <= duration * (1 + 1e-9) + 1e-12
    # The grid's level is its minimax value over every design point.
    return worst_ratio(shaper, req) <= level * (1 + 1e-7) + 1e-12


def _finish_weighted(ctx, solver, grid, stats):
    """Weighted vibration: the pruned grid optimum, then its times freed by the polish.

    Pruning leaves pairs of adjacent grid amplitudes (one impulse between two grid times);
    merged, they start the polish, which is kept when it verifies and does not raise the
    weighted objective above the grid shaper's.
    """
    shaper, report, final = grid_exchange(ctx, solver, grid, Objective.MIN_WEIGHTED_VIBRATION)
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
