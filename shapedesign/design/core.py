"""``design(spec)``: search, extraction, polish, exchange and verification, end to end."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import solvers as backends
from ..objective import Objective, worst_ratio
from ..shaper import Shaper
from ..spec import ShaperSpec, parse_problem
from . import resources
from .extract import grid_shaper, merge_runs
from .finish import (
    Context,
    finish,
    polish_exchange,
    polish_grid,
    polish_points,
    sparsify,
    tidy,
    verify_shaper,
)
from .formulation import base_time_step, requirements
from .result import DesignResult, DesignStatus
from .runs import best_effort, polish_per_impulse, positive_bound, runs_break_bounds
from .search import (
    COARSE_STEPS_PER_PERIOD,
    GridSolver,
    duration_lower_bound,
    max_steps,
    search,
    shortest,
)

__all__ = ["design"]

# Without max_duration the time-optimal search gives up beyond this many longest periods.
_CAP_PERIODS = resources.CAP_PERIODS
# Coarse-grid steps of slack in the time-optimal search when the polish follows.
_COARSE_SLACK = 2


@dataclass
class _Outcome:
    """Internal result of one (sub-)design before it is wrapped in a DesignResult."""

    status: DesignStatus
    shaper: Shaper | None
    report: object | None
    message: str = ""
    objective_value: float = math.nan
    stats: dict = field(default_factory=dict)


def _time_step_factor(spec, dt):
    """Coarse-grid multiple of ``dt``: about 25 steps per shortest period."""
    coarse = 1.0 / (COARSE_STEPS_PER_PERIOD * spec.highest_frequency)
    return max(1, int(round(coarse / dt)))


# -- objectives ---------------------------------------------------------------------------------
def _tolerance_text(req, level):
    tols = np.unique(req.scale[req.hard])
    if tols.size == 1:
        return f"the smallest tolerance reachable is {level * tols[0]:.4g} (asked {tols[0]:g})"
    return f"the smallest reachable vibration is {level:.4g} times each mode's tolerance"


def _only_unit_impulse(spec) -> bool:
    """Partial sums pinned to 1: every partial sum is 1, so the shaper is one unit impulse."""
    ps = spec.partial_sums
    return ps is not None and ps.min >= 1.0 and ps.max <= 1.0


def _unit_impulse(spec) -> _Outcome:
    shaper = Shaper([1.0], [0.0])
    report = verify_shaper(shaper, spec)
    status = DesignStatus.OPTIMAL if report.passed else DesignStatus.INFEASIBLE
    text = "partial_sums min = max = 1 leave one shaper, the unit impulse (no shaping)"
    if not report.passed:
        text = f"no shaper meets the spec: {text}, worst vibration {report.worst_vibration:.4g}"
    return _Outcome(status, shaper, report, text, 0.0)


def _min_duration(ctx, spec) -> _Outcome:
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
    if k > 1 and n_max // k >= 2:
        # With the polish to follow, the coarse length need not be exact: a step or two of
        # slack saves solves, and a slightly longer start is strictly feasible for IPOPT.
        slack = _COARSE_SLACK if ctx.polish else 0
        coarse = shortest(solver, k * dt, n_max // k, duration_lower_bound(req), slack)
        if ctx.polish and coarse.best is not None and runs_break_bounds(coarse.best, req):
            out = _per_impulse(ctx, solver, coarse.best, Objective.MIN_DURATION)
            if out is not None:
                return out
            slotted = True
        elif ctx.polish and coarse.best is not None:
            # The polish frees the times, so a coarse grid that finds the impulse structure is
            # enough; the fine grid is the fallback.
            polished = polish_grid(ctx, polish_points(solver), coarse.best, Objective.MIN_DURATION)
            if polished is not None and polished[0].duration <= coarse.best.duration + 1e-12:
                shaper, report = polished
                # Certificate: no design-grid shaper a step shorter exists, so the polished one
                # is the global optimum to within a design-grid step (the polish alone is
                # only a local optimum of its impulse count).
                n_check = int(math.floor(shaper.duration / dt + 1e-9)) - 1
                if n_check < 1 or not solver.solve(n_check, dt, exact=False).feasible:
                    stats = {
                        "grid_steps": coarse.best.n_steps,
                        "time_step": coarse.best.dt,
                        "polished": True,
                        "certified_steps": n_check,
                    }
                    return _Outcome(
                        DesignStatus.OPTIMAL,
                        shaper,
                        report,
                        _optimal_text(shaper),
                        shaper.duration,
                        _stats(solver, stats),
                    )
                first = polished
    found = search(solver, dt, n_max * dt, cap, k, coarse=coarse)
    if found.best is None:
        return _infeasible(ctx, spec, solver, found, dt, cap)
    if ctx.polish and not slotted and runs_break_bounds(found.best, req):
        out = _per_impulse(ctx, solver, found.best, Objective.MIN_DURATION)
        if out is not None:
            return out
        slotted = True
    if slotted:
        out = _unbounded(ctx, solver, found.best, 1.7 * found.best.duration, Objective.MIN_DURATION)
        shorter = positive_bound(ctx, spec, out, _min_duration)  # never longer than positive
        return out if shorter is None else _Outcome(DesignStatus.OPTIMAL, *shorter)
    shaper, report, stats = finish(ctx, solver, found.best, Objective.MIN_DURATION)
    if first is not None and report.passed and first[0].duration < shaper.duration:
        shaper, report = first
        stats["polished"] = True
    status = DesignStatus.OPTIMAL if report.passed else DesignStatus.VERIFICATION_FAILED
    message = (
        _optimal_text(shaper)
        if report.passed
        else "the shaper did not pass verification: " + "; ".join(c.name for c in report.failed)
    )
    if report.passed and not stats.get("polished") and spec.sample_time is not None:
        message += _grid_text(found.best.n_steps, stats.get("grid_steps"), dt)
    return _Outcome(status, shaper, report, message, shaper.duration, _stats(solver, stats))


def _unbounded(ctx, solver, grid, limit, objective) -> _Outcome:
    """No shaper with every impulse within the amplitude bounds: a failure, never a success.

    The grid optimum's runs of adjacent slots add up past the bounds (see :mod:`.runs`) and no
    per-impulse polish verified. The result carries the best shaper found whose impulses are
    each within the bounds (a least-vibration polish within ``limit`` s) and its vibration, or,
    when there is none, the per-slot grid shaper; its status is ``INFEASIBLE``.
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
    return _Outcome(status, shaper, report, text, value, _stats(solver, stats))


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


def _per_impulse(ctx, solver, grid, objective):
    """The grid optimum's runs as single impulses within the amplitude bounds, polished.

    An :class:`_Outcome` for ``min-duration``, else ``(shaper, report, stats, text)``;
    ``None`` when no polish from the runs verifies (the caller then keeps the per-slot grid
    shaper). See :mod:`.runs` for why the bounds hold per impulse here.
    """
    got = polish_per_impulse(ctx, polish_points(solver), grid, objective, polish_exchange)
    if got is None:
        return None
    shaper, report = got
    stats = _stats(
        solver,
        {"grid_steps": grid.n_steps, "time_step": grid.dt, "polished": True, "per_impulse": True},
    )
    lo, hi = solver.req.amplitude_bounds
    text = (
        f"{shaper.n_impulses} impulses, each within the amplitude bounds [{lo:g}, {hi:g}] "
        "(optimal for its impulse count and sign pattern)"
    )
    if objective.time_optimal:
        return _Outcome(
            DesignStatus.OPTIMAL,
            shaper,
            report,
            f"time-optimal shaper: {text}, duration {shaper.duration:.6g} s",
            shaper.duration,
            stats,
        )
    return shaper, report, stats, text


_ADVICE = "add partial_sums bounds, or a sample_time (bounds per sample), see design.runs"


def _optimal_text(shaper):
    return f"time-optimal shaper: {shaper.n_impulses} impulses, duration {shaper.duration:.6g} s"


def _infeasible(ctx, spec, solver, found, dt, cap):
    last = found.longest
    stats = _stats(solver, {"grid_steps": last.n_steps if last else 0, "time_step": dt})
    if last is not None and last.status == "error":
        msg = "; ".join(dict.fromkeys(solver.errors)) or last.status
        return _Outcome(DesignStatus.SOLVER_ERROR, None, None, f"solver failed: {msg}", stats=stats)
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
        parts.append(_tolerance_text(solver.req, level))
    elif last is not None and last.status == "infeasible":
        parts.append("the equality and bound constraints cannot be met there")
    if spec.max_duration is not None and per_impulse:
        # How long would it have to be, with the bounds per impulse? The design without limit.
        sub = spec.model_copy(update={"max_duration": None})
        sub_ctx = Context(sub, ctx.backend, ctx.backend_options, ctx.polish)
        longer = _min_duration(sub_ctx, sub)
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
        stats.update(_stats(solver, {}))
        if longer.best is not None:
            parts.append(f"a duration of about {longer.best.duration:.4g} s would be needed")
    return _Outcome(DesignStatus.INFEASIBLE, shaper, report, "; ".join(parts), stats=stats)


def _fixed_duration(ctx, spec, objective) -> _Outcome:
    req = requirements(spec)
    solver = GridSolver(req, ctx.backend, ctx.backend_options)
    dt = base_time_step(spec)
    n = max(1, int(math.floor(spec.max_duration / dt + 1e-9)))
    grid = solver.solve(n, dt, kind=objective.grid_kind)
    if grid.status != "optimal":
        stats = _stats(solver, {"grid_steps": n, "time_step": dt})
        if grid.status == "infeasible":
            return _Outcome(
                DesignStatus.INFEASIBLE,
                None,
                None,
                f"no shaper within {spec.max_duration:g} s meets the constraints",
                stats=stats,
            )
        return _Outcome(
            DesignStatus.SOLVER_ERROR,
            None,
            None,
            f"solver failed: {grid.status} ({'; '.join(solver.errors)})",
            stats=stats,
        )
    got = None
    slotted = ctx.polish and objective.minimax and runs_break_bounds(grid, req)
    if slotted:
        got = _per_impulse(ctx, solver, grid, objective)
        if got is None:
            return _unbounded(ctx, solver, grid, spec.max_duration, objective)
    shaper, report, stats = got[:3] if got else finish(ctx, solver, grid, objective)
    value = objective.value(shaper, solver.req)
    if objective.weighted:
        what = f"weighted mean square vibration {value:.4g}"
    else:
        what = f"worst vibration {report.worst_vibration:.4g}"
    stats = _stats(solver, stats)
    if not report.passed:
        hard = [c.name for c in report.failed]
        status = DesignStatus.VERIFICATION_FAILED
        if objective.minimax and solver.req.hard.any() and value > 1.0:
            status = DesignStatus.INFEASIBLE
            what += "; " + _tolerance_text(solver.req, value)
        return _Outcome(status, shaper, report, f"{what}; failed: {', '.join(hard)}", value, stats)
    return _Outcome(
        DesignStatus.OPTIMAL,
        shaper,
        report,
        f"{shaper.n_impulses} impulses over {shaper.duration:.6g} s, {what}",
        value,
        stats,
    )


def _stats(solver, extra):
    counts = {"solves": solver.solves, "iterations": solver.iterations}
    return {**counts, "solver_time": solver.solver_time, **extra}


def _convolved(ctx, spec) -> _Outcome:
    """Design each mode alone (time-optimal), then convolve the shapers (seed §9.2.5)."""
    parts, totals = [], {"solves": 0, "iterations": 0, "solver_time": 0.0}
    steps, polished = [], []
    for i, mode in enumerate(spec.modes):
        sub = spec.model_copy(
            update={"modes": [mode], "multimode": "concurrent", "max_duration": None}
        )
        sub_ctx = Context(sub, ctx.backend, ctx.backend_options, ctx.polish)
        out = _min_duration(sub_ctx, sub)
        ctx.polish_rounds += sub_ctx.polish_rounds
        ctx.polish_iterations += sub_ctx.polish_iterations
        ctx.exchange_points += sub_ctx.exchange_points
        for key in totals:
            totals[key] += out.stats.get(key, 0)
        steps.append(out.stats.get("grid_steps"))
        polished.append(bool(out.stats.get("polished")))
        if out.shaper is None or out.status is not DesignStatus.OPTIMAL:
            return _Outcome(out.status, None, None, f"mode {i}: {out.message}", stats=totals)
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
    return _Outcome(status, shaper, report, message, shaper.duration, totals)


def _objective(spec, shaper) -> float:
    """The objective value of ``shaper`` under ``spec`` (see ``DesignResult.objective_value``)."""
    objective = Objective(spec.objective)
    return (
        shaper.duration if objective.time_optimal else objective.value(shaper, requirements(spec))
    )


# -- the public entry ---------------------------------------------------------------------------
def _as_spec(spec) -> ShaperSpec:
    if isinstance(spec, ShaperSpec):
        return spec
    if isinstance(spec, dict):
        return parse_problem(spec)
    raise ValueError(f"spec must be a ShaperSpec or a mapping, got {type(spec).__name__}")


def _check_backend_fits(name: str, spec) -> None:
    """Refuse, before any solve, a linear-programming backend for a problem with cones."""
    if backends.solves_cones(name):
        return
    needs = []
    if spec.band_modes:
        needs.append("tolerance bands (a second-order cone per band point)")
    if spec.objective == "min-vibration":
        needs.append("a minimised vibration (second-order cones)")
    if spec.objective == "min-weighted-vibration":
        needs.append("a quadratic weighted-vibration objective")
    if needs:
        raise ValueError(
            f"backend {name!r} solves linear programs only, and this problem has "
            f"{' and '.join(needs)}; use backend 'clarabel' or 'cvxpy'"
        )


def design(spec, backend: str | None = None, **options) -> DesignResult:
    """Design a shaper from a problem spec by convex optimisation, and verify it.

    Parameters
    ----------
    spec : ShaperSpec or dict
        The problem (:func:`shapedesign.load_problem` reads one from YAML).
    backend : str, optional
        Cone-program backend (``shapedesign.solvers.available()``); default
        ``spec.solver.backend`` (``"clarabel"``).
    **options
        ``polish`` (bool, default ``spec.solver.polish``): free the impulse times with
        CasADi + IPOPT when no ``sample_time`` is set. ``constraints``, ``objective``
        (backend ``"cvxpy"`` only): callables of the cvxpy amplitude variable adding
        constraints or objective terms on the design grid (then nothing is polished).
        ``solver``: the cvxpy solver name. Anything else goes to the backend.

    Returns
    -------
    DesignResult
        For a multi-input spec (``inputs > 1``) one shaper per input in ``shapers``, designed
        together (:mod:`.multi_input`, Pao 1999). Always a result: ``status`` says whether the
        design is optimal and verified, infeasible (the message says what is achievable), failed
        verification or met a solver error; ``verification`` is the independent report.

    Raises
    ------
    ValueError
        For a spec that does not validate, an unknown backend or option, a linear-programming
        backend (``highs``) for a problem with cones, or
        ``multimode: convolved`` with several modes and an objective other than
        ``min-duration``.

    Examples
    --------
    >>> import shapedesign as sd
    >>> spec = sd.ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}])
    >>> result = sd.design(spec)
    >>> result.success, round(result.shaper.duration, 6)
    (True, 0.5)
    """
    start = time.perf_counter()
    spec = _as_spec(spec)
    resources.check(spec)  # before any work: the numbers and what to change, or nothing
    if spec.firmware is not None or spec.max_impulses is not None:
        from .limits import design_within_limits  # the firmware's limits (issue 13)

        return design_within_limits(spec, backend, **options)
    if (
        spec.multimode == "convolved"
        and len(spec.modes) > 1
        and not Objective(spec.objective).time_optimal
    ):
        # A convolution multiplies per-mode shapers and adds their durations: there is no
        # per-mode share of a fixed max_duration or of one spectrum to optimise separately.
        raise ValueError(
            f"multimode: 'convolved' applies to objective min-duration only (it convolves "
            f"per-mode time-optimal shapers); objective {spec.objective} needs multimode: "
            "'concurrent' (one problem over all modes)"
        )
    name = backend or spec.solver.backend
    solve = backends.get(name)
    _check_backend_fits(name, spec)
    polish = bool(options.pop("polish", spec.solver.polish))
    backend_options = dict(options)
    if name == "cvxpy" and backend_options.get("solver") is None:
        backend_options["solver"] = spec.solver.cvxpy_solver
    custom = bool(backend_options.get("constraints") or backend_options.get("objective"))
    if custom and name != "cvxpy":
        raise ValueError("constraints and objective callables need backend='cvxpy'")
    polish = polish and spec.sample_time is None and not custom
    if spec.inputs > 1:
        if custom:
            raise ValueError("constraints and objective callables are single-input only")
        from .multi_input import design_inputs

        return design_inputs(spec, name, solve, backend_options, polish)
    ctx = Context(spec, solve, backend_options, polish)
    if Objective(spec.objective).time_optimal:
        if spec.multimode == "convolved" and len(spec.modes) > 1:
            out = _convolved(ctx, spec)
        else:
            out = _min_duration(ctx, spec)
    else:
        out = _fixed_duration(ctx, spec, Objective(spec.objective))
    shaper, report = out.shaper, out.report
    objective_value = out.objective_value
    if shaper is not None:
        shaper, report = tidy(shaper, report, spec)
        if shaper is not out.shaper and not math.isnan(objective_value):
            objective_value = _objective(spec, shaper)
    stats = dict(out.stats)
    stats.update(
        polish_rounds=ctx.polish_rounds,
        polish_iterations=ctx.polish_iterations,
        exchange_points=ctx.exchange_points,
    )
    stats.setdefault("polished", False)
    return DesignResult(
        status=out.status,
        shaper=shaper,
        verification=report,
        solve_time=time.perf_counter() - start,
        backend=name,
        message=out.message,
        objective_value=objective_value,
        statistics=stats,
    )
