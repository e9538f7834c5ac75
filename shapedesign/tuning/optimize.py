"""The designed optimum: least printer vibrations at bounded smoothing, within firmware limits.

Three steps (design.md §2, applied to the printer score of :mod:`.score`):

1. the cone program of :mod:`.cone` on a coarse time grid, for a few right extents of the
   grid beyond the pinned centroid (leading slots may stay empty; the last slot is the last
   impulse) — each globally optimal on its grid;
2. each good grid optimum merged into impulses and, when the firmware takes fewer, reduced by
   merging the closest light neighbours;
3. the continuous-time polish of :mod:`.polish` from those starts and from any extra starts
   (the firmware's fitted built-ins, so the design is never worse than they are), keeping the
   best shaper that meets every limit by the score's own evaluation. When a score of zero is
   reached, a last polish lowers the smoothing at zero score.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..design.extract import merge_runs
from ..library import ei, ei2, mzv, zv
from ..shaper import Shaper
from . import cone
from .limits import DEFAULT_LIMITS, Limits
from .polish import polish
from .score import SMOOTHING_ACCEL, PrinterSpectrum, smoothing, vibrations

__all__ = ["Limits", "design_shaper", "reduce_impulses"]


# Coarse grid step (s): 12 steps per period at the score's top bin (200 Hz); the polish frees
# the times afterwards, so a finer grid buys little and costs much (measured 10x per halving).
_GRID_STEP = 4e-4
# Right extents of the grid beyond the centroid, in units of sqrt(2 S / accel) — the distance
# at which a full impulse alone would reach the smoothing bound.
_EXTENTS = (0.75, 1.0, 1.5, 2.0, 2.5)
_LEFT = 3.0
# Grid optima polished (best first).
_POLISH_GRIDS = 2
# Scores below this count as zero (every bin under the threshold); a grid level below
# _ZERO_GRID (solver tolerance) means zero is reachable on the grid.
_ZERO = 1e-9
_ZERO_GRID = 1e-5
# Grid amplitudes below this fraction of the largest are solver noise, not impulses.
_MERGE_ZERO = 1e-3
_SLACK = 1e-9


def reduce_impulses(shaper: Shaper, count: int) -> Shaper:
    """Merge neighbours until ``count`` impulses remain.

    Each step merges the adjacent pair with the smallest ``gap * lighter amplitude`` into one
    impulse at their amplitude-weighted time, which keeps the sum and the centroid.

    Parameters
    ----------
    shaper : Shaper
        The impulses to merge (positive amplitudes).
    count : int
        Impulses to keep (at least one).

    Returns
    -------
    Shaper
        Starting at time 0, with ``shaper``'s name.
    """
    a, t = list(shaper.amplitudes), list(shaper.times)
    while len(a) > max(count, 1):
        cost = np.diff(t) * np.minimum(a[:-1], a[1:])
        i = int(np.argmin(cost))
        total = a[i] + a[i + 1]
        t[i : i + 2] = [(a[i] * t[i] + a[i + 1] * t[i + 1]) / total if total else t[i]]
        a[i : i + 2] = [total]
    times = np.asarray(t) - t[0]
    return Shaper(a, times, name=shaper.name)


def _grid_starts(spectrum, size, scv, backend, goal=("vibrations", 0.0)):
    """Merged grid optima over the extent scan, best first.

    ``size`` (mm) sets the grid's extent; ``goal`` is ``("vibrations", _)`` (least score at
    smoothing <= ``size``) or ``("smoothing", max_score)``. When a score of zero is reachable
    the least-score program has a whole face of optima (the interior-point answer spreads over
    every slot); the least-smoothing program at zero score then gives the sparse starts.
    """
    h = np.sqrt(2.0 * size / SMOOTHING_ACCEL)
    left = int(round(_LEFT * h / _GRID_STEP))
    grids = [
        np.arange(left + max(1, int(round(e * h / _GRID_STEP))) + 1) * _GRID_STEP for e in _EXTENTS
    ]

    def scan(objective, max_score):
        found = []
        for times in grids:
            g = cone.solve_grid(
                spectrum,
                times,
                left,
                size,
                scv,
                backend=backend,
                objective=objective,
                max_score=max_score,
            )
            if g is not None:
                found.append((g.level, merge_runs(g.amplitudes, g.times, zero=_MERGE_ZERO)))
        return sorted(found, key=lambda item: item[0])

    found = scan(*goal)
    if goal[0] == "vibrations" and found and found[0][0] <= _ZERO_GRID:
        found = scan("smoothing", 0.0) or found
    return [shaper for _, shaper in found[:_POLISH_GRIDS]]


def _family_seeds(max_smoothing, scv, limits):
    """Closed-form shapers (zv, mzv, ei, ei2 at damping 0.1) moved to the smoothing bound.

    A shaper's smoothing falls as its frequency rises, so each family meets the bound at one
    frequency (found by root bracketing); as seeds they make the design never worse than the
    closed forms at the same smoothing.
    """
    seeds = []
    for family in (zv, mzv, ei, ei2):

        def gap(log_f, family=family):
            return smoothing(family(float(np.exp(log_f)), 0.1), scv=scv) - max_smoothing

        lo, hi = np.log(1.0), np.log(2000.0)
        if gap(lo) < 0 or gap(hi) > 0:
            continue
        shaper = family(float(np.exp(brentq(gap, lo, hi, xtol=1e-10))), 0.1)
        if shaper.n_impulses <= limits.max_impulses:
            seeds.append(shaper)
    return seeds


def _evaluate(shaper, spectrum, max_smoothing, scv, limits, max_vibrations=None):
    """Sort key of a shaper that fits and keeps the bound, else ``None``.

    ``(vibrations, smoothing)`` at a smoothing bound; ``(smoothing, vibrations)`` at a
    vibrations bound.
    """
    if shaper is None or not limits.admits(shaper):
        return None
    s = smoothing(shaper, scv=scv)
    if max_vibrations is None:
        if s > max_smoothing * (1.0 + _SLACK):
            return None
        return vibrations(shaper, spectrum), s
    v = vibrations(shaper, spectrum)
    return None if v > max_vibrations * (1.0 + _SLACK) else (s, v)


def design_shaper(
    spectrum: PrinterSpectrum,
    max_smoothing: float | None,
    limits: Limits = DEFAULT_LIMITS,
    scv: float = 5.0,
    starts=(),
    backend: str = "clarabel",
    progress=None,
    max_vibrations: float | None = None,
) -> Shaper | None:
    """The loadable shaper with the least printer vibrations at smoothing <= ``max_smoothing``.

    Or, with ``max_vibrations``, the least smoothing at vibrations <= ``max_vibrations``: the
    same steps with the cone program's and the polish's ``objective="smoothing"`` at that
    score bound, the grid sized by the least smoothing of the ``starts`` that keep it.

    Parameters
    ----------
    spectrum : PrinterSpectrum
    max_smoothing : float or None
        Smoothing bound, mm (Klipper's definition, :func:`.score.smoothing`); ``None`` with
        ``max_vibrations``.
    limits : Limits
        The target firmware's limits on a custom shaper.
    scv : float
        Square-corner velocity, mm/s.
    starts : sequence of Shaper
        Extra starting shapers (e.g. the firmware's built-ins within the bound); any that
        fits is also a candidate, so the result is never worse than the best of them.
    backend : str
        Cone backend for the grid program.
    progress : callable, optional
        Called with a short text before each stage.
    max_vibrations : float, optional
        Vibrations bound (a fraction): least smoothing within it instead.

    Returns
    -------
    Shaper or None
        ``None`` when nothing that fits keeps the bound.
    """
    say = progress or (lambda text: None)
    if max_vibrations is None:
        say(f"grid programs at smoothing <= {max_smoothing:.4f} mm")
        size, goal = max_smoothing, ("vibrations", 0.0)
    else:
        kept = [smoothing(s, scv=scv) for s in starts if vibrations(s, spectrum) <= max_vibrations]
        size, goal = (min(kept) if kept else 0.15), ("smoothing", float(max_vibrations))
        say(f"grid programs at vibrations <= {100 * max_vibrations:.3g} %")
    seeds = []
    for grid in _grid_starts(spectrum, size, scv, backend, goal):
        count = min(grid.n_impulses, limits.max_impulses)
        seeds += [reduce_impulses(grid, c) for c in sorted({count, max(count - 1, 2)})]
    seeds += _family_seeds(size * (1.0 - 1e-9), scv, limits)
    seeds += [s.normalized() for s in starts if s.n_impulses <= limits.max_impulses]
    best = None
    for i, seed in enumerate(seeds):
        say(f"polish {i + 1}/{len(seeds)} ({seed.n_impulses} impulses)")
        for shaper in (seed, _polish(spectrum, seed, max_smoothing, scv, limits, *goal)):
            key = _evaluate(shaper, spectrum, max_smoothing, scv, limits, max_vibrations)
            if key is not None and (best is None or key < best[0]):
                best = (key, shaper)
    if best is None:
        return None
    key, shaper = best
    if max_vibrations is None and key[0] <= _ZERO:
        # Least smoothing at zero score, every bin a margin under the threshold (so the
        # firmware's clock cannot undo the zero): preferred whenever it keeps the zero.
        say("zero vibrations reached: least smoothing at zero")
        tighter = _polish(spectrum, shaper, max_smoothing, scv, limits, "smoothing", 0.0)
        again = _evaluate(tighter, spectrum, max_smoothing, scv, limits)
        if again is not None and again[0] <= _ZERO:
            shaper = tighter
    return Shaper(shaper.amplitudes, shaper.times, name="designed")


def _polish(spectrum, seed, max_smoothing, scv, limits, objective, max_score=0.0):
    if seed.n_impulses < 2:
        return None
    return polish(
        spectrum,
        seed,
        max_smoothing,
        scv=scv,
        limits=limits,
        objective=objective,
        max_score=max_score,
    )
