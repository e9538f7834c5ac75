"""Designs a firmware can load: ``firmware:`` and ``max_impulses:`` in the problem.

The unlimited design comes first (:func:`shapedesign.design` without the limits). When the
target firmware loads it (:meth:`shapedesign.firmware.Target.can_load`: a named form that
reproduces it, or a custom list within the firmware's limits) and it has at most
``max_impulses`` impulses, it is the answer. Otherwise a cardinality-limited search looks for
the best shaper that fits:

- *fewer impulses* (targets with a custom list, or no target): for a positive time-optimal
  spec, impulses dropped from the verified unlimited optimum one step at a time
  (:mod:`.reduction`: a windowed grid solve, then the polish), the shortest found at each
  count; besides it (``N`` up to 8), instead of it (other specs), or when it finds nothing
  within ``N``, starts with at most ``N``
  impulses — the unlimited optimum merged down to ``N`` (the adjacent pair of smallest weight
  merged at its amplitude-weighted time, repeatedly) and the closed-form shapers of at most
  ``N`` impulses at each mode — each polished with the impulse count fixed (times and
  amplitudes free, CasADi + IPOPT, with the verifier's worst points exchanged in, as the
  unlimited designer's polish does);
- *the firmware's own named types* (every target that has them): each type's parameters
  (frequency, damping ratio) searched on a grid and refined (Nelder-Mead) for the objective on
  the design points, evaluated on the shaper the firmware *executes* (its formulas, its clock).

Every candidate is verified by :func:`shapedesign.verify` and must load on the target. The best
verified one is returned. When none passes (:mod:`.limit_outcome`), the status is
``infeasible`` only where that is proven (an impulse count below what zero vibration needs, a
problem infeasible without the limits); otherwise ``not-found``: the search is local (dropped
impulses, polished starts, a parameter search), so finding nothing proves nothing. Either
failure carries the best loadable shaper found and what it achieves, and ``above_limit``, the
shortest verified shaper found with more impulses than the limit.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

from .. import library
from ..sensitivity import residual_vibration
from ..shaper import Shaper
from . import firmware_forms
from .limit_outcome import limited_result, proof
from .result import DesignResult, DesignStatus
from .unlimited import design_unlimited

__all__ = ["design_within_limits", "merge_to"]

# Closed-form starts for the fewer-impulse search (positive shapers only).
_STARTS = ("zv", "mzv", "zvd", "ei", "zvdd", "ei2", "zvdn", "ei3")
# Grid of the named-type parameter search: frequency factors of the nominal, damping ratios.
_FREQUENCY_FACTORS = np.geomspace(0.6, 1.8, 49)
_DAMPING_POINTS = 7
# Closed-form starts kept for the fewer-impulse search (the best on the design points), the
# bisection steps on the duration, and the longest search without max_duration (periods).
_LIBRARY_STARTS = 2
_BISECTIONS = 6
# Duration growth per continuation step, and the design points the minimax stage keeps.
_GROWTH = 1.1
_MINIMAX_POINTS = 120
_CAP_PERIODS = 40.0
# Limits up to this many impulses try the polished starts besides the reduction.
_FEW_IMPULSES = 8
# The named-type search holds the tolerance with this relative margin on the design points, so
# that the verifier's dense grid (which sees between them) passes too.
_NAMED_MARGIN = 5e-3


def merge_to(shaper: Shaper, n_impulses: int) -> Shaper:
    """``shaper`` with adjacent impulses merged until at most ``n_impulses`` remain.

    The adjacent pair of smallest total ``|A|`` merges into one impulse at its
    amplitude-weighted time (the time of the larger one when the signs differ), so the big
    impulses that carry the cancellation keep their places.

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    n_impulses : int
        Most impulses to keep (at least 1).
    """
    a, t = list(shaper.amplitudes), list(shaper.times)
    while len(a) > max(1, int(n_impulses)):
        weights = [abs(a[i]) + abs(a[i + 1]) for i in range(len(a) - 1)]
        i = int(np.argmin(weights))
        total = a[i] + a[i + 1]
        if a[i] * a[i + 1] > 0:
            ti = (a[i] * t[i] + a[i + 1] * t[i + 1]) / total
        else:
            ti = t[i] if abs(a[i]) >= abs(a[i + 1]) else t[i + 1]
        a[i : i + 2], t[i : i + 2] = [total], [ti]
    return Shaper.from_impulses(a, t, name=shaper.name)


def _limit(spec, target) -> int | None:
    limits = [spec.max_impulses]
    if target is not None and target.accepts_custom:
        limits.append(target.max_impulses)
    limits = [n for n in limits if n is not None]
    return min(limits) if limits else None


def _fits(shaper: Shaper | None, target, limit: int | None) -> bool:
    if shaper is None or (limit is not None and shaper.n_impulses > limit):
        return False
    return target is None or target.can_load(shaper)


def _mode_starts(spec, limit: int, positive: bool):
    """Closed-form shapers with at most ``limit`` impulses at each mode's nominal point."""
    out = []
    for mode in spec.modes:
        f0, z0 = mode.nominal
        for name in _STARTS:
            if not positive:
                break
            kwargs = {"n": 3} if name == "zvdn" else {}
            try:
                s = library.get_shaper(name, frequency=f0, damping_ratio=min(z0, 0.3), **kwargs)
            except ValueError:
                continue
            if s.n_impulses <= limit:
                out.append(s)
    if len(spec.modes) > 1 and positive:
        product = library.zv(*spec.modes[0].nominal)
        for mode in spec.modes[1:]:
            product = product * library.zv(*mode.nominal)
        if product.n_impulses <= limit:
            out.append(product)
    return out


def _design_points_ratio(req, shaper: Shaper) -> float:
    """Largest ``V / tolerance`` over the hard design points (and zero modes, to 1e-3)."""
    hard = np.asarray(req.hard, dtype=bool)
    ratio = 0.0
    if hard.any():
        v = residual_vibration(shaper, req.frequency[hard], req.damping_ratio[hard])
        ratio = float(np.max(np.asarray(v) / req.scale[hard]))
    for f0, z0, _ in req.zero_modes:
        ratio = max(ratio, float(residual_vibration(shaper, f0, z0)) / 1e-3)
    return ratio


def _stretched(shaper: Shaper, duration: float) -> Shaper:
    return Shaper(shaper.amplitudes, shaper.times * (duration / shaper.duration))


def _feasible_start(req, start: Shaper, shortest: float, longest: float) -> Shaper | None:
    """A start of ``start``'s impulse count that meets the tolerances on the design points.

    Continuation in the duration: from ``shortest`` (the unlimited optimum, a lower bound) the
    duration grows by :data:`_GROWTH` while the minimax polish (``min-vibration`` with the
    duration capped, on at most :data:`_MINIMAX_POINTS` of the design points, warm-started from
    the previous solve) leaves the worst point above its tolerance; then bisection between the
    last failing and the first passing duration. The full point set and the exchange with the
    verifier come in the final min-duration polish.
    """
    from .polish import Polisher

    m = start.n_impulses
    picks = np.unique(np.linspace(0, req.frequency.size - 1, _MINIMAX_POINTS).round().astype(int))
    mask = np.zeros(req.frequency.size, dtype=bool)
    mask[picks] = True
    few = req.subset(mask)

    def attempt(duration, seed):
        try:
            polisher = Polisher(few, m, "min-vibration", duration, reference_time=duration)
            got = polisher.solve(_stretched(seed, duration))
        except (ValueError, RuntimeError):  # a model IPOPT cannot evaluate: no start
            return None, False
        if got.shaper is None or got.shaper.n_impulses != m:
            return None, False
        return got.shaper, _design_points_ratio(few, got.shaper) <= 1.0 - _NAMED_MARGIN

    low, duration, seed, found = shortest, max(shortest, 1e-6), start, None
    while duration <= longest:
        got, ok = attempt(duration, seed)
        if ok:
            found = got
            break
        seed = got if got is not None else seed
        low, duration = duration, duration * _GROWTH
    if found is None:
        return None
    for _ in range(_BISECTIONS):
        mid = 0.5 * (low + found.duration)
        got, ok = attempt(mid, found)
        if ok:
            found = got
        else:
            low = mid
    return found


def _fewer_impulses(spec, base, limit: int, backend, options, progress=None) -> tuple:
    """Candidates with at most ``limit`` impulses, ``(shaper, report or None)`` pairs (the
    starts themselves and their polished forms, or the reduction's verified shapers), and the
    shortest verified shaper the reduction found at the fewest impulses above ``limit`` (or
    ``None``).

    The reduction (:mod:`.reduction`) first. Up to :data:`_FEW_IMPULSES` the polished starts
    are tried too and the shortest verified candidate wins: their merged start found a
    5-impulse shaper of three printer bands at 0.1058 s where the reduction ended at 0.1659 s.
    Above, the starts are the fallback only: for three modes with ``max_impulses: 16`` their
    continuations took 52 s and verified none, where the reduction found 16 impulses at
    +0.0008 %.
    """
    from .. import solvers
    from .finish import Context
    from .formulation import requirements

    req = requirements(spec)
    solve = solvers.get(backend or spec.solver.backend)
    # A context per search: each has the polish budget of a design.
    ctx = Context(spec, solve, dict(options), True)
    reduced, above, ran = _reduced(ctx, req, base, limit, options, progress)
    if reduced and limit > _FEW_IMPULSES:
        return reduced, above
    ctx = Context(spec, solve, dict(options), True)
    # Above the few, the starts' continuations cost minutes and verify nothing where the
    # reduction ran (bands 1-1.4, 5-7, 15-20 Hz to 12 impulses: 470 s of the 602 s, loaded):
    # only their unpolished forms, so the result still has a shaper within the limit.
    polish = not (ran and limit > _FEW_IMPULSES)
    if progress is not None and polish:
        progress(f"max_impulses {limit}: polishing starts of at most {limit} impulses")
    return reduced + _polished_starts(ctx, req, base, limit, polish), above


def _reduced(ctx, req, base, limit: int, options, progress=None) -> tuple:
    """The shortest verified shaper the reduction (:mod:`.reduction`) finds within ``limit``
    impulses, as a one-pair list (empty when it does not apply or finds none), the shortest
    it found at the fewest impulses above ``limit`` (else ``None``), and whether it ran."""
    from .formulation import base_time_step
    from .reduction import reduce_impulses
    from .search import GridSolver

    spec = ctx.spec
    time_optimal = spec.objective == "min-duration" and np.any(req.hard)
    # The reduction polishes, so only where the unlimited design may (no sample grid, no
    # custom cvxpy terms, the polish not switched off) and for one input.
    custom = options.get("constraints") or options.get("objective")
    polishes = bool(options.get("polish", spec.solver.polish)) and not custom
    polishes = polishes and spec.sample_time is None and spec.inputs == 1
    if not (time_optimal and req.positive and polishes and base.success):
        return [], None, False
    if not base.shaper.n_impulses > limit >= 2:
        return [], None, False
    solver = GridSolver(req, ctx.backend, ctx.backend_options)
    dt = base_time_step(spec)
    found = reduce_impulses(ctx, solver, base.shaper, limit, dt, progress)
    within = [found[n] for n in found if n <= limit]
    above = [n for n in found if n > limit]
    nearest = found[min(above)][0] if above else None
    return ([min(within, key=lambda r: r[0].duration)] if within else []), nearest, True


def _polished_starts(ctx, req, base, limit: int, polish_them: bool = True) -> list:
    """Starts of at most ``limit`` impulses (the optimum merged down, closed forms), each with
    its polished form when that verifies (see the module docstring); with ``polish_them``
    false the starts alone."""
    from .finish import polish_exchange as polish

    spec = ctx.spec
    positive = spec.amplitudes.min >= 0
    time_optimal = spec.objective == "min-duration" and np.any(req.hard)
    starts = sorted(_mode_starts(spec, limit, positive), key=lambda s: _design_points_ratio(req, s))
    starts = starts[:_LIBRARY_STARTS]
    if base.shaper is not None and base.shaper.n_impulses > 1:
        starts.insert(0, merge_to(base.shaper, limit))
    shortest = base.shaper.duration if base.success else 0.25 / spec.highest_frequency
    longest = spec.max_duration or _CAP_PERIODS / spec.lowest_frequency
    n_equalities = 1 + sum(2 * (nd + 1) for _, _, nd in req.zero_modes)
    out = []
    for start in starts:
        out.append((start, None))  # unpolished, so an infeasible limit still has a shaper
        if not polish_them or start.n_impulses < 2 or n_equalities > 2 * start.n_impulses - 1:
            continue  # too few impulses for the zero-vibration equalities: nothing to polish
        if time_optimal:
            start = _feasible_start(req, start, shortest, longest)
            if start is None:
                continue
        got = polish(ctx, req, start, spec.objective, spec.max_duration)
        if got is not None and got[0].n_impulses <= limit:
            out.append(got)
    return out


def _fast_objective(spec, req):
    """``J(shaper)``: the objective on the design points, with infeasibility penalised."""
    f, z, scale = req.frequency, req.damping_ratio, req.scale
    hard = np.asarray(req.hard, dtype=bool)

    def worst(shaper):
        ratio = 0.0
        if hard.any():
            v = residual_vibration(shaper, f[hard], z[hard])
            ratio = float(np.max(np.asarray(v) / scale[hard]))
        for f0, z0, _ in req.zero_modes:  # a named shaper is rarely exact: 1e-3 counts as zero
            ratio = max(ratio, float(residual_vibration(shaper, f0, z0)) / 1e-3)
        return ratio

    def value(shaper):
        if spec.max_duration is not None and shaper.duration > spec.max_duration * (1 + 1e-9):
            return 1e3 + shaper.duration / spec.max_duration
        if spec.objective == "min-duration":
            w = worst(shaper)
            feasible = w <= 1.0 - _NAMED_MARGIN
            return shaper.duration * spec.highest_frequency if feasible else 1e2 + w
        if spec.objective == "min-weighted-vibration":
            v = np.asarray(residual_vibration(shaper, req.weights_frequency, 0.0))
            penalty = max(0.0, worst(shaper) - 1.0) if hard.any() else 0.0
            return float(np.sum(req.weights * v**2) / np.sum(req.weights)) + 1e2 * penalty
        v = np.asarray(residual_vibration(shaper, f, z))
        return float(np.max(v / scale))

    return value


def _named_candidates(spec, target) -> list:
    """The best shaper of each of ``target``'s named types for ``spec`` (unverified)."""
    from .formulation import requirements

    req = requirements(spec)
    value = _fast_objective(spec, req)
    f_ref = float(np.sqrt(spec.lowest_frequency * spec.highest_frequency))
    out = []
    for nt in target.named_types.values():
        z_hi = min(nt.damping_range[1], 0.5)
        zetas = np.linspace(nt.damping_range[0], z_hi, _DAMPING_POINTS)

        def cost(p, nt=nt):
            if nt.check(p[0], p[1]):
                return 1e6
            try:
                return value(nt.shaper(p[0], p[1]))
            except ValueError:
                return 1e6

        grid = [(cost((f_ref * k, z0)), f_ref * k, z0) for z0 in zetas for k in _FREQUENCY_FACTORS]
        grid.sort()
        best = None
        for c0, f0, z0 in grid[:3]:
            scale = np.array([f0, max(z_hi, 1e-3)])
            fit = minimize(
                lambda x, s=scale: cost(x * s),
                np.array([f0, z0]) / scale,
                method="Nelder-Mead",
                options={"xatol": 1e-7, "fatol": 1e-10, "maxiter": 300},
            )
            c, p = (fit.fun, fit.x * scale) if fit.fun <= c0 else (c0, np.array([f0, z0]))
            if best is None or c < best[0]:
                best = (c, p)
        if best is not None and best[0] < 1e6:
            f, z = (float(v) for v in best[1])
            out.append(target.named(nt.name, f, z))
    return out + firmware_forms.family_candidates(spec, target, value, f_ref)


def design_within_limits(
    spec, backend: str | None = None, progress=None, **options
) -> DesignResult:
    """:func:`shapedesign.design` for a spec with ``firmware`` and/or ``max_impulses``.

    See the module docstring for the search; returns a :class:`DesignResult` whose shaper
    (when there is one) loads on ``spec.firmware`` and has at most ``spec.max_impulses``
    impulses.

    Parameters
    ----------
    spec : ShaperSpec
        The problem, with ``firmware`` and/or ``max_impulses`` set.
    backend : str, optional
        Cone-program backend; default ``spec.solver.backend``.
    progress : callable, optional
        Called with a line of text at each stage of the search (the command line shows it).
    **options
        As for :func:`shapedesign.design` (the unlimited design and the polish use them).
    """
    from ..firmware import get_target

    start = time.perf_counter()
    target = get_target(spec.firmware) if spec.firmware else None
    free = spec.model_copy(update={"firmware": None, "max_impulses": None})
    limit = _limit(spec, target)
    where = f" on {target.name}" if target is not None else ""
    say = progress or (lambda text: None)
    say("the design without the limits")
    base = design_unlimited(free, backend, **dict(options))
    if base.shaper is not None:
        say(f"without the limits: {base.shaper.n_impulses} impulses, {base.shaper.duration:.6g} s")
    if base.success and _fits(base.shaper, target, limit):
        on_clock = firmware_forms.on_clock_result(free, base, target, backend, options, say)
        if on_clock is not base and on_clock is not None:
            return replace(on_clock, solve_time=time.perf_counter() - start)
    if base.success and _fits(base.shaper, target, limit) and on_clock is base:
        note = f"; it loads{where}" if target else f"; within {limit} impulses"
        return replace(base, message=base.message + note, solve_time=time.perf_counter() - start)
    candidates, above = [], None
    if limit is not None and limit >= 2 and (target is None or target.accepts_custom):
        search = firmware_forms.search_spec(free, target)  # inside a margin on a clock
        found, above = _fewer_impulses(search, base, limit, backend, options, progress)
        candidates += [s for s, _ in found]
    if target is not None:
        candidates += _named_candidates(free, target)
    if base.shaper is not None and base.status is not DesignStatus.OPTIMAL:
        candidates.append(base.shaper)
    reports = firmware_forms.verified_as_executed(
        candidates, free, target, lambda s: _fits(s, target, limit)
    )
    stats = dict(base.statistics, limited_candidates=len(reports), unlimited_impulses=None)
    if base.shaper is not None:
        stats["unlimited_impulses"] = base.shaper.n_impulses
    if above is None and base.success and limit is not None and base.shaper.n_impulses > limit:
        above = base.shaper  # the verified unlimited optimum, when nothing nearer was found
    parts = (f"with at most {limit} impulses" if limit else "", f"that loads{where}" * bool(where))
    limits = " ".join(x for x in parts if x)
    searched = ["impulses dropped from the verified optimum, merged and closed-form starts"] * (
        bool(limit)
    )
    searched += ["the firmware's named types"] * bool(target is not None and target.named_types)
    outcome = (limits, proof(free, base, limit), above, ", ".join(searched))
    return limited_result(reports, free, base, outcome, time.perf_counter() - start, stats)
