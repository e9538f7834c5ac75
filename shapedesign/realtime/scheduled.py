"""The streaming filter that follows a :class:`~shapedesign.realtime.schedule.ShaperSchedule`.

It forms each output from the shaper valid now, reading its input history (the *read* form of
the convolution); :mod:`shapedesign.realtime.schedule` explains why, and the two ``timing``
choices.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from ..core import validation
from .filter import as_block
from .schedule import SCHEDULE_TIMINGS, ShaperSchedule

__all__ = ["ScheduledShaperFilter", "ScheduledFilterState"]

# Read positions this close to a sample (in samples) are taken as on it, so that a schedule held
# at a sample-aligned entry reproduces the time-invariant filter to round-off.
_ON_SAMPLE = 1e-9
# Radians of accumulated phase after which step() rebases its phase list (float64 resolution
# there is ~2e-13 rad, far below a sample's phase step).
_REBASE_PHASE = 1e3


@dataclass(frozen=True, eq=False)
class ScheduledFilterState:
    """Saved state of a :class:`ScheduledShaperFilter`.

    Attributes
    ----------
    history : ndarray, shape (history_length,)
        The last inputs, oldest first.
    phase : ndarray, shape (history_length,)
        Accumulated mode phase at those samples (radians, relative to the newest); zeros for
        ``timing="time"``.
    samples : int
        Samples processed since construction or reset.
    """

    history: np.ndarray
    phase: np.ndarray
    samples: int = 0

    def __post_init__(self):
        for name in ("history", "phase"):
            # Finite, or the restored filter would emit NaN for a whole history length.
            arr = validation.vector(name, getattr(self, name), min_size=0)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)


class ScheduledShaperFilter:
    """Streaming shaper whose impulses follow a measured parameter through a schedule.

    Parameters
    ----------
    schedule : ShaperSchedule
    sample_time : float
        Seconds.
    timing : {"phase", "time"}, optional
        How impulse times become read delays (module documentation). Default ``"phase"`` when
        the schedule has a frequency, else ``"time"``.

    Attributes
    ----------
    history_length : int
        Past inputs kept: enough for the longest delay the table can ask for.

    Notes
    -----
    ``y[n] = sum_i A_i(p[n]) u(n - delay_i[n])`` with linear interpolation between input
    samples; inputs before the first are the value given to :meth:`reset` (0 by default).
    With ``timing="phase"`` the accumulated phase advances by ``2 pi f(p[n]) sample_time`` at
    each sample, and ``delay_i[n]`` is where it was ``phi_i(p[n])`` below its current value.
    """

    def __init__(self, schedule: ShaperSchedule, sample_time: float, timing: str | None = None):
        if not isinstance(schedule, ShaperSchedule):
            raise ValueError(f"schedule must be a ShaperSchedule, got {type(schedule).__name__}")
        if timing is None:
            timing = "time" if schedule.frequencies is None else "phase"
        if timing not in SCHEDULE_TIMINGS:
            raise ValueError(f"timing must be one of {SCHEDULE_TIMINGS}, got {timing!r}")
        if timing == "phase" and schedule.frequencies is None:
            raise ValueError("timing='phase' needs a schedule built with frequency=...")
        self.schedule = schedule
        self.timing = timing
        self.sample_time = validation.sample_time(sample_time)
        longest = schedule.max_duration
        if timing == "phase":
            # The longest phase delay is read where the mode is slowest.
            sweep = np.linspace(schedule.parameters[0], schedule.parameters[-1], 1001)
            longest = float(
                schedule.phases(sweep).max() / (2 * np.pi * schedule.frequency(sweep).min())
            )
        # One more than the longest delay so an off-grid last impulse has both neighbours.
        self.history_length = int(np.ceil(longest / self.sample_time - _ON_SAMPLE)) + 1
        self.reset()

    def reset(self, value: float = 0.0) -> None:
        """Bring the filter to rest at ``value`` (all remembered inputs set to it).

        Parameters
        ----------
        value : float
            The input the filter is at rest with.
        """
        v = validation.real("value", value)
        self._lists = None  # step() works on Python lists, converted on demand
        self._history = np.full(self.history_length, v)
        # Before the first sample the phase is taken to have advanced at the slowest rate,
        # so start-up reads stay inside the history.
        self._phase = np.zeros(self.history_length)
        if self.timing == "phase":
            slowest = 2 * np.pi * float(self.schedule.frequency(self.schedule.parameters).min())
            self._phase = slowest * self.sample_time * np.arange(-self.history_length + 1, 1.0)
        self._samples = 0

    @property
    def samples(self) -> int:
        """Samples processed since construction or the last :meth:`reset`."""
        return self._samples

    # The remembered inputs and phases live either as numpy arrays of the last history_length
    # samples (process) or as growing Python lists trimmed now and then (step).
    def _as_arrays(self) -> None:
        if self._lists is not None:
            xl, pl = self._lists
            h = self.history_length
            self._history = np.array(xl[-h:])
            phase = np.array(pl[-h:])
            self._phase = phase - phase[-1]
            self._lists = None

    def _as_lists(self) -> tuple[list, list]:
        if self._lists is None:
            self._lists = (self._history.tolist(), self._phase.tolist())
            self._carry = 0.0
        return self._lists

    @property
    def state(self) -> ScheduledFilterState:
        """A snapshot of the remembered inputs (and phases)."""
        self._as_arrays()
        return ScheduledFilterState(self._history.copy(), self._phase.copy(), self._samples)

    def restore(self, state: ScheduledFilterState) -> None:
        """Continue from a saved :attr:`state`.

        Parameters
        ----------
        state : ScheduledFilterState
            A state saved by :attr:`state`.
        """
        if not isinstance(state, ScheduledFilterState):
            raise ValueError(f"state must be a ScheduledFilterState, got {type(state).__name__}")
        if state.history.size != self.history_length or state.phase.size != self.history_length:
            raise ValueError(
                f"state holds {state.history.size} inputs, this filter keeps {self.history_length}"
            )
        self._lists = None
        self._history = np.array(state.history)
        self._phase = np.array(state.phase)
        self._samples = int(state.samples)

    def _read_positions(self, p: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Fractional read positions (n, m) in the linear history ``[remembered, block]``."""
        h, n = self.history_length, p.size
        now = (h + np.arange(n))[:, None]
        if self.timing == "time":
            return now - times / self.sample_time
        step = 2 * np.pi * self.schedule.frequency(p) * self.sample_time
        # Extended precision (where the platform has it) keeps the sum's round-off below the
        # float64 resolution of the phase itself.
        ahead = np.cumsum(step, dtype=np.longdouble) + np.longdouble(self._phase[-1])
        phase = np.concatenate([self._phase, ahead.astype(float)])
        target = phase[now] - self.schedule.phases(p)
        pos = np.interp(target, phase, np.arange(phase.size, dtype=float))
        # Rebase so the newest sample is at phase 0 (the accumulated phase never grows large).
        self._next_phase = phase[n : n + h] - phase[-1]
        return pos

    def process(self, block, parameters) -> np.ndarray:
        """Shape a block with the parameter measured at each sample.

        Parameters
        ----------
        block : array_like, shape (n,)
            Command samples.
        parameters : float or array_like, shape (n,)
            The scheduling parameter at each sample (one number: constant over the block).

        Returns
        -------
        ndarray, shape (n,)
        """
        u = as_block(block)
        n, h = u.size, self.history_length
        try:
            p = np.broadcast_to(np.asarray(parameters, dtype=float), u.shape)
        except ValueError as exc:
            raise ValueError(f"parameters must be one number or {n} numbers") from exc
        p = as_block(p, "parameters")
        if self.timing == "phase" and n > h:
            # Bounded chunks keep the accumulated phase, and its round-off, small.
            return np.concatenate(
                [self.process(u[i : i + h], p[i : i + h]) for i in range(0, n, h)]
            )
        self._as_arrays()
        amps, times = self.schedule.impulses(p)
        pos = self._read_positions(p, times)
        # Linear input history: remembered inputs, the block, and a zero read with weight 0.
        x = np.concatenate([self._history, u, [0.0]])
        lo = np.floor(pos)
        frac = pos - lo
        snap = frac > 1.0 - _ON_SAMPLE
        lo[snap] += 1.0
        frac[snap | (frac < _ON_SAMPLE)] = 0.0
        lo = np.clip(lo.astype(int), 0, h + n - 1)
        read = (1.0 - frac) * x[lo] + frac * x[lo + 1]
        y = np.sum(amps * read, axis=1)
        self._history = x[n : n + h].copy()
        if self.timing == "phase":
            self._phase = self._next_phase
        self._samples += n
        return y

    def step(self, u: float, parameter: float) -> float:
        """Shape one sample with the parameter measured now.

        Pure Python on lists (no numpy call per sample); the same arithmetic as
        :meth:`process`, to round-off of the accumulated phase.

        Parameters
        ----------
        u : float
            The command sample.
        parameter : float
            The scheduling parameter now.
        """
        x, p = float(u), float(parameter)
        if not (math.isfinite(x) and math.isfinite(p)):
            raise ValueError(f"u and parameter must be finite, got {u!r} and {parameter!r}")
        xl, pl = self._as_lists()
        amps, times, phases, f = self.schedule._scalar(p)
        xl.append(x)
        now = len(xl) - 1
        oldest = now - self.history_length
        if self.timing == "phase":
            # Compensated (Kahan) sum: the phase drifts no more than one rounding of itself.
            last, inc = pl[-1], 2 * math.pi * f * self.sample_time - self._carry
            current = last + inc
            self._carry = (current - last) - inc
            pl.append(current)
            positions = []
            for phi in phases:
                target = current - phi
                k = bisect_right(pl, target) - 1
                if k < oldest:
                    positions.append(float(oldest))
                elif k >= now:
                    positions.append(float(now))
                else:
                    positions.append(k + (target - pl[k]) / (pl[k + 1] - pl[k]))
        else:
            pl.append(0.0)
            positions = [now - t / self.sample_time for t in times]
        y = 0.0
        for a, pos in zip(amps, positions, strict=True):
            lo = math.floor(pos)
            frac = pos - lo
            if frac > 1.0 - _ON_SAMPLE:
                lo, frac = lo + 1, 0.0
            elif frac < _ON_SAMPLE:
                frac = 0.0
            lo = min(max(lo, oldest), now)
            y += a * (xl[lo] if frac == 0.0 else (1.0 - frac) * xl[lo] + frac * xl[lo + 1])
        self._samples += 1
        if len(xl) > 2 * self.history_length + 256:
            # Keep the last history_length samples (a memmove); rebase the phase only once it
            # has grown enough to cost resolution, since that loop is O(history_length).
            del xl[: -self.history_length]
            del pl[: -self.history_length]
            if abs(pl[-1]) > _REBASE_PHASE:
                newest = pl[-1]
                pl[:] = [v - newest for v in pl]
        return y

    def __repr__(self) -> str:
        return (
            f"ScheduledShaperFilter({self.schedule!r}, sample_time={self.sample_time!r}, "
            f"timing={self.timing!r}, history_length={self.history_length})"
        )
