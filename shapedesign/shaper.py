"""The :class:`Shaper` value type: an impulse sequence ``(A_i, t_i)``.

Pure data and the operations on it (convolution, normalisation, shaping of a sampled command,
alignment to a sample grid, serialisation). It imports no solver and no plotting.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from .sensitivity import check_damping_ratio, check_frequency, vibration_kernels

__all__ = ["Shaper", "DISCRETIZE_METHODS"]

#: Ways of moving impulses onto a sample grid, see :meth:`Shaper.discretize`.
DISCRETIZE_METHODS = ("round", "linear", "phase")

# Impulses closer than this (seconds, relative to the duration) are the same sample / time.
_TIME_EPS = 1e-9


def _as_vector(name: str, values) -> np.ndarray:
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(
            f"{name} must be finite, got {float(arr[bad][0])!r} at index {int(np.argmax(bad))}"
        )
    arr.setflags(write=False)
    return arr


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

    def __post_init__(self):
        a = _as_vector("amplitudes", self.amplitudes)
        t = _as_vector("times", self.times)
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
        """True when both shapers have the same impulses to within ``atol``."""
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
        """
        a = np.asarray(amplitudes, dtype=float).ravel()
        t = np.asarray(times, dtype=float).ravel()
        if a.size != t.size:
            raise ValueError(
                f"amplitudes and times must have equal lengths, got {a.size} and {t.size}"
            )
        if a.size == 0:
            raise ValueError("amplitudes must not be empty")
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
        """True when every impulse time is a multiple of ``sample_time`` (to ``tol`` samples)."""
        k = self.times / _check_sample_time(sample_time)
        return bool(np.all(np.abs(k - np.round(k)) <= tol))

    def sample_indices(self, sample_time: float) -> np.ndarray:
        """Impulse delays in samples; raises ``ValueError`` if the shaper is not aligned."""
        if not self.is_aligned(sample_time):
            raise ValueError(
                f"impulse times are not multiples of sample_time = {sample_time!r}; "
                "use discretize() first"
            )
        return np.round(self.times / sample_time).astype(int)

    def discretize(
        self,
        sample_time: float,
        method: str = "linear",
        frequency: float | None = None,
        damping_ratio: float = 0.0,
    ) -> Shaper:
        """Move every impulse onto the sample grid ``k * sample_time``.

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
        dt = _check_sample_time(sample_time)
        if method not in DISCRETIZE_METHODS:
            raise ValueError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
        pos = self.times / dt
        below = np.floor(pos + 1e-9)
        frac = np.clip(pos - below, 0.0, 1.0)
        frac[frac < 1e-9] = 0.0
        if method == "round":
            return Shaper.from_impulses(self.amplitudes, np.round(pos) * dt, name=self.name)
        if method == "linear":
            lo, hi = self.amplitudes * (1.0 - frac), self.amplitudes * frac
        else:
            if frequency is None:
                raise ValueError("frequency is required for method='phase'")
            lo, hi = _phase_split(self.amplitudes, below, frac, dt, frequency, damping_ratio)
        idx = np.concatenate([below, below + 1.0])
        amps = np.concatenate([lo, hi])
        # Accumulate per sample index, then drop the empty slots.
        n = int(idx.max()) + 1
        grid = np.bincount(idx.astype(int), weights=amps, minlength=n)
        if method == "phase":
            grid = _restore_dc_gain(grid, self.dc_gain, dt, frequency, damping_ratio)
        keep = np.abs(grid) > 1e-14
        return Shaper.from_impulses(grid[keep], np.nonzero(keep)[0] * dt, name=self.name)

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
        """JSON text of :meth:`to_dict` (floats written with full precision)."""
        return json.dumps(self.to_dict(), **kwargs)

    @classmethod
    def from_json(cls, text: str) -> Shaper:
        """Inverse of :meth:`to_json`."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"shaper JSON is not valid: {exc}") from exc
        return cls.from_dict(data)


def _check_sample_time(sample_time) -> float:
    dt = float(sample_time)
    if not np.isfinite(dt) or dt <= 0:
        raise ValueError(f"sample_time must be finite and > 0 s, got {sample_time!r}")
    return dt


def _phase_split(amplitudes, below, frac, dt, frequency, damping_ratio):
    """Split each impulse between samples ``below`` and ``below + 1`` keeping its mode vector.

    Solves ``a e^{s t_k} + b e^{s t_{k+1}} = A e^{s t}`` (``s = zeta omega + j omega_d``) for real
    ``a, b`` — two real equations, two unknowns (Murphy & Watanabe 1992).
    """
    f = float(check_frequency(frequency))
    zeta = float(check_damping_ratio(damping_ratio))
    omega = 2 * np.pi * f
    omega_d = omega * np.sqrt(1 - zeta**2)
    if omega_d * dt >= np.pi:
        raise ValueError(
            f"sample_time = {dt!r} s is too long for a phase-preserving split at {f} Hz "
            "(needs fewer than half a damped period per sample)"
        )
    # Relative to the lower sample: a + b e^{s dt} = A e^{s delta}, delta = frac * dt.
    sigma = zeta * omega
    delta = frac * dt
    rhs_mag = amplitudes * np.exp(sigma * delta)
    b = rhs_mag * np.sin(omega_d * delta) / (np.exp(sigma * dt) * np.sin(omega_d * dt))
    a = rhs_mag * np.cos(omega_d * delta) - b * np.exp(sigma * dt) * np.cos(omega_d * dt)
    return a, b


def _restore_dc_gain(grid, dc_gain, dt, frequency, damping_ratio):
    """Smallest change of the grid amplitudes that restores ``sum A`` and keeps the mode vector.

    Only slots already occupied are changed, so no impulse is added.
    """
    occupied = np.nonzero(np.abs(grid) > 1e-14)[0]
    if occupied.size < 3:
        return grid
    t = occupied * dt
    c, s = vibration_kernels(t, frequency, damping_ratio)
    # Rows: DC gain, then the real and imaginary parts of the vibration vector at the mode.
    constraints = np.vstack([np.ones(occupied.size), c, s])
    residual = np.array([dc_gain - grid[occupied].sum(), 0.0, 0.0])
    change, *_ = np.linalg.lstsq(constraints, residual, rcond=None)
    out = grid.copy()
    out[occupied] += change
    return out
