"""Baseline commands: step, pulse (a crane button press), trapezoidal and S-curve moves, paths.

A :class:`Command` is a sampled signal on a uniform grid: what a controller sends to the plant
every ``sample_time`` seconds, held in between. Moves are evaluated exactly at the samples from
their piecewise-polynomial definition (constant acceleration segments for the trapezoid,
constant jerk segments for the S-curve), so the finite differences used by the limit checks are
averages of the true derivatives and never exceed the limits the move was built for.

Seed §9.2.1 (Fig. 9.7, the button press), §9.2.7 (Fig. 9.19, the square path).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import validation

__all__ = [
    "Command",
    "QUANTITIES",
    "step",
    "pulse",
    "trapezoid",
    "s_curve",
    "polyline_path",
    "square_path",
]

#: What a command's values are: the signal the plant's input expects.
QUANTITIES = ("position", "velocity", "acceleration")


@dataclass(frozen=True, eq=False)
class Command:
    """A sampled command ``values[k]`` held over ``[k dt, (k+1) dt)``.

    Attributes
    ----------
    values : ndarray, shape (n,) or (n, n_axes)
        The signal; after the last sample it is held at its last value.
    sample_time : float
        Seconds between samples.
    quantity : {"position", "velocity", "acceleration"}
        What ``values`` are; the limit checks differentiate accordingly.
    name : str
    """

    values: np.ndarray
    sample_time: float
    quantity: str = "position"
    name: str = ""

    def __post_init__(self):
        v = np.array(self.values, dtype=float)
        if v.ndim not in (1, 2) or v.shape[0] == 0:
            raise ValueError(f"values must be a non-empty 1-D or 2-D array, got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("values must be finite")
        v.setflags(write=False)
        object.__setattr__(self, "values", v)
        object.__setattr__(
            self, "sample_time", validation.positive("sample_time", self.sample_time)
        )
        if self.quantity not in QUANTITIES:
            raise ValueError(f"quantity must be one of {QUANTITIES}, got {self.quantity!r}")

    @property
    def time(self) -> np.ndarray:
        """Sample times ``k * sample_time``, shape (n,)."""
        return np.arange(self.values.shape[0]) * self.sample_time

    @property
    def duration(self) -> float:
        """Time of the last sample (seconds)."""
        return (self.values.shape[0] - 1) * self.sample_time

    @property
    def n_axes(self) -> int:
        return 1 if self.values.ndim == 1 else int(self.values.shape[1])

    def extended(self, duration: float) -> Command:
        """The command held at its last value until ``duration`` seconds (never shortened).

        Parameters
        ----------
        duration : float
            Total length in seconds after extension.
        """
        n = int(np.ceil(float(duration) / self.sample_time - 1e-9)) + 1
        extra = max(0, n - self.values.shape[0])
        held = np.concatenate([self.values, np.repeat(self.values[-1:], extra, axis=0)])
        return Command(held, self.sample_time, self.quantity, self.name)

    def derivative(self, order: int = 1) -> np.ndarray:
        """Backward differences ``Delta^order values / dt^order``, shape (n, ...).

        Before ``t = 0`` the machine is at rest: a position command is taken to have held its
        first sample, a velocity or acceleration command to have been zero (so a velocity pulse
        shows its initial jump). Differences of order ``k`` amplify the rounding of the samples
        by about ``2^k / dt^k``.

        Parameters
        ----------
        order : int
            Derivative order (>= 1).
        """
        first = self.values[:1] if self.quantity == "position" else np.zeros_like(self.values[:1])
        v = np.concatenate([np.repeat(first, order, axis=0), self.values])
        return np.diff(v, n=order, axis=0) / self.sample_time**order

    def __call__(self, t):
        """Zero-order-hold value at time(s) ``t``, shape ``t.shape (+ (n_axes,))``."""
        k = np.floor(np.asarray(t, dtype=float) / self.sample_time + 1e-9).astype(int)
        return self.values[np.clip(k, 0, self.values.shape[0] - 1)]


def _grid(duration: float, sample_time: float) -> np.ndarray:
    n = int(np.ceil(duration / sample_time - 1e-9)) + 1
    return np.arange(n) * sample_time


def step(
    amplitude: float = 1.0, duration: float = 1.0, sample_time: float = 0.001, name: str = "step"
) -> Command:
    """A step of ``amplitude`` at ``t = 0``, sampled for ``duration`` seconds.

    Parameters
    ----------
    amplitude : float
        Level of the command (its quantity's unit).
    duration : float
        Length of the command in seconds.
    sample_time : float
        Sample period in seconds.
    name : str
        Label.
    """
    a = validation.real("amplitude", amplitude)
    t = _grid(
        validation.positive("duration", duration), validation.positive("sample_time", sample_time)
    )
    return Command(np.full(t.size, a), sample_time, "position", name)


def pulse(
    amplitude: float,
    width: float,
    duration: float | None = None,
    sample_time: float = 0.001,
    quantity: str = "velocity",
    name: str = "pulse",
) -> Command:
    """A rectangular pulse: ``amplitude`` on ``[0, width)``, then 0 (seed Fig. 9.7).

    The crane operator's button press: the trolley runs at ``amplitude`` m/s while the button
    is held for ``width`` seconds (``quantity="velocity"``).

    Parameters
    ----------
    amplitude : float
        Level of the command (its quantity's unit).
    width : float
        Seconds the pulse lasts.
    duration : float, optional
        Length of the command in seconds; default twice ``width``.
    sample_time : float
        Sample period in seconds.
    quantity : str
        What the samples are (a name in :data:`QUANTITIES`).
    name : str
        Label.
    """
    a = validation.real("amplitude", amplitude)
    w = validation.positive("width", width)
    total = 2 * w if duration is None else validation.positive("duration", duration)
    t = _grid(total, validation.positive("sample_time", sample_time))
    return Command(np.where(t < w - 1e-9 * sample_time, a, 0.0), sample_time, quantity, name)


def _piecewise_polynomial(durations, top, order, t):
    """Position, velocity, acceleration at ``t`` of a motion whose ``order``-th derivative is
    ``top[i]`` on consecutive segments of ``durations[i]`` (starting at rest at 0).

    ``order = 2``: constant-acceleration segments; ``order = 3``: constant-jerk segments.
    """
    edges = np.concatenate([[0.0], np.cumsum(durations)])
    # State (p, v, a) at each segment start, by exact integration.
    p, v, a = 0.0, 0.0, 0.0
    starts = []
    for h, u in zip(durations, top, strict=True):
        acc = u if order == 2 else a
        starts.append((p, v, acc))
        if order == 2:
            p, v = p + v * h + u * h * h / 2, v + u * h
        else:
            p, v, a = (
                p + v * h + a * h * h / 2 + u * h**3 / 6,
                v + a * h + u * h * h / 2,
                a + u * h,
            )
    tc = np.clip(t, 0.0, edges[-1])
    seg = np.clip(np.searchsorted(edges, tc, side="right") - 1, 0, len(durations) - 1)
    s = tc - edges[seg]
    p0, v0, a0 = (np.array(c)[seg] for c in zip(*starts, strict=True))
    u = np.asarray(top, dtype=float)[seg]
    if order == 2:
        return p0 + v0 * s + u * s * s / 2, v0 + u * s, np.where(t < edges[-1], u, 0.0)
    pos = p0 + v0 * s + a0 * s * s / 2 + u * s**3 / 6
    return pos, v0 + a0 * s + u * s * s / 2, a0 + u * s


def _move_limits(distance, max_velocity, max_acceleration):
    """``(sign, |distance|, max_velocity, max_acceleration)`` of a move, checked."""
    d = validation.real("distance", distance)
    v = validation.positive("max_velocity", max_velocity)
    a = validation.positive("max_acceleration", max_acceleration)
    return np.sign(d) or 1.0, abs(d), v, a


def trapezoid_segments(distance: float, max_velocity: float, max_acceleration: float):
    """Durations (s) and accelerations of the fastest trapezoidal-velocity move.

    Accelerate at ``a``, cruise at ``v``, decelerate; triangular when ``|distance| < v^2/a``.

    Parameters
    ----------
    distance : float
        Signed move length (any unit: the plant's position unit).
    max_velocity, max_acceleration : float
        Limits in that unit per second and per second squared (> 0).

    Returns
    -------
    durations, accelerations : ndarray, shape (3,)
        Seconds of each phase and its acceleration (signed like ``distance``).
    """
    sign, d, v, a = _move_limits(distance, max_velocity, max_acceleration)
    ta = v / a
    if d < v * ta:  # the cruise speed is never reached
        ta, tv = np.sqrt(d / a), 0.0
    else:
        tv = (d - v * ta) / v
    return np.array([ta, tv, ta]), sign * np.array([a, 0.0, -a])


def s_curve_segments(
    distance: float, max_velocity: float, max_acceleration: float, max_jerk: float
):
    """Durations (s) and jerks of the fastest jerk-limited (seven-segment S-curve) move.

    Phases: +j, 0, -j (reach the peak speed), cruise, -j, 0, +j. When the peak acceleration or
    the cruise speed cannot be reached, the constant-acceleration or cruise phases vanish and
    the peak speed ``V'`` solves ``distance = V' T_a(V')``, ``T_a`` the time to reach ``V'``
    (Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines*, 2008, §3.4).

    Parameters
    ----------
    distance : float
        Move length, in the plant's position unit.
    max_velocity : float
        Speed limit (position unit per second).
    max_acceleration : float
        Acceleration limit (position unit per second squared).
    max_jerk : float
        Jerk limit (position unit per second cubed).

    Returns
    -------
    durations, jerks : ndarray, shape (7,)
    """
    sign, d, v, a = _move_limits(distance, max_velocity, max_acceleration)
    j = validation.positive("max_jerk", max_jerk)

    def accel_phase(speed):
        """(jerk time, constant-acceleration time) to go from rest to ``speed``."""
        if speed * j >= a * a:
            return a / j, speed / a - a / j
        return np.sqrt(speed / j), 0.0

    tj, ta = accel_phase(v)
    ramp = 2 * tj + ta  # time to reach v; it covers v * ramp / 2 (symmetric speed profile)
    if v * ramp <= d:
        peak, tv = v, (d - v * ramp) / v
    else:
        # Peak speed below v: d = V' (V'/a + a/j) if the acceleration saturates, else
        # d = 2 V'^(3/2) / sqrt(j).
        peak = 0.5 * a * (-a / j + np.sqrt((a / j) ** 2 + 4 * d / a))
        if peak * j < a * a:
            peak = (d * np.sqrt(j) / 2) ** (2 / 3)
        tj, ta = accel_phase(peak)
        tv = 0.0
    durations = np.array([tj, ta, tj, tv, tj, ta, tj])
    return durations, sign * np.array([j, 0.0, -j, 0.0, -j, 0.0, j])


def _move(durations, top, order, sample_time, start, name, settle):
    """The position command of a rest-to-rest move's segments, sampled (arguments checked)."""
    sample_time = validation.positive("sample_time", sample_time)
    start = validation.real("start", start)
    t = _grid(float(np.sum(durations)) + settle, sample_time)
    pos, _, _ = _piecewise_polynomial(durations, top, order, t)
    return Command(start + pos, sample_time, "position", name)


def trapezoid(
    distance: float,
    max_velocity: float,
    max_acceleration: float,
    sample_time: float = 0.001,
    settle: float = 0.0,
    start: float = 0.0,
) -> Command:
    """Trapezoidal-velocity position command from ``start`` to ``start + distance``.

    Parameters
    ----------
    distance : float
        Move length (any unit; the sign gives the direction).
    max_velocity, max_acceleration : float
        Limits in distance/s and distance/s^2.
    sample_time : float
        Seconds.
    settle : float
        Extra seconds held at the end (to watch residual vibration).
    start : float
        Initial position.
    """
    durations, acc = trapezoid_segments(distance, max_velocity, max_acceleration)
    return _move(durations, acc, 2, sample_time, start, "trapezoid", settle)


def s_curve(
    distance: float,
    max_velocity: float,
    max_acceleration: float,
    max_jerk: float,
    sample_time: float = 0.001,
    settle: float = 0.0,
    start: float = 0.0,
) -> Command:
    """Jerk-limited (S-curve) position command; see :func:`s_curve_segments`.

    Parameters
    ----------
    distance : float
        Signed move length (any unit: the plant's position unit).
    max_velocity, max_acceleration, max_jerk : float
        Limits in that unit per second, per second squared and per second cubed (> 0).
    sample_time : float
        Sample period in seconds.
    settle : float
        Seconds held at the end after the move (to watch residual vibration).
    start : float
        Starting position.
    """
    durations, jerk = s_curve_segments(distance, max_velocity, max_acceleration, max_jerk)
    return _move(durations, jerk, 3, sample_time, start, "s-curve", settle)


def polyline_path(
    vertices,
    speed: float,
    sample_time: float = 0.001,
    max_acceleration: float | None = None,
    settle: float = 0.0,
    name: str = "path",
) -> Command:
    """A 2-D (or n-D) path through ``vertices``: position command of shape (n, n_axes).

    Parameters
    ----------
    vertices : array_like, shape (n_vertices, n_axes)
        Corner points, visited in order (repeat the first to close the path).
    speed : float
        Path speed (distance/s).
    sample_time : float
    max_acceleration : float, optional
        None: constant speed along the whole path, with instantaneous speed changes at the
        start, the corners and the end (the "very fast" square of seed Fig. 9.19). Otherwise each
        edge is a rest-to-rest trapezoidal move with this acceleration.
    settle : float
        Extra seconds held at the last vertex.
    name : str
        Label.
    """
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
        raise ValueError(f"vertices must be a finite (n >= 2, n_axes) array, got {pts.shape}")
    v = validation.positive("speed", speed)
    st = validation.positive("sample_time", sample_time)
    edges = np.diff(pts, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    if np.any(lengths <= 0):
        raise ValueError("vertices must not repeat consecutively")
    if max_acceleration is None:
        durations = lengths / v
        arc_of = None
    else:
        segs = [trapezoid_segments(L, v, max_acceleration) for L in lengths]
        durations = np.array([s[0].sum() for s in segs])
        arc_of = segs
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    t = _grid(starts[-1] + settle, st)
    k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(lengths) - 1)
    local = np.clip(t - starts[k], 0.0, durations[k])
    if arc_of is None:
        fraction = local / durations[k]
    else:
        fraction = np.empty(t.size)
        for i, (dur, acc) in enumerate(arc_of):
            mask = k == i
            arc, _, _ = _piecewise_polynomial(dur, acc, 2, local[mask])
            fraction[mask] = arc / lengths[i]
    return Command(pts[k] + fraction[:, None] * edges[k], st, "position", name)


def square_path(
    side: float = 3.0,
    speed: float = 10.0,
    sample_time: float = 0.001,
    max_acceleration: float | None = None,
    settle: float = 0.0,
) -> Command:
    """The closed square of seed Fig. 9.19: corners (0,0), (s,0), (s,s), (0,s), back to (0,0).

    ``side`` in any length unit (3 for the 3 in x 3 in square), ``speed`` in that unit per
    second; see :func:`polyline_path`.

    Parameters
    ----------
    side : float
        Length of a side.
    speed : float
        Path speed (length per second).
    sample_time : float
        Sample period in seconds.
    max_acceleration : float
        Acceleration limit (position unit per second squared).
    settle : float
        Seconds held at the end after the move.
    """
    s = validation.positive("side", side)
    corners = [[0.0, 0.0], [s, 0.0], [s, s], [0.0, s], [0.0, 0.0]]
    return polyline_path(corners, speed, sample_time, max_acceleration, settle, name="square")
