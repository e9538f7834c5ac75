"""Argument checks shared by the feedforward modules: each raises ``ValueError`` naming the
argument, so a bad call fails at the boundary instead of deep inside a simulation."""

from __future__ import annotations

import numbers

import numpy as np


def real(name: str, value, *, minimum: float | None = None, strict: bool = False) -> float:
    """``value`` as a finite float, optionally ``>= minimum`` (``> minimum`` if ``strict``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if minimum is not None:
        if strict and v <= minimum:
            raise ValueError(f"{name} must be > {minimum}, got {value!r}")
        if not strict and v < minimum:
            raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return v


def positive(name: str, value) -> float:
    """``value`` as a finite float ``> 0``."""
    return real(name, value, minimum=0.0, strict=True)


def nonnegative(name: str, value) -> float:
    """``value`` as a finite float ``>= 0``."""
    return real(name, value, minimum=0.0)


def count(name: str, value, *, minimum: int = 0) -> int:
    """``value`` as an int ``>= minimum`` (integral floats such as ``2.0`` are accepted)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if float(value) != int(value):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return v


def vector(name: str, values, *, min_size: int = 1) -> np.ndarray:
    """``values`` as a finite one-dimensional float array with at least ``min_size`` entries."""
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if arr.size < min_size:
        raise ValueError(f"{name} must have at least {min_size} entries, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.isfinite(arr)))
        raise ValueError(f"{name} must be finite, got {arr[bad]!r} at index {bad}")
    return arr
