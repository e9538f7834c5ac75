"""Shaping of baseline commands, actuator-limit checks and path deviation.

``shape(command, shaper)`` convolves a sampled :class:`~shapedesign.command.profiles.Command`
with a :class:`~shapedesign.shaper.Shaper` (seed §9.2.3: convolving a zero-vibration impulse
sequence with any command gives a zero-vibration command). Because convolution commutes with
differencing, the shaped command's finite-difference velocity, acceleration and jerk are the
shaper applied to the baseline's: a shaper with amplitudes ``A_i`` scales each peak by at most
``sum |A_i|`` (1 for positive shapers, so positive shapers never break a limit the baseline
respects; negative shapers can). :func:`check_limits` measures it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..shaper import Shaper
from .profiles import QUANTITIES, Command

__all__ = [
    "shape",
    "LimitCheck",
    "check_limits",
    "path_deviation",
    "corner_overshoot",
]

# Derivative names in order, starting at position.
_ORDER = ("position", "velocity", "acceleration", "jerk")


def shape(command: Command, shaper: Shaper, method: str = "linear") -> Command:
    """The shaped command: ``command`` convolved with ``shaper``.

    Parameters
    ----------
    command : Command
        Baseline command (any quantity, one or several axes).
    shaper : Shaper
        Impulses off the sample grid are split onto it, see :meth:`Shaper.discretize`.
    method : {"linear", "round", "phase"}
        How off-grid impulses move to the grid (``"phase"`` needs the shaper's mode; use
        ``shaper.discretize(...)`` first for that).

    Returns
    -------
    Command
        Longer than ``command`` by the shaper's duration (rounded up to a sample).
    """
    if not isinstance(command, Command):
        raise ValueError(f"command must be a Command, got {type(command).__name__}")
    if not isinstance(shaper, Shaper):
        raise ValueError(f"shaper must be a Shaper, got {type(shaper).__name__}")
    values = shaper.shape(command.values, command.sample_time, method=method)
    label = f"{command.name} * {shaper.name}" if command.name and shaper.name else command.name
    return Command(values, command.sample_time, command.quantity, label)


@dataclass(frozen=True)
class LimitCheck:
    """Peaks of a command's derivatives against actuator limits.

    Attributes
    ----------
    passed : bool
        Every given limit holds (to the relative ``tolerance``).
    peaks : dict
        ``{"velocity": ndarray (n_axes,), ...}``: largest ``|value|`` per axis for each limited
        quantity.
    limits : dict
        The limits that were checked.
    violations : list of str
        One readable line per broken limit.
    """

    passed: bool
    peaks: dict = field(default_factory=dict)
    limits: dict = field(default_factory=dict)
    violations: list = field(default_factory=list)


def check_limits(
    command: Command,
    max_position: float | None = None,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    max_jerk: float | None = None,
    tolerance: float = 1e-6,
) -> LimitCheck:
    """Check a sampled command against symmetric limits ``|derivative| <= limit`` per axis.

    Derivatives are backward differences of the samples (what a controller running at
    ``sample_time`` would ask of the drive), taken relative to ``command.quantity``: for a
    velocity command ``max_velocity`` bounds the values themselves and ``max_acceleration``
    their first difference. Limits below the command's own quantity are ignored.

    Parameters
    ----------
    command : Command
    max_position, max_velocity, max_acceleration, max_jerk : float, optional
        Limits in the command's units per second^k; ``None`` skips a quantity.
    tolerance : float
        Relative slack on each limit: finite differences of order ``k`` amplify the rounding
        of the samples by about ``2^k / dt^k``.

    Returns
    -------
    LimitCheck
    """
    if not isinstance(command, Command):
        raise ValueError(f"command must be a Command, got {type(command).__name__}")
    given = {
        "position": max_position,
        "velocity": max_velocity,
        "acceleration": max_acceleration,
        "jerk": max_jerk,
    }
    base = QUANTITIES.index(command.quantity)
    peaks, limits, violations = {}, {}, []
    for name, limit in given.items():
        if limit is None:
            continue
        limit = float(limit)
        if not np.isfinite(limit) or limit <= 0:
            raise ValueError(f"max_{name} must be finite and > 0, got {limit!r}")
        order = _ORDER.index(name) - base
        if order < 0:
            continue
        values = command.values if order == 0 else command.derivative(order)
        peak = np.atleast_1d(np.abs(values).max(axis=0))
        peaks[name], limits[name] = peak, limit
        if np.any(peak > limit * (1 + tolerance)):
            violations.append(f"{name}: peak {peak.max():.6g} exceeds the limit {limit:.6g}")
    return LimitCheck(not violations, peaks, limits, violations)


def _segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each point (n, d) to each segment a_j b_j, shape (n, n_segments)."""
    ab = b - a
    rel = points[:, None, :] - a[None, :, :]
    length2 = np.einsum("kd,kd->k", ab, ab)
    # A zero-length segment (a repeated vertex) is its end point: s = 0, not 0 / 0.
    safe = np.where(length2 > 0, length2, 1.0)
    s = np.clip(np.einsum("nkd,kd->nk", rel, ab) / safe, 0.0, 1.0)
    closest = a[None] + s[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2)


def path_deviation(points, vertices, closed: bool = False) -> np.ndarray:
    """Distance of each point from the polyline through ``vertices``.

    The geometric tracking error of a path (seed Fig. 9.19-9.20): how far the end point, or a
    shaped command, strays from the desired path, regardless of timing.

    Parameters
    ----------
    points : array_like, shape (n, n_axes)
    vertices : array_like, shape (m, n_axes)
    closed : bool
        Also include the edge from the last vertex back to the first.

    Returns
    -------
    ndarray, shape (n,)
    """
    p = np.asarray(points, dtype=float)
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[0] < 2:
        raise ValueError(f"vertices must have shape (m >= 2, n_axes), got {v.shape}")
    if p.ndim != 2 or p.shape[1] != v.shape[1]:
        raise ValueError(f"points must have shape (n, {v.shape[1]}), got {p.shape}")
    if closed:
        v = np.vstack([v, v[:1]])
    out = np.empty(p.shape[0])
    chunk = 20_000
    for lo in range(0, p.shape[0], chunk):
        out[lo : lo + chunk] = _segment_distances(p[lo : lo + chunk], v[:-1], v[1:]).min(axis=1)
    return out


def corner_overshoot(points, vertices) -> float:
    """Largest distance by which ``points`` leave a convex polygon (0 if they never do).

    The overshoot of a path around a convex shape such as the square of seed Fig. 9.19: the
    flexible end point swings outside at each corner; cutting a corner (inside) does not count.

    Parameters
    ----------
    points : array_like, shape (n, 2)
    vertices : array_like, shape (m, 2)
        Polygon corners in either orientation; a repeated closing vertex is allowed.
    """
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise ValueError(f"vertices must have shape (m >= 3, 2), got {v.shape}")
    if np.allclose(v[0], v[-1]):
        v = v[:-1]
    p = np.asarray(points, dtype=float)
    edges = np.roll(v, -1, axis=0) - v
    area2 = np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    rel = p[None, :, :] - v[:, None, :]
    cross = edges[:, None, 0] * rel[..., 1] - edges[:, None, 1] * rel[..., 0]
    # Outside when on the outer side of some edge (convex polygon, orientation from the area).
    outside = np.any(np.sign(area2) * cross < -1e-12 * np.abs(area2), axis=0)
    if not outside.any():
        return 0.0
    return float(path_deviation(p[outside], v, closed=True).max())
