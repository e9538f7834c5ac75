"""Desired trajectories with the derivatives that plant inversion needs.

Model-inverting feedforward evaluates ``m r'' + b r'`` (and, for friction, ``sign(r')``) on the
desired path, so a trajectory here is position, velocity and acceleration as functions of time.
The path is at rest at ``position(0)`` for ``t < 0``: simulations start from that rest state.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import make_interp_spline
from scipy.optimize import brentq

from ..core import validation

__all__ = ["Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """A desired path ``r(t)`` (units of position) with its first two derivatives.

    Parameters
    ----------
    position, velocity, acceleration : callable
        Vectorised functions of time (s) returning ``r``, ``dr/dt``, ``d2r/dt2`` with the shape
        of their argument. For ``t < 0`` they must return the rest value (``r(0)``, 0, 0).
    name : str, optional
        Label for reports.

    Examples
    --------
    >>> r = Trajectory.cosine(frequency=0.5)          # r(t) = 1 - cos(pi t), seed Eq. 9.23
    >>> float(r.position(1.0))
    2.0
    """

    position: Callable[[np.ndarray], np.ndarray]
    velocity: Callable[[np.ndarray], np.ndarray]
    acceleration: Callable[[np.ndarray], np.ndarray]
    name: str = ""

    @classmethod
    def cosine(cls, frequency: float, amplitude: float = 1.0) -> Trajectory:
        """``r(t) = amplitude (1 - cos(2 pi frequency t))`` for ``t >= 0`` (seed Eq. 9.23).

        Parameters
        ----------
        frequency : float
            Frequency of the cosine in Hz (the seed's 8 s period is ``frequency = 0.125``).
        amplitude : float
            Half the travel; the path swings between 0 and ``2 amplitude``.

        Notes
        -----
        Position and velocity are continuous at ``t = 0``; the acceleration jumps from 0 to
        ``amplitude * omega**2`` (its value at ``t = 0`` is the right limit).
        """
        f = validation.positive("frequency", frequency)
        a = validation.real("amplitude", amplitude)
        w = 2.0 * np.pi * f

        def pos(t):
            t = np.asarray(t, dtype=float)
            return np.where(t >= 0, a * (1.0 - np.cos(w * t)), 0.0)

        def vel(t):
            t = np.asarray(t, dtype=float)
            return np.where(t >= 0, a * w * np.sin(w * t), 0.0)

        def acc(t):
            t = np.asarray(t, dtype=float)
            return np.where(t >= 0, a * w * w * np.cos(w * t), 0.0)

        return cls(pos, vel, acc, name=f"cosine {f:g} Hz")

    @classmethod
    def from_samples(cls, times, positions, name: str = "sampled") -> Trajectory:
        """A quintic interpolating spline through sampled positions, held at both ends.

        Parameters
        ----------
        times : array_like, shape (n,)
            Strictly increasing sample times in seconds, ``times[0] = 0``; ``n >= 6``.
        positions : array_like, shape (n,)
            Desired positions at ``times``.
        """
        t = validation.vector("times", times, min_size=6)
        y = validation.vector("positions", positions, min_size=6)
        if y.size != t.size:
            raise ValueError(f"positions must have {t.size} entries like times, got {y.size}")
        if t[0] != 0.0:
            raise ValueError(f"times must start at 0, got {t[0]!r}")
        if np.any(np.diff(t) <= 0):
            raise ValueError("times must be strictly increasing")
        spline = make_interp_spline(t, y, k=5)
        d1, d2 = spline.derivative(1), spline.derivative(2)
        t_end = float(t[-1])

        def wrap(fun, rest_start, rest_end):
            def f(tt):
                tt = np.asarray(tt, dtype=float)
                inside = (tt >= 0) & (tt <= t_end)
                out = np.where(tt < 0, rest_start, rest_end)
                return np.where(inside, fun(np.clip(tt, 0.0, t_end)), out)

            return f

        return cls(wrap(spline, y[0], y[-1]), wrap(d1, 0.0, 0.0), wrap(d2, 0.0, 0.0), name=name)

    def velocity_reversals(self, t_end: float, resolution: int = 4000) -> np.ndarray:
        """Times in ``(0, t_end)`` where the desired velocity changes sign, shape (k,).

        Found by scanning ``resolution`` points and refining each sign change with Brent's
        method; these are the instants where a Coulomb-friction feedforward jumps.

        Parameters
        ----------
        t_end : float
            End of the search, s.
        resolution : float
            Sampling step of the search, s.
        """
        t_end = validation.positive("t_end", t_end)
        grid = np.linspace(0.0, t_end, validation.count("resolution", resolution, minimum=10) + 1)
        v = np.asarray(self.velocity(grid), dtype=float)
        sign = np.sign(v)
        # Zero samples belong to the interval where the sign actually flips.
        nz = np.flatnonzero(sign != 0)
        out = []
        for i, j in zip(nz[:-1], nz[1:], strict=True):
            if sign[i] != sign[j]:
                if j == i + 1:
                    out.append(brentq(lambda s: float(self.velocity(s)), grid[i], grid[j]))
                else:
                    out.append(0.5 * (grid[i + 1] + grid[j - 1]))
        return np.array(out, dtype=float)
