"""Time-varying shaping: a shaper scheduled on a measured parameter.

When the mode moves while the machine runs (a crane hoisting its payload, ``f = sqrt(g/L)/2pi``;
a printer bed whose mass grows), the controller measures the parameter (the cable length) every
sample and shapes with the shaper designed for it. :class:`ShaperSchedule` is the table of
shapers designed offline at parameter values ``p_0 < p_1 < ...``, interpolated between entries;
:class:`~shapedesign.realtime.ScheduledShaperFilter` is the streaming filter that follows it.

Why the filter reads its history instead of writing ahead
---------------------------------------------------------
The circular buffer of Fig. 9.17 (:class:`~shapedesign.realtime.ShaperFilter`) *writes* each
input's shares into future slots. If the impulse delays change, shares already written stay
where the old shaper put them: when delays grow (lowering the payload lengthens the period)
fewer shares land per sample and a constant command sags, by ``1 / (1 + dk/dn)`` for a delay
``k`` growing ``dk/dn`` samples per sample; when they shrink, shares pile up and it surges. The
scheduled filter therefore uses the equivalent *read* form of the same convolution: it keeps a
circular buffer of past inputs and forms each output from the shaper valid **now**::

    y[n] = sum_i A_i(p[n]) u(n - delay_i[n]),

reading inputs between samples by linear interpolation (the same split of an off-grid impulse
between its two neighbours as ``Shaper.discretize(method="linear")``). With a fixed parameter
this is exactly the time-invariant filter. Every table shaper has ``sum A_i = 1`` and the
interpolation keeps that sum, so a constant command passes unchanged whatever the parameter
does; amplitudes and delays are continuous in the parameter, so a smoothly varying parameter
gives an output without jumps.

Delays (``timing=``)
--------------------
``"phase"`` (default when the schedule knows the mode's frequency)
    Impulse ``i`` of a shaper designed for frequency ``f`` sits at phase ``phi_i = 2 pi f t_i``
    of the mode (ZVD: 0, pi, 2 pi). The free response of a slowly varying oscillator to an
    impulse at time ``m`` goes as ``sin(Phi(t) - Phi(m))`` with the accumulated phase
    ``Phi(t) = integral of omega`` (the WKB approximation), so two impulses cancel when their
    *phase* difference is right, not their time difference. The filter accumulates ``Phi`` from
    the measured parameter and reads impulse ``i`` from the sample at which ``Phi`` was
    ``phi_i`` ago. In the crane simulation of ``tests/test_realtime_schedule.py`` this leaves
    several times less sway than ``"time"``.
``"time"``
    ``delay_i = t_i(p[n])``: the delays of the shaper for the current parameter. Needs no
    frequency; good when the parameter changes little over one shaper duration. While the
    payload is lowered it reads too far back (it uses the longest, current period), while it is
    hoisted too little.

Interpolation between table entries (``interpolation=``)
--------------------------------------------------------
``"impulse"`` (default)
    Impulse-wise: amplitudes and times (and phases) of impulse ``i`` interpolated linearly
    between the two entries that bracket the parameter. Needs the same impulse count in every
    entry; for closed-form shapers (ZV, ZVD, EI), whose times scale with the period, it gives
    nearly the shaper of the interpolated mode. :meth:`ShaperSchedule.residual_vibration`
    measures the vibration this leaves between entries.
``"blend"``
    Cross-fade: the union of both entries' impulses weighted ``1 - w`` and ``w``, the same as
    running both entries' filters and cross-fading their outputs. Works for entries with
    different impulse counts; leaves more vibration between entries than ``"impulse"``.
``"nearest"``
    The nearest entry, switched abruptly (a naive gain-scheduled controller): the output jumps
    when the entry changes. The baseline to compare with.

Outside the table the parameter is clipped to its first or last entry.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable, Sequence

import numpy as np

from ..core.validation import check_frequency
from ..sensitivity import residual_vibration as _residual_vibration
from ..shaper import Shaper
from .filter import as_block

__all__ = ["ShaperSchedule", "SCHEDULE_INTERPOLATIONS", "SCHEDULE_TIMINGS"]

#: Ways of interpolating a :class:`ShaperSchedule` between its entries.
SCHEDULE_INTERPOLATIONS = ("impulse", "blend", "nearest")
#: How the scheduled filter (:mod:`.scheduled`) turns the current impulses into read delays.
SCHEDULE_TIMINGS = ("phase", "time")


class ShaperSchedule:
    """A table of shapers designed offline over a parameter range, interpolated between entries.

    Parameters
    ----------
    parameters : array_like, shape (n_entries,)
        Strictly increasing parameter values (any unit, e.g. cable length in metres).
    shapers : sequence of Shaper, length n_entries
        The shaper designed at each parameter value.
    interpolation : {"impulse", "blend", "nearest"}
        See the module documentation; ``"impulse"`` needs equal impulse counts.
    frequency : callable or array_like, shape (n_entries,), optional
        The mode's frequency in Hz: a function of the parameter (vectorised over arrays), or
        one value per entry (interpolated linearly between entries). Needed for
        ``timing="phase"`` in :class:`~shapedesign.realtime.ScheduledShaperFilter`.

    Raises
    ------
    ValueError
        Naming ``parameters``, ``shapers``, ``interpolation`` or ``frequency``.

    Examples
    --------
    >>> import numpy as np
    >>> from shapedesign import library
    >>> crane_hz = lambda length: np.sqrt(9.81 / length) / (2 * np.pi)
    >>> sched = ShaperSchedule.from_function(
    ...     np.linspace(2.0, 8.0, 7), lambda L: library.zvd(crane_hz(L)), frequency=crane_hz)
    >>> round(sched(3.5).duration, 4)    # halfway between the 3 m and 4 m entries
    3.7434
    """

    def __init__(
        self,
        parameters,
        shapers: Sequence[Shaper],
        interpolation: str = "impulse",
        frequency=None,
    ):
        p = np.array(parameters, dtype=float).ravel()
        if p.size == 0 or not np.all(np.isfinite(p)):
            raise ValueError("parameters must be a non-empty sequence of finite numbers")
        if np.any(np.diff(p) <= 0):
            raise ValueError(f"parameters must be strictly increasing, got {p.tolist()}")
        shapers = list(shapers)
        if len(shapers) != p.size or not all(isinstance(s, Shaper) for s in shapers):
            raise ValueError(
                f"shapers must be {p.size} Shaper objects, one per parameter value, "
                f"got {len(shapers)} items"
            )
        if interpolation not in SCHEDULE_INTERPOLATIONS:
            raise ValueError(
                f"interpolation must be one of {SCHEDULE_INTERPOLATIONS}, got {interpolation!r}"
            )
        counts = {s.n_impulses for s in shapers}
        if interpolation == "impulse" and len(counts) > 1:
            raise ValueError(
                "shapers must all have the same number of impulses for interpolation='impulse' "
                f"(got {sorted(counts)}); use interpolation='blend'"
            )
        self.parameters = p
        self.parameters.setflags(write=False)
        self.shapers = tuple(shapers)
        self.interpolation = interpolation
        # Table arrays (n_entries, m); shorter shapers padded with zero impulses at t = 0.
        m = max(counts)
        self._amps = np.zeros((p.size, m))
        self._times = np.zeros((p.size, m))
        for j, s in enumerate(shapers):
            self._amps[j, : s.n_impulses] = s.amplitudes
            self._times[j, : s.n_impulses] = s.times
        self._frequency_fn = None
        self._phases = None
        if frequency is not None:
            if callable(frequency):
                self._frequency_fn = frequency
                entry_hz = np.asarray(frequency(p), dtype=float)
            else:
                entry_hz = np.array(frequency, dtype=float).ravel()
            if entry_hz.shape != p.shape:
                raise ValueError(
                    f"frequency must give one value per entry ({p.size}), got shape "
                    f"{entry_hz.shape}"
                )
            self.frequencies = np.asarray(check_frequency(entry_hz, "frequency"), dtype=float)
            # Phase of each impulse at its entry's mode, radians.
            self._phases = 2 * np.pi * self.frequencies[:, None] * self._times
        else:
            self.frequencies = None
        # Python-float copies of the table for the per-sample path (no numpy call per sample).
        self._lists = (
            p.tolist(),
            self._amps.tolist(),
            self._times.tolist(),
            None if self._phases is None else self._phases.tolist(),
            None if self.frequencies is None else self.frequencies.tolist(),
        )

    @classmethod
    def from_function(
        cls,
        parameters,
        design: Callable[[float], Shaper],
        interpolation: str = "impulse",
        frequency=None,
    ) -> ShaperSchedule:
        """Build the table by calling ``design(p)`` at each parameter value."""
        p = np.array(parameters, dtype=float).ravel()
        return cls(p, [design(float(v)) for v in p], interpolation, frequency)

    @property
    def max_duration(self) -> float:
        """Longest shaper duration over the table (seconds)."""
        return float(self._times.max())

    def frequency(self, parameters) -> np.ndarray:
        """The mode's frequency in Hz at each parameter value (clipped to the table).

        Parameters
        ----------
        parameters : array_like
            Values of the scheduling parameter.

        Raises
        ------
        ValueError
            If the schedule was built without ``frequency``.
        """
        if self.frequencies is None:
            raise ValueError("this schedule has no frequency; build it with frequency=...")
        p = np.clip(as_block(parameters, "parameters"), self.parameters[0], self.parameters[-1])
        if self._frequency_fn is not None:
            return np.asarray(self._frequency_fn(p), dtype=float)
        return np.interp(p, self.parameters, self.frequencies)

    def _bracket(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower entry index and weight of the upper entry for each parameter value."""
        table = self.parameters
        if table.size == 1:
            return np.zeros(p.shape, dtype=int), np.zeros(p.shape)
        j = np.clip(np.searchsorted(table, p, side="right") - 1, 0, table.size - 2)
        w = np.clip((p - table[j]) / (table[j + 1] - table[j]), 0.0, 1.0)
        return j, w

    def _interpolate(self, table: np.ndarray, j, w, weigh: bool) -> np.ndarray:
        """Interpolate an (n_entries, m) table; ``weigh`` scales blended halves by 1-w, w."""
        if self.parameters.size == 1:
            return table[j]
        lo, hi, w = table[j], table[j + 1], w[:, None]
        if self.interpolation == "impulse":
            return (1.0 - w) * lo + w * hi
        if self.interpolation == "blend":
            return np.hstack([(1.0 - w) * lo, w * hi]) if weigh else np.hstack([lo, hi])
        return np.where(w >= 0.5, hi, lo)

    def _scalar(self, p: float):
        """``(amplitudes, times, phases, frequency)`` at one parameter value, as Python floats.

        The same interpolation as :meth:`impulses`, :meth:`phases` and :meth:`frequency`, for
        :meth:`ScheduledShaperFilter.step`; ``phases`` and ``frequency`` are None without a
        frequency.
        """
        params, amps, times, phases, freqs = self._lists
        if len(params) == 1:
            j, w = 0, 0.0
        else:
            j = min(max(bisect_right(params, p) - 1, 0), len(params) - 2)
            w = min(max((p - params[j]) / (params[j + 1] - params[j]), 0.0), 1.0)
        if freqs is None:
            f = None
        elif self._frequency_fn is not None:
            f = float(self._frequency_fn(min(max(p, params[0]), params[-1])))
        else:
            f = freqs[j] if len(params) == 1 else (1.0 - w) * freqs[j] + w * freqs[j + 1]

        def row(table, weigh):
            if table is None or len(params) == 1:
                return None if table is None else table[0]
            lo, hi = table[j], table[j + 1]
            if self.interpolation == "impulse":
                return [(1.0 - w) * a + w * b for a, b in zip(lo, hi, strict=True)]
            if self.interpolation == "blend":
                return [(1.0 - w) * a for a in lo] + [w * b for b in hi] if weigh else lo + hi
            return hi if w >= 0.5 else lo

        return row(amps, True), row(times, False), row(phases, False), f

    def impulses(self, parameters) -> tuple[np.ndarray, np.ndarray]:
        """Amplitudes and times of the interpolated shaper at each parameter value.

        Parameters
        ----------
        parameters : array_like, shape (n,)

        Returns
        -------
        amplitudes, times : ndarray, shape (n, m)
            ``m`` the impulse count (twice the largest for ``"blend"``); zero-amplitude padding
            impulses sit at time 0.
        """
        j, w = self._bracket(as_block(parameters, "parameters"))
        return self._interpolate(self._amps, j, w, True), self._interpolate(
            self._times, j, w, False
        )

    def phases(self, parameters) -> np.ndarray:
        """Phase of each interpolated impulse at its mode, radians, shape (n, m).

        Parameters
        ----------
        parameters : array_like
            Values of the scheduling parameter.
        """
        if self._phases is None:
            raise ValueError("this schedule has no frequency; build it with frequency=...")
        j, w = self._bracket(as_block(parameters, "parameters"))
        return self._interpolate(self._phases, j, w, False)

    def __call__(self, parameter: float) -> Shaper:
        """The interpolated shaper at one parameter value."""
        a, t = self.impulses([parameter])
        return Shaper.from_impulses(a[0], t[0])

    def residual_vibration(self, parameters, frequencies=None, damping_ratio=0.0) -> np.ndarray:
        """Residual vibration the interpolated shaper leaves at each parameter's true mode.

        Parameters
        ----------
        parameters : array_like, shape (n,)
            Parameter values, typically a dense sweep between the table entries.
        frequencies : array_like, shape (n,), optional
            The mode's frequency in Hz at each value; default :meth:`frequency`.
        damping_ratio : float or array_like, shape (n,)

        Returns
        -------
        ndarray, shape (n,)
            ``V`` (design.md §1) of ``self(p)`` at ``(frequency, damping_ratio)``: zero at
            zero-vibration entries, rising between them by the interpolation error.
        """
        p = as_block(parameters, "parameters")
        f = self.frequency(p) if frequencies is None else frequencies
        f = np.broadcast_to(np.asarray(f, dtype=float), p.shape)
        z = np.broadcast_to(np.asarray(damping_ratio, dtype=float), p.shape)
        return np.array(
            [
                float(_residual_vibration(self(pi), fi, zi))
                for pi, fi, zi in zip(p, f, z, strict=True)
            ]
        )

    def __repr__(self) -> str:
        return (
            f"ShaperSchedule({self.parameters.size} entries on "
            f"[{float(self.parameters[0])!r}, {float(self.parameters[-1])!r}], "
            f"interpolation={self.interpolation!r})"
        )
