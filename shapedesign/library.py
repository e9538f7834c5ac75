"""Closed-form input shapers: one pure function each, one registry.

Frequencies in Hz, damping as the ratio ``damping_ratio``; every function returns a
:class:`~shapedesign.shaper.Shaper`. Where an exact damped solution exists it is used; otherwise
the published curve fit, whose residual vibration is only approximately what the undamped
design promises (the docstrings say by how much). Reference values:
``shared/reference/closed_forms.md``.

The registry :data:`SHAPERS` maps a name to a :class:`ShaperInfo`, which is callable like the
function it wraps and carries the facts tests and the CLI need (citation, positivity, whether
``V = 0`` exactly at the design mode).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from math import comb
from types import MappingProxyType

import numpy as np
from scipy.optimize import brentq, root

from . import _checks
from ._checks import check_damping_ratio, check_frequency
from .shaper import Shaper

__all__ = [
    "zv",
    "zvd",
    "zvdd",
    "zvddd",
    "zvdn",
    "mzv",
    "ei",
    "ei2",
    "ei3",
    "um_zv",
    "um_zvd",
    "sna",
    "get_shaper",
    "ShaperInfo",
    "SHAPERS",
    "ALIASES",
]

#: Tolerance the published damped fits of the multi-hump EI shapers were made for.
FIT_TOLERANCE = 0.05
#: Largest damping ratio accepted by the shapers built from published curve fits. Checked here
#: on [0, 0.3]: amplitudes stay positive and the humps within 15 % of the tolerance; beyond it
#: the fits degrade fast (negative EI amplitudes from zeta = 0.31 to 0.58).
FIT_MAX_DAMPING = 0.3


def _mode(frequency, damping_ratio, fitted: bool = False):
    """Validated ``(f, zeta, K, T_d)``: Hz, ratio, ``exp(-zeta pi / sqrt(1-zeta^2))``, seconds.

    ``fitted``: the shaper uses a published curve fit when damped, valid up to
    :data:`FIT_MAX_DAMPING`.
    """
    f = check_frequency(frequency)
    z = check_damping_ratio(damping_ratio)
    if f.ndim or z.ndim:
        raise ValueError(
            "frequency and damping_ratio must be scalars for a library shaper, "
            f"got shapes {f.shape} and {z.shape}"
        )
    f, z = float(f), float(z)
    if fitted and z > FIT_MAX_DAMPING:
        raise ValueError(
            f"damping_ratio must be <= {FIT_MAX_DAMPING} for a shaper built from a published "
            f"curve fit, got {z!r}; design one for heavier damping with sd.design"
        )
    root = np.sqrt(1.0 - z * z)
    return f, z, float(np.exp(-z * np.pi / root)), 1.0 / (f * root)


def _poly(coefficients, x):
    """``c0 + c1 x + c2 x^2 + ...`` for each row of ``coefficients``."""
    c = np.asarray(coefficients, dtype=float)
    return c @ x ** np.arange(c.shape[-1])


# -- ZV family -------------------------------------------------------------------------------
#: Most zero derivatives :func:`zvdn` builds: the first and last impulses are ``2^-(n+1)`` of
#: the total (undamped), which drops below the double-precision resolution of the unit sum
#: (2^-52) past n = 50; a longer shaper only adds delay that no arithmetic can resolve.
MAX_ZVDN_DERIVATIVES = 50


def zvdn(n: int, frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZV shaper with ``n`` zero derivatives, ZVD^n (Singer & Seering 1990; Singhose Eq. 9.22).

    ``A_i = C(n+1, i) K^i / (1+K)^{n+1}``, ``t_i = i T_d / 2``, ``i = 0..n+1``: the ZV
    shaper convolved with itself ``n + 1`` times. Exact for every damping ratio: ``V`` and its
    first ``n`` derivatives with respect to frequency vanish at the design mode. Undamped,
    ``V(r) = |cos(pi r / 2)|^{n+1}`` with ``r`` the frequency ratio.

    Parameters
    ----------
    n : int
        Number of zero derivatives (0 = ZV, 1 = ZVD, 2 = ZVDD, ...), at most
        :data:`MAX_ZVDN_DERIVATIVES`.
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 1)``.

    Returns
    -------
    Shaper
        ``n + 2`` positive impulses over ``(n + 1) T_d / 2`` seconds.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be an integer >= 0, got {n!r}")
    if n > MAX_ZVDN_DERIVATIVES:
        raise ValueError(
            f"n must be <= {MAX_ZVDN_DERIVATIVES}, got {n!r}: the outer impulses of ZVD^n are "
            "2^-(n+1) of the total, below double precision beyond that (and the shaper would "
            "last (n + 1) / 2 periods)"
        )
    n = int(n)
    _, _, k, td = _mode(frequency, damping_ratio)
    i = np.arange(n + 2)
    amps = np.array([comb(n + 1, j) * k**j for j in i]) / (1.0 + k) ** (n + 1)
    names = {0: "ZV", 1: "ZVD", 2: "ZVDD", 3: "ZVDDD"}
    return Shaper(amps, i * td / 2.0, name=names.get(n, f"ZVD{n}"))


def zv(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration shaper (Smith 1957; Singhose Eq. 9.13-9.20).

    Two impulses ``[1, K] / (1 + K)`` at ``[0, T_d / 2]``; exact for every damping ratio.

    Parameters
    ----------
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    """
    return zvdn(0, frequency, damping_ratio)


def zvd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration-and-derivative shaper (Singer & Seering 1990; Singhose Eq. 9.22).

    Three impulses ``[1, 2K, K^2] / (1 + K)^2`` at ``[0, T_d / 2, T_d]``; exact.

    Parameters
    ----------
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    """
    return zvdn(1, frequency, damping_ratio)


def zvdd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZVDD: zero vibration and two zero derivatives (Singer & Seering 1990); exact.

    Parameters
    ----------
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    """
    return zvdn(2, frequency, damping_ratio)


def zvddd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZVDDD: zero vibration and three zero derivatives (``zvdn(3, ...)``); exact.

    Parameters
    ----------
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    """
    return zvdn(3, frequency, damping_ratio)


def mzv(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """MZV shaper as defined in Klipper's ``klippy/extras/shaper_defs.py``.

    ``A ∝ [1 - 1/√2, (√2 - 1) K', (1 - 1/√2) K'^2]`` with
    ``K' = exp(-0.75 zeta pi / sqrt(1 - zeta^2))`` at ``[0, 0.375, 0.75] T_d``: impulses
    spaced 3/8 of a period, so undamped ``V`` vanishes at ``r = 1`` and ``r = 5/3``. Exact zero at
    the design mode for every damping ratio; shorter (0.75 T_d) but less robust than ZVD.

    Parameters
    ----------
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    """
    _, z, _, td = _mode(frequency, damping_ratio)
    kp = np.exp(-0.75 * z * np.pi / np.sqrt(1.0 - z * z))
    a = 1.0 - 1.0 / np.sqrt(2.0)
    amps = np.array([a, (np.sqrt(2.0) - 1.0) * kp, a * kp**2])
    return Shaper(amps / amps.sum(), np.array([0.0, 0.375, 0.75]) * td, name="MZV")


# -- Extra-insensitive shapers ---------------------------------------------------------------
# Damped fit of the EI shaper (Singhose, Seering & Singer 1994), rows A1, A3; columns are the
# coefficients of [1, zeta, zeta^2], each a pair (constant, multiplier of V).
EI_A1 = ((0.24968, 0.24961), (0.80008, 1.23328), (0.49599, 3.17316))
EI_A3 = ((0.25149, 0.21474), (-0.83249, 1.41498), (0.85181, -4.90094))
# t2 / T_d: columns [1, zeta, zeta^2, zeta^3]; rows: multipliers of 1, V, V^2.
EI_T2 = (
    (0.4999, 0.0, 0.0, 0.0),
    (0.0, 0.46159, 4.26169, 1.75601),
    (0.0, 8.57843, -108.644, 336.989),
)


def ei(frequency: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Extra-insensitive (EI) shaper (Singhose, Seering & Singer 1994).

    Undamped, exact: ``A = [(1+V)/4, (1-V)/2, (1+V)/4]`` at ``[0, T/2, T]`` with
    ``V = tolerance``; then ``V(f) = tolerance`` and ``dV/df = 0`` at the design frequency,
    with zeros on either side (``r = 0.859951, 1.140049`` at 5 %) and ``I(5%) = 0.399451``.

    Damped (``damping_ratio > 0``): the published quadratic / cubic curve fit in ``V`` and
    ``zeta``. It is accurate to about 1-2 % and slightly exceeds its own tolerance: at
    ``zeta = 0.1``, 5 % it gives a hump of 0.0506. The fit at ``zeta = 0`` differs from the exact
    undamped shaper by about 3e-4 in ``A_1``, so ``ei`` is marginally discontinuous at 0.

    Parameters
    ----------
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 0.3]`` (:data:`FIT_MAX_DAMPING`, the fit's range).
    tolerance : float
        Vibration limit ``Vtol`` in ``(0, 1)``, e.g. 0.05 for 5 %.

    Returns
    -------
    Shaper
        Three positive impulses over one damped period.
    """
    _, z, _, td = _mode(frequency, damping_ratio, fitted=True)
    v = _checks.tolerance(tolerance)
    if z == 0.0:
        amps = np.array([(1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0])
        return Shaper(amps, np.array([0.0, 0.5, 1.0]) * td, name="EI")
    zeta_pow = z ** np.arange(3)
    a1 = float(zeta_pow @ (np.array(EI_A1) @ [1.0, v]))
    a3 = float(zeta_pow @ (np.array(EI_A3) @ [1.0, v]))
    t2 = float(np.array([1.0, v, v * v]) @ np.array(EI_T2) @ z ** np.arange(4))
    return Shaper([a1, 1.0 - a1 - a3, a3], [0.0, t2 * td, td], name="EI")


# Damped cubic fits of the multi-hump EI shapers at 5 % (Singhose, Porter, Tuttle & Singer 1997):
# rows are t_2.. (in undamped periods) and A_1..; columns the coefficients of [1, z, z^2, z^3].
EI2_T = (
    (0.49890, 0.16270, -0.54262, 6.16180),
    (0.99748, 0.18382, -1.58270, 8.17120),
    (1.49920, -0.09297, -0.28338, 1.85710),
)
EI2_A = (
    (0.16054, 0.76699, 2.26560, -1.22750),
    (0.33911, 0.45081, -2.58080, 1.73650),
    (0.34089, -0.61533, -0.68765, 0.42261),
    (0.15997, -0.60246, 1.00280, -0.93145),
)
EI3_T = (
    (0.49974, 0.23834, 0.44559, 12.4720),
    (0.99849, 0.29808, -2.36460, 23.3990),
    (1.49870, 0.10306, -2.01390, 17.0320),
    (1.99960, -0.28231, 0.61536, 5.40450),
)
EI3_A = (
    (0.11275, 0.76632, 3.29160, -1.44380),
    (0.23698, 0.61164, -2.57850, 4.85220),
    (0.30008, -0.19062, -2.14560, 0.13744),
    (0.23775, -0.73297, 0.46885, -2.08650),
    (0.11244, -0.45439, 0.96382, -1.46000),
)


def _multi_hump(name, exact, t_fit, a_fit, frequency, damping_ratio, tolerance):
    f, z, _, td = _mode(frequency, damping_ratio, fitted=True)
    v = _checks.tolerance(tolerance)
    if z == 0.0:
        amps = exact(v)
        return Shaper(amps, 0.5 * td * np.arange(amps.size), name=name)
    if abs(v - FIT_TOLERANCE) > 1e-12:
        raise ValueError(
            f"tolerance must be {FIT_TOLERANCE} for a damped {name} shaper (the published "
            f"fit is for 5 % only), got {tolerance!r}; use damping_ratio=0 or sd.design"
        )
    times = np.concatenate([[0.0], _poly(t_fit, z) / f])
    amps = _poly(a_fit, z)
    # The fitted amplitudes sum to 1.0005, not 1: normalise for unity DC gain.
    return Shaper(amps / amps.sum(), times, name=name)


def _ei2_exact(v):
    x = (v * v * (np.sqrt(1.0 - v * v) + 1.0)) ** (1.0 / 3.0)
    a1 = (3.0 * x * x + 2.0 * x + 3.0 * v * v) / (16.0 * x)
    return np.array([a1, 0.5 - a1, 0.5 - a1, a1])


def _ei3_exact(v):
    a1 = (1.0 + 3.0 * v + 2.0 * np.sqrt(2.0 * v * (v + 1.0))) / 16.0
    a2 = (1.0 - v) / 4.0
    return np.array([a1, a2, 1.0 - 2.0 * (a1 + a2), a2, a1])


def ei2(frequency: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Two-hump EI shaper (Singhose, Porter, Tuttle & Singer 1997).

    Undamped, exact: ``X = (V^2 (sqrt(1-V^2) + 1))^{1/3}``, ``A_1 = (3X^2 + 2X + 3V^2) / (16X)``,
    ``A = [A_1, 1/2 - A_1, 1/2 - A_1, A_1]`` at ``[0, T/2, T, 3T/2]``: ``V = 0`` at the design
    frequency and two humps of exactly ``V = tolerance`` (``I(5%) = 0.72454``).

    Damped: the published cubic fits in ``zeta`` for 5 % (so ``tolerance`` must be 0.05),
    normalised to unity DC gain. The fits are not exact: ``V`` at the design mode is small but
    not 0, and the humps exceed 5 % by up to about 10 % (0.0537 for the fit at ``zeta = 0``).

    Parameters
    ----------
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 0.3]`` (:data:`FIT_MAX_DAMPING`, the fits' range).
    tolerance : float
        ``Vtol`` in ``(0, 1)``; 0.05 when damped.
    """
    return _multi_hump("EI2", _ei2_exact, EI2_T, EI2_A, frequency, damping_ratio, tolerance)


def ei3(frequency: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Three-hump EI shaper (Singhose, Porter, Tuttle & Singer 1997).

    Undamped, exact: ``A_1 = (1 + 3V + 2 sqrt(2V(V+1))) / 16``, ``A_2 = (1 - V) / 4``,
    ``A_3 = 1 - 2(A_1 + A_2)``, ``A = [A_1, A_2, A_3, A_2, A_1]`` at ``[0, T/2, T, 3T/2, 2T]``:
    three humps of exactly ``V = tolerance``, the middle one at the design frequency
    (``I(5%) = 0.96389``).

    Damped: the published cubic fits for 5 % (``tolerance`` must be 0.05), normalised to unity
    DC gain; their humps exceed 5 % by up to about 10 % (0.0551 at ``zeta = 0.1``).

    Parameters
    ----------
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 0.3]`` (:data:`FIT_MAX_DAMPING`, the fits' range).
    tolerance : float
        ``Vtol`` in ``(0, 1)``; 0.05 when damped.
    """
    return _multi_hump("EI3", _ei3_exact, EI3_T, EI3_A, frequency, damping_ratio, tolerance)


# -- Negative and unity-magnitude shapers ----------------------------------------------------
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
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    """
    f, z, _, _ = _mode(frequency, damping_ratio, fitted=True)
    if z == 0.0:
        times = np.array([0.0, 1.0 / 6.0, 1.0 / 3.0]) / f
    else:
        times = np.concatenate([[0.0], _poly(_UM_ZV_T, z) / f])
    return Shaper([1.0, -1.0, 1.0], times, name="UM-ZV")


def um_zvd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Unity-magnitude ZVD shaper (Singhose, Singer & Seering 1997).

    Amplitudes ``[1, -1, 1, -1, 1]``; times from the published cubic fit in ``zeta`` (in
    undamped periods) for every damping ratio, undamped included. A fit, not exact: ``V`` at the
    design mode is about 2e-4. ``damping_ratio`` up to :data:`FIT_MAX_DAMPING`.

    Parameters
    ----------
    frequency : float
        Mode frequency in Hz.
    damping_ratio : float
        Damping ratio, in ``[0, 1)``.
    """
    f, z, _, _ = _mode(frequency, damping_ratio, fitted=True)
    times = np.concatenate([[0.0], _poly(_UM_ZVD_T, z) / f])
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
    f, z, _, _ = _mode(frequency, damping_ratio)
    p = _check_negative(negative)
    omega_d = 2.0 * np.pi * f * np.sqrt(1.0 - z * z)
    if z == 0.0:
        theta = float(np.arccos(p / (1.0 + p)))
        amps, phases = np.array([(1.0 + p) / 2.0, -p, (1.0 + p) / 2.0]), np.array([0, 1, 2]) * theta
    else:
        amps, phases = _sna_time_optimal(p, z / np.sqrt(1.0 - z * z))
    return Shaper(amps, phases / omega_d, name="SNA")


# -- Registry --------------------------------------------------------------------------------
@dataclass(frozen=True)
class ShaperInfo:
    """A library shaper and the facts about it.

    Calling the entry calls the function, so ``SHAPERS["zvd"](1.0)`` works.

    Attributes
    ----------
    name : str
        Registry key.
    function : callable
        ``function(frequency, damping_ratio=0.0, **parameters) -> Shaper``.
    citation : str
        Where the shaper was published.
    positive : bool
        All amplitudes are positive.
    exact_zero : bool
        ``V = 0`` exactly at the design mode for every damping ratio.
    exact_zero_undamped : bool
        ``V = 0`` exactly at the design mode when ``damping_ratio = 0``.
    damped : str
        ``"exact"`` (closed form for every damping ratio) or ``"fit"`` (published curve fit
        when damped).
    max_damping_ratio : float
        Bound on ``damping_ratio`` (1, excluded, for exact forms; the fit's range otherwise).
    parameters : tuple of str
        Keyword parameters beyond ``frequency`` and ``damping_ratio``.
    defaults : mapping
        Values for those parameters used when listing the library (e.g. ``n = 3`` for zvdn).
    """

    name: str
    function: Callable[..., Shaper]
    citation: str
    positive: bool
    exact_zero: bool
    exact_zero_undamped: bool
    damped: str
    parameters: tuple[str, ...] = ()
    defaults: Mapping[str, object] = field(default_factory=dict)

    @property
    def max_damping_ratio(self) -> float:
        """Bound on ``damping_ratio``: 1 (excluded) when exact, :data:`FIT_MAX_DAMPING` for fits."""
        return FIT_MAX_DAMPING if self.damped == "fit" else 1.0

    def __call__(self, *args, **kwargs) -> Shaper:
        return self.function(*args, **kwargs)

    def example(self, frequency: float = 1.0, damping_ratio: float = 0.0) -> Shaper:
        """The shaper at ``frequency`` with the listing :attr:`defaults`.

        Parameters
        ----------
        frequency : float
            Mode frequency in Hz.
        damping_ratio : float
            Damping ratio, in ``[0, 1)``.
        """
        return self.function(frequency=frequency, damping_ratio=damping_ratio, **self.defaults)


_SS90 = "Singer & Seering 1990"
_SPTS97 = "Singhose, Porter, Tuttle & Singer 1997"
_SSS97 = "Singhose, Singer & Seering 1997"
_ENTRIES = (
    ShaperInfo("zv", zv, "Smith 1957; " + _SS90, True, True, True, "exact"),
    ShaperInfo("zvd", zvd, _SS90, True, True, True, "exact"),
    ShaperInfo("zvdd", zvdd, _SS90, True, True, True, "exact"),
    ShaperInfo("zvdn", zvdn, _SS90, True, True, True, "exact", ("n",), {"n": 3}),
    ShaperInfo("mzv", mzv, "Klipper shaper_defs.py", True, True, True, "exact"),
    ShaperInfo(
        "ei", ei, "Singhose, Seering & Singer 1994", True, False, False, "fit", ("tolerance",)
    ),
    ShaperInfo("ei2", ei2, _SPTS97, True, False, True, "fit", ("tolerance",)),
    ShaperInfo("ei3", ei3, _SPTS97, True, False, False, "fit", ("tolerance",)),
    ShaperInfo("um_zv", um_zv, _SSS97, False, False, True, "fit"),
    ShaperInfo("um_zvd", um_zvd, _SSS97, False, False, False, "fit"),
    ShaperInfo("sna", sna, _SSS97, False, True, True, "exact", ("negative",)),
)

#: Name -> :class:`ShaperInfo` (callable like the shaper function); read-only.
SHAPERS: Mapping[str, ShaperInfo] = MappingProxyType({e.name: e for e in _ENTRIES})


#: Names users type (Klipper's and RepRapFirmware's spellings) -> ``(registry name, fixed
#: parameters)``.
ALIASES: Mapping[str, tuple[str, Mapping[str, object]]] = MappingProxyType(
    {"2hump_ei": ("ei2", {}), "3hump_ei": ("ei3", {}), "zvddd": ("zvdn", {"n": 3})}
)


def get_shaper(name: str, **params) -> Shaper:
    """Library shaper by name, e.g. ``get_shaper("ei", frequency=2.0, tolerance=0.03)``.

    Names are case-insensitive and ``-`` may stand for ``_`` (``"UM-ZV"``); the aliases of
    :data:`ALIASES` (``2hump_ei``, ``3hump_ei``, ``zvddd``) name the same shapers.

    Parameters
    ----------
    name : str
        A key of :data:`SHAPERS`.
    **params : keyword arguments
        The shaper's arguments (``frequency``, ``damping_ratio``, ...).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid names) or bad parameters.
    """
    key = str(name).strip().lower().replace("-", "_")
    if key in ALIASES:
        key, fixed = ALIASES[key]
        if set(fixed) & set(params):
            raise ValueError(f"{name!r} fixes {', '.join(fixed)}; use {key!r} to choose it")
        params = {**params, **fixed}
    if key not in SHAPERS:
        valid = ", ".join([*SHAPERS, *ALIASES])
        raise ValueError(f"unknown shaper {name!r}; valid names: {valid}")
    info = SHAPERS[key]
    allowed = {"frequency", "damping_ratio", *info.parameters}
    unknown = sorted(set(params) - allowed)
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {', '.join(unknown)} for shaper {key!r}; "
            f"valid: {', '.join(sorted(allowed))}"
        )
    if "frequency" not in params:
        raise ValueError(f"frequency is required for shaper {key!r}")
    return info.function(**params)
