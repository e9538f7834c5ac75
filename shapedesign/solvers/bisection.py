"""The smallest feasible length of a problem whose feasibility is monotone in that length.

Time-optimal design (shortest shaper, shortest command) asks for the smallest grid length
``n`` at which a program is feasible; feasibility only grows with ``n`` (a longer grid contains
the shorter one), so bisect (design.md §2). When the probe reports a minimax level ``v*``
(feasible iff ``v* <= 1``) the next length is interpolated where ``log v*`` crosses 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["bisect"]


def bisect(
    probe: Callable, lo: int, hi: int, hi_result, lo_level=None, slack: int = 0, interpolate=True
):
    """Smallest feasible ``n`` in ``(lo, hi]``, ``lo`` infeasible and ``hi`` feasible.

    The next length is where the secant through the last two probes' ``log v*`` crosses 0
    (regula falsi on the first step), kept inside the bracket, falling back to halving when
    fewer than two levels are known or the bracket did not halve over the last three probes.

    Parameters
    ----------
    probe : callable
        ``probe(n)`` solves at length ``n`` and returns an object with ``feasible`` (bool) and
        ``level`` (the minimax level ``v*``, ``nan`` or ``inf`` when unknown).
    lo : int
        A length known infeasible (0 counts as infeasible).
    hi : int
        A length known feasible.
    hi_result : object
        What ``probe(hi)`` returned.
    lo_level : float, optional
        The level at ``lo`` when known.
    slack : int
        Stop when ``hi - lo <= slack + 1`` (``slack`` lengths of tolerance).
    interpolate : bool
        Interpolate on the levels; ``False`` halves the bracket every time (and the probe's
        results need no ``level``).

    Returns
    -------
    hi : int
        The smallest feasible length found.
    hi_result : object
        What ``probe`` returned there.
    """
    level = _level if interpolate else _no_level
    # (length, log level) of the probes with a known level, oldest first.
    known = [(n, math.log(v)) for n, v in ((lo, lo_level), (hi, level(hi_result))) if _finite(v)]
    widths = [hi - lo]
    while hi - lo > 1 + slack:
        mid = (lo + hi) // 2
        # The secant through the last two levels (at first the bracket's ends: regula falsi).
        # The level is far from log-linear over a wide bracket (v* = 3.9, 0.81 at 45, 68
        # steps), so the two nearest the root predict it best; but a secant may creep, so the
        # bracket must halve every three probes or the next probe halves it.
        fast = len(widths) < 4 or hi - lo <= widths[-4] // 2
        if len(known) >= 2 and fast:
            (n1, y1), (n2, y2) = known[-2:]
            if y1 != y2:
                root = n2 - y2 * (n2 - n1) / (y2 - y1)
                mid = min(max(int(math.ceil(root - 1e-9)), lo + 1), hi - 1)
        result = probe(mid)
        if _finite(level(result)):
            known.append((mid, math.log(level(result))))
        if result.feasible:
            hi, hi_result = mid, result
        else:
            lo = mid
        widths.append(hi - lo)
    return hi, hi_result


def _finite(value) -> bool:
    return value is not None and 0 < value < math.inf


def _level(result) -> float:
    return result.level


def _no_level(result) -> float:
    return math.nan
