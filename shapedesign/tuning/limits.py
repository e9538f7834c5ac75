"""What a firmware's custom shaper may hold: the limits the design and its polish keep to."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..shaper import Shaper

__all__ = ["Limits", "DEFAULT_LIMITS"]


@dataclass(frozen=True)
class Limits:
    """What a firmware's custom shaper may hold.

    Attributes
    ----------
    max_impulses : int
    max_duration : float
        Longest shaper, s.
    min_amplitude : float
        Smallest impulse amplitude.
    """

    max_impulses: int = 25
    max_duration: float = 0.2
    min_amplitude: float = 1e-3

    def admits(self, shaper: Shaper) -> bool:
        """True when ``shaper`` fits: count, duration and amplitudes.

        Parameters
        ----------
        shaper : Shaper
            A candidate custom shaper.
        """
        return bool(
            shaper.n_impulses <= self.max_impulses
            and shaper.duration <= self.max_duration + 1e-12
            and np.all(shaper.amplitudes >= self.min_amplitude - 1e-12)
        )


#: The limits a design keeps to when none are given: 25 impulses within 0.2 s (Kalico's custom
#: shaper), amplitudes of at least 1e-3.
DEFAULT_LIMITS = Limits()
