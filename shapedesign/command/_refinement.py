"""Step 3 of :func:`~shapedesign.command.optimal.time_optimal`: switch times off the grid.

The switching structure is read off the farthest move in the grid's final time
(:func:`~shapedesign.command._lp.solve_reach`), whose optimum is the unique bang-bang input,
rather than off the feasibility LP's vertex, which at the shortest grid chatters with spurious
switches; it starts IPOPT (:func:`~shapedesign.command._switching.refine_switches`, which also
folds away the stretches shorter than a sample it leaves). When that fails, a grid of half the
step or folding away the shortest stretches of the structure usually shows the structure.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ._arguments import Setup
from ._bounds import memory_samples
from ._lp import GridProblem, lift, solve_reach, terminal_conditions
from ._search import shortest_grid
from ._switching import extract_switches, fold_stretch, refine_switches

__all__ = ["refine_command"]


def refine_command(setup: Setup, model, problem: GridProblem, grid, n: int, n_max: int):
    """Step 3: switch times refined off the grid, ``(refined, note)``.

    ``refined`` is ``(levels, durations)`` or ``None`` (the grid command is kept; ``note`` says
    why). The structure comes from the farthest move in ``n`` samples; where that move is
    degenerate (fewer stretches than terminal conditions: a rigid-body bang-bang that lasts a
    whole number of periods cancels the vibration by itself), from ``grid``, the feasibility
    LP's input, as well.
    """
    dt, u_max, fuel = problem.sample_time, setup.u_max, setup.fuel_bound
    start, note = _start(problem, n, grid)
    refined, note1 = _refine_from_grid(model, start, dt, n, u_max, fuel)
    note = f"{note}: {note1}"
    if refined is None and start is not grid:
        refined, note1 = _refine_from_grid(model, grid, dt, n, u_max, fuel)
        note = f"{note}; from the grid command: {note1}"
    n_finer = memory_samples(model.basis.shape[1], False, fuel is not None)
    if refined is None and n < n_max and 2 * n <= n_finer:
        # A switch being born (a stretch much shorter than a sample) can hide the switching
        # structure; a finer grid usually shows it.
        finer_model = lift(setup.plant, setup.distance, setup.derivatives, dt / 2)
        finer = replace(problem, model=finer_model, sample_time=dt / 2)
        best2, _ = shortest_grid(finer, max(model.basis.shape[1], 2), 2 * n)
        if best2 is not None:
            start2, note2 = _start(finer, best2[0], np.clip(best2[1].x, -u_max, u_max))
            refined, note3 = _refine_from_grid(finer.model, start2, dt / 2, best2[0], u_max, fuel)
            note = f"{note}; on a grid of {dt / 2:.6g} s, {note2}: {note3}"
    if refined is None:
        # Otherwise simplify the structure: fold away the shortest excursions.
        refined, note4 = _refine_from_grid(model, grid, dt, n, u_max, fuel, folds=4)
        note = f"{note}; folding short stretches of the grid command: {note4}"
    return refined, note


def _start(problem: GridProblem, n: int, grid):
    """The input the switching structure is read from: the farthest move in ``n`` samples
    (:func:`solve_reach`), or ``grid`` when that LP fails; ``(input, note)``."""
    reach = solve_reach(problem, n)
    if reach.x is None:
        return grid, f"from the grid command (farthest-move LP: {reach.message})"
    u_max = problem.u_max
    return np.clip(reach.x, -u_max, u_max), f"from the farthest move in {n} samples"


def _refine_from_grid(model, grid, dt, n, u_max, fuel_bound, folds=0):
    """Switch structure of a grid input, refined by IPOPT: ``(levels, durations)`` or None.

    With ``folds > 0``, on failure the shortest interior stretch is folded into its neighbours
    and the refinement retried, up to ``folds`` times.
    """
    levels, durations = extract_switches(grid, dt, u_max, allow_coast=fuel_bound is not None)
    if not levels.size:
        return None, "no switching structure"
    if levels.size < model.basis.shape[1]:
        # As many durations as terminal conditions at least, or IPOPT has no room.
        return None, f"{levels.size} stretches for {model.basis.shape[1]} terminal conditions"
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
