"""How printer firmware scores a shaper against a measured spectrum.

Klipper's calibration (``klippy/extras/shaper_calibrate.py``, Klipper3d/klipper, releases
v0.12 and later; the same in Kalico) judges a shaper by three figures, restated in
``shared/data/resonances/README.md`` and implemented here once:

* **vibrations** — the fraction of the spectrum's power above a threshold that the shaper
  lets through, at the worst of a few damping ratios;
* **smoothing** — how far the shaped path strays at a 90 or 180 degree corner, at 5000 mm/s²
  with the square-corner velocity ``scv`` (mm/s);
* **max_accel** — the largest acceleration at which that smoothing stays at or below 0.12.

The residual vibration ``V`` itself comes from :mod:`shapedesign.sensitivity` (the one copy of
the formula); this module adds only the printer's weighting and the smoothing geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..sensitivity import NUMPY, mode_rates, residual_vibration, squared_vibration

__all__ = [
    "TEST_DAMPING_RATIOS",
    "SMOOTHING_ACCEL",
    "TARGET_SMOOTHING",
    "MAX_FREQUENCY",
    "REDUCTION",
    "PrinterSpectrum",
    "calibration_psd",
    "vibrations",
    "vibration_curve",
    "smoothing",
    "smoothing_rows",
    "scaled_vibrations",
    "scaled_smoothing",
    "max_accel",
]

#: Damping ratios a shaper is scored at; the worst counts (the printer's damping is unknown).
TEST_DAMPING_RATIOS = (0.075, 0.1, 0.15)
#: Acceleration (mm/s²) at which smoothing is measured.
SMOOTHING_ACCEL = 5000.0
#: Smoothing (mm) that defines ``max_accel``.
TARGET_SMOOTHING = 0.12
#: Highest spectrum bin (Hz) the score looks at.
MAX_FREQUENCY = 200.0
#: A shaper reduces vibration at most this many times: power below ``max / REDUCTION`` is ignored.
REDUCTION = 20.0
# Below 2 * 5 Hz Klipper rolls the spectrum off (accelerometer drift, not resonance).
_ROLL_OFF = 10.0


def calibration_psd(frequencies, psd, divided: bool = False) -> np.ndarray:
    """The spectrum as the calibration weighs it: divided by ``f + 0.1`` and rolled off below 10 Hz.

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        Bin frequencies in Hz (>= 0).
    psd : array_like, shape (n,)
        Power spectral density, (mm/s²)²/Hz.
    divided : bool
        The PSD was already divided and rolled off (Klipper's ``calibration_data_*.csv``).

    Returns
    -------
    ndarray, shape (n,)
    """
    f = np.asarray(frequencies, dtype=float)
    p = np.array(psd, dtype=float)
    if divided:
        return p
    p = p / (f + 0.1)
    low = f < _ROLL_OFF
    p[low] *= np.exp(1.0 - (_ROLL_OFF / (f[low] + 0.1)) ** 2)
    return p


@dataclass(frozen=True)
class PrinterSpectrum:
    """A spectrum ready for scoring: bins up to :data:`MAX_FREQUENCY` and their weights.

    Attributes
    ----------
    frequencies : ndarray, shape (n,)
        Bin frequencies in Hz.
    weights : ndarray, shape (n,)
        Calibration PSD of each bin (:func:`calibration_psd`).
    damping_ratios : tuple of float
        Damping ratios the score takes the worst over.
    """

    frequencies: np.ndarray
    weights: np.ndarray
    damping_ratios: tuple = TEST_DAMPING_RATIOS

    @classmethod
    def from_psd(cls, frequencies, psd, divided=False, damping_ratios=TEST_DAMPING_RATIOS):
        """Build from a raw (or, with ``divided``, an already divided) PSD."""
        f = np.asarray(frequencies, dtype=float)
        keep = f <= MAX_FREQUENCY
        p = calibration_psd(f, psd, divided)[keep]
        return cls(f[keep], p, tuple(float(z) for z in damping_ratios))

    @property
    def threshold(self) -> float:
        """Power ignored in every bin: ``max(weights) / 20``."""
        return float(self.weights.max()) / REDUCTION

    @property
    def excess(self) -> np.ndarray:
        """``max(weights - threshold, 0)``: what an unshaped move leaves in each bin."""
        return np.maximum(self.weights - self.threshold, 0.0)


def vibration_curve(shaper, frequencies, damping_ratios=TEST_DAMPING_RATIOS) -> np.ndarray:
    """Worst ``V`` over the damping ratios at each frequency, for the normalised shaper.

    A bin at 0 Hz passes everything (``V = 1``); the sensitivity function needs ``f > 0``.

    Parameters
    ----------
    shaper : Shaper
        Normalised to unit sum first.
    frequencies : array_like, shape (n,)
        Hz (0 allowed).
    damping_ratios : sequence of float
        The plant damping ratios the worst is taken over (default: the calibration's test
        ratios 0.075, 0.1 and 0.15).

    Returns
    -------
    ndarray, shape (len(frequencies),)
    """
    f = np.asarray(frequencies, dtype=float)
    out = np.ones(f.shape)
    pos = f > 0
    z = np.asarray(damping_ratios, dtype=float)[:, None]
    unit = shaper.normalized()
    out[pos] = np.max(residual_vibration(unit, f[pos][None, :], z), axis=0)
    return out


def vibrations(shaper, spectrum: PrinterSpectrum) -> float:
    """The fraction of the spectrum's excess power the shaper leaves, worst over damping.

    ``max_z sum_k max(V(f_k, z) p_k - thr, 0) / sum_k max(p_k - thr, 0)`` with
    ``thr = max(p) / 20``, ``V`` of the shaper normalised to unit sum.

    Parameters
    ----------
    shaper : Shaper
    spectrum : PrinterSpectrum

    Returns
    -------
    float
        0.05 means 5 % of the vibration left.
    """
    return float(scaled_vibrations(shaper, [1.0], spectrum)[0])


def smoothing_rows(times, centroid, accel=SMOOTHING_ACCEL, scv=5.0):
    """Rows ``(r90, r180)`` with ``smoothing = max(r90 @ A, r180 @ A)`` for unit-sum ``A``.

    Exact for any amplitudes whose weighted mean time is ``centroid``: the offset of a 90°
    corner, ``sqrt(2) sum_{d_i >= 0} A_i (scv + accel/2 d_i) d_i``, and of a 180° turn,
    ``sum A_i accel/2 d_i^2``, with ``d_i = t_i - centroid``. With the centroid fixed both are
    linear in the amplitudes — what makes the design a cone program.

    Parameters
    ----------
    times : array_like, shape (n,)
        Impulse times, s.
    centroid : float
        The amplitude-weighted mean time, s.
    accel : float
        Acceleration in mm/s² (the calibration uses 5000).
    scv : float
        Square-corner velocity in mm/s.

    Returns
    -------
    r90, r180 : ndarray, shape (n,)
        In mm per unit amplitude.
    """
    d = np.asarray(times, dtype=float) - float(centroid)
    half = 0.5 * accel
    r90 = np.where(d >= 0, np.sqrt(2.0) * (scv + half * d) * d, 0.0)
    return r90, half * d * d


def smoothing(shaper, accel=SMOOTHING_ACCEL, scv=5.0) -> float:
    """Klipper's smoothing of a shaper in mm (larger of the 90° and 180° corner offsets).

    Parameters
    ----------
    shaper : Shaper
        Normalised to unit sum first.
    accel : float
        Acceleration in mm/s² (the calibration uses 5000).
    scv : float
        Square-corner velocity in mm/s (Klipper's default 5).

    Returns
    -------
    float
        mm.
    """
    return float(scaled_smoothing(shaper, [1.0], scv, accel)[0])


def scaled_smoothing(shaper, scales, scv=5.0, accel=SMOOTHING_ACCEL) -> np.ndarray:
    """:func:`smoothing` of ``shaper`` with its times scaled by each of ``scales`` (mm).

    The one evaluation of the smoothing (``smoothing`` is its ``scales = [1]``): the rows of
    :func:`smoothing_rows` scale as ``s`` (the scv term) and ``s^2``.

    Parameters
    ----------
    shaper : Shaper
        The shape (normalised to unit sum here).
    scales : array_like, shape (m,)
        Time scale factors (> 0).
    scv : float
        Square-corner velocity, mm/s.
    accel : float
        Acceleration in mm/s² (the calibration uses 5000).
    """
    unit = shaper.normalized()
    a, t = unit.amplitudes, unit.times
    s = np.asarray(scales, dtype=float)
    d = t - float(a @ t)
    ahead = d >= 0
    half = 0.5 * accel
    lead, spread = a[ahead] @ d[ahead], a[ahead] @ d[ahead] ** 2
    r90 = np.sqrt(2.0) * (scv * s * lead + half * s * s * spread)
    return np.maximum(r90, half * s * s * (a @ d**2))


def scaled_vibrations(shaper, scales, spectrum: PrinterSpectrum) -> np.ndarray:
    """:func:`vibrations` of ``shaper`` with its times scaled by each of ``scales``.

    The one evaluation of the score (``vibrations`` is its ``scales = [1]``): ``V`` of the
    scaled shaper at ``f_k`` is ``V`` of the shaper at ``s f_k``, so a whole frequency scan of a
    named type is one call of :func:`shapedesign.sensitivity.squared_vibration`.

    Parameters
    ----------
    shaper : Shaper
        The shape (normalised to unit sum here).
    scales : array_like, shape (m,)
        Time scale factors (> 0).
    spectrum : PrinterSpectrum
    """
    unit = shaper.normalized()
    a, t = unit.amplitudes, unit.times
    s = np.asarray(scales, dtype=float)
    f, p, thr = spectrum.frequencies, spectrum.weights, spectrum.threshold
    # V <= sum |A| = 1 for a positive shaper: bins at or under the threshold leave nothing.
    pos = (f > 0) & ((p > thr) | bool(np.any(a < 0)))
    rest = np.maximum(p[f <= 0] - thr, 0.0).sum()
    worst = np.zeros(s.size)
    for z in spectrum.damping_ratios:
        rate, omega_d = mode_rates(s[:, None] * f[pos][None, :], z)
        v2 = squared_vibration(a, t, rate, omega_d, t[-1], NUMPY)
        left = np.maximum(np.sqrt(np.maximum(v2, 0.0)) * p[pos] - thr, 0.0).sum(axis=1)
        worst = np.maximum(worst, left + rest)
    return worst / spectrum.excess.sum()


def max_accel(shaper, scv=5.0, target=TARGET_SMOOTHING) -> float:
    """Largest acceleration (mm/s²) at which the smoothing stays at or below ``target`` mm.

    Smoothing increases with acceleration, so a root bracket is searched then bisected.

    Parameters
    ----------
    shaper : Shaper
        Normalised to unit sum first.
    scv : float
        Square-corner velocity in mm/s.
    target : float
        Smoothing allowed, mm (the calibration's 0.12).

    Returns
    -------
    float
        mm/s²: 0 when even a tiny acceleration exceeds ``target``, ``inf`` when none does.
    """

    def excess(accel):
        return smoothing(shaper, accel, scv) - target

    if excess(1e-9) > 0:
        return 0.0
    hi = 1000.0
    while excess(hi) <= 0:
        hi *= 2.0
        if hi > 1e9:
            return float("inf")
    return float(brentq(excess, 0.0, hi, xtol=1e-6))
