"""RepRapFirmware 3.5.3: ``M593`` with running sums and intervals.

Model of ``src/Movement/AxisShaper.cpp`` of RRF 3.5.3 (shared facts in :mod:`._m593`); power-on
``S`` is 0.1:

- ``P"custom"``: ``H`` = the running sums of the amplitudes for every impulse but the last
  (the last sum is 1), ``T`` = the intervals between consecutive impulses in seconds, kept as
  (unrounded) step-clock counts. Without ``T`` every interval is half the damped period of F. A
  single ``T`` value is repeated for every ``H`` (so ``H0.2:0.6 T0.01`` spaces three impulses
  10 ms apart, and one ``H`` with one ``T`` is a two-impulse shaper).
- RRF 3.5 plans each shaped acceleration as segments accelerating at ``H_i`` times the
  acceleration; its planner assumes ``0 <= H_i <= 1``, so running sums outside [0, 1] (shapers
  whose partial sums leave the actuator range) are not written.
- Named types: intervals are ``0.5``, ``0.375`` or the fitted differences times the damped
  period, in (unrounded) step clocks.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..shaper import Shaper
from . import _m593 as m
from .base import number
from .rrf36 import RRF36

__all__ = ["RRF35"]


def _build(kind):
    def build(frequency, damping_ratio, clocked):
        _, period = m.damped(frequency, damping_ratio)
        delays = m.fitted_periods(kind, damping_ratio) * period
        return m.impulses_from(m.amplitudes(kind, damping_ratio), delays)

    return build


class RRF35(RRF36):
    """RepRapFirmware 3.5 (Duet 3): named types and custom running-sum lists of ≤ 5 impulses."""

    name = "rrf-3.5"
    release = "RepRapFirmware 3.5.3, Duet 3 step clock 750 kHz"
    default_damping = 0.1
    repeat_single_t = True
    named_types = MappingProxyType(m.named_types(_build))

    def check_custom(self, shaper: Shaper) -> list[str]:
        """Why RRF 3.5 would misread ``shaper``'s running sums ([] when it would not).

        Parameters
        ----------
        shaper : Shaper
            The intended shaper, within the common limits of :meth:`Target.check`.

        Returns
        -------
        list of str
            A message when a running sum leaves [0, 1]: the 3.5 planner applies each as a
            fraction of the acceleration.
        """
        sums = shaper.partial_sums
        if np.any(sums < -1e-12) or np.any(sums > 1.0 + 1e-12):
            return [
                f"running sums leave [0, 1] (from {sums.min():.3g} to {sums.max():.3g}); "
                "RRF 3.5 applies them as fractions of the acceleration"
            ]
        return []

    def write_custom(self, shaper: Shaper, axis: str) -> str:
        if shaper.n_impulses == 1:
            return f'M593 P"none" ; {self.name}: a single impulse, no shaping\n'
        sums, times = shaper.partial_sums, shaper.times
        h = ":".join(number(x) for x in sums[:-1])
        t = ":".join(number(x) for x in np.diff(times))
        return (
            f'M593 P"custom" H{h} T{t} ; {self.name}: running sums of the amplitudes, '
            f"intervals in s ({shaper.name or 'custom'})\n"
        )

    def read_custom(self, state: dict) -> Shaper:
        """The executed shaper of a ``P"custom"`` state (3.5: running sums and intervals).

        Parameters
        ----------
        state : dict
            The ``M593`` state (:func:`._m593.m593_state`): ``F`` (Hz) and ``S`` for the
            intervals when ``T`` is absent (half the damped period each), ``H`` the running
            sums of impulses 1..N-1 and ``T`` the intervals between impulses (s), both as the
            line's raw text.

        Returns
        -------
        Shaper
            Amplitudes the differences of the sums (the last sum is 1), times the cumulated
            intervals, unrounded.

        Raises
        ------
        FirmwareConfigError
            More than four values, a ``T`` count unlike ``H``'s after padding, or a negative
            interval.
        """
        f, z = state["F"], state["S"]
        sums = m.float_array(state["H"], "H", pad=False)
        intervals = m.custom_t(
            state, sums.size, "Too few durations given", "intervals", repeat=self.repeat_single_t
        )
        if intervals is None:
            intervals = np.full(sums.size, 0.5 / (f * np.sqrt(1.0 - z * z)))
        amps = np.diff(np.concatenate([[0.0], sums, [1.0]]))
        times = np.concatenate([[0.0], np.cumsum(intervals)])
        return Shaper.from_impulses(amps, times, name="custom")
