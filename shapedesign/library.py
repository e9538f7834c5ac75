"""Closed-form input shapers: one pure function each, one registry.

Frequencies in Hz, damping as the ratio ``damping_ratio``; every function returns a
:class:`~shapedesign.shaper.Shaper`. Reference values: ``shared/reference/closed_forms.md``.
"""

from __future__ import annotations

from math import comb

import numpy as np

from .sensitivity import check_damping_ratio, check_frequency
from .shaper import Shaper

__all__ = ["zv", "zvd", "zvdd", "zvdn", "get_shaper", "SHAPERS"]


def _mode(frequency, damping_ratio):
    """Return (K, damped period T_d) for a mode; validates both arguments."""
    f = float(check_frequency(frequency))
    z = float(check_damping_ratio(damping_ratio))
    root = np.sqrt(1.0 - z * z)
    return float(np.exp(-z * np.pi / root)), 1.0 / (f * root)


def zvdn(n: int, frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZV shaper with ``n`` zero derivatives, ZVD^n (Singer & Seering 1990; Singhose Eq. 9.4-9.6).

    ``A_i = C(n+1, i) K^i / (1+K)^{n+1}``, ``t_i = i T_d / 2``, ``i = 0..n+1``.
    """
    if int(n) != n or n < 0:
        raise ValueError(f"n must be an integer >= 0, got {n!r}")
    n = int(n)
    k, td = _mode(frequency, damping_ratio)
    i = np.arange(n + 2)
    amps = np.array([comb(n + 1, j) * k**j for j in i]) / (1.0 + k) ** (n + 1)
    names = {0: "ZV", 1: "ZVD", 2: "ZVDD"}
    return Shaper(amps, i * td / 2.0, name=names.get(n, f"ZVD{n}"))


def zv(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration shaper (Smith 1957; Singhose Eq. 9.4)."""
    return zvdn(0, frequency, damping_ratio)


def zvd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration-and-derivative shaper (Singer & Seering 1990)."""
    return zvdn(1, frequency, damping_ratio)


def zvdd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZVDD: zero vibration and two zero derivatives (Singer & Seering 1990)."""
    return zvdn(2, frequency, damping_ratio)


SHAPERS = {"zv": zv, "zvd": zvd, "zvdd": zvdd, "zvdn": zvdn}


def get_shaper(name: str, **params) -> Shaper:
    """Library shaper by name; the error lists the valid names."""
    try:
        fn = SHAPERS[name.lower()]
    except KeyError:
        raise ValueError(
            f"unknown shaper {name!r}; valid names: {', '.join(sorted(SHAPERS))}"
        ) from None
    return fn(**params)
