"""Step 2 of :func:`~shapedesign.command.optimal.time_optimal`: the shortest feasible grid.

Feasibility is monotone in the final time (a feasible input can wait at the goal), so the
fewest feasible samples are found by doubling from a lower bound and then bisecting
(:func:`shapedesign.solvers.bisect`). A move much shorter than a mode period is searched again
on a finer automatic grid; under a deflection bound the bound is tightened by the overshoot
seen between the samples and the search repeated.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..solvers import bisect
from ..solvers.status import Status
from ._arguments import Setup
from ._bounds import SampleCapError, sample_cap_message, search_plan
from ._lp import GridProblem, lift, solve_grid
from .check import dense_peak_deflection

__all__ = ["GridSearch", "grid_search", "shortest_grid"]


@dataclass(frozen=True)
class GridSearch:
    """Outcome of the grid search: the shortest feasible grid, or why there is none."""

    problem: GridProblem
    best: tuple | None
    n_max: int
    status: Status = Status.OPTIMAL
    message: str = ""
    n_min: int = 1


def grid_search(setup: Setup, model) -> GridSearch | str:
    """Step 2: the shortest feasible grid LP (or the reason none is).

    Returns the search plan's reason (a ``str``) when a necessary bound already exceeds the
    final-time cap.
    """
    plant, dt, bound = setup.plant, setup.sample_time, setup.deflection_bound
    problem = GridProblem(
        model,
        dt,
        setup.u_max,
        deflection=(plant.deflection_C, plant.deflection_D),
        deflection_bound=bound,
        fuel_bound=setup.fuel_bound,
        backend=setup.backend,
        backend_options=setup.backend_options,
    )
    n_min = max(model.basis.shape[1], 2)
    plan = search_plan(
        plant,
        setup.distance,
        setup.u_max,
        bound,
        setup.fuel_bound,
        dt,
        n_min,
        setup.max_final_time,
        setup.max_samples,
    )
    if isinstance(plan, str):
        return plan
    n_start, n_max, limit, by_samples = plan
    best, failure = shortest_grid(problem, n_start, n_max)
    if best is not None and best[0] == n_start > n_min:
        # The search started at a lower bound (with a margin) and found it feasible at once:
        # look below it too, so the result is the shortest grid all the same.
        best, failure = shortest_grid(problem, n_min, n_start)
    if best is not None and setup.automatic_grid:
        best, problem = _resolve_short_move(
            best,
            problem,
            plant,
            setup.distance,
            setup.derivatives,
            n_min,
            setup.samples_per_period,
        )
        dt = problem.sample_time
    overshoot = ""
    # The deflection bound holds at the samples; between them the deflection can overshoot it
    # slightly. Tighten the bound by the overshoot seen in a dense simulation and re-solve.
    for _ in range(4):
        if best is None or bound is None:
            break
        peak = dense_peak_deflection(plant, best[1].x, dt)
        if peak <= bound * (1 + 1e-6):
            break
        tighter = problem.deflection_bound * bound / peak * (1 - 1e-4)
        problem = replace(problem, deflection_bound=tighter)
        overshoot = (
            f"; the grid command of {best[0]} samples met deflection_bound at the samples but "
            f"peaked at {peak:.4g} between them, and with the bound tightened to {tighter:.4g} "
            "none fits (a smaller sample_time resolves the deflection better)"
        )
        best, failure = shortest_grid(problem, best[0], n_max)
    if best is not None:
        return GridSearch(problem, best, n_max, n_min=n_min)
    if failure.status == Status.INFEASIBLE and by_samples and not overshoot:
        why = f"no command meets the limits within {n_max} samples"
        raise SampleCapError(sample_cap_message(dt, n_max, limit, why))
    if failure.status == Status.INFEASIBLE:
        message = (
            f"no command meets the limits within {n_max * dt:.6g} s ({n_max} samples of "
            f"{dt:.6g} s; {limit}){overshoot}: {failure.message}"
        )
        return GridSearch(problem, None, n_max, Status.INFEASIBLE, message)
    return GridSearch(problem, None, n_max, Status.SOLVER_ERROR, failure.message)


class _SolverFailed(Exception):
    """A grid LP that ended neither optimal nor infeasible: the search stops with it."""

    def __init__(self, solution):
        super().__init__(solution.message)
        self.solution = solution


def _probe(problem: GridProblem):
    """The grid LP at ``n`` samples, as :func:`~shapedesign.solvers.bisect` probes it."""

    def solve(n):
        sol = solve_grid(problem, n)
        if sol.status not in (Status.OPTIMAL, Status.INFEASIBLE):
            raise _SolverFailed(sol)
        return sol

    return solve


def shortest_grid(problem: GridProblem, n_min: int, n_max: int):
    """Smallest feasible sample count in ``[n_min, n_max]``: doubling, then bisection.

    Returns ``((n, solution), None)``, or ``(None, failure)`` with the last infeasible or failed
    solve.
    """
    probe = _probe(problem)
    lo, n = n_min - 1, n_min
    try:
        while not (sol := probe(n)).feasible:
            lo = n
            if n >= n_max:
                return None, sol
            n = min(2 * n, n_max)
        return bisect(probe, lo, n, sol, interpolate=False), None
    except _SolverFailed as exc:
        return None, exc.solution


def _resolve_short_move(best, problem, plant, d, r, n_min, samples_per_period, rounds=3):
    """A finer automatic grid for a move much shorter than a mode period.

    The default time step is a fraction of the mode period; a strong actuator (large
    ``u_max``) can finish the move in a few such samples, where the grid, not the actuator,
    would set the final time. While the move spans fewer than ``samples_per_period / 2``
    samples, divide the step by an integer ``k`` (so the current optimum stays representable
    and feasible at ``k`` times as many samples) and search again.
    """
    for _ in range(rounds):
        n = best[0]
        if 2 * n >= samples_per_period:
            break
        k = -(-samples_per_period // n)
        dt = problem.sample_time / k
        finer = replace(problem, model=lift(plant, d, r, dt), sample_time=dt)
        found, _ = shortest_grid(finer, n_min, n * k)
        if found is None:
            break
        best, problem = found, finer
    return best, problem
