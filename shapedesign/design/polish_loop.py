"""The polish loop: merged grid impulses start the CasADi polish, whose equal-ripple optimum is
re-solved with the verifier's worst points until the dense check passes."""

from __future__ import annotations

import itertools

import numpy as np

from ..shaper import Shaper
from .context import EXCHANGE_ROUNDS, verify_shaper, violations
from .extract import grid_shaper, merge_runs
from .polish import RETRY_IMPULSES
from .resources import MAX_POLISH_IMPULSES

__all__ = ["polish_exchange", "polish_grid", "polish_points", "collapse"]

# Polish solves allowed in one design, and split starts tried when the merged one fails: a
# structure the polish cannot find quickly falls back to the (verified) grid shaper.
_POLISH_BUDGET = 16
_SPLIT_TRIES = 3
# Exchange points a polish problem has room for before it is rebuilt larger.
_SLOTS = 24
#: Merged grid impulses closer than this fraction of the shortest period start the polish as
#: one impulse (:func:`polish_grid`).
CLOSE_PERIODS = 0.1
#: When the polish from that start fails, positive impulses closer than this fraction start it
#: as one in a second try (four modes over 0.2-6.7 Hz: the coarse vertex splits impulses into
#: pairs 6-8 grid steps apart, 0.12 periods of 6.7 Hz; 31 merged impulses leave IPOPT at its
#: iteration limit, 24 polish to the 21-impulse optimum, which the certificate then proves).
WIDE_CLOSE_PERIODS = 0.15


def _clean(shaper: Shaper) -> Shaper:
    """Drop round-off impulses of a polished shaper, keeping ``sum A``."""
    return grid_shaper(shaper.amplitudes, shaper.times, name=shaper.name, zero=1e-9)


def collapse(shaper: Shaper, close: float | None = None) -> Shaper:
    """Merge impulses that the polish drove together and drop those it drove to zero.

    Two impulses at one time (or one of zero amplitude) make the polish degenerate; the same
    shaper with fewer impulses is a clean start for the next solve.

    Parameters
    ----------
    shaper : Shaper
        A polished shaper.
    close : float, optional
        Impulses closer than this (s) are merged (at their amplitude-weighted mean time);
        default ``1e-4`` of the duration.
    """
    a, t = shaper.amplitudes.copy(), shaper.times
    small = np.abs(a) < 1e-6 * np.abs(a).max()
    if small.any() and not small.all():
        a[np.argmax(np.abs(a))] += a[small].sum()
        a, t = a[~small], t[~small]
    if close is None:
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


def polish_exchange(
    ctx, req, start: Shaper, objective, max_duration, keep_signs=False, attempts=None
):
    """Polish with times free and exchange worst points; ``(shaper, report)`` or ``None``.

    ``keep_signs``: every impulse keeps the sign it has in the start (per-impulse amplitude
    bounds, :mod:`.runs`).

    Parameters
    ----------
    ctx : Context
        The design's settings (``spec``) and counters; the polish budget is spent on it.
    req : Requirements
        Constraint points and bounds of the polish; the worst points are added to them.
    start : Shaper
        The start (its impulse count is kept).
    objective : Objective or str
        What the polish minimises.
    max_duration : float or None
        Longest shaper allowed, s.
    keep_signs : bool
        Every impulse keeps the sign it has in the start.
    attempts : int, optional
        IPOPT settings tried per solve (:class:`~shapedesign.design.polish.Polisher`).
    """
    from .polish import Polisher

    spec = ctx.spec
    added: list = []
    polishers: dict = {}
    current = start
    fallback = None  # the start before a collapse, should the collapsed count fail
    floor = 0  # collapsing below this count was tried and failed
    for _ in range(EXCHANGE_ROUNDS):
        m = current.n_impulses
        previous = None  # a smaller problem this round's rebuild replaces
        if m < 2 or m > MAX_POLISH_IMPULSES or ctx.polish_rounds >= _POLISH_BUDGET:
            return None
        if m not in polishers or len(added) > polishers[m].slots:
            # (Re)built with room for every exchange point so far and as many again.
            slots = max(_SLOTS, 2 * len(added))
            previous = polishers.get(m)
            try:
                polishers[m] = Polisher(
                    req,
                    m,
                    objective,
                    max_duration,
                    reference_time=max(start.duration, 1e-9),
                    slots=slots,
                    signs=current.amplitudes if keep_signs else None,
                    attempts=attempts,
                )
            except Exception:  # noqa: BLE001 - a failed model build falls back to the grid
                return None
        polisher = polishers[m]
        polisher.add_points([p for p in added if p not in polisher.added])
        if previous is not None:
            polisher.adopt_warm_start(previous)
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
        collapsed = collapse(result.shaper)
        if floor <= collapsed.n_impulses < m:
            # Should the smaller count fail, restart from this solve's (well separated) start.
            fallback = current
            current = collapsed
            continue
        shaper = _clean(result.shaper)
        report = verify_shaper(shaper, spec)
        if report.passed:
            return shaper, report
        points = violations(report)
        if not points:
            return None
        ctx.exchange_points += len(points)
        added += points
        current = result.shaper
    return None


def _split(shaper: Shaper, dt: float):
    """Starts with one more impulse: each interior impulse split in two, ``dt`` apart."""
    a, t = shaper.amplitudes, shaper.times
    for i in range(1, a.size - 1):
        amps = np.r_[a[:i], a[i] / 2, a[i] / 2, a[i + 1 :]]
        times = np.r_[t[:i], t[i] - dt / 2, t[i] + dt / 2, t[i + 1 :]]
        yield Shaper(amps, times)


def polish_points(solver):
    """Requirements for the polish: the grid's generated (active) points when it has them.

    The points a grid solve needed are those that matter near the optimum; the exchange loop
    adds any others the verifier finds violated.

    Parameters
    ----------
    solver : GridSolver
        The grid solver, with its requirements and the active subset of its last solve.
    """
    if solver.active is None or solver.active.size != solver.req.frequency.size:
        return solver.req
    return solver.req.subset(solver.active)


def polish_grid(ctx, req, grid, objective):
    """Polish from the merged grid solution; if that fails, from one impulse more.

    A grid too coarse to separate two close impulses merges them (four-impulse optima near
    the EI's insensitivity limit); splitting an interior impulse recovers the structure.
    Conversely, a grid vertex may split one impulse over slots a few steps apart (five modes
    over 1-20 Hz: pairs 2 and 4 steps apart, one of the pair nearly zero), a degenerate start
    IPOPT does not settle; positive impulses closer than :data:`CLOSE_PERIODS` of the shortest
    period start as one; when that polish fails, those closer than :data:`WIDE_CLOSE_PERIODS`
    start a second one.

    Parameters
    ----------
    ctx : Context
        The design's settings (``spec.max_duration`` limits the polish) and counters.
    req : Requirements
        Constraint points (:func:`polish_points`) and bounds of the polish.
    grid : GridSolution
        The grid optimum whose merged runs start the polish (``dt`` spaces a split).
    objective : Objective or str
        What the polish minimises.
    """
    merged = start = merge_runs(grid.amplitudes, grid.times)
    if req.positive:
        # Only positive impulses: close signed ones are the structure of a signed shaper
        # (a +1 beside a -1 of a unity-magnitude shaper is two impulses, not one of 0).
        start = collapse(merged, CLOSE_PERIODS / ctx.spec.highest_frequency)
    if start.n_impulses < 2:
        return None
    if req.outside_bounds(start.amplitudes):
        # Runs of saturated amplitudes (bang-bang, signed shapers): the optimum is spread over
        # the grid, not a few impulses, and merging it would break the bounds.
        return None
    polished = polish_exchange(ctx, req, start, objective, ctx.spec.max_duration)
    if polished is not None:
        return polished
    if req.positive:
        wider = collapse(merged, WIDE_CLOSE_PERIODS / ctx.spec.highest_frequency)
        if 2 <= wider.n_impulses < start.n_impulses:
            polished = polish_exchange(ctx, req, wider, objective, ctx.spec.max_duration)
            if polished is not None:
                return polished
    best = None
    if start.n_impulses > RETRY_IMPULSES:
        return None  # fail fast: splits of a many-impulse start fail as it did
    for alt in itertools.islice(_split(start, grid.dt), _SPLIT_TRIES):
        got = polish_exchange(ctx, req, alt, objective, ctx.spec.max_duration)
        if got is not None and (best is None or got[0].duration < best[0].duration):
            best = got
    return best
