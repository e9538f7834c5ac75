"""Step 3 of :func:`~shapedesign.command.optimal.time_optimal`: switch times off the grid.

The grid optimum's switching structure (:func:`~shapedesign.command._switching.extract_switches`)
starts IPOPT (:func:`~shapedesign.command._switching.refine_switches`, which also folds away the
stretches shorter than a sample it leaves); when that fails, a grid of half the step or folding
away the shortest stretches of the grid's structure usually shows the structure.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ._arguments import Setup
from ._bounds import memory_samples
from ._lp import GridProblem, lift, terminal_conditions
from ._search import shortest_grid
from ._switching import extract_switches, fold_stretch, refine_switches

__all__ = ["refine_command"]


def refine_command(setup: Setup, model, problem: GridProblem, grid, n: int, n_max: int):
    """Step 3: switch times refined off the grid, ``(refined, note)``.

    ``refined`` is ``(levels, durations)`` or ``None`` (the grid command is kept; ``note`` says
    why).
    """
    dt, u_max, fuel = problem.sample_time, setup.u_max, setup.fuel_bound
    refined, note = _refine_from_grid(model, grid, dt, n, u_max, fuel)
    n_finer = memory_samples(model.basis.shape[1], False, fuel is not None)
    if refined is None and n < n_max and 2 * n <= n_finer:
        # A chattering grid optimum (several vertices at nearly the same final time) can
        # hide the switching structure; a finer grid usually shows it.
        finer_model = lift(setup.plant, setup.distance, setup.derivatives, dt / 2)
        finer = replace(problem, model=finer_model, sample_time=dt / 2)
        best2, _ = shortest_grid(finer, max(model.basis.shape[1], 2), 2 * n)
        if best2 is not None:
            grid2 = np.clip(best2[1].x, -u_max, u_max)
            refined, note2 = _refine_from_grid(finer.model, grid2, dt / 2, best2[0], u_max, fuel)
            note = f"{note}; from a grid of {dt / 2:.6g} s: {note2}"
    if refined is None:
        # Otherwise simplify the structure: fold away the shortest excursions.
        refined, note3 = _refine_from_grid(model, grid, dt, n, u_max, fuel, folds=4)
        note = f"{note}; folding short stretches: {note3}"
    return refined, note


def _refine_from_grid(model, grid, dt, n, u_max, fuel_bound, folds=0):
    """Switch structure of a grid input, refined by IPOPT: ``(levels, durations)`` or None.

    With ``folds > 0``, on failure the shortest interior stretch is folded into its neighbours
    and the refinement retried, up to ``folds`` times.
    """
    levels, durations = extract_switches(grid, dt, u_max, allow_coast=fuel_bound is not None)
    if not levels.size:
        return None, "no switching structure"
    *_, scale = terminal_conditions(model, dt, n)
    # A grid optimum that chatters (short excursions between saturated stretches) gives too
    # many switches for IPOPT to sort out; fold the shortest interior stretch into its
    # neighbours and try again.
    for _ in range(folds + 1):
        refined, note = refine_switches(model, levels, durations, scale, fuel_bound, short=dt)
        if refined is not None or levels.size <= 3:
            return refined, note
        levels, durations = _fold_shortest(levels, durations)
    return refined, note


def _fold_shortest(levels, durations):
    """Remove the shortest interior stretch (:func:`fold_stretch`)."""
    return fold_stretch(levels, durations, 1 + int(np.argmin(durations[1:-1])))
