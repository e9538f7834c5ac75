"""Argument checks every module uses.

Each check returns the value in the form the caller computes with, or raises ``ValueError``
naming the argument and what was expected, so a bad call fails at the boundary instead of deep
inside a solver or a simulation. This module imports nothing of ours.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = [
    "check_frequency",
    "check_damping_ratio",
    "sample_time",
    "real",
    "positive",
    "nonnegative",
    "count",
    "tolerance",
    "vector",
    "block",
]


def check_frequency(frequency, name: str = "frequency") -> np.ndarray:
    """Return ``frequency`` (Hz) as a float array, or raise naming ``name``.

    Parameters
    ----------
    frequency : array_like
        Frequencies in Hz.
    name : str
        Argument name used in the error message.

    Raises
    ------
    ValueError
        If any value is not finite or not strictly positive.
    """
    f = np.asarray(frequency, dtype=float)
    if f.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        bad = f[~(np.isfinite(f) & (f > 0))].ravel()[0]
        raise ValueError(f"{name} must be finite and > 0 Hz, got {float(bad)!r}")
    return f


def check_damping_ratio(damping_ratio, name: str = "damping_ratio") -> np.ndarray:
    """Return ``damping_ratio`` as a float array, or raise naming ``name``.

    Parameters
    ----------
    damping_ratio : array_like
        Damping ratios (dimensionless).
    name : str
        Argument name used in the error message.

    Raises
    ------
    ValueError
        If any value is not finite or outside ``[0, 1)``.
    """
    z = np.asarray(damping_ratio, dtype=float)
    if z.size == 0:
        raise ValueError(f"{name} must not be empty")
    ok = np.isfinite(z) & (z >= 0) & (z < 1)
    if not np.all(ok):
        bad = z[~ok].ravel()[0]
        raise ValueError(f"{name} must be in [0, 1), got {float(bad)!r}")
    return z


def real(name: str, value, *, minimum: float | None = None, strict: bool = False) -> float:
    """``value`` as a finite float, optionally ``>= minimum`` (``> minimum`` if ``strict``).

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : real number
        A Python or numpy real scalar (not a bool, not a string, not an array).
    minimum : float, optional
        Lower bound.
    strict : bool
        The bound is strict (``value > minimum``).
    """
    if (
        isinstance(value, (bool, np.bool_, str, bytes))
        or not isinstance(value, (numbers.Real, np.ndarray))
        or np.ndim(value) != 0
    ):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if minimum is not None:
        if strict and v <= minimum:
            raise ValueError(f"{name} must be > {minimum:g}, got {value!r}")
        if not strict and v < minimum:
            raise ValueError(f"{name} must be >= {minimum:g}, got {value!r}")
    return v


def positive(name: str, value) -> float:
    """``value`` as a finite float ``> 0``, or a ``ValueError`` naming ``name``.

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : float
        The number to check.
    """
    return real(name, value, minimum=0.0, strict=True)


def nonnegative(name: str, value) -> float:
    """``value`` as a finite float ``>= 0``, or a ``ValueError`` naming ``name``.

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : float
        The number to check.
    """
    return real(name, value, minimum=0.0)


def sample_time(value, name: str = "sample_time") -> float:
    """A controller sample period in seconds: a finite float ``> 0``.

    Parameters
    ----------
    value : real number
        The period in seconds.
    name : str
        Argument name used in the error message.
    """
    return _float_in(name, value, lambda v: v > 0, "> 0 s")


def tolerance(value, name: str = "tolerance") -> float:
    """A vibration tolerance ``Vtol`` in ``(0, 1)`` (0.05 = 5 % of the unshaped vibration).

    Parameters
    ----------
    value : real number
        The tolerance.
    name : str
        Argument name used in the error message.
    """
    return _float_in(name, value, lambda v: 0.0 < v < 1.0, "in (0, 1)")


def count(name: str, value, *, minimum: int = 0) -> int:
    """``value`` as an int ``>= minimum`` (integral floats such as ``2.0`` are accepted).

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : real number
        The count.
    minimum : int
        Smallest accepted value.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if float(value) != int(value):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return v


def vector(name: str, values, *, min_size: int = 1) -> np.ndarray:
    """``values`` as a new finite one-dimensional float array of at least ``min_size`` entries.

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    values : array_like, shape (n,)
        The numbers.
    min_size : int
        Fewest entries accepted.
    """
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if arr.size < min_size:
        if min_size == 1:
            raise ValueError(f"{name} must not be empty")
        raise ValueError(f"{name} must have at least {min_size} entries, got {arr.size}")
    bad = ~np.isfinite(arr)
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"{name} must be finite, got {float(arr[k])!r} at index {k}")
    return arr


def block(values, name: str = "block", ndim: int = 1, hint: str = "") -> np.ndarray:
    """A block of samples as a finite float array with ``ndim`` dimensions.

    Parameters
    ----------
    values : array_like
        The samples; a scalar counts as a block of one when ``ndim`` is 1.
    name : str
        Argument name used in the error message.
    ndim : int
        Required number of dimensions.
    hint : str
        Appended to the message of a wrong shape (what to use instead).
    """
    try:
        u = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of numbers, got {values!r}") from exc
    if ndim == 1 and u.ndim == 0:
        u = u.reshape(1)
    if u.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {u.shape}{hint}")
    if not np.all(np.isfinite(u)):
        raise ValueError(f"{name} must be finite")
    return u


def _float_in(name: str, value, accept, expected: str) -> float:
    """``float(value)`` when it is finite and ``accept(value)``; else raise saying ``expected``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number {expected}, got {value!r}") from None
    if not np.isfinite(v) or not accept(v):
        raise ValueError(f"{name} must be finite and {expected}, got {value!r}")
    return v
