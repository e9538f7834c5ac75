"""``design(spec)``: search, extraction, polish, exchange and verification, end to end."""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..sensitivity import residual_vibration
from ..shaper import Shaper
from ..spec import ShaperSpec, parse_problem
from . import backends
from .extract import grid_shaper, merge_runs, support
from .formulation import base_time_step, requirements
from .result import DesignResult, DesignStatus
from .search import (
    COARSE_STEPS_PER_PERIOD,
    GridSolver,
    duration_lower_bound,
    max_steps,
    search,
    shortest,
)

__all__ = ["design"]

# Exchange rounds (worst points added, re-solved) before giving up on verification.
_EXCHANGE_ROUNDS = 10
# Without max_duration the time-optimal search gives up beyond this many longest periods.
_CAP_PERIODS = 40.0
# Polish solves allowed in one design, and split starts tried when the merged one fails: a
# structure the polish cannot find quickly falls back to the (verified) grid shaper.
_POLISH_BUDGET = 16
_SPLIT_TRIES = 3
# Coarse-grid steps of slack in the time-optimal search when the polish follows.
_COARSE_SLACK = 2


def _verify(shaper, spec):
    from ..verify import verify

    return verify(shaper, spec)


@dataclass
class _Outcome:
    """Internal result of one (sub-)design before it is wrapped in a DesignResult."""

    status: DesignStatus
    shaper: Shaper | None
    report: object | None
    message: str = ""
    objective_value: float = math.nan
    stats: dict = field(default_factory=dict)


@dataclass
class _Context:
    spec: ShaperSpec
    backend: object
    backend_options: dict
    polish: bool
    polish_rounds: int = 0
    polish_iterations: int = 0
    exchange_points: int = 0


def _violations(report):
    """Worst points above their tolerance, as ``(mode_index, frequency, damping_ratio)``."""
    out = []
    for p in report.worst_points:
        tol = p.tolerance
        if tol is not None and p.vibration > tol * (1.0 - 1e-7):
            out.append((p.mode_index, p.frequency, p.damping_ratio))
    return out


def _clean(shaper: Shaper) -> Shaper:
    """Drop round-off impulses of a polished shaper, keeping ``sum A``."""
    return grid_shaper(shaper.amplitudes, shaper.times, name=shaper.name, zero=1e-9)


def _time_step_factor(spec, dt):
    """Coarse-grid multiple of ``dt``: about 25 steps per shortest period."""
    coarse = 1.0 / (COARSE_STEPS_PER_PERIOD * spec.highest_frequency)
    return max(1, int(round(coarse / dt)))


# -- the grid path ------------------------------------------------------------------------------
def _grid_exchange(ctx, solver, sol, objective):
    """Exchange loop on a fixed grid: re-solve with the verifier's worst points until it passes.

    Also settles the damped normalisation (design.md §2): when the grid's end is not the
    shaper's last impulse, the grid constraint was optimistic, so the last grid amplitude is held
    away from zero (and, for the time-optimal search, the grid lengthened) until it holds.
    """
    spec = ctx.spec
    damped = bool(np.any(solver.req.damping_ratio > 0))
    time_optimal = objective == "min-duration"
    n_max = None
    if spec.max_duration is not None:
        n_max = int(math.floor(spec.max_duration / sol.dt + 1e-9))
    last_sign = 0
    shaper = report = None
    kind = "weighted" if objective == "min-weighted-vibration" else None
    for _ in range(_EXCHANGE_ROUNDS + 1):
        sol = _sparsify(solver, sol, last_sign, kind)
        amps = sol.amplitudes
        shaper = grid_shaper(amps, sol.times)
        nz = np.flatnonzero(np.abs(amps) > 1e-7 * np.abs(amps).max())
        if damped and nz[-1] < amps.size - 1 and last_sign == 0 and solver.req.has_band:
            last_sign = 1 if amps[nz[-1]] > 0 else -1
            sol = _resolve(solver, sol, last_sign, time_optimal, n_max, objective)
            if sol is None:
                break
            continue
        report = _verify(shaper, spec)
        if report.passed:
            return shaper, report, sol
        points = _violations(report)
        if not points:
            break
        ctx.exchange_points += len(points)
        solver.req = solver.req.with_points(points)
        sol = _resolve(solver, sol, last_sign, time_optimal, n_max, objective)
        if sol is None:
            break
    if report is None or report.shaper is not shaper:
        report = _verify(shaper, spec)
    return shaper, report, sol


def _sparsify(solver, sol, last_sign=0, kind=None):
    """Re-solve on the support of ``sol`` so that round-off amplitudes become exact zeros.

    Interior-point solutions leave ~1e-9 on grid slots that are not impulses; dropping them
    would perturb ``V`` by as much, so the support is fixed and the program solved again.
    Returns ``sol`` itself when the restricted program is worse.
    """
    amps = sol.amplitudes
    mask = ~support(amps, 1e-6)
    if not mask.any():
        return sol
    new = solver.solve(sol.n_steps, sol.dt, kind=kind, last_sign=last_sign, zero_mask=mask)
    if new.status != "optimal" or new.level > max(sol.level, 0.0) * (1 + 1e-7) + 1e-12:
        return sol
    if kind == "weighted" and new.objective > sol.objective * (1 + 1e-6) + 1e-12:
        return sol
    if "v" not in sol.program.index and not new.feasible:
        return sol
    return new


def _resolve(solver, sol, last_sign, time_optimal, n_max, objective):
    kind = "weighted" if objective == "min-weighted-vibration" else None
    new = solver.solve(sol.n_steps, sol.dt, kind=kind, last_sign=last_sign)
    if not time_optimal:
        return new if new.status == "optimal" else None
    n = sol.n_steps
    # Lengthen one step at a time: the extra constraints rarely cost more than a step or two.
    while not new.feasible and (n_max is None or n < n_max) and n < sol.n_steps + 50:
        n += 1
        new = solver.solve(n, sol.dt, last_sign=last_sign)
    return new if new.feasible else None


# -- the polish path ----------------------------------------------------------------------------
def _collapse(shaper: Shaper) -> Shaper:
    """Merge impulses that the polish drove together and drop those it drove to zero.

    Two impulses at one time (or one of zero amplitude) make the polish degenerate; the same
    shaper with fewer impulses is a clean start for the next solve.
    """
    a, t = shaper.amplitudes.copy(), shaper.times
    small = np.abs(a) < 1e-6 * np.abs(a).max()
    if small.any() and not small.all():
        a[np.argmax(np.abs(a))] += a[small].sum()
        a, t = a[~small], t[~small]
    close = 1e-4 * max(shaper.duration, 1e-12)
    merged_a, merged_t = [a[0]], [t[0]]
    for ai, ti in zip(a[1:], t[1:], strict=True):
        if ti - merged_t[-1] < close and merged_a[-1] + ai != 0.0:
            total = merged_a[-1] + ai
            merged_t[-1] = (merged_a[-1] * merged_t[-1] + ai * ti) / total
            merged_a[-1] = total
        else:
            merged_a.append(ai)
            merged_t.append(ti)
    return Shaper.from_impulses(merged_a, merged_t, name=shaper.name)


def _polish(ctx, req, start: Shaper, objective, max_duration):
    """Polish with times free and exchange worst points; ``(shaper, report)`` or ``None``."""
    from .polish import Polisher

    spec = ctx.spec
    added: list = []
    polishers: dict = {}
    current = start
    fallback = None  # the start before a collapse, should the collapsed count fail
    floor = 0  # collapsing below this count was tried and failed
    for _ in range(_EXCHANGE_ROUNDS):
        m = current.n_impulses
        if m < 2 or ctx.polish_rounds >= _POLISH_BUDGET:
            return None
        if m not in polishers:
            try:
                polishers[m] = Polisher(
                    req, m, objective, max_duration, reference_time=max(start.duration, 1e-9)
                )
            except Exception:  # noqa: BLE001 - a failed model build falls back to the grid
                return None
        polisher = polishers[m]
        polisher.add_points([p for p in added if p not in polisher.added])
        try:
            result = polisher.solve(current)
        except RuntimeError:  # a CasADi evaluation error: fall back to the grid shaper
            return None
        ctx.polish_rounds += 1
        ctx.polish_iterations += result.iterations
        if not result.success or result.shaper is None:
            if fallback is None:
                return None
            # The merged impulses were needed (a band at the limit of the smaller count).
            floor = m + 1
            current, fallback = fallback, None
            continue
        collapsed = _collapse(result.shaper)
        if floor <= collapsed.n_impulses < m:
            # Should the smaller count fail, restart from this solve's (well separated) start.
            fallback = current
            current = collapsed
            continue
        shaper = _clean(result.shaper)
        report = _verify(shaper, spec)
        if report.passed:
            return shaper, report
        points = _violations(report)
        if not points:
            return None
        ctx.exchange_points += len(points)
        added += points
        if len(added) > polisher.slots:
            return None
        current = result.shaper
    return None


def _split(shaper: Shaper, dt: float):
    """Starts with one more impulse: each interior impulse split in two, ``dt`` apart."""
    a, t = shaper.amplitudes, shaper.times
    for i in range(1, a.size - 1):
        amps = np.r_[a[:i], a[i] / 2, a[i] / 2, a[i + 1 :]]
        times = np.r_[t[:i], t[i] - dt / 2, t[i] + dt / 2, t[i + 1 :]]
        yield Shaper(amps, times)


def _polish_points(solver):
    """Requirements for the polish: the grid's generated (active) points when it has them.

    The points a grid solve needed are those that matter near the optimum; the exchange loop
    adds any others the verifier finds violated.
    """
    if solver.active is None or solver.active.size != solver.req.frequency.size:
        return solver.req
    return solver.req.subset(solver.active)


def _polish_grid(ctx, req, grid, objective):
    """Polish from the merged grid solution; if that fails, from one impulse more.

    A grid too coarse to separate two close impulses merges them (four-impulse optima near
    the EI's insensitivity limit); splitting an interior impulse recovers the structure.
    """
    start = merge_runs(grid.amplitudes, grid.times)
    if start.n_impulses < 2:
        return None
    a_lo, a_hi = req.amplitude_bounds
    slack = 1e-6 * max(1.0, abs(a_lo), abs(a_hi))
    if np.any(start.amplitudes > a_hi + slack) or np.any(start.amplitudes < a_lo - slack):
        # Runs of saturated amplitudes (bang-bang, signed shapers): the optimum is spread over
        # the grid, not a few impulses, and merging it would break the bounds.
        return None
    polished = _polish(ctx, req, start, objective, ctx.spec.max_duration)
    if polished is not None:
        return polished
    best = None
    for alt in itertools.islice(_split(start, grid.dt), _SPLIT_TRIES):
        got = _polish(ctx, req, alt, objective, ctx.spec.max_duration)
        if got is not None and (best is None or got[0].duration < best[0].duration):
            best = got
    return best


def _finish(ctx, solver, grid, objective):
    """From a grid solution to a verified shaper: polish (if allowed), else grid exchange."""
    stats = {"grid_steps": grid.n_steps, "time_step": grid.dt, "polished": False}
    if ctx.polish and objective in ("min-duration", "min-vibration"):
        polished = _polish_grid(ctx, _polish_points(solver), grid, objective)
        if polished is not None:
            shaper, report = polished
            if objective == "min-duration":
                better = shaper.duration <= grid.duration * (1 + 1e-9) + 1e-12
            else:
                # The grid's level is its minimax value over every design point.
                better = _worst_ratio(shaper, solver.req) <= grid.level * (1 + 1e-7) + 1e-12
            if better:
                stats["polished"] = True
                return shaper, report, stats
    shaper, report, final = _grid_exchange(ctx, solver, grid, objective)
    if final is not None:
        stats["grid_steps"] = final.n_steps
    return shaper, report, stats


# -- objectives ---------------------------------------------------------------------------------
def _tolerance_text(req, level):
    tols = np.unique(req.scale[req.hard])
    if tols.size == 1:
        return f"the smallest tolerance reachable is {level * tols[0]:.4g} (asked {tols[0]:g})"
    return f"the smallest reachable vibration is {level:.4g} times each mode's tolerance"


def _min_duration(ctx, spec) -> _Outcome:
    req = requirements(spec)
    solver = GridSolver(req, ctx.backend, ctx.backend_options)
    dt = base_time_step(spec)
    cap = _CAP_PERIODS / spec.lowest_frequency
    k = _time_step_factor(spec, dt)
    n_max = max_steps(dt, spec.max_duration, cap)
    coarse = None
    if k > 1 and n_max // k >= 2:
        # With the polish to follow, the coarse length need not be exact: a step or two of
        # slack saves solves, and a slightly longer start is strictly feasible for IPOPT.
        slack = _COARSE_SLACK if ctx.polish else 0
        coarse = shortest(solver, k * dt, n_max // k, duration_lower_bound(req), slack)
        if ctx.polish and coarse.best is not None:
            # The polish frees the times, so a coarse grid that finds the impulse structure is
            # enough; the fine grid is the fallback.
            polished = _polish_grid(ctx, _polish_points(solver), coarse.best, "min-duration")
            if polished is not None and polished[0].duration <= coarse.best.duration + 1e-12:
                shaper, report = polished
                stats = {
                    "grid_steps": coarse.best.n_steps,
                    "time_step": coarse.best.dt,
                    "polished": True,
                }
                return _Outcome(
                    DesignStatus.OPTIMAL,
                    shaper,
                    report,
                    _optimal_text(shaper),
                    shaper.duration,
                    _stats(solver, stats),
                )
    found = search(solver, dt, spec.max_duration, cap, k, coarse=coarse)
    if found.best is None:
        return _infeasible(ctx, spec, solver, found, dt, cap)
    shaper, report, stats = _finish(ctx, solver, found.best, "min-duration")
    status = DesignStatus.OPTIMAL if report.passed else DesignStatus.VERIFICATION_FAILED
    message = (
        _optimal_text(shaper)
        if report.passed
        else "the shaper did not pass verification: " + "; ".join(c.name for c in report.failed)
    )
    return _Outcome(status, shaper, report, message, shaper.duration, _stats(solver, stats))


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
    if last is not None and last.status == "optimal" and solver.req.has_band:
        parts.append(_tolerance_text(solver.req, last.level))
        last = _sparsify(solver, last)
        shaper = grid_shaper(last.amplitudes, last.times)
        report = _verify(shaper, spec)
    elif last is not None and last.status == "infeasible":
        parts.append("the equality and bound constraints cannot be met there")
    if spec.max_duration is not None:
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
    kind = "weighted" if objective == "min-weighted-vibration" else "minimax"
    grid = solver.solve(n, dt, kind=kind)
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
    shaper, report, stats = _finish(ctx, solver, grid, objective)
    if objective == "min-weighted-vibration":
        v = np.atleast_1d(residual_vibration(shaper, req.weights_frequency))
        value = float(req.weights @ v**2)
        what = f"weighted mean square vibration {value:.4g}"
    else:
        value = _worst_ratio(shaper, solver.req)
        what = f"worst vibration {report.worst_vibration:.4g}"
    stats = _stats(solver, stats)
    if not report.passed:
        hard = [c.name for c in report.failed]
        status = DesignStatus.VERIFICATION_FAILED
        if objective == "min-vibration" and solver.req.hard.any() and value > 1.0:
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


def _worst_ratio(shaper, req):
    """Largest ``V / scale`` over the minimax points (the min-vibration objective)."""
    v = residual_vibration(shaper, req.frequency, req.damping_ratio)
    return float(np.max(np.asarray(v) / req.scale)) if req.frequency.size else 0.0


def _stats(solver, extra):
    out = {
        "solves": solver.solves,
        "iterations": solver.iterations,
        "solver_time": solver.solver_time,
    }
    out.update(extra)
    return out


def _convolved(ctx, spec) -> _Outcome:
    """Design each mode alone (time-optimal), then convolve the shapers (seed §9.2.5)."""
    parts, totals = [], {"solves": 0, "iterations": 0, "solver_time": 0.0}
    steps, polished = [], []
    for i, mode in enumerate(spec.modes):
        sub = spec.model_copy(
            update={"modes": [mode], "multimode": "concurrent", "max_duration": None}
        )
        sub_ctx = _Context(sub, ctx.backend, ctx.backend_options, ctx.polish)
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
    report = _verify(shaper, spec)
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


# -- the public entry ---------------------------------------------------------------------------
def _as_spec(spec) -> ShaperSpec:
    if isinstance(spec, ShaperSpec):
        return spec
    if isinstance(spec, dict):
        return parse_problem(spec)
    raise ValueError(f"spec must be a ShaperSpec or a mapping, got {type(spec).__name__}")


def design(spec, backend: str | None = None, **options) -> DesignResult:
    """Design a shaper from a problem spec by convex optimisation, and verify it.

    Parameters
    ----------
    spec : ShaperSpec or dict
        The problem (:func:`shapedesign.load_problem` reads one from YAML).
    backend : str, optional
        Cone-program backend (``shapedesign.design.backends.available()``); default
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
        Always a result: ``status`` says whether the design is optimal and verified,
        infeasible (the message says what is achievable), failed verification or met a solver
        error; ``verification`` is the independent report on ``shaper``.

    Raises
    ------
    ValueError
        For a spec that does not validate, an unknown backend or option.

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
    name = backend or spec.solver.backend
    solve = backends.get(name)
    polish = bool(options.pop("polish", spec.solver.polish))
    backend_options = dict(options)
    if name == "cvxpy" and backend_options.get("solver") is None:
        backend_options["solver"] = spec.solver.cvxpy_solver
    custom = bool(backend_options.get("constraints") or backend_options.get("objective"))
    if custom and name != "cvxpy":
        raise ValueError("constraints and objective callables need backend='cvxpy'")
    polish = polish and spec.sample_time is None and not custom
    ctx = _Context(spec, solve, backend_options, polish)
    if spec.objective == "min-duration":
        if spec.multimode == "convolved" and len(spec.modes) > 1:
            out = _convolved(ctx, spec)
        else:
            out = _min_duration(ctx, spec)
    else:
        out = _fixed_duration(ctx, spec, spec.objective)
    stats = dict(out.stats)
    stats.update(
        polish_rounds=ctx.polish_rounds,
        polish_iterations=ctx.polish_iterations,
        exchange_points=ctx.exchange_points,
    )
    stats.setdefault("polished", False)
    return DesignResult(
        status=out.status,
        shaper=out.shaper,
        verification=out.report,
        solve_time=time.perf_counter() - start,
        backend=name,
        message=out.message,
        objective_value=out.objective_value,
        statistics=stats,
    )
