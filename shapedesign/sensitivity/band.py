"""Insensitivity, the insensitive band, sensitivity curves and surfaces (seed Fig. 9.13-9.14)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from ..core.validation import check_damping_ratio, check_frequency
from .vibration import impulses, residual_vibration

if TYPE_CHECKING:  # pragma: no cover
    from ..shaper import Shaper

__all__ = ["insensitivity", "insensitive_band", "sensitivity_curve", "sensitivity_surface"]


def _band_edge(v, frequency, damping_ratio, limit, direction, max_ratio, steps):
    """Frequency (Hz) where ``v`` first exceeds ``limit`` moving away from ``frequency``."""
    if direction > 0:
        grid = frequency * np.linspace(1.0, max_ratio, steps)
    else:
        grid = frequency * np.linspace(1.0, 1.0 / max_ratio, steps)
    values = v(grid) - limit
    above = np.nonzero(values > 0)[0]
    if above.size == 0:
        return float(grid[-1])
    k = int(above[0])
    return float(brentq(lambda x: float(v(x)) - limit, grid[k - 1], grid[k], xtol=1e-12))


def insensitive_band(
    shaper: Shaper,
    frequency: float,
    damping_ratio: float = 0.0,
    tolerance: float = 0.05,
    slack: float = 1e-6,
    max_ratio: float = 4.0,
):
    """Contiguous band around ``frequency`` on which ``V <= tolerance``.

    Parameters
    ----------
    shaper : Shaper
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Damping ratio at which the band is measured.
    tolerance : float
        Vibration limit ``Vtol``.
    slack : float
        Relative slack on ``tolerance``: optimal shapers touch it exactly (design.md §1).
    max_ratio : float
        Search ``[frequency / max_ratio, frequency * max_ratio]``.

    Returns
    -------
    (low, high) : tuple of float
        Band edges in Hz, or ``(frequency, frequency)`` when ``V(frequency) > tolerance``.
    """
    f0 = float(check_frequency(frequency))
    check_damping_ratio(damping_ratio)
    if not np.isfinite(tolerance) or tolerance <= 0:
        raise ValueError(f"tolerance must be finite and > 0, got {tolerance!r}")
    limit = tolerance * (1.0 + slack)

    def v(f):
        return residual_vibration(shaper, f, damping_ratio)

    if v(f0) > limit:
        return f0, f0
    # Resolve features of the sensitivity curve: sample finer than a tenth of the period of
    # its fastest oscillation in frequency (1 / duration).
    span = f0 * (max_ratio - 1.0)
    duration = float(impulses(shaper)[1].max())
    steps = int(np.clip(10 * span * max(duration, 1.0 / f0), 2000, 200_000))
    low = _band_edge(v, f0, damping_ratio, limit, -1, max_ratio, steps)
    high = _band_edge(v, f0, damping_ratio, limit, +1, max_ratio, steps)
    return low, high


def insensitivity(
    shaper: Shaper,
    frequency: float,
    damping_ratio: float = 0.0,
    tolerance: float = 0.05,
    slack: float = 1e-6,
) -> float:
    """Insensitivity ``I(Vtol)``: width of the band ``V <= tolerance`` over the design frequency.

    ZVD has about 0.287 and EI about 0.399 at 5 %, undamped (Singhose, Seering & Singer 1994).

    Parameters
    ----------
    shaper : Shaper
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
    tolerance : float
        ``Vtol``, e.g. 0.05.
    slack : float
        Relative slack on ``tolerance`` (default 1e-6).

    Returns
    -------
    float
        Dimensionless width; 0 when ``V`` already exceeds the tolerance at ``frequency``.
    """
    low, high = insensitive_band(shaper, frequency, damping_ratio, tolerance, slack)
    return (high - low) / float(frequency)


def sensitivity_curve(shaper: Shaper, frequencies, damping_ratio=0.0):
    """Sensitivity curve data (seed Fig. 9.13): ``(frequencies, V)``, both shape (n,).

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    frequencies : array_like, shape (n,)
        Hz.
    damping_ratio : float
        Damping ratio of the curve.
    """
    f = check_frequency(frequencies).ravel()
    return f, np.atleast_1d(residual_vibration(shaper, f, damping_ratio))


def sensitivity_surface(shaper: Shaper, frequencies, damping_ratios):
    """Sensitivity surface data (seed Fig. 9.14).

    Parameters
    ----------
    frequencies : array_like, shape (n_f,)
        Hz.
    damping_ratios : array_like, shape (n_z,)
    shaper : Shaper
        The impulses (amplitudes, times in seconds).

    Returns
    -------
    frequencies : ndarray, shape (n_f,)
    damping_ratios : ndarray, shape (n_z,)
    vibration : ndarray, shape (n_z, n_f)
        ``V`` at each (damping ratio, frequency) pair.
    """
    f = check_frequency(frequencies).ravel()
    z = check_damping_ratio(damping_ratios).ravel()
    return f, z, residual_vibration(shaper, f[None, :], z[:, None])
