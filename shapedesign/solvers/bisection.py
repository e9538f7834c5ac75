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

    The next length is interpolated where ``log v*`` crosses 0 (regula falsi with the Illinois
    modification: an end kept twice has its value halved), falling back to halving when no
    level is known.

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
    a = (
        math.log(lo_level)
        if interpolate and lo_level is not None and 1 < lo_level < math.inf
        else None
    )
    b = math.log(level(hi_result)) if 0 < level(hi_result) < 1 else None
    kept = 0  # +1 for each consecutive move of hi, -1 for each of lo
    while hi - lo > 1 + slack:
        mid = (lo + hi) // 2
        if a is not None and b is not None:
            root = lo + (hi - lo) * a / (a - b)
            mid = min(max(int(math.ceil(root - 1e-9)), lo + 1), hi - 1)
        result = probe(mid)
        if result.feasible:
            hi, hi_result = mid, result
            b = math.log(level(result)) if level(result) > 0 else None
            kept = kept + 1 if kept > 0 else 1
            if kept > 1 and a is not None:
                a *= 0.5
        else:
            lo = mid
            a = math.log(level(result)) if 1 < level(result) < math.inf else None
            kept = kept - 1 if kept < 0 else -1
            if kept < -1 and b is not None:
                b *= 0.5
    return hi, hi_result


def _level(result) -> float:
    return result.level


def _no_level(result) -> float:
    return math.nan
