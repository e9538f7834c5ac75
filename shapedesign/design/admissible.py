"""Shapers of neighbouring problems that a signed problem admits: seeds of its per-impulse polish.

With per-impulse amplitude bounds ``[a_min < 0, a_max]`` (:mod:`.runs`) the polish is local: it
finds the optimum of the impulse count and sign pattern it starts from, and the starts the grid
offers can all fail. Two neighbouring problems have shapers that every such problem admits:

- the problem without its ``partial_sums`` bounds (a relaxation): its optimum qualifies when
  it keeps the partial sums anyway;
- the negative bound halved, ``[a_min / 2, a_max]`` (a subset of the bounds): its grid optimum
  saturates fewer slots, so its runs give a start the polish settles.

Each is designed once (not recursively), in that order until one qualifies: its shaper counts
only when the verifier passes it against the original problem (bounds and partial sums
included); the per-impulse polish then tries to shorten it within the original bounds.

A band of I = 0.6 at 1 Hz (0.7-1.3 Hz, 5 %) fell back to the positive optimum (4 impulses,
1.36656 s) within ``[-1, 1]``, and within ``[-0.5, 1]`` with partial sums ``[0, 1]``: the polish
budget went to the grid's starts, and the alternating starts that followed did not verify.
``[-0.5, 1]`` alone gives a 7-impulse shaper of 1.16241 s (negatives at -0.5, partial sums
0.003-1), which both admit: now their answer (the second in 26 s, was 75-118 s, loaded).
"""

from __future__ import annotations

import contextvars

from .context import Context, verify_shaper
from .result import DesignStatus

__all__ = ["admissible_seeds"]

# A neighbouring problem is designed without seeds of its own (one level, not a recursion).
_SEEDING = contextvars.ContextVar("shapedesign_admissible_seeding", default=False)


def _neighbours(spec) -> list:
    """The field changes of the neighbouring problems (see the module docstring)."""
    lo, hi = spec.amplitudes.min, spec.amplitudes.max
    changes = []
    if spec.partial_sums is not None:
        changes.append({"partial_sums": None})
    if lo < 0.0:
        changes.append({"amplitudes": {"min": 0.5 * lo, "max": hi}})
    return changes


def admissible_seeds(ctx, spec, min_duration) -> list:
    """Verified time-optimal shapers of ``spec``'s neighbours that ``spec`` admits.

    Parameters
    ----------
    ctx : Context
        The design's settings; its polish counters gain the neighbours' work.
    spec : ShaperSpec
        The signed, time-optimal problem with per-impulse bounds.
    min_duration : callable
        The time-optimal designer, ``min_duration(ctx, spec) -> outcome``.

    Returns
    -------
    list of Shaper
        The first neighbour's shaper that passes :func:`shapedesign.verify` against ``spec``
        (one at most; empty when none does).
    """
    if _SEEDING.get():
        return []
    token = _SEEDING.set(True)
    found = []
    try:
        for change in _neighbours(spec):
            other = type(spec).model_validate({**spec.model_dump(), **change})
            fresh = Context(other, ctx.backend, ctx.backend_options, ctx.polish)
            got = min_duration(fresh, other)
            ctx.polish_rounds += fresh.polish_rounds
            ctx.polish_iterations += fresh.polish_iterations
            ctx.exchange_points += fresh.exchange_points
            if got.status is DesignStatus.OPTIMAL and got.shaper is not None:
                if verify_shaper(got.shaper, spec).passed:
                    found.append(got.shaper)
                    break  # the first that qualifies: each neighbour costs a design
    finally:
        _SEEDING.reset(token)
    return found
