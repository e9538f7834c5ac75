"""A firmware's named shapers fitted to a spectrum the way its own calibration does.

Klipper's ``SHAPER_CALIBRATE`` / ``calibrate_shaper.py`` (Klipper3d/klipper v0.12,
``klippy/extras/shaper_calibrate.py``; Kalico keeps it), restated:

* for each autotuned type, frequencies from the type's lowest (:data:`LOWEST_FREQUENCY`) to
  150 Hz in 0.2 Hz steps are scored at damping_ratio 0.1, from the highest down; with a
  smoothing bound the scan stops at the first frequency that exceeds it;
* the frequency of least vibrations is the best; the pick is then the lowest-score frequency
  whose vibrations stay below 1.1 times the best, the score being
  ``smoothing * (v^1.5 + 0.2 v + 0.01)``;
* across types, a later type replaces the recommendation when its score is 20 % lower, or
  5 % lower with 10 % less smoothing.

The shapers themselves come from :func:`shapedesign.firmware.named` — what each firmware
executes for its named types — so RepRapFirmware's and Marlin's own formulas are fitted the
same way. For a named-only target, :func:`best_named` searches type, frequency *and*
damping_ratio (which the calibration never tunes) for the least vibrations at a smoothing bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..firmware import get_target
from .score import PrinterSpectrum, max_accel, smoothing, vibrations

__all__ = [
    "Fit",
    "LOWEST_FREQUENCY",
    "CALIBRATION_TYPES",
    "calibrate",
    "fit_named",
    "recommend",
    "best_named",
]

#: Klipper's scan start per type (Hz); other firmwares' types start at the value of the
#: Klipper type with the same impulse count or 20 Hz.
LOWEST_FREQUENCY = {"zv": 21.0, "mzv": 23.0, "zvd": 29.0, "ei": 29.0, "2hump_ei": 39.0}
LOWEST_FREQUENCY["3hump_ei"] = 48.0
_HIGHEST_FREQUENCY = 150.0
_STEP = 0.2
#: The calibration's default damping_ratio.
CALIBRATION_DAMPING = 0.1
#: Types the calibration tries, by target (others: every named type of the target).
CALIBRATION_TYPES = {
    "klipper": ("zv", "mzv", "ei", "2hump_ei", "3hump_ei"),
    "kalico": ("zv", "mzv", "ei", "2hump_ei", "3hump_ei"),
}


@dataclass(frozen=True)
class Fit:
    """A named shaper with its parameters and printer figures."""

    name: str
    frequency: float
    damping_ratio: float
    shaper: object
    vibrations: float
    smoothing: float

    @property
    def score(self) -> float:
        """Klipper's ranking score ``smoothing * (v^1.5 + 0.2 v + 0.01)``."""
        v = self.vibrations
        return self.smoothing * (v**1.5 + 0.2 * v + 0.01)


def _lowest(target, name) -> float:
    if name in LOWEST_FREQUENCY:
        return LOWEST_FREQUENCY[name]
    n = target.named_types[name].n_impulses
    by_count = {2: 21.0, 3: 23.0, 4: 39.0, 5: 48.0}
    return by_count.get(n, 20.0)


def _fit(target, name, frequency, damping_ratio, spectrum, scv) -> Fit:
    shaper = target.named(name, frequency, damping_ratio)
    return Fit(
        name,
        float(frequency),
        float(damping_ratio),
        shaper,
        vibrations(shaper, spectrum),
        smoothing(shaper, scv=scv),
    )


def fit_named(target, name, spectrum: PrinterSpectrum, scv=5.0, max_smoothing=None) -> Fit:
    """One named type fitted by the calibration's frequency scan (module notes).

    Parameters
    ----------
    target : shapedesign.firmware.Target
    name : str
        A named type of ``target``.
    spectrum : PrinterSpectrum
    scv : float
        Square-corner velocity, mm/s.
    max_smoothing : float, optional
        Stop the scan at the first frequency whose smoothing exceeds this (mm).

    Returns
    -------
    Fit
    """
    freqs = np.arange(_lowest(target, name), _HIGHEST_FREQUENCY, _STEP)[::-1]
    best, results = None, []
    for f in freqs:
        fit = _fit(target, name, f, CALIBRATION_DAMPING, spectrum, scv)
        if max_smoothing and fit.smoothing > max_smoothing and best is not None:
            return best
        results.append(fit)
        if best is None or fit.vibrations < best.vibrations:
            best = fit
    selected = best
    for fit in results[::-1]:
        if fit.vibrations < best.vibrations * 1.1 and fit.score < selected.score:
            selected = fit
    return selected


def calibrate(target, spectrum: PrinterSpectrum, scv=5.0, max_smoothing=None) -> list[Fit]:
    """Every type the target's calibration tries, fitted (:func:`fit_named`).

    Parameters
    ----------
    target : str or shapedesign.firmware.Target
        The firmware, by name or as its target.
    spectrum : PrinterSpectrum
        The measured spectrum the fits are scored against.
    scv : float
        Square-corner velocity, mm/s.
    max_smoothing : float, optional
        Smoothing bound of each type's frequency scan, mm (see :func:`fit_named`).

    Returns
    -------
    list of Fit
        In the calibration's order (what :func:`recommend` expects).
    """
    t = get_target(target)
    names = CALIBRATION_TYPES.get(t.name, tuple(t.named_types))
    return [fit_named(t, n, spectrum, scv, max_smoothing) for n in names if n in t.named_types]


def recommend(fits: list[Fit]) -> Fit:
    """The calibration's recommendation among ``fits``.

    A later fit replaces the pick when its score is 20 % lower, or 5 % lower with 10 % less
    smoothing (Klipper's rule).

    Parameters
    ----------
    fits : list of Fit
        The fitted types, in the calibration's order (:func:`calibrate`).

    Returns
    -------
    Fit
    """
    best = None
    for fit in fits:
        if (
            best is None
            or fit.score * 1.2 < best.score
            or (fit.score * 1.05 < best.score and fit.smoothing * 1.1 < best.smoothing)
        ):
            best = fit
    return best


def _penalised(target, name, spectrum, scv, max_smoothing):
    nt = target.named_types[name]

    def cost(x):
        f, z = float(x[0]), float(x[1])
        if nt.check(f, z):
            return 10.0
        fit = _fit(target, name, f, z, spectrum, scv)
        return fit.vibrations + 10.0 * max(fit.smoothing - max_smoothing, 0.0) / max_smoothing

    return cost


def best_named(target, spectrum: PrinterSpectrum, max_smoothing: float, scv=5.0) -> Fit | None:
    """The named shaper (type, frequency, damping_ratio) of least vibrations at a smoothing bound.

    A coarse scan (2 Hz, damping_ratio in steps of 0.05 within what the type accepts, up to
    0.3) finds the best point of each type; Nelder-Mead then refines it, and only refined
    points that meet the bound count.

    Parameters
    ----------
    target : str or shapedesign.firmware.Target
        The firmware, by name or as its target; its named types are searched.
    spectrum : PrinterSpectrum
        The measured spectrum the shapers are scored against.
    max_smoothing : float
        Smoothing bound, mm.
    scv : float
        Square-corner velocity, mm/s.

    Returns
    -------
    Fit or None
        ``None`` when no named shaper of the target meets ``max_smoothing``.
    """
    t = get_target(target)
    best = None
    for name, nt in t.named_types.items():
        z_lo, z_hi = nt.damping_range
        dampings = np.arange(max(z_lo, 0.0), min(z_hi, 0.3) + 1e-9, 0.05).clip(z_lo, z_hi)
        freqs = np.arange(max(_lowest(t, name) - 10.0, nt.frequency_range[0]), 151.0, 2.0)
        start = None
        for z in dampings:
            for f in freqs:
                fit = _fit(t, name, f, z, spectrum, scv)
                if fit.smoothing <= max_smoothing and (
                    start is None or fit.vibrations < start.vibrations
                ):
                    start = fit
        if start is None:
            continue
        res = minimize(
            _penalised(t, name, spectrum, scv, max_smoothing),
            [start.frequency, start.damping_ratio],
            method="Nelder-Mead",
            options={"xatol": 1e-3, "fatol": 1e-7, "maxiter": 200},
        )
        refined = start
        if not nt.check(*res.x):
            fit = _fit(t, name, res.x[0], res.x[1], spectrum, scv)
            if fit.smoothing <= max_smoothing and fit.vibrations < start.vibrations:
                refined = fit
        if best is None or refined.vibrations < best.vibrations:
            best = refined
    return best


def figures(shaper, spectrum: PrinterSpectrum, scv=5.0) -> dict:
    """``vibrations``, ``smoothing``, ``max_accel`` and ``impulses`` of a shaper."""
    return {
        "vibrations": vibrations(shaper, spectrum),
        "smoothing": smoothing(shaper, scv=scv),
        "max_accel": max_accel(shaper, scv=scv),
        "impulses": int(shaper.n_impulses),
    }
