"""RepRapFirmware 3.6-dev 8875b7ec (2024-10-24): ``M593`` with amplitudes and delays.

Model of ``src/Movement/AxisShaper.cpp`` of RRF 3.6-dev 8875b7ec (shared facts in
:mod:`._m593`); power-on ``S`` is 0.05:

- ``P"custom"``: ``H`` = the amplitudes of impulses 1..N-1 (the last is ``1 - sum(H)``), ``T`` =
  each impulse's delay from the first in seconds, converted with ``lrintf(T * StepClockRate)``
  (32-bit floats throughout, as the firmware computes).
  Without ``T`` impulse ``i`` comes ``(dampedPeriod * i) / 2`` clocks after the first. A single
  ``T`` value is padded to all four slots, so a line with one ``H`` and one ``T`` (a two-impulse
  shaper) is rejected ("Number of delays must be same as number of amplitudes"): the writer
  adds a zero-amplitude impulse halfway instead, which the firmware accepts and which does
  nothing.
- Named types: the damped period is first rounded to whole step clocks,
  ``dampedPeriod = lrintf(StepClockRate / f_d)``; ``zvd``-family delays are
  ``(dampedPeriod * i) / 2`` in integer arithmetic, ``mzv`` delays ``(3 * dampedPeriod) / 8``
  and twice that, ``ei2``/``ei3`` delays ``lrintf(fit * dampedPeriod)``.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..shaper import Shaper
from . import _m593 as m
from .base import NamedForm, Target, number

__all__ = ["RRF36"]


def _delays(kind: str, frequency: float, damping_ratio: float, clocked: bool) -> np.ndarray:
    _, period = m.damped(frequency, damping_ratio)
    if not clocked:
        return m.fitted_periods(kind, damping_ratio) * period
    dp = int(np.rint(period))
    if kind == "mzv":
        first = (3 * dp) // 8
        return np.array([0, first, 2 * first], dtype=float)
    if kind in ("ei2", "ei3"):
        return np.rint(m.fitted_periods(kind, damping_ratio) * float(dp))
    return np.array([(dp * i) // 2 for i in range(m.NAMED[kind])], dtype=float)


def _build(kind):
    def build(frequency, damping_ratio, clocked):
        delays = _delays(kind, frequency, damping_ratio, clocked)
        return m.impulses_from(m.amplitudes(kind, damping_ratio), delays)

    return build


class RRF36(Target):
    """RepRapFirmware 3.6 (Duet 3, 750 kHz step clock): named types and custom lists of ≤ 5."""

    name = "rrf-3.6"
    release = "RepRapFirmware 3.6-dev 8875b7ec (2024-10-24), Duet 3 step clock 750 kHz"
    #: Power-on ``S`` of this release.
    default_damping = 0.05
    #: Whether a single ``T`` value is repeated for every ``H`` (3.5.3) rather than padded.
    repeat_single_t = False
    suffix = ".g"
    axes = ("x", "y", "z", "all")
    named_types = MappingProxyType(m.named_types(_build))
    accepts_custom = True
    max_impulses = m.MAX_IMPULSES
    clock = 1.0 / m.STEP_CLOCK_RATE

    def write_named(self, form: NamedForm, axis: str) -> str:
        return (
            f'M593 P"{form.type.name}" F{number(form.frequency)} S{number(form.damping_ratio)}'
            f" ; {self.name}: the firmware's own {form.type.name} (one shaper for all axes)\n"
        )

    def write_custom(self, shaper: Shaper, axis: str) -> str:
        if shaper.n_impulses == 1:
            return f'M593 P"none" ; {self.name}: a single impulse, no shaping\n'
        amps, times = shaper.amplitudes, shaper.times
        if shaper.n_impulses == 2:  # one H and one T would be padded and rejected
            amps = np.array([amps[0], 0.0, amps[1]])
            times = np.array([0.0, 0.5 * times[1], times[1]])
        h = ":".join(number(a) for a in amps[:-1])
        t = ":".join(number(x) for x in times[1:])
        return (
            f'M593 P"custom" H{h} T{t} ; {self.name}: amplitudes of impulses 1..N-1, '
            f"delays from the first in s ({shaper.name or 'custom'})\n"
        )

    def read(self, text: str, axis: str | None = None) -> Shaper:
        """The shaper RRF 3.6 executes after the ``M593`` lines of ``text`` (all axes).

        Parameters
        ----------
        text : str
            G-code; the ``M593`` lines run in order from power-on (no shaping, F = 40 Hz,
            S = :attr:`default_damping`), ``;`` starts a comment.
        axis : str, optional
            Not used: RepRapFirmware applies one shaper to every axis.

        Returns
        -------
        Shaper
            A named type by this release's formulas on the 750 kHz step clock, or the
            custom list (:meth:`read_custom`); one impulse for ``P"none"``.

        Raises
        ------
        FirmwareConfigError
            What ``M593`` rejects (:func:`._m593.m593_state`, :meth:`read_custom`).
        """
        state = m.m593_state(text, self.default_damping)
        kind, f, z = state["type"], state["F"], state["S"]
        if kind == "none":
            return Shaper([1.0], [0.0], name="none")
        if kind in self.named_types:
            amps, times = self.named_types[kind].build(f, z, True)
            return Shaper.from_impulses(amps, times, name=kind)
        return self.read_custom(state)

    def read_custom(self, state: dict) -> Shaper:
        """The executed shaper of a ``P"custom"`` state (3.6: amplitudes and delays).

        Parameters
        ----------
        state : dict
            The ``M593`` state (:func:`._m593.m593_state`): ``F`` (Hz) and ``S`` for the
            delays when ``T`` is absent, ``H`` the amplitudes of impulses 1..N-1 and ``T``
            their delays from the first (s), both as the line's raw text.

        Returns
        -------
        Shaper
            The last amplitude is ``1 - sum(H)``; delays rounded to whole step clocks.

        Raises
        ------
        FirmwareConfigError
            More than four values, a ``T`` count unlike ``H``'s after padding, or a negative
            delay.
        """
        f, z = state["F"], state["S"]
        amps = m.float_array(state["H"], "H", pad=False)
        same = "Number of delays must be same as number of amplitudes"
        raw = m.custom_t(state, amps.size, same, "delays")
        if raw is not None:  # lrintf(T * StepClockRate), in 32-bit floats
            delays = np.rint(raw.astype(np.float32) * np.float32(m.STEP_CLOCK_RATE)).astype(float)
        else:
            dp = int(np.rint(m.damped(f, z)[1]))
            delays = np.array([(dp * i) // 2 for i in range(1, amps.size + 1)], dtype=float)
        last = float(np.float32(1.0) - amps.astype(np.float32).sum(dtype=np.float32))
        a, t = m.impulses_from(np.append(amps, last), np.append(0.0, delays))
        return Shaper.from_impulses(a, t, name="custom")
