"""The :class:`Shaper` value type: an impulse sequence ``(A_i, t_i)``.

Pure data and the operations on it (convolution, normalisation, alignment checks, shaping of
sampled commands, serialisation). It imports nothing of ours but the ground-floor helpers
:mod:`.validation` and :mod:`.sample_grid` (the arithmetic that moves impulses onto a sample
grid); :mod:`shapedesign.core.discretize` offers :meth:`Shaper.discretize` and :meth:`Shaper.shape`
as functions and depends on this module only.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .core import sample_grid, validation

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Shaper"]

# Impulses closer than this (seconds, relative to the duration) are the same sample / time.
_TIME_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class Shaper:
    """An input shaper: impulses of amplitude ``A_i`` at times ``t_i`` (seconds).

    Parameters
    ----------
    amplitudes : array_like, shape (n,)
        Impulse amplitudes. Positive shapers sum to 1 (unity DC gain); negative amplitudes
        are allowed (negative and unity-magnitude shapers).
    times : array_like, shape (n,)
        Impulse times in seconds: first 0, strictly increasing.
    name : str, optional
        Label used in reports and plots.

    Raises
    ------
    ValueError
        Naming ``amplitudes`` or ``times`` and the offending value when lengths differ, a value
        is not finite, the first time is not 0 or the times do not increase strictly.

    Examples
    --------
    >>> s = Shaper(amplitudes=[0.25, 0.5, 0.25], times=[0.0, 0.5, 1.0])
    >>> s.duration
    1.0
    """

    amplitudes: np.ndarray
    times: np.ndarray
    name: str = field(default="", compare=False)

    if TYPE_CHECKING:  # the constructor takes any array-like; the fields hold read-only arrays

        def __init__(self, amplitudes: ArrayLike, times: ArrayLike, name: str = "") -> None: ...

    def __post_init__(self):
        a = validation.vector("amplitudes", self.amplitudes)
        t = validation.vector("times", self.times)
        if a.size != t.size:
            raise ValueError(
                f"amplitudes and times must have equal lengths, got {a.size} and {t.size}"
            )
        if t[0] != 0.0:
            raise ValueError(f"times must start at 0, got times[0] = {float(t[0])!r}")
        steps = np.diff(t)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0)) + 1
            raise ValueError(
                f"times must be strictly increasing, got times[{k}] = {float(t[k])!r} "
                f"after times[{k - 1}] = {float(t[k - 1])!r}"
            )
        a.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "times", t)

    # -- basic properties ---------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """Time of the last impulse in seconds (the delay the shaper adds)."""
        return float(self.times[-1])

    @property
    def n_impulses(self) -> int:
        """Number of impulses."""
        return int(self.amplitudes.size)

    @property
    def dc_gain(self) -> float:
        """Sum of the amplitudes (1 for a shaper that reaches the commanded setpoint)."""
        return float(self.amplitudes.sum())

    @property
    def partial_sums(self) -> np.ndarray:
        """Running sums ``sum_{i<=j} A_i``: the shaped unit step after each impulse."""
        return np.cumsum(self.amplitudes)

    @property
    def time_spread(self) -> float:
        """Amplitude-weighted spread of the impulse times about their centroid, in seconds.

        ``sqrt(sum A_i (t_i - tbar)^2 / sum A_i)`` with ``tbar = sum A_i t_i / sum A_i``: the
        standard deviation of the shaper seen as a distribution of its command over time. It
        measures how much the shaper smooths (blurs) a path, the quantity printer firmware ranks
        shapers by besides their delay. Meant for positive shapers; for signed ones the weighted
        variance can be negative and ``nan`` is returned.
        """
        a, t = self.amplitudes, self.times
        total = a.sum()
        if abs(total) < 1e-12:
            return float("nan")
        centre = float(a @ t) / total
        variance = float(a @ (t - centre) ** 2) / total
        return float(np.sqrt(variance)) if variance >= 0 else float("nan")

    def __len__(self) -> int:
        return self.n_impulses

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        return (
            f"Shaper({label}amplitudes={np.array2string(self.amplitudes, precision=6)}, "
            f"times={np.array2string(self.times, precision=6)})"
        )

    def __eq__(self, other) -> bool:
        if not isinstance(other, Shaper):
            return NotImplemented
        return bool(
            self.n_impulses == other.n_impulses
            and np.array_equal(self.amplitudes, other.amplitudes)
            and np.array_equal(self.times, other.times)
        )

    def __hash__(self) -> int:
        return hash((self.amplitudes.tobytes(), self.times.tobytes()))

    def isclose(self, other: Shaper, atol: float = 1e-9) -> bool:
        """True when both shapers have the same impulses to within ``atol``.

        Parameters
        ----------
        other : Shaper
            The other shaper.
        atol : float
            Absolute tolerance on amplitudes and times (s).
        """
        return bool(
            self.n_impulses == other.n_impulses
            and np.allclose(self.amplitudes, other.amplitudes, rtol=0, atol=atol)
            and np.allclose(self.times, other.times, rtol=0, atol=atol)
        )

    # -- algebra ------------------------------------------------------------------------------
    @classmethod
    def from_impulses(cls, amplitudes, times, name: str = "", tol: float | None = None) -> Shaper:
        """Build a shaper from unsorted impulses, merging coincident ones and dropping zeros.

        Times are shifted so the first impulse is at 0. ``tol`` (seconds) defaults to 1e-9
        times the span of the times.

        Raises
        ------
        ValueError
            Naming ``amplitudes``, ``times`` or ``tol``: a value that is not finite (NaN would
            otherwise vanish in the merge and an infinite time swallow the rest), unequal
            lengths, no impulses, all amplitudes zero, or a negative ``tol``.
        """
        a = validation.vector("amplitudes", _flat(amplitudes))
        t = validation.vector("times", _flat(times))
        if a.size != t.size:
            raise ValueError(
                f"amplitudes and times must have equal lengths, got {a.size} and {t.size}"
            )
        if tol is not None:
            tol = validation.nonnegative("tol", tol)
        order = np.argsort(t, kind="stable")
        a, t = a[order], t[order] - t[order][0]
        span = max(float(t[-1]), 1.0)
        tol = _TIME_EPS * span if tol is None else tol
        merged_a, merged_t = [a[0]], [t[0]]
        for ai, ti in zip(a[1:], t[1:], strict=True):
            if ti - merged_t[-1] <= tol:
                merged_a[-1] += ai
            else:
                merged_a.append(ai)
                merged_t.append(ti)
        merged_a, merged_t = np.array(merged_a), np.array(merged_t)
        keep = np.abs(merged_a) > 1e-15
        if not keep.any():
            raise ValueError("amplitudes are all zero")
        merged_a, merged_t = merged_a[keep], merged_t[keep]
        return cls(merged_a, merged_t - merged_t[0], name=name)

    def convolve(self, other: Shaper) -> Shaper:
        """Convolution of two shapers (multi-mode shaping, seed §9.2.5).

        The result cancels the vibration of both factors: ``V_ab = V_a * V_b`` at every mode.

        Parameters
        ----------
        other : Shaper
            The other shaper.
        """
        if not isinstance(other, Shaper):
            raise TypeError(f"other must be a Shaper, got {type(other).__name__}")
        a = np.outer(self.amplitudes, other.amplitudes).ravel()
        t = np.add.outer(self.times, other.times).ravel()
        name = f"{self.name}*{other.name}" if self.name and other.name else ""
        return Shaper.from_impulses(a, t, name=name)

    def __mul__(self, other):
        if isinstance(other, Shaper):
            return self.convolve(other)
        return NotImplemented

    def normalized(self) -> Shaper:
        """The shaper scaled so its amplitudes sum to 1 (unity DC gain)."""
        total = self.amplitudes.sum()
        if abs(total) < 1e-12:
            raise ValueError("amplitudes sum to zero; the shaper cannot be normalised")
        return Shaper(self.amplitudes / total, self.times, name=self.name)

    # -- sampled commands ---------------------------------------------------------------------
    def is_aligned(self, sample_time: float, tol: float = 1e-9) -> bool:
        """True when every impulse time is a multiple of ``sample_time`` (to ``tol`` samples).

        Parameters
        ----------
        sample_time : float
            Sample period in seconds.
        tol : float
            Tolerance in samples.
        """
        with np.errstate(over="ignore", invalid="ignore"):  # overflowing in samples: not aligned
            k = self.times / validation.sample_time(sample_time)
            return bool(np.all(np.abs(k - np.round(k)) <= tol))

    def sample_indices(self, sample_time: float) -> np.ndarray:
        """Impulse delays in samples; raises ``ValueError`` if the shaper is not aligned.

        Parameters
        ----------
        sample_time : float
            Sample period in seconds.
        """
        if not self.is_aligned(sample_time):
            raise ValueError(
                f"impulse times are not multiples of sample_time = {sample_time!r}; "
                "use discretize() first"
            )
        return np.round(sample_grid.sample_positions(self.times, sample_time)).astype(np.int64)

    def discretize(
        self,
        sample_time: float,
        method: str = "linear",
        frequency: float | None = None,
        damping_ratio: float = 0.0,
    ) -> Shaper:
        """Move every impulse onto the sample grid ``k * sample_time``.

        A controller running at ``sample_time`` can only delay by whole samples, so a
        continuous-time shaper's impulses must be on this grid before it shapes a sampled
        command (:meth:`shape` does this itself).

        Parameters
        ----------
        sample_time : float
            Controller sample period in seconds.
        method : {"round", "linear", "phase"}
            ``"round"``: each impulse to its nearest sample (what some firmware does; leaves
            vibration at the design mode). ``"linear"``: each impulse split between its two
            neighbouring samples in proportion to its distance from them (keeps ``sum A`` and the
            amplitude-weighted mean time). ``"phase"``: the phase-preserving split of Murphy &
            Watanabe (IEEE T-RA 8(2), 1992): each impulse is split between its two neighbouring
            samples so that its vibration vector at the mode ``(frequency, damping_ratio)`` is
            unchanged; then the smallest change of the grid amplitudes that keeps that vector
            restores ``sum A`` exactly. Zero vibration at the mode stays zero.
        frequency : float, optional
            Mode in Hz; required for ``"phase"``.
        damping_ratio : float
            Damping ratio of that mode.

        Returns
        -------
        Shaper
            Aligned to the grid; impulses on the same sample are merged.
        """
        grid = sample_grid.grid_impulses(
            self.amplitudes, self.times, sample_time, method, frequency, damping_ratio
        )
        return Shaper.from_impulses(*grid, name=self.name)

    def shape(self, command, sample_time: float, method: str = "linear") -> np.ndarray:
        """Convolve a sampled command with the shaper.

        Parameters
        ----------
        command : array_like, shape (n,) or (n, n_axes)
            Command samples at ``sample_time`` spacing, starting at ``t = 0``. After its last
            sample the command is held at its final value (a controller's setpoint stays put).
        sample_time : float
            Seconds.
        method : str
            How off-grid impulses are moved to the grid, see :meth:`discretize`.

        Returns
        -------
        ndarray, shape (n + d,) or (n + d, n_axes)
            The shaped command, ``d`` the shaper's delay in samples, so the full transition
            (including the shaper's tail) is returned.
        """
        u = np.asarray(command, dtype=float)
        if u.ndim not in (1, 2) or u.shape[0] == 0:
            raise ValueError(f"command must be a non-empty 1-D or 2-D array, got shape {u.shape}")
        aligned = self if self.is_aligned(sample_time) else self.discretize(sample_time, method)
        delays = aligned.sample_indices(sample_time)
        d = int(delays[-1])
        held = np.concatenate([u, np.repeat(u[-1:], d, axis=0)], axis=0)
        out = np.zeros_like(held)
        for amp, k in zip(aligned.amplitudes, delays, strict=True):
            out[k:] += amp * held[: held.shape[0] - k]
        return out

    def to_lti(self, sample_time: float, method: str = "linear", form: str = "scipy"):
        """The shaper as the FIR filter it is on a sample grid: ``H(z) = sum_i A_i z^-k_i``.

        A continuous shaper is a sum of pure delays, which has no exact rational transfer
        function (a Pade approximation would move the zeros that cancel the vibration), so only
        the exact sampled form is offered.

        Parameters
        ----------
        sample_time : float
            Seconds; off-grid impulses are moved onto the grid by :meth:`discretize`.
        method : str
            How off-grid impulses are moved, see :meth:`discretize`.
        form : {"scipy", "control"}
            ``scipy.signal.dlti`` (a discrete ``TransferFunction``), or a python-control
            ``TransferFunction`` with ``dt = sample_time`` (needs ``shapedesign[control]``).

        Returns
        -------
        scipy.signal.dlti or control.TransferFunction
            Numerator ``[A_0, ..., A_d]`` and denominator ``z^d`` (``d`` the delay in samples).
        """
        aligned = self if self.is_aligned(sample_time) else self.discretize(sample_time, method)
        delays = aligned.sample_indices(sample_time)
        num = np.zeros(int(delays[-1]) + 1)
        num[delays] = aligned.amplitudes
        den = np.zeros_like(num)
        den[0] = 1.0
        if form == "control":
            import control  # the optional extra shapedesign[control]

            return control.TransferFunction(num, den, float(sample_time))
        if form != "scipy":
            raise ValueError(f"form must be 'scipy' or 'control', got {form!r}")
        from scipy.signal import dlti

        return dlti(num, den, dt=float(sample_time))

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-data form ``{"amplitudes": [...], "times": [...], "name": ...}``."""
        out = {"amplitudes": self.amplitudes.tolist(), "times": self.times.tolist()}
        if self.name:
            out["name"] = self.name
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Shaper:
        """Inverse of :meth:`to_dict`; accepts a result JSON's ``"shaper"`` object too."""
        if not isinstance(data, dict):
            raise ValueError(f"shaper data must be a mapping, got {type(data).__name__}")
        if "shaper" in data and isinstance(data["shaper"], dict):
            data = data["shaper"]
        missing = [k for k in ("amplitudes", "times") if k not in data]
        if missing:
            raise ValueError(f"shaper data is missing {', '.join(missing)}")
        return cls(data["amplitudes"], data["times"], name=str(data.get("name", "")))

    def to_json(self, **kwargs) -> str:
        """JSON text of :meth:`to_dict` (floats written with full precision).

        Parameters
        ----------
        **kwargs : keyword arguments
            Passed to :func:`json.dumps`.
        """
        return json.dumps(self.to_dict(), **kwargs)

    @classmethod
    def from_json(cls, text: str) -> Shaper:
        """Inverse of :meth:`to_json`."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"shaper JSON is not valid: {exc}") from exc
        return cls.from_dict(data)


def _flat(values):
    """``values`` as a flat float array when it converts; as given otherwise (for the message)."""
    try:
        return np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        return values
