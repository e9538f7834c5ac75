"""Fewer impulses for little duration: drop impulses from a verified shaper, re-solve, polish.

A firmware that loads at most ``N`` impulses needs the shortest shaper with ``N``, while the
time-optimal shaper of a multi-mode band may have more (three modes over 1-20 Hz: 17). Some
impulses of the current (verified) shaper are dropped; the grid program (:mod:`.search`) is
then solved with amplitudes allowed only in windows around the times of the others, stretched
to the trial length, and the length grows until the program is feasible on the design points.
The grid mass of each window starts the polish (:mod:`.polish_loop`) as one impulse, so the
start nearly meets the design points and IPOPT mainly moves the times. The convex solve finds
the new structure reliably; merging two impulses and polishing directly does not (IPOPT
stalls from such an infeasible start: 360 iterations without converging, three modes).

Each step tries several drops (:func:`_drops`: single impulses, lightest first, and mirror
pairs of a symmetric shaper) and keeps the shortest verified shaper found for each impulse
count; the next step starts from the best of the largest count below. Each drop is first
forecast (a polish on the design points only); the shortest forecasts get the verified polish.
Three modes over 1-20 Hz (17 impulses at the optimum): 15 impulses at +0.002 %, 13 at
+0.011 %, 12 at +0.19 %; five modes (22): 20 at +0.007 %. The result is the best found, not a
certificate: dropping impulses is a local search, and which drops win is sensitive to the
starts (12 impulses of three modes came out between +0.075 % and +0.30 % as the settings
changed).
"""

from __future__ import annotations

import numpy as np

from ..shaper import Shaper
from .context import Context
from .polish import Polisher
from .polish_loop import collapse, polish_exchange, polish_points
from .search import GridSolver

__all__ = ["reduce_impulses", "window_mask", "window_start"]

# Impulses tried as the one to drop at each step (the lightest; one of each mirror pair of a
# symmetric shaper), and mirror pairs dropped together: three modes' best drops were the
# lightest pair, or the sixth to eighth lightest impulse, seldom the lightest.
CANDIDATES = 8
PAIRS = 4
# Forecasts (one polish on the design points) of each step tried with the verified polish, and
# the relative cost of a drop's forecast that ends the step's forecasts.
POLISHED = 3
ACCEPT = 1e-3
# Forecasts that end a step's forecasts whatever they cost (three modes, 13 to 12 impulses:
# the best of eight forecasts was the second of the first three).
FORECASTS = 3
# IPOPT settings tried per polish (of three): a start the first two do not settle seldom
# wins, and failing costs 360 iterations where two attempts cost 160.
ATTEMPTS = 2
# ... and per forecast: a forecast that fails costs its full iteration budget per attempt.
FORECAST_ATTEMPTS = 1
# First relative growth of the trial length while the windowed program is infeasible (it
# doubles each time), and how often: six steps reach +19 %, past which a drop is of no use
# beside the others (five modes: the drops that needed more took 10-34 s of grid solves each
# and none of them forecast).
_GROWTH = 3e-3
_GROWTH_STEPS = 6
# Half-width of a window: this fraction of the gap to the nearer neighbour, at least a few slots.
_WINDOW_FRACTION = 0.3
_WINDOW_SLOTS = 3


def window_mask(times, n_steps: int, dt: float) -> np.ndarray:
    """Slots of the grid ``j dt`` outside every window (held at zero), shape ``(n_steps + 1,)``.

    Each time gets a window of half-width :data:`_WINDOW_FRACTION` of the gap to its nearer
    neighbour (at least :data:`_WINDOW_SLOTS` slots), so that each window holds one impulse;
    the last slot stays free (it sets the length).

    Parameters
    ----------
    times : array_like of shape (m,)
        Increasing impulse times, s (m >= 2).
    n_steps : int
        Grid length ``N``.
    dt : float
        Grid step, s.
    """
    t = np.asarray(times, dtype=float)
    gaps = np.diff(t)
    nearer = np.minimum(np.r_[gaps[:1], gaps], np.r_[gaps, gaps[-1:]])
    half = np.maximum(_WINDOW_FRACTION * nearer, _WINDOW_SLOTS * dt)
    grid = np.arange(int(n_steps) + 1) * dt
    inside = np.zeros(grid.size, dtype=bool)
    for ti, hi in zip(t, half, strict=True):
        lo, up = np.searchsorted(grid, [ti - hi, ti + hi])
        inside[lo:up] = True
    inside[-1] = True
    return ~inside


def window_start(amplitudes, grid_times, times) -> Shaper:
    """One impulse per window: the grid mass nearest each time, at its weighted mean time.

    Parameters
    ----------
    amplitudes, grid_times : array_like of shape (N + 1,)
        A (non-negative) grid solution and its times, s.
    times : array_like of shape (m,)
        The window centres, s.
    """
    a = np.asarray(amplitudes, dtype=float)
    g = np.asarray(grid_times, dtype=float)
    t = np.asarray(times, dtype=float)
    on = np.flatnonzero(a > 0.0)
    owner = np.argmin(np.abs(g[on, None] - t[None, :]), axis=1)
    mass = np.bincount(owner, weights=a[on], minlength=t.size)
    moment = np.bincount(owner, weights=a[on] * g[on], minlength=t.size)
    keep = mass > 1e-9 * max(mass.max(), 1e-300)
    return Shaper.from_impulses(mass[keep], moment[keep] / mass[keep])


def _symmetric(shaper: Shaper) -> bool:
    a, t = shaper.amplitudes, shaper.times
    return np.allclose(a, a[::-1], rtol=1e-6) and np.allclose(
        t, t[-1] - t[::-1], atol=1e-9 * max(t[-1], 1e-300)
    )


def _drops(shaper: Shaper) -> list:
    """The impulse sets to try dropping, as index tuples.

    The :data:`CANDIDATES` lightest impulses one at a time (one of each mirror pair of a
    symmetric shaper); for a symmetric shaper also the :data:`PAIRS` lightest mirror pairs
    together, and the middle impulse, which keep it symmetric, the structure of undamped
    time-optimal shapers.
    """
    order = [int(i) for i in np.argsort(np.abs(shaper.amplitudes), kind="stable")]
    last = shaper.n_impulses - 1
    if not _symmetric(shaper):
        return [(j,) for j in order[:CANDIDATES]]
    singles = [(j,) for j in order if j <= last - j][:CANDIDATES]
    pairs = [(j, last - j) for j in order if j < last - j][:PAIRS]
    return singles + pairs


def _windowed_solve(solver, times, dt, n_start):
    """A feasible windowed grid solution at the first length from ``n_start`` steps up that
    has one, or ``None``. Any feasible solution starts the polish, so a generated solve stops
    at the first master that meets the design points (``exact=False``: five modes 98 s to
    46 s)."""
    n, growth = int(n_start), _GROWTH
    for _ in range(_GROWTH_STEPS):
        stretched = times * (n * dt / times[-1])
        sol = solver.solve(
            n, dt, kind="minimax", zero_mask=window_mask(stretched, n, dt), exact=False
        )
        if sol.feasible:
            return sol, stretched
        # Doubling steps: a drop that costs 0.01 % is found at the first length or so, one
        # that costs a tenth of the duration within six solves; the polish then shortens it.
        n = int(np.ceil(n * (1.0 + growth))) + 1
        growth *= 2.0
    return None, None


def _start(solver, shaper: Shaper, drop: tuple, dt: float) -> Shaper | None:
    """The polish start of ``shaper`` without the impulses ``drop``: one impulse per window of
    the windowed grid solution, or None when that program stays infeasible."""
    times = np.delete(shaper.times, list(drop))
    if times.size < 2 or times[-1] <= 0.0:
        return None
    sol, stretched = _windowed_solve(solver, times, dt, np.ceil(shaper.duration / dt - 1e-9))
    if sol is None:
        return None
    start = window_start(sol.amplitudes, sol.times, stretched)
    return start if start.n_impulses >= 2 else None


def _forecast(req, start: Shaper, max_duration) -> Shaper | None:
    """One min-duration polish on the design points, without the exchange: the duration of
    the verified polish to about 0.02 % (three modes), at a third of its cost."""
    try:
        polisher = Polisher(req, start.n_impulses, "min-duration", max_duration,
                            reference_time=start.duration, attempts=FORECAST_ATTEMPTS)  # fmt: skip
        got = polisher.solve(start)
    except (ValueError, RuntimeError):  # a model IPOPT cannot evaluate: no forecast
        return None
    return collapse(got.shaper) if got.success and got.shaper is not None else None


def _polish(ctx, req, start: Shaper):
    """The verified polish of ``start`` (:func:`.polish_loop.polish_exchange`), or None."""
    # A context of its own per polish: each has the polish budget of a design.
    sub = Context(ctx.spec, ctx.backend, ctx.backend_options, True)
    got = polish_exchange(sub, req, start, "min-duration", None, attempts=ATTEMPTS)
    ctx.polish_rounds += sub.polish_rounds
    ctx.polish_iterations += sub.polish_iterations
    ctx.exchange_points += sub.exchange_points
    return got  # polish_exchange returns only a verified shaper


def _order(shaper: Shaper, limit: int) -> list:
    """:func:`_drops` in the order tried: mirror pairs first while two or more impulses are to
    go (they keep a symmetric shaper symmetric and go down two at once), else singles first."""
    drops = _drops(shaper)
    if shaper.n_impulses - limit >= 2:
        return [d for d in drops if len(d) > 1] + [d for d in drops if len(d) == 1]
    return drops


def _step(ctx, solver, shaper: Shaper, dt: float, limit: int) -> list:
    """Verified ``(shaper, report)`` pairs of fewer impulses than ``shaper``.

    The drops are forecast in turn (:func:`_order`) until one costs at most :data:`ACCEPT` of
    the duration (three modes' cheap drops cost 0.002-0.01 %, and the first found was as good
    as the best of all) or :data:`FORECASTS` have succeeded; then the forecasts are polished,
    shortest first, until one verifies (at most :data:`POLISHED`).
    """
    forecasts = []
    for drop in _order(shaper, limit):
        start = _start(solver, shaper, drop, dt)
        points = polish_points(solver)
        # Minimising the duration, max_duration is inactive at the optimum or makes it
        # infeasible, and the start has to be longer than the optimum: a bound in the grid
        # search or in IPOPT only made starts fail (two modes, a cap 0.1 % above the 6-impulse
        # optimum). The verification checks it.
        guess = None if start is None else _forecast(points, start, None)
        if guess is None or not 2 <= guess.n_impulses < shaper.n_impulses:
            continue
        forecasts.append(guess)
        if guess.duration <= shaper.duration * (1.0 + ACCEPT) or len(forecasts) >= FORECASTS:
            break
    forecasts.sort(key=lambda s: s.duration)
    for guess in forecasts[:POLISHED]:
        got = _polish(ctx, polish_points(solver), guess)
        if got is not None and got[0].n_impulses < shaper.n_impulses:
            return [got]
    return []


def reduce_impulses(ctx, solver, shaper: Shaper, limit: int, dt: float, progress=None) -> dict:
    """The shortest verified shaper found for each impulse count below ``shaper``'s.

    From the largest count down, the best shaper found with that count has its drops
    (:func:`_order`) forecast and polished (:func:`_step`); each result competes for its own
    count (a polish may merge impulses, a pair drop removes two). The counts at or below
    ``limit`` end it, and so does a step that verifies nothing.

    Returns ``{n_impulses: (shaper, report)}`` (empty when no drop verified).

    Parameters
    ----------
    ctx : Context
        The design's settings (a positive, time-optimal spec) and counters.
    solver : GridSolver
        The grid solver of the spec's requirements.
    shaper : Shaper
        The verified start, e.g. the time-optimal shaper, with more than ``limit`` impulses.
    limit : int
        Most impulses wanted (at least 2).
    dt : float
        Step of the design grid, s.
    progress : callable, optional
        Called with a line of text after each step (the count reached and its duration).
    """
    limit = max(2, int(limit))
    best: dict = {}
    current, step = shaper, None
    while current is not None and current.n_impulses > limit:
        # A fresh solver per step, with the points the last step generated.
        active = None if step is None or step.active is None else step.active.copy()
        step = GridSolver(solver.req, solver.backend, solver.options, active=active)
        for got in _step(ctx, step, current, dt, limit):
            n = got[0].n_impulses
            if n not in best or got[0].duration < best[n][0].duration:
                best[n] = got
        below = [n for n in best if n < current.n_impulses]
        reached = best[max(below)][0] if below else None
        if progress is not None and reached is None:
            progress(f"max_impulses {limit}: no shaper below {current.n_impulses} impulses")
        elif progress is not None:
            cost = 100.0 * (reached.duration / shaper.duration - 1.0)
            progress(
                f"max_impulses {limit}: {reached.n_impulses} impulses, "
                f"{reached.duration:.6g} s (+{cost:.3g} %)"
            )
        current = reached
    return best
