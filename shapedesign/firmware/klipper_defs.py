"""The pulses each Klipper and Kalico release computes for its named and parameterised types.

Restated in our words from the releases' behaviour (``shared/reference/firmware.md`` and the
conformance numbers the project's tests load); the formulas are the published shapers:

- ``zv``, ``zvd`` (Singer & Seering 1990) and ``mzv`` (impulses 3/8 of a damped period apart,
  ``K' = exp(-0.75 ζπ/√(1-ζ²))``) are the same in every release.
- **Old EI closed forms** (Klipper v0.13.0 61c0c8d2, 2025-04-11; Kalico main f2532ee3,
  2026-07-19): the undamped EI, two- and three-hump EI at a fixed ``V = 1/20`` with impulse
  ``i`` at ``i`` half damped periods, scaled by ``K^i``, ``K = exp(-ζπ/√(1-ζ²))``.
- **New EI forms** (Klipper master 84104bbb, 2026-08-07, since 5da026a3 2025-09-22; Kalico
  bleeding-edge-v2 e0a57a0b, 2026-06-19): the damped curve fits of Singhose, Seering & Singer
  1994 (EI, with ``V`` a parameter on master) and of Singhose, Porter, Tuttle & Singer 1997 (two-
  and three-hump EI at 5 %, times in undamped periods ``1/f``).
- **Kalico bleeding-edge's 3hump_ei**: its table's first amplitude row lost a comma (three
  coefficients, the last two summed), and the evaluator takes the polynomial degree from that
  row, so every amplitude and time polynomial of that type drops its cubic term.
- **Klipper master's generalised MZV** ``mzv(n, t)`` (e4c4a5b9, 2026-04-27): ``n`` pulses
  equally spaced over ``t`` damped periods; undamped, the amplitudes are the coefficients of
  the polynomial whose ``n - 1`` roots lie on the unit circle at the angles
  ``θ0 + j s`` (``θ0 = 2π t / (n-1)``, ``s = (2π - 2θ0)/(n-2)``, ``j = 0..n-2``), normalised
  to sum 1; damped, pulse ``i`` is scaled by ``exp(-ζ ω Δ)^i`` with ``Δ`` the spacing. ``n = 3,
  t = 0.75`` is the classic MZV.

Amplitudes are returned as the release's shaper function returns them (not normalised, first
time 0); the step generator divides them by their sum (:func:`executed_table`).
"""

from __future__ import annotations

import math

import numpy as np

from ..library import EI2_A, EI2_T, EI3_A, EI3_T, EI_A1, EI_A3, EI_T2

__all__ = [
    "TYPES",
    "OLD_EI_TOLERANCE",
    "MZV_T_DEFAULT",
    "pulses",
    "mzv_pulses",
    "mzv_problems",
    "mzv_t_from_tau",
    "executed_table",
]

#: The named types of every Klipper and Kalico release, in the firmware's order.
TYPES = ("zv", "mzv", "zvd", "ei", "2hump_ei", "3hump_ei")
#: The fixed vibration tolerance of the old EI forms, ``1 / SHAPER_VIBRATION_REDUCTION``.
OLD_EI_TOLERANCE = 1.0 / 20.0
#: ``t`` of ``mzv`` when neither ``t`` nor ``tau`` is given (or given as 0).
MZV_T_DEFAULT = 0.75
#: Largest ``t`` per ``n`` accepted here: the last value Klipper master accepts on its own 0.01
#: grid of ``t`` before its amplitude system turns singular (pivot below 1e-10) or ``t`` reaches
#: ``(n-1)/2``; master's singular range between grid points is not known closer (``n = 4,
#: t = 1.4999999`` is singular there), so a ``t`` above it is refused.
MZV_T_SINGULAR_FROM = {3: 0.99, 4: 1.49, 5: 1.98, 6: 2.43, 7: 2.84, 8: 3.19, 9: 3.5, 10: 3.79,
                       11: 4.0}  # fmt: skip


def _damped(frequency: float, damping_ratio: float) -> tuple[float, float, float]:
    """``(K, damped period, sqrt(1-ζ²))``; ``ValueError`` where the release divides by zero."""
    root = math.sqrt(max(1.0 - damping_ratio * damping_ratio, 0.0))
    if root == 0.0 or frequency <= 0.0:
        raise ValueError(
            f"damping_ratio {damping_ratio!r} at frequency {frequency!r} Hz divides by zero in "
            "the firmware's formula (Python ZeroDivisionError on the printer)"
        )
    return math.exp(-damping_ratio * math.pi / root), 1.0 / (frequency * root), root


def _zv(f, z):
    k, td, _ = _damped(f, z)
    return [1.0, k], [0.0, 0.5 * td]


def _zvd(f, z):
    k, td, _ = _damped(f, z)
    return [1.0, 2.0 * k, k * k], [0.0, 0.5 * td, td]


def _old_ei(f, z):
    k, td, _ = _damped(f, z)
    a1 = 0.25 * (1.0 + OLD_EI_TOLERANCE)
    return [a1, 0.5 * (1.0 - OLD_EI_TOLERANCE) * k, a1 * k * k], [0.0, 0.5 * td, td]


def _old_ei2(f, z):
    k, td, _ = _damped(f, z)
    v2 = OLD_EI_TOLERANCE**2
    x = (v2 * (math.sqrt(1.0 - v2) + 1.0)) ** (1.0 / 3.0)
    a1 = (3.0 * x * x + 2.0 * x + 3.0 * v2) / (16.0 * x)
    a2 = (0.5 - a1) * k
    return [a1, a2, a2 * k, a1 * k**3], [0.0, 0.5 * td, td, 1.5 * td]


def _old_ei3(f, z):
    k, td, _ = _damped(f, z)
    v, k2 = OLD_EI_TOLERANCE, k * k
    a1 = 0.0625 * (1.0 + 3.0 * v + 2.0 * math.sqrt(2.0 * (v + 1.0) * v))
    a2 = 0.25 * (1.0 - v) * k
    a3 = (0.5 * (1.0 + v) - 2.0 * a1) * k2
    return [a1, a2, a3, a2 * k2, a1 * k2 * k2], [0.0, 0.5 * td, td, 1.5 * td, 2.0 * td]


def new_ei(f: float, z: float, v_tol: float = OLD_EI_TOLERANCE):
    """The damped EI fit (Singhose, Seering & Singer 1994) as Klipper master computes it.

    Parameters
    ----------
    f : float
        Frequency, Hz.
    z : float
        Damping ratio.
    v_tol : float
        Vibration tolerance ``V`` of the fit (master's ``ei(v_tol=...)``; 0.05 otherwise).

    Returns
    -------
    tuple of list
        Amplitudes (dimensionless) and times (s from the first): ``t_3`` one damped period.
    """
    _, td, _ = _damped(f, z)
    zp, v = np.array([1.0, z, z * z]), float(v_tol)
    a1 = float(zp @ (np.array(EI_A1) @ [1.0, v]))
    a3 = float(zp @ (np.array(EI_A3) @ [1.0, v]))
    t2 = float(np.array([1.0, v, v * v]) @ np.array(EI_T2) @ (z ** np.arange(4)))
    return [a1, 1.0 - a1 - a3, a3], [0.0, t2 * td, td]


def _fit(rows, z: float, degree: int = 3) -> np.ndarray:
    rows = np.asarray(rows, dtype=float)[:, : degree + 1]
    return rows @ (z ** np.arange(degree + 1))


def _new_ei2(f, z):
    _damped(f, 0.0)
    return list(_fit(EI2_A, z)), [0.0, *(_fit(EI2_T, z) / f)]


def _new_ei3(f, z, typo: bool = False):
    _damped(f, 0.0)
    if typo:  # the first row's last two coefficients summed, and degree 2 for every row
        rows_a = np.array(EI3_A, dtype=float)
        rows_a[0, 2] += rows_a[0, 3]
        return list(_fit(rows_a, z, 2)), [0.0, *(_fit(EI3_T, z, 2) / f)]
    return list(_fit(EI3_A, z)), [0.0, *(_fit(EI3_T, z) / f)]


def _mzv3(f, z):
    _, td, root = _damped(f, z)
    k = math.exp(-0.75 * z * math.pi / root)
    a = 1.0 - 1.0 / math.sqrt(2.0)
    return [a, (math.sqrt(2.0) - 1.0) * k, a * k * k], [0.0, 0.375 * td, 0.75 * td]


def mzv_t_from_tau(n: int, tau: float) -> float:
    """``t`` of ``mzv(n, tau=...)``: ``tau (n-1) / (n + 2 tau - 2)`` (Klipper master).

    Parameters
    ----------
    n : int
        Pulses.
    tau : float
        Master's ``tau`` parameter.

    Returns
    -------
    float
        The span in damped periods.
    """
    return tau * (n - 1) / (n + 2.0 * tau - 2.0)


def _mzv_undamped(n: int, t: float) -> np.ndarray:
    theta = 2.0 * math.pi * t / (n - 1)
    step = (2.0 * math.pi - 2.0 * theta) / (n - 2) if n > 2 else 0.0
    roots = np.exp(1j * (theta + step * np.arange(n - 1)))
    b = np.real(np.poly(roots))[::-1]
    return b / b.sum()


def mzv_problems(n, t: float, capacity: int = 10) -> list[str]:
    """Why Klipper master refuses ``mzv(n=n, t=t)`` ([] when it loads it).

    Parameters
    ----------
    n : int
        Pulses (an int of at least 3; a float is refused as master refuses ``n=4.0``).
    t : float
        Span in damped periods (after ``tau`` and the default are applied).
    capacity : int
        The step generator's pulse table (10 on master).

    Returns
    -------
    list of str
        The release's objections, in its order: ``n`` below 3, ``n`` not an int, ``t`` not
        below ``0.5 (n-1)`` (1e-7 slack), the amplitude system singular, an amplitude below
        -1e-5, and more pulses than the table holds.
    """
    if n < 3:
        return [f"mzv: n={n} is below the minimum of 3"]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        return [f"mzv: n must be an integer (n={n!r} has a decimal point)"]
    limit = 0.5 * (n - 1)
    if t - limit >= -1e-7:
        return [f"mzv: t={t:g} must be below 0.5*(n-1) = {limit:g} for n={n}"]
    if t > MZV_T_SINGULAR_FROM.get(int(n), math.inf):
        return [f"mzv: the amplitude equations are singular at n={n}, t={t:g}"]
    if np.any(_mzv_undamped(int(n), t) < -1e-5):
        return [f"mzv: n={n}, t={t:g} gives negative amplitudes (t must be at least 0.5)"]
    if n > capacity:
        return [f"mzv: n={n} pulses, the step generator's table holds at most {capacity}"]
    return []


def mzv_pulses(f: float, z: float, n: int = 3, t: float = MZV_T_DEFAULT):
    """Klipper master's ``mzv(n=n, t=t)``: amplitudes and times (s) before normalisation.

    Parameters
    ----------
    f : float
        Frequency, Hz.
    z : float
        Damping ratio.
    n : int
        Pulses, at least 3.
    t : float
        Span in damped periods, in ``[0.5, (n-1)/2)``.

    Returns
    -------
    tuple of list
        Amplitudes and times; for ``n = 3, t = 0.75`` the classic MZV.
    """
    _, td, _ = _damped(f, z)
    if n == 3 and t == MZV_T_DEFAULT:
        return _mzv3(f, z)
    spacing = t * td / (n - 1)
    k = math.exp(-z * 2.0 * math.pi * f * spacing)
    b = _mzv_undamped(int(n), float(t))
    return list(b * k ** np.arange(n)), list(spacing * np.arange(n))


def pulses(form: str, kind: str, f: float, z: float, **params):
    """Amplitudes and times (s) a release's shaper function returns for type ``kind``.

    Parameters
    ----------
    form : str
        ``"old"`` (the old EI closed forms), ``"new"`` (the new EI fits), ``"new-typo"`` (new,
        with Kalico bleeding-edge's 3hump_ei).
    kind : str
        One of :data:`TYPES`.
    f : float
        Frequency, Hz.
    z : float
        Damping ratio.
    **params
        ``n``, ``t`` for ``mzv`` and ``v_tol`` for ``ei`` (Klipper master only; the caller
        checks them).

    Returns
    -------
    tuple of list
        Amplitudes (not normalised) and times from 0.
    """
    if kind == "mzv":
        return mzv_pulses(f, z, **params)
    if kind == "ei" and form != "old":
        return new_ei(f, z, **params)
    table = {
        "zv": _zv,
        "zvd": _zvd,
        "ei": _old_ei,
        "2hump_ei": _old_ei2 if form == "old" else _new_ei2,
        "3hump_ei": _old_ei3 if form == "old" else _new_ei3,
    }
    if kind == "3hump_ei" and form == "new-typo":
        return _new_ei3(f, z, typo=True)
    return table[kind](f, z)


def executed_table(amplitudes, times) -> tuple[np.ndarray, np.ndarray]:
    """The step generator's pulse table for the lists ``amplitudes``, ``times`` (``init_shaper``).

    Each amplitude divided by their sum, the order reversed, the times negated and shifted so
    that the amplitude-weighted mean time is 0: the executed position is
    ``Σ (A_i/ΣA) x(t - T_i + c)`` with ``c = Σ A_i T_i / ΣA``, a pure delay of the shaper
    ``(A/ΣA, T)``.

    Parameters
    ----------
    amplitudes, times : array_like
        The shaper function's lists (or any shaper's impulses), times in seconds.

    Returns
    -------
    tuple of ndarray
        ``(a, t)``, index 0 the pulse with the largest original time.
    """
    a = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    total = a.sum()
    centre = float(a @ t) / total
    return (a / total)[::-1], (centre - t)[::-1]
