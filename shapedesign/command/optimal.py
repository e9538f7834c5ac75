"""Time-optimal and robust time-optimal rest-to-rest commands with actuator limits.

Seed §9.2.8 ("if the actuator limits are well known and the fastest move times are desired,
command generation can be used to develop the time-optimal command profiles", refs. 33-37:
Singer & Seering; Singh & Vadali 1993; Liu & Wie 1992; Pao & Singhose). The method:

1. **Grid LP.** The input is piecewise constant on a grid of ``sample_time``; the plant is
   discretised exactly (zero-order hold, augmented matrix exponential); the rest-to-rest
   terminal conditions — and, for ``robust_derivatives = r``, their first ``r`` derivatives with
   respect to the mode frequency — are linear in the samples, as are ``|u| <= u_max``, the
   transient deflection bound and the fuel bound: a linear program, built as a cone program
   without cones and solved through the designer's backend registry
   (:func:`shapedesign.command._lp.solve_program`; HiGHS' dual simplex by default).
2. **Grid search** on the number of samples: feasibility is monotone in the final time (a
   feasible input can wait at the goal), so the shortest feasible grid final time is found with
   a doubling search and the bisection of :func:`shapedesign.solvers.bisect`.
3. **Refinement.** The grid input is bang-bang (or bang-off-bang under a fuel bound) except at
   the samples a switch falls in; the switch times are read off and moved off the grid by IPOPT
   (CasADi) to the exact optimum. Under a deflection bound the optimum has singular arcs, so the
   grid solution is returned as is.
4. **Verification** (:mod:`.check`) by simulating the plant's own ODE with a stiff solver
   (Radau), integrated piecewise between the switches, independently of the LP's
   discretisation.

:func:`time_optimal` runs these steps in turn after validating its arguments (validate -> grid
search -> refine -> verify). Every argument after the plant is a plain number, so a YAML
problem ``kind: command`` maps onto it field by field.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from .. import _checks, solvers
from ..plants import Plant
from ..solvers import bisect
from ..solvers.status import Status
from ._bounds import SampleCapError, memory_samples, sample_cap_message, search_plan
from ._lp import DEFAULT_BACKEND, GridProblem, lift, solve_grid, terminal_conditions
from ._switching import extract_switches, refine_switches
from .check import dense_peak_deflection, verify_command
from .result import STATUSES, TimeOptimalResult, TimeOptimalVerification

__all__ = [
    "time_optimal",
    "verify_command",
    "TimeOptimalResult",
    "TimeOptimalVerification",
    "STATUSES",
]


def time_optimal(
    plant: Plant,
    distance: float,
    u_max: float,
    robust_derivatives: int = 0,
    deflection_bound: float | None = None,
    fuel_bound: float | None = None,
    sample_time: float | None = None,
    samples_per_period: int = 60,
    max_final_time: float | None = None,
    max_samples: int = 4000,
    refine: bool = True,
    verify: bool = True,
    verify_nonlinear: bool = True,
    verify_tolerance: float = 1e-6,
    backend: str = DEFAULT_BACKEND,
    backend_options: dict | None = None,
) -> TimeOptimalResult:
    """Shortest rest-to-rest command with ``|u| <= u_max`` (robust, deflection- or fuel-limited).

    Parameters
    ----------
    plant : Plant
        A single-input plant with a rest-to-rest move (:class:`~shapedesign.plants.TwoMass`,
        :class:`~shapedesign.plants.Crane`, :class:`~shapedesign.plants.SpringMass`).
    distance : float
        Move length (m or the plant's unit). YAML ``distance``.
    u_max : float
        Actuator limit ``|u| <= u_max`` in the input's unit (N, m/s^2, ...). YAML ``u_max``.
    robust_derivatives : int
        0: the terminal state is exact for the nominal mode. ``r >= 1``: also its first ``r``
        derivatives with respect to the mode frequency vanish (robust time-optimal; Liu & Wie
        1992, Singh & Vadali 1993), at most 4. For the floating oscillator 1 and 2 refine to
        5 and 7 switches; higher orders may keep the (verified) grid command when the LP's
        optimum chatters. YAML ``robust_derivatives``.
    deflection_bound : float, optional
        ``|deflection| <= deflection_bound`` at every grid sample (spring stretch, payload sway
        in m); the command then has singular arcs and is returned on the grid.
        YAML ``deflection_bound``.
    fuel_bound : float, optional
        ``integral |u| dt <= fuel_bound`` (reaction jets; the command becomes bang-off-bang).
        YAML ``fuel_bound``.
    sample_time : float, optional
        LP grid in seconds; default the shortest mode period over ``samples_per_period``.
        YAML ``sample_time``.
    samples_per_period : int
        See ``sample_time``. YAML ``samples_per_period``.
    max_final_time : float, optional
        Give up (status ``"infeasible"``) if no command this short exists. Default: 4 times
        the rigid-body lower bound (the bang-bang time of the plant as a rigid body, or under
        a fuel bound the coasting time at the fastest speed the fuel allows) plus 10 periods
        of the slowest mode (:func:`shapedesign.command._bounds.default_cap`). When a
        necessary lower bound on the final time already exceeds it (a deflection bound too
        small for the spring to move the payload in time: ``t_f >= 2 sqrt(|d| / (|kappa| D))``
        with ``y'' = kappa * deflection``), the result is ``"infeasible"`` at once, saying so.
        YAML ``max_final_time``.
    max_samples : int
        Largest LP grid. The grid is also limited so that one LP's dense constraint matrix
        stays within 16 MiB (about 1,020 samples with a deflection bound, 720 with a fuel bound);
        the message of an ``"infeasible"`` result names the cap that stopped the search.
    refine : bool
        Refine the switch times with CasADi + IPOPT. YAML ``refine``.
    verify : bool
        Simulate the result with a stiff ODE solver. YAML ``verify``.
    verify_nonlinear : bool
        Verify on the plant's nonlinear ODE when it has one. YAML ``verify_nonlinear``.
    verify_tolerance : float
        Terminal error allowed by the verification, relative to ``max(1, |distance|)``.
        YAML ``verify_tolerance``.
    backend : str
        Backend of the grid LPs, a name in :func:`shapedesign.solvers.available`.
        ``"highs"`` (dual simplex) returns vertices, which the switch extraction reads
        directly; an interior-point backend (``"clarabel"``) costs a second solve per LP that
        moves its solution to a vertex of the optimal face (it can be a different vertex,
        so the refined command agrees to the refinement's accuracy, not bit for bit).
    backend_options : dict, optional
        Options for the backend (e.g. ``{"method": "highs-ipm"}``, Clarabel settings).

    Returns
    -------
    TimeOptimalResult
        ``status`` is ``"optimal"``, ``"infeasible"`` (no command within ``max_final_time``,
        or limits no input can meet) or ``"solver-error"``; failures never raise.

    Raises
    ------
    ValueError
        Bad arguments, naming the argument; a ``SampleCapError`` (a ``ValueError`` naming
        ``sample_time``) when ``max_samples`` or the LP memory cap, not the final-time cap,
        stops the search (the move needs more samples of this ``sample_time`` than allowed: a
        question of the grid, not an infeasible move).

    Examples
    --------
    >>> from shapedesign.plants import TwoMass
    >>> res = time_optimal(TwoMass(1, 1, 1), distance=1.0, u_max=1.0)
    >>> str(res.status), res.n_switches
    ('optimal', 3)
    """
    arguments = dict(locals())  # as given; step 1 checks them
    start = time.perf_counter()
    setup = _validate(arguments)
    dt = setup.sample_time

    def done(status, message, **kw):
        return TimeOptimalResult(
            status=status,
            message=message,
            sample_time=dt,
            robust_derivatives=setup.derivatives,
            solve_time=time.perf_counter() - start,
            backend=backend,
            **kw,
        )

    model = lift(plant, setup.distance, setup.derivatives, dt)
    if abs(model.u_final) > setup.u_max:
        return done(
            Status.INFEASIBLE,
            f"holding the goal needs |u| = {abs(model.u_final):.6g} > u_max = {setup.u_max:.6g}",
        )
    found = _grid_search(setup, model)
    if isinstance(found, str):
        return done(Status.INFEASIBLE, found)
    if found.best is None:
        return done(found.status, found.message)
    n, sol = found.best
    # A short move may have been re-solved on a finer automatic grid.
    dt, model = found.problem.sample_time, found.problem.model
    grid = np.clip(sol.x, -setup.u_max, setup.u_max)
    kw = {
        "grid_input": grid,
        "grid_final_time": n * dt,
        "final_time": n * dt,
        "u_final": model.u_final,
    }
    message = f"grid optimum: {n} samples of {dt:.6g} s"
    peak = float(np.max(np.abs(grid)))
    if n == found.n_min and peak < setup.u_max * (1 - 1e-6):
        # Feasible at the fewest samples that can reach the goal at all, without saturating:
        # the sample grid, not u_max, sets this final time.
        message += (
            f" (the fewest that can reach the goal; the input peaks at {peak:.4g} < u_max, so "
            "the sample grid, not the actuator, sets the final time: a smaller sample_time "
            "moves faster)"
        )
    if refine and setup.deflection_bound is None:
        refined, note = _refine(setup, model, found.problem, grid, n, found.n_max)
        if refined is not None:
            lv, hv = refined
            kw.update(levels=lv, durations=hv, final_time=float(hv.sum()), refined=True)
            message = f"{message}; switch times refined ({note})"
        else:
            message = f"{message}; kept the grid command ({note})"
    result = done(Status.OPTIMAL, message, **kw)
    if verify:
        check = verify_command(
            plant,
            result,
            setup.distance,
            setup.deflection_bound,
            setup.fuel_bound,
            verify_tolerance,
            nonlinear=verify_nonlinear,
        )
        result = done(Status.OPTIMAL, message, verification=check, **kw)
    return result


@dataclass(frozen=True)
class _Setup:
    """The checked arguments of :func:`time_optimal`."""

    plant: Plant
    distance: float
    u_max: float
    derivatives: int
    deflection_bound: float | None
    fuel_bound: float | None
    sample_time: float
    max_final_time: float | None
    max_samples: int
    backend: str
    backend_options: dict
    samples_per_period: int = 60
    automatic_grid: bool = True


def _validate(arguments: dict) -> _Setup:
    """Step 1 of :func:`time_optimal`: check every argument (``ValueError`` naming it)."""
    plant, distance, u_max = arguments["plant"], arguments["distance"], arguments["u_max"]
    robust_derivatives = arguments["robust_derivatives"]
    deflection_bound, fuel_bound = arguments["deflection_bound"], arguments["fuel_bound"]
    sample_time, samples_per_period = arguments["sample_time"], arguments["samples_per_period"]
    max_final_time, max_samples = arguments["max_final_time"], arguments["max_samples"]
    backend, backend_options = arguments["backend"], arguments["backend_options"]
    if not isinstance(plant, Plant):
        raise ValueError(f"plant must be a Plant, got {type(plant).__name__}")
    if plant.n_inputs != 1:
        raise ValueError(f"plant must have one input, {type(plant).__name__} has {plant.n_inputs}")
    try:
        d = float(distance)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"distance must be a number, got {distance!r}") from exc
    if not np.isfinite(d) or d == 0:
        raise ValueError(f"distance must be finite and non-zero, got {distance!r}")
    u_max = _check_positive("u_max", u_max)
    if int(robust_derivatives) != robust_derivatives or not 0 <= robust_derivatives <= 4:
        raise ValueError(f"robust_derivatives must be an integer 0..4, got {robust_derivatives!r}")
    solvers.get(backend)  # ValueError naming ``backend`` when unknown
    if backend_options is not None and not isinstance(backend_options, dict):
        raise ValueError(f"backend_options must be a dict, got {type(backend_options).__name__}")
    deflection_bound = _check_positive("deflection_bound", deflection_bound, allow_none=True)
    fuel_bound = _check_positive("fuel_bound", fuel_bound, allow_none=True)
    if int(samples_per_period) != samples_per_period or samples_per_period < 4:
        raise ValueError(f"samples_per_period must be an integer >= 4, got {samples_per_period!r}")
    if int(max_samples) != max_samples or max_samples < 8:
        raise ValueError(f"max_samples must be an integer >= 8, got {max_samples!r}")
    period = 1.0 / max(f for f, _ in plant.modes)
    dt = period / samples_per_period if sample_time is None else None
    dt = _check_positive("sample_time", sample_time) if dt is None else dt
    if max_final_time is not None:
        max_final_time = _check_positive("max_final_time", max_final_time)
    return _Setup(
        plant,
        d,
        u_max,
        int(robust_derivatives),
        deflection_bound,
        fuel_bound,
        dt,
        max_final_time,
        int(max_samples),
        backend,
        dict(backend_options or {}),
        int(samples_per_period),
        sample_time is None,
    )


@dataclass(frozen=True)
class _Found:
    """Outcome of the grid search: the shortest feasible grid, or why there is none."""

    problem: GridProblem
    best: tuple | None
    n_max: int
    status: Status = Status.OPTIMAL
    message: str = ""
    n_min: int = 1


def _grid_search(setup: _Setup, model) -> _Found | str:
    """Step 2 of :func:`time_optimal`: the shortest feasible grid LP (or the reason none is).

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
    best, failure = _shortest_grid(problem, n_start, n_max)
    if best is not None and best[0] == n_start > n_min:
        # The search started at a lower bound (with a margin) and found it feasible at once:
        # look below it too, so the result is the shortest grid all the same.
        best, failure = _shortest_grid(problem, n_min, n_start)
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
        best, failure = _shortest_grid(problem, best[0], n_max)
    if best is not None:
        return _Found(problem, best, n_max, n_min=n_min)
    if failure.status == Status.INFEASIBLE and by_samples and not overshoot:
        why = f"no command meets the limits within {n_max} samples"
        raise SampleCapError(sample_cap_message(dt, n_max, limit, why))
    if failure.status == Status.INFEASIBLE:
        message = (
            f"no command meets the limits within {n_max * dt:.6g} s ({n_max} samples of "
            f"{dt:.6g} s; {limit}){overshoot}: {failure.message}"
        )
        return _Found(problem, None, n_max, Status.INFEASIBLE, message)
    return _Found(problem, None, n_max, Status.SOLVER_ERROR, failure.message)


def _refine(setup: _Setup, model, problem: GridProblem, grid, n: int, n_max: int):
    """Step 3 of :func:`time_optimal`: switch times refined off the grid, ``(refined, note)``.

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
        best2, _ = _shortest_grid(finer, max(model.basis.shape[1], 2), 2 * n)
        if best2 is not None:
            grid2 = np.clip(best2[1].x, -u_max, u_max)
            refined, note2 = _refine_from_grid(finer.model, grid2, dt / 2, best2[0], u_max, fuel)
            note = f"{note}; from a grid of {dt / 2:.6g} s: {note2}"
    if refined is None:
        # Otherwise simplify the structure: fold away the shortest excursions.
        refined, note3 = _refine_from_grid(model, grid, dt, n, u_max, fuel, folds=4)
        note = f"{note}; folding short stretches: {note3}"
    return refined, note


def _check_positive(name, value, allow_none=False):
    return None if value is None and allow_none else _checks.positive(name, value)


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


def _shortest_grid(problem: GridProblem, n_min: int, n_max: int):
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
        refined, note = refine_switches(model, levels, durations, scale, fuel_bound)
        if refined is not None or levels.size <= 3:
            return refined, note
        levels, durations = _fold_shortest(levels, durations)
    return refined, note


def _fold_shortest(levels, durations):
    """Remove the shortest interior stretch; its neighbours share its time (and merge when
    their levels agree)."""
    k = 1 + int(np.argmin(durations[1:-1]))
    h = durations.copy()
    h[k - 1] += h[k] / 2
    h[k + 1] += h[k] / 2
    out_l, out_h = [], []
    for i, (level, width) in enumerate(zip(levels, h, strict=True)):
        if i == k:
            continue
        if out_l and out_l[-1] == level:
            out_h[-1] += width
        else:
            out_l.append(level)
            out_h.append(width)
    return np.array(out_l), np.array(out_h)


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
        found, _ = _shortest_grid(finer, n_min, n * k)
        if found is None:
            break
        best, problem = found, finer
    return best, problem
