"""Streaming input shaping: the circular-buffer filter of Singhose's Fig. 9.17.

A controller calls the filter once per sample with the baseline command (a joystick reading, a
trajectory generator's output) and sends the returned value to its feedback loop. Each incoming
sample is multiplied by every impulse amplitude and added into the buffer slot that impulse's
delay points at; the current slot is emitted and cleared (seed §9.2.6). The buffer holds exactly
the contributions already committed to the next ``delay_samples`` outputs, which is the whole
state of the filter: :attr:`ShaperFilter.state` saves it and :meth:`ShaperFilter.restore` puts it
back, so a controller can resume after a restart.

Classes
-------
ShaperFilter
    One axis: :meth:`~ShaperFilter.step` per sample (pure Python, about 0.5 us for three
    impulses on a 2-core x86-64, ``benchmarks/realtime.py``), :meth:`~ShaperFilter.process` for
    blocks (vectorised, bit-identical output, several times faster than
    ``scipy.signal.lfilter`` with the equivalent FIR).
MultiAxisShaperFilter
    An ``(n_samples, n_axes)`` stream with one shaper per axis.
FilterState
    Saved state of a :class:`ShaperFilter`.

The time-varying (scheduled) filter lives in :mod:`shapedesign.realtime.scheduled`; C99 export
of this filter in :mod:`shapedesign.realtime.codegen`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import validation
from ..core.discretize import DISCRETIZE_METHODS
from ..shaper import Shaper

__all__ = ["ShaperFilter", "MultiAxisShaperFilter", "FilterState", "DEFAULT_DISCRETIZE_METHOD"]

#: How :class:`ShaperFilter` moves off-grid impulses onto the sample grid unless told otherwise.
#: ``"linear"`` splits each impulse between its two neighbouring samples: it keeps the DC gain and
#: the amplitude-weighted delay, needs no knowledge of the mode, and is what
#: :meth:`Shaper.shape` uses by default, so the streaming and offline results agree. Pass
#: ``method="phase"`` with the mode's ``frequency`` to keep zero vibration exactly at the mode
#: (Murphy & Watanabe 1992), or design the shaper on the sample grid in the first place.
DEFAULT_DISCRETIZE_METHOD = "linear"

#: Longest delay (samples) a :class:`ShaperFilter` buffers: 2^24 slots, 128 MiB of float64
#: (a 1 s shaper at 16 MHz); beyond it a too-fine sample_time would exhaust memory instead.
MAX_DELAY_SAMPLES = 2**24


@dataclass(frozen=True, eq=False)
class FilterState:
    """Saved state of a :class:`ShaperFilter`.

    Attributes
    ----------
    pending : ndarray, shape (delay_samples,)
        Contributions already committed to the next ``delay_samples`` outputs; ``pending[0]``
        belongs to the next output (before that sample's own ``A_0 u`` is added).
    shaper : Shaper
        The sample-aligned shaper the filter runs; a state restores only into a filter running
        the same shaper at the same sample time.
    sample_time : float
        Seconds.
    samples : int
        Number of samples the filter had processed since construction or :meth:`reset`.
    """

    pending: np.ndarray
    shaper: Shaper
    sample_time: float
    samples: int = 0

    def __post_init__(self):
        # A NaN restored into the buffer would spoil the next delay_samples outputs.
        pending = validation.vector("pending", self.pending, min_size=0)
        pending.setflags(write=False)
        object.__setattr__(self, "pending", pending)
        object.__setattr__(self, "samples", validation.count("samples", self.samples))

    def to_dict(self) -> dict:
        """Plain data (JSON-ready) to store the state across a controller restart."""
        return {
            "pending": self.pending.tolist(),
            "shaper": self.shaper.to_dict(),
            "sample_time": self.sample_time,
            "samples": self.samples,
        }

    @classmethod
    def from_dict(cls, data: dict) -> FilterState:
        """Inverse of :meth:`to_dict`."""
        if not isinstance(data, dict):
            raise ValueError(f"state data must be a mapping, got {type(data).__name__}")
        missing = [k for k in ("pending", "shaper", "sample_time") if k not in data]
        if missing:
            raise ValueError(f"state data is missing {', '.join(missing)}")
        return cls(
            pending=data["pending"],
            shaper=Shaper.from_dict(data["shaper"]),
            sample_time=float(data["sample_time"]),
            samples=int(data.get("samples", 0)),
        )


class ShaperFilter:
    """Real-time input shaper: the circular buffer of Singhose Fig. 9.17.

    Parameters
    ----------
    shaper : Shaper
        The input shaper. Off-grid impulses are moved to the grid with
        :meth:`Shaper.discretize` (``method``); an aligned shaper is used as it is.
    sample_time : float
        Controller sample period in seconds.
    method : {"linear", "round", "phase"}
        Discretisation of off-grid impulses, default :data:`DEFAULT_DISCRETIZE_METHOD`.
    frequency : float, optional
        Mode in Hz, required for ``method="phase"``.
    damping_ratio : float
        Damping ratio of that mode (``method="phase"`` only).

    Attributes
    ----------
    shaper : Shaper
        The sample-aligned shaper the filter runs.
    design_shaper : Shaper
        The shaper as given.
    delays : ndarray of int, shape (n_impulses,)
        Impulse delays in samples.
    delay_samples : int
        Delay of the last impulse in samples (the filter's latency for a step command).
    buffer_length : int
        ``delay_samples + 1``: slots in the circular buffer.

    Notes
    -----
    With impulse delays ``k_i`` (samples) the output is ``y[n] = sum_i A_i u[n - k_i]``, the
    filter starting at rest (``u[n < 0] = 0``, or the value given to :meth:`reset`). The
    algorithm (seed §9.2.6): at each sample, ``A_i u`` is added into slot ``head + k_i`` (modulo
    the buffer length) for every impulse, slot ``head`` is emitted and cleared, and ``head``
    advances. :meth:`process` computes the same numbers with one vectorised add per impulse,
    adding contributions to each output in the same order as :meth:`step`, so the two agree
    bit for bit. Fed with a command followed by ``delay_samples`` copies of its last value, the
    output equals the offline :meth:`Shaper.shape`.

    Examples
    --------
    >>> from shapedesign.library import zvd
    >>> f = ShaperFilter(zvd(1.0), sample_time=0.1)      # impulses at 0, 0.5, 1 s
    >>> [round(f.step(1.0), 6) for _ in range(12)][4:7]
    [0.25, 0.75, 0.75]
    """

    def __init__(
        self,
        shaper: Shaper,
        sample_time: float,
        method: str = DEFAULT_DISCRETIZE_METHOD,
        frequency: float | None = None,
        damping_ratio: float = 0.0,
    ):
        if not isinstance(shaper, Shaper):
            raise ValueError(f"shaper must be a Shaper, got {type(shaper).__name__}")
        dt = validation.sample_time(sample_time)
        if method not in DISCRETIZE_METHODS:
            raise ValueError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
        if shaper.is_aligned(dt):
            aligned = shaper
        else:
            aligned = shaper.discretize(dt, method, frequency, damping_ratio)
        self.design_shaper = shaper
        self.shaper = aligned
        self.sample_time = dt
        self.delays = aligned.sample_indices(dt)
        if self.delays[-1] > MAX_DELAY_SAMPLES:
            raise ValueError(
                f"sample_time = {dt!r} s makes the shaper's delay {int(self.delays[-1])} "
                f"samples, more than the {MAX_DELAY_SAMPLES} a filter buffers "
                f"({8 * MAX_DELAY_SAMPLES // 2**20} MiB); use a longer sample_time"
            )
        self.delays.setflags(write=False)
        self.amplitudes = aligned.amplitudes
        self.delay_samples = int(self.delays[-1])
        self.buffer_length = self.delay_samples + 1
        self._pairs = tuple(
            (float(a), int(k)) for a, k in zip(self.amplitudes, self.delays, strict=True)
        )
        # Reverse impulse order = order in which contributions reach an output slot (larger
        # delay, earlier input): process() adds in this order to match step() bit for bit.
        self._reversed = self._pairs[::-1]
        self.reset()

    # -- state --------------------------------------------------------------------------------
    # The buffer lives either as a Python list (fast scalar access for step) or as a numpy
    # array of pending values (for process); it is converted only when the caller switches.
    def _to_ring(self) -> None:
        ring = self._pending.tolist()
        ring.append(0.0)
        self._ring, self._head, self._pending = ring, 0, None

    def _to_pending(self) -> None:
        ring, h = self._ring, self._head
        unrolled = ring[h:] + ring[:h]
        self._pending = np.array(unrolled[: self.delay_samples], dtype=float)
        self._ring = None

    def _pending_view(self) -> np.ndarray:
        if self._pending is None:
            self._to_pending()
        return self._pending

    def reset(self, value: float = 0.0) -> None:
        """Bring the filter to rest at ``value``, as if ``value`` had been its input forever.

        ``reset()`` (value 0) makes the filter behave exactly as a newly built one.

        Parameters
        ----------
        value : float
            The input the filter is at rest with.
        """
        v = validation.real("value", value)
        d = self.delay_samples
        if v == 0.0:
            pending = np.zeros(d)
        else:
            # Slot j ahead holds v * (sum of amplitudes whose delay exceeds j).
            per_delay = np.zeros(d + 1)
            np.add.at(per_delay, self.delays, self.amplitudes)
            tail = np.cumsum(per_delay[::-1])[::-1]
            pending = v * tail[1:]
        self._pending, self._ring, self._head = pending, None, 0
        self._samples = 0

    @property
    def state(self) -> FilterState:
        """A snapshot of the filter's state (independent of later processing)."""
        return FilterState(
            pending=self._pending_view().copy(),
            shaper=self.shaper,
            sample_time=self.sample_time,
            samples=self._samples,
        )

    def restore(self, state: FilterState) -> None:
        """Continue from a saved :attr:`state`.

        Parameters
        ----------
        state : FilterState
            A state saved by :attr:`state`.

        Raises
        ------
        ValueError
            Naming ``state`` when it belongs to a different shaper or sample time.
        """
        if not isinstance(state, FilterState):
            raise ValueError(f"state must be a FilterState, got {type(state).__name__}")
        if not np.isclose(state.sample_time, self.sample_time, rtol=1e-12, atol=0.0):
            raise ValueError(
                f"state was saved at sample_time = {state.sample_time!r} s, "
                f"this filter runs at {self.sample_time!r} s"
            )
        if state.shaper != self.shaper or state.pending.size != self.delay_samples:
            raise ValueError("state belongs to a filter running a different shaper")
        self._pending, self._ring, self._head = np.array(state.pending), None, 0
        self._samples = int(state.samples)

    @property
    def samples(self) -> int:
        """Samples processed since construction or the last :meth:`reset`."""
        return self._samples

    # -- filtering ----------------------------------------------------------------------------
    def step(self, u: float) -> float:
        """Shape one command sample and return the one to send now.

        Parameters
        ----------
        u : float
            Baseline command at this sample; finite (a NaN or infinity would spoil the next
            ``delay_samples`` outputs, so it is refused as :meth:`process` refuses it).

        Returns
        -------
        float
            Shaped command.

        Raises
        ------
        ValueError
            Naming ``u`` when it is not a finite number; the filter's state is unchanged.
        """
        try:
            x = float(u)
        except (TypeError, ValueError):
            raise ValueError(f"u must be a finite number, got {u!r}") from None
        if not math.isfinite(x):
            raise ValueError(f"u must be finite, got {u!r}")
        if self._ring is None:
            self._to_ring()
        ring, h, n = self._ring, self._head, self.buffer_length
        for a, k in self._pairs:
            j = h + k
            if j >= n:
                j -= n
            ring[j] += a * x
        y = ring[h]
        ring[h] = 0.0
        h += 1
        self._head = 0 if h == n else h
        self._samples += 1
        return y

    def process(self, block) -> np.ndarray:
        """Shape a block of command samples (vectorised; same result as repeated :meth:`step`).

        Parameters
        ----------
        block : array_like, shape (n,)
            Consecutive command samples; any length, including 0.

        Returns
        -------
        ndarray, shape (n,)
            Shaped samples.
        """
        u = as_block(block)
        n, d = u.size, self.delay_samples
        acc = np.zeros(n + d)
        acc[:d] = self._pending_view()
        for a, k in self._reversed:
            acc[k : k + n] += a * u
        self._pending = acc[n:].copy()
        self._samples += n
        return acc[:n]

    def __repr__(self) -> str:
        return (
            f"ShaperFilter({self.shaper!r}, sample_time={self.sample_time!r}, "
            f"delay_samples={self.delay_samples})"
        )


def as_block(block, name: str = "block", ndim: int = 1) -> np.ndarray:
    """A block of samples as a finite float array (:func:`shapedesign.core.validation.block`).

    Parameters
    ----------
    block : array_like
        The samples.
    name : str
        Argument name used in the error message.
    ndim : int
        Required number of dimensions.
    """
    hint = "; shape several axes with MultiAxisShaperFilter" if name == "block" else ""
    return validation.block(block, name, ndim, hint)


class MultiAxisShaperFilter:
    """Shape an ``(n_samples, n_axes)`` command stream with one shaper per axis.

    Parameters
    ----------
    shapers : Shaper or sequence of Shaper
        One shaper per axis, or a single shaper used on every axis (then give ``n_axes``).
    sample_time : float
        Seconds.
    n_axes : int, optional
        Number of axes when ``shapers`` is a single shaper.
    method, frequency, damping_ratio
        Passed to every axis's :class:`ShaperFilter`; ``frequency`` and ``damping_ratio`` may
        also be sequences, one per axis.

    Attributes
    ----------
    filters : tuple of ShaperFilter
        The per-axis filters.
    delay_samples : ndarray of int, shape (n_axes,)
        Each axis's delay. Axes shaped for different modes have different delays, which shifts
        the axes in time against each other by up to ``max - min`` samples.
    """

    def __init__(
        self,
        shapers,
        sample_time: float,
        n_axes: int | None = None,
        method: str = DEFAULT_DISCRETIZE_METHOD,
        frequency=None,
        damping_ratio=0.0,
    ):
        if isinstance(shapers, Shaper):
            if n_axes is None or int(n_axes) != n_axes or n_axes < 1:
                raise ValueError(
                    f"n_axes must be an integer >= 1 when one shaper is given, got {n_axes!r}"
                )
            shapers = [shapers] * int(n_axes)
        else:
            shapers = list(shapers)
            if not shapers:
                raise ValueError("shapers must not be empty")
            if n_axes is not None and n_axes != len(shapers):
                raise ValueError(f"n_axes = {n_axes!r} but {len(shapers)} shapers were given")
        m = len(shapers)
        freqs = _per_axis("frequency", frequency, m)
        zetas = _per_axis("damping_ratio", damping_ratio, m)
        self.filters = tuple(
            ShaperFilter(s, sample_time, method, f, z)
            for s, f, z in zip(shapers, freqs, zetas, strict=True)
        )
        self.sample_time = self.filters[0].sample_time
        self.delay_samples = np.array([f.delay_samples for f in self.filters])

    @property
    def n_axes(self) -> int:
        """Number of axes."""
        return len(self.filters)

    def reset(self, value=0.0) -> None:
        """Bring every axis to rest at ``value`` (a number or one number per axis).

        Parameters
        ----------
        value : float or array_like, shape (n_axes,)
            The input each axis is at rest with.
        """
        for f, v in zip(self.filters, _per_axis("value", value, self.n_axes), strict=True):
            f.reset(v)

    @property
    def state(self) -> tuple[FilterState, ...]:
        """Per-axis snapshots."""
        return tuple(f.state for f in self.filters)

    def restore(self, state) -> None:
        """Continue from a saved :attr:`state` (a sequence of per-axis states).

        Parameters
        ----------
        state : tuple of FilterState
            One per axis, as saved by :attr:`state`.
        """
        state = tuple(state)
        if len(state) != self.n_axes:
            raise ValueError(f"state must hold {self.n_axes} axis states, got {len(state)}")
        for f, s in zip(self.filters, state, strict=True):
            f.restore(s)

    def step(self, u) -> np.ndarray:
        """Shape one sample of every axis: ``u`` shape (n_axes,) -> shape (n_axes,).

        Parameters
        ----------
        u : array_like, shape (n_axes,)
            One sample per axis.
        """
        x = as_block(u, "u")
        if x.size != self.n_axes:
            raise ValueError(f"u must have {self.n_axes} values, got shape {x.shape}")
        return np.array([f.step(v) for f, v in zip(self.filters, x.tolist(), strict=True)])

    def process(self, block) -> np.ndarray:
        """Shape a block: ``block`` shape (n_samples, n_axes) -> same shape.

        Parameters
        ----------
        block : array_like, shape (n_samples, n_axes)
            Command samples, one column per axis.
        """
        u = as_block(block, ndim=2)
        if u.shape[1] != self.n_axes:
            raise ValueError(f"block must have {self.n_axes} columns, got shape {u.shape}")
        out = np.empty_like(u)
        for j, f in enumerate(self.filters):
            out[:, j] = f.process(u[:, j])
        return out


def _per_axis(name: str, value, n: int) -> list:
    if value is None or np.ndim(value) == 0:
        return [value] * n
    values = list(value)
    if len(values) != n:
        raise ValueError(f"{name} must be one value or {n} values, got {len(values)}")
    return values
