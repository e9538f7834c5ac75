"""What a shaper design minimises: a small strategy type instead of comparing strings.

A problem's ``objective`` field (design.md §3) names one of three; each knows the program kind a
fixed-duration grid solve uses, how to value a shaper and which of two results is better.
"""

from __future__ import annotations

import enum

import numpy as np

from ..sensitivity import residual_vibration, weighted_vibration

__all__ = ["Objective", "worst_ratio"]


class Objective(str, enum.Enum):
    """The objective of a design (compares equal to the problem file's text)."""

    #: The shortest shaper that meets every requirement (time-optimal).
    MIN_DURATION = "min-duration"
    #: The least worst ratio ``V / tolerance`` over the band points, within ``max_duration``.
    MIN_VIBRATION = "min-vibration"
    #: The least weighted mean square vibration over a spectrum, within ``max_duration``.
    MIN_WEIGHTED_VIBRATION = "min-weighted-vibration"

    def __str__(self) -> str:
        return self.value

    @property
    def time_optimal(self) -> bool:
        """Minimise the duration (the search bisects the grid length)."""
        return self is Objective.MIN_DURATION

    @property
    def minimax(self) -> bool:
        """Minimise the worst ``V / scale`` over the band points (at a fixed duration)."""
        return self is Objective.MIN_VIBRATION

    @property
    def weighted(self) -> bool:
        """Minimise ``sum_k w_k V(f_k)^2`` over a spectrum (at a fixed duration)."""
        return self is Objective.MIN_WEIGHTED_VIBRATION

    @property
    def grid_kind(self) -> str:
        """The cone program of a fixed-duration grid solve (:func:`build_program`'s ``kind``)."""
        return "weighted" if self.weighted else "minimax"

    def value(self, shaper, req) -> float:
        """The objective value of ``shaper``: seconds, a worst ratio or a weighted mean square.

        Parameters
        ----------
        shaper : Shaper
            The shaper to value.
        req : shapedesign.design.formulation.Requirements
            The numeric requirements (band points and their limits, the spectrum).
        """
        if self.time_optimal:
            return shaper.duration
        if self.weighted:
            return weighted_vibration(shaper, req.weights_frequency, req.weights)
        return worst_ratio(shaper, req)

    def better(self, got, best) -> bool:
        """Whether ``got`` beats ``best``, both ``(shaper, report)`` pairs (``best`` may be None).

        Parameters
        ----------
        got : (Shaper, VerificationReport)
            A candidate.
        best : (Shaper, VerificationReport) or None
            The best so far.
        """
        if best is None:
            return True
        if self.time_optimal:
            return got[0].duration < best[0].duration - 1e-12
        return got[1].worst_vibration < best[1].worst_vibration


def worst_ratio(shaper, req) -> float:
    """Largest ``V / scale`` over the requirement points (the min-vibration objective).

    Parameters
    ----------
    shaper : Shaper
        The shaper.
    req : shapedesign.design.formulation.Requirements
        Its band points (``frequency``, ``damping_ratio``) and their limits (``scale``).
    """
    v = residual_vibration(shaper, req.frequency, req.damping_ratio)
    return float(np.max(np.asarray(v) / req.scale)) if req.frequency.size else 0.0
