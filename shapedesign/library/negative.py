"""Shapers with negative impulses: unity-magnitude ZV and ZVD, specified-negative-amplitude ZV.

They are shorter than the positive shapers for the same mode, at the price of an actuator that
must follow a signed command.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, root

from ..shaper import Shaper
from .mode import design_mode, polynomial

__all__ = ["um_zv", "um_zvd", "sna"]

_UM_ZV_T = ((0.16658, 0.29277, 0.075438, 0.21335), (0.33323, 0.0053322, 0.17914, 0.20125))
_UM_ZVD_T = (
    (0.08945, 0.28411, 0.23013, 0.16401),
    (0.36613, -0.08833, 0.24048, 0.17001),
    (0.64277, 0.29103, 0.23262, 0.43784),
    (0.73228, 0.00992, 0.49385, 0.38633),
)


def um_zv(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Unity-magnitude ZV shaper (Singhose, Singer & Seering 1997).

    Amplitudes ``[1, -1, 1]``, so the shaped step of a bang-bang actuator stays at full
    magnitude (partial sums 1, 0, 1). Undamped, exact: times ``[0, T/6, T/3]``, ``V = 0`` at the
    design frequency, ``I(5%) = 0.05515``. Damped: the published cubic fit of the times in
    ``zeta`` (in undamped periods), which leaves a small non-zero ``V`` at the design mode
    (about 2e-4); ``damping_ratio`` up to :data:`FIT_MAX_DAMPING`.

    Parameters
    ----------
    frequency, damping_ratio : float
        The design mode: Hz, and a damping ratio within the fit's range ``[0, 0.3]``.
    """
    f, z, _, _ = design_mode(frequency, damping_ratio, fitted=True)
    if z == 0.0:
        times = np.array([0.0, 1.0 / 6.0, 1.0 / 3.0]) / f
    else:
        times = np.concatenate([[0.0], polynomial(_UM_ZV_T, z) / f])
    return Shaper([1.0, -1.0, 1.0], times, name="UM-ZV")


def um_zvd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Unity-magnitude ZVD shaper (Singhose, Singer & Seering 1997).

    Amplitudes ``[1, -1, 1, -1, 1]``; times from the published cubic fit in ``zeta`` (in
    undamped periods) for every damping ratio, undamped included. A fit, not exact: ``V`` at the
    design mode is about 2e-4. ``damping_ratio`` up to :data:`FIT_MAX_DAMPING`.

    Parameters
    ----------
    frequency, damping_ratio : float
        As for :func:`um_zv`.
    """
    f, z, _, _ = design_mode(frequency, damping_ratio, fitted=True)
    times = np.concatenate([[0.0], polynomial(_UM_ZVD_T, z) / f])
    return Shaper([1.0, -1.0, 1.0, -1.0, 1.0], times, name="UM-ZVD")


def _check_negative(negative) -> float:
    try:
        p = float(negative)
    except (TypeError, ValueError):
        raise ValueError(f"negative must be a number in (0, 1], got {negative!r}") from None
    if not np.isfinite(p) or not 0.0 < p <= 1.0:
        raise ValueError(f"negative must be in (0, 1], got {negative!r}")
    return p


def _sna_mapped_phase(p: float, rate: float) -> float:
    """Phase ``theta`` of the damped ZV-style SNA: the undamped solution at ``omega_d`` with each
    impulse scaled by ``exp(-zeta omega t_i)``, i.e. ``[1, -2 cos(theta) / x, 1 / x^2]`` at
    phases ``[0, theta, 2 theta]``, ``x = exp(rate theta)``, normalised so the middle is ``-P``.
    """

    def middle(th):
        # 1 - 2 cos(th) / x + 1 / x^2 written as a sum of squares, so it stays positive (no
        # cancellation) as theta -> 0.
        x = np.exp(rate * th)
        return (2.0 * np.cos(th) / x) / ((1.0 - np.cos(th) / x) ** 2 + (np.sin(th) / x) ** 2)

    # middle() falls monotonically from +inf at theta -> 0 to 0 at theta = pi/2.
    return brentq(lambda th: middle(th) - p, 1e-9, np.pi / 2.0, xtol=1e-15, rtol=1e-15)


def _sna_time_optimal(p: float, rate: float):
    """Amplitudes and phases ``omega_d t`` of the shortest damped ``[a_1, -P, a_3]`` ZV shaper.

    With ``E(x) = exp((rate + j) x)`` and ``a_1 = 1 + P - a_3``, zero vibration reads
    ``G = (1 + P) - P E(x_2) + a_3 (E(x_3) - 1) = 0``. Minimising ``x_3`` subject to it, the
    Lagrange conditions in ``a_3`` and ``x_2`` make ``E(x_3) - 1`` and ``(rate + j) E(x_2)``
    parallel; with ``a_3`` real this leaves two real equations in ``(x_2, x_3)``, solved by
    Newton's method from the scaled-ZV solution (within 1.5 % of the optimum up to zeta = 0.5).
    Where that does not reach a valid, shorter shaper (seen only for zeta >= 0.97 with
    P < 5e-5, where the optimum is degenerate), the scaled-ZV solution itself is returned.
    """
    theta = _sna_mapped_phase(p, rate)
    u = rate + 1j

    def sine(a, b):  # sine of the angle between complex numbers a and b: scale-free
        return np.imag(a * np.conj(b)) / (abs(a) * abs(b))

    def equations(x):
        e2, e3 = np.exp(u * x[0]), np.exp(u * x[1])
        return [sine((1.0 + p) - p * e2, e3 - 1.0), sine(e3 - 1.0, u * e2)]

    sol = root(equations, [theta, 2.0 * theta], method="hybr", tol=1e-15)
    x2, x3 = sol.x
    e2, e3 = np.exp(u * x2), np.exp(u * x3)
    a3 = -np.real(((1.0 + p) - p * e2) * np.conj(e3 - 1.0)) / abs(e3 - 1.0) ** 2
    amps = np.array([1.0 + p - a3, -p, a3])
    # hybr may report "no progress" when started at the answer (zeta -> 0): judge the residual.
    converged = np.max(np.abs(equations(sol.x))) < 1e-12
    if converged and 0.0 < x2 < x3 <= 2.0 * theta and np.all(amps[[0, 2]] > 0.0):
        return amps, np.array([0.0, x2, x3])
    x = np.exp(rate * theta)
    raw = np.array([1.0, -2.0 * np.cos(theta) / x, 1.0 / x**2])
    return raw / raw.sum(), np.array([0.0, theta, 2.0 * theta])


def sna(frequency: float, damping_ratio: float = 0.0, negative: float = 0.5) -> Shaper:
    """Specified-negative-amplitude ZV shaper (Singhose, Singer & Seering 1997).

    The shortest three impulses ``[a_1, -P, a_3]`` with ``P = negative``, unity DC gain and
    ``V = 0`` at the design mode. Undamped, exact: ``a_1 = a_3 = (1 + P) / 2``,
    ``t_2 = acos(P / (1 + P)) / omega``, ``t_3 = 2 t_2``; ``P = 1`` is the undamped UM-ZV shaper.

    Damped: no closed form is published; the time-optimal solution is solved here from its
    optimality conditions (two equations, Newton's method), so ``V = 0`` holds to rounding and
    the duration is minimal (bar a degenerate corner, ``zeta >= 0.97`` with ``P < 5e-5``, where
    the scaled solution described next is returned). Scaling the undamped solution by
    ``exp(-zeta omega t_i)``, as for ZV, also cancels the vibration but is longer: by 0.05 % at
    ``zeta = 0.1`` and 1.5 % at 0.5.

    Parameters
    ----------
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 1)``.
    negative : float
        Magnitude ``P`` of the negative impulse, in ``(0, 1]``.

    Returns
    -------
    Shaper
        Amplitudes ``[a_1, -P, a_3]``, shorter than the ZV shaper's half damped period.
    """
    f, z, _, _ = design_mode(frequency, damping_ratio)
    p = _check_negative(negative)
    omega_d = 2.0 * np.pi * f * np.sqrt(1.0 - z * z)
    if z == 0.0:
        theta = float(np.arccos(p / (1.0 + p)))
        amps, phases = np.array([(1.0 + p) / 2.0, -p, (1.0 + p) / 2.0]), np.array([0, 1, 2]) * theta
    else:
        amps, phases = _sna_time_optimal(p, z / np.sqrt(1.0 - z * z))
    return Shaper(amps, phases / omega_d, name="SNA")
