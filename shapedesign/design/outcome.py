"""The result of one (sub-)design before it becomes a :class:`~.result.DesignResult`, and the
statistics and messages the designers share."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..shaper import Shaper
from .result import DesignResult, DesignStatus

__all__ = ["Outcome", "design_result", "solve_stats", "tolerance_text", "optimal_text"]


@dataclass
class Outcome:
    """The result of one (sub-)design before it is wrapped in a DesignResult."""

    status: DesignStatus
    shaper: Shaper | None
    report: object | None
    message: str = ""
    objective_value: float = math.nan
    stats: dict = field(default_factory=dict)


def solve_stats(solver, extra):
    """The solver's work so far (solves, iterations, time) merged with ``extra``.

    Parameters
    ----------
    solver : GridSolver
        The grid solver of the problem (its counters).
    extra : dict
        More statistics of the design.
    """
    counts = {"solves": solver.solves, "iterations": solver.iterations}
    return {**counts, "solver_time": solver.solver_time, **extra}


def tolerance_text(req, level):
    """What the smallest reachable vibration is, in words, for a minimax ``level`` above 1.

    Parameters
    ----------
    req : Requirements
        The problem's numbers (the tolerances of its hard points).
    level : float
        The minimax level reached: the worst vibration over each point's tolerance.
    """
    tols = np.unique(req.scale[req.hard])
    if tols.size == 1:
        return f"the smallest tolerance reachable is {level * tols[0]:.4g} (asked {tols[0]:g})"
    return f"the smallest reachable vibration is {level:.4g} times each mode's tolerance"


def optimal_text(shaper):
    """The message of a time-optimal design.

    Parameters
    ----------
    shaper : Shaper
        The designed shaper.
    """
    return f"time-optimal shaper: {shaper.n_impulses} impulses, duration {shaper.duration:.6g} s"


def design_result(outcome, work, backend, start, shapers=()) -> DesignResult:
    """``outcome`` as a :class:`DesignResult`, with the polish counters and the time taken.

    Parameters
    ----------
    outcome : Outcome
        The design's status, shaper, report, message, value and statistics.
    work : PolishWork
        The design's polish and exchange counters (its context).
    backend : str
        Name of the backend used.
    start : float
        ``time.perf_counter()`` when the design began, s.
    shapers : tuple of Shaper
        One shaper per input (multi-input designs); empty otherwise.
    """
    stats = {**outcome.stats, **work.counts()}
    stats.setdefault("polished", False)
    return DesignResult(
        status=outcome.status,
        shaper=outcome.shaper,
        verification=outcome.report,
        solve_time=time.perf_counter() - start,
        backend=backend,
        message=outcome.message,
        objective_value=outcome.objective_value,
        statistics=stats,
        shapers=shapers,
    )
