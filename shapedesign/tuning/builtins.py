"""A firmware's named shapers fitted to a spectrum the way its own calibration does.

The frequency scan and each release's rules are in :mod:`.calibration` (Klipper master's
reworked recommendation and ``max_vibrations``; the older rules of Klipper v0.13.0 and Kalico
main). The shapers themselves come from :func:`shapedesign.firmware.named` — what each firmware
executes for its named types — so RepRapFirmware's and Marlin's own formulas are fitted the
same way. For a named-only target, :func:`best_named` searches type, frequency *and*
damping_ratio (which the calibration never tunes) for the least vibrations at a smoothing bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..firmware import get_target
from .calibration import klipper_score, rules_for, scaled_figures, scan_frequencies, select
from .score import PrinterSpectrum, max_accel, smoothing, vibrations

__all__ = [
    "Fit",
    "LOWEST_FREQUENCY",
    "CALIBRATION_DAMPING",
    "calibrate",
    "fit_named",
    "named_scan",
    "recommend",
    "best_named",
]

#: Klipper's scan start per type (Hz); other firmwares' types start at the value of the
#: Klipper type with the same impulse count or 20 Hz.
LOWEST_FREQUENCY = {"zv": 21.0, "mzv": 23.0, "zvd": 29.0, "ei": 29.0, "2hump_ei": 39.0}
LOWEST_FREQUENCY["3hump_ei"] = 48.0
#: The calibration's default damping_ratio.
CALIBRATION_DAMPING = 0.1
# Relative agreement at which a type's shape counts as scaling exactly with 1 / frequency.
_SCALE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Fit:
    """A named shaper with its parameters and printer figures."""

    name: str
    frequency: float
    damping_ratio: float
    shaper: object
    vibrations: float
    smoothing: float
    params: tuple = ()

    @property
    def score(self) -> float:
        """Klipper's ranking score ``smoothing * (v^1.5 + 0.2 v + 0.01)``."""
        return float(klipper_score(self.vibrations, self.smoothing))

    @property
    def max_accel(self) -> float:
        """mm/s² at which the smoothing reaches 0.12 mm (scv 5 mm/s)."""
        return max_accel(self.shaper)


def _lowest(target, name) -> float:
    if name in LOWEST_FREQUENCY:
        return LOWEST_FREQUENCY[name]
    n = target.named_types[name].n_impulses
    by_count = {2: 21.0, 3: 23.0, 4: 39.0, 5: 48.0}
    return by_count.get(n, 20.0)


def _shape(target, name, frequency, damping_ratio, params):
    """The type's shaper by its formula, before any clock rounding (unit sum)."""
    nt = target.named_type(name)
    return nt.shaper(frequency, damping_ratio, clocked=False, **params).normalized()


def _scales_exactly(target, name, frequency, damping_ratio, shape, params) -> bool:
    """Whether the type's formula at ``frequency`` is ``shape`` with its times scaled."""
    other = _shape(target, name, frequency, damping_ratio, params)
    if other.n_impulses != shape.n_impulses:
        return False
    ratio = shape.times[-1] / other.times[-1] if other.times[-1] > 0 else 1.0
    return bool(
        np.allclose(other.amplitudes, shape.amplitudes, rtol=0, atol=_SCALE_TOLERANCE)
        and np.allclose(other.times * ratio, shape.times, rtol=_SCALE_TOLERANCE, atol=0)
    )


def named_scan(target, name, spectrum, frequencies, damping_ratio, scv=5.0, **params):
    """Vibrations and smoothing of a named type's formula at each of ``frequencies`` (Hz).

    One vectorised evaluation (:func:`.calibration.scaled_figures`) when the formula's times
    scale exactly with ``1 / frequency`` (checked at the middle and the end of the scan), else
    one shaper per frequency. A firmware clock's rounding (Marlin's 1 kHz) is left out: the
    scan ranks the formula, and :func:`fit_named` scores the executed shaper it picks.

    Parameters
    ----------
    target : shapedesign.firmware.Target
    name : str
        A named type of ``target``.
    spectrum : PrinterSpectrum
    frequencies : array_like, shape (m,)
        Hz (> 0).
    damping_ratio : float
        The type's damping parameter.
    scv : float
        Square-corner velocity, mm/s.
    **params : float
        Further parameters of the type (Klipper master's ``n``, ``t``, ``v_tol``).

    Returns
    -------
    vibrations, smoothing : ndarray, shape (m,)
    """
    f = np.asarray(frequencies, dtype=float)
    f0 = float(f[0])
    shape = _shape(target, name, f0, damping_ratio, params)
    if all(
        _scales_exactly(target, name, x, damping_ratio, shape, params)
        for x in {float(f[-1]), float(f[len(f) // 2])}
    ):
        return scaled_figures(shape, f0 / f, spectrum, scv)
    shapers = [_shape(target, name, x, damping_ratio, params) for x in f]
    return (
        np.array([vibrations(s, spectrum) for s in shapers]),
        np.array([smoothing(s, scv=scv) for s in shapers]),
    )


def _fit(target, name, frequency, damping_ratio, spectrum, scv, **params) -> Fit:
    shaper = target.named(name, frequency, damping_ratio, **params)
    return Fit(
        name,
        float(frequency),
        float(damping_ratio),
        shaper,
        vibrations(shaper, spectrum),
        smoothing(shaper, scv=scv),
        tuple(sorted(params.items())),
    )


def fit_named(
    target, name, spectrum: PrinterSpectrum, scv=5.0, max_smoothing=None, max_vibrations=None
) -> Fit:
    """One named type fitted by the release's calibration scan (:mod:`.calibration`).

    Parameters
    ----------
    target : str or shapedesign.firmware.Target
    name : str
        A named type of ``target``.
    spectrum : PrinterSpectrum
    scv : float
        Square-corner velocity, mm/s.
    max_smoothing : float, optional
        Stop the scan at the first frequency whose smoothing exceeds this (mm).
    max_vibrations : float, optional
        Klipper master's vibrations bound (a fraction); other releases ignore it.

    Returns
    -------
    Fit
        At the picked frequency, its figures those of the shaper the firmware executes.
    """
    t = get_target(target)
    freqs = scan_frequencies(_lowest(t, name))
    v, s = named_scan(t, name, spectrum, freqs, CALIBRATION_DAMPING, scv)
    i = select(v, s, rules_for(t), max_smoothing, max_vibrations)
    return _fit(t, name, freqs[i], CALIBRATION_DAMPING, spectrum, scv)


def calibrate(
    target, spectrum: PrinterSpectrum, scv=5.0, max_smoothing=None, max_vibrations=None
) -> list[Fit]:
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
    max_vibrations : float, optional
        Klipper master's vibrations bound (a fraction).

    Returns
    -------
    list of Fit
        In the calibration's order (what :func:`recommend` expects).
    """
    t = get_target(target)
    names = rules_for(t).types or tuple(t.named_types)
    return [
        fit_named(t, n, spectrum, scv, max_smoothing, max_vibrations)
        for n in names
        if n in t.named_types
    ]


def recommend(fits: list[Fit], target="klipper", max_vibrations=None) -> Fit:
    """The release's recommendation among ``fits`` (:mod:`.calibration`).

    A later fit replaces the pick when its score is 20 % lower, or — Klipper v0.13.0 and
    Kalico main — 5 % lower with 10 % less smoothing, or — Klipper master — lower with less
    than 1.15 times the smoothing. Master with ``max_vibrations`` recommends among the fits that
    meet it, when any does.

    Parameters
    ----------
    fits : list of Fit
        The fitted types, in the calibration's order (:func:`calibrate`).
    target : str or shapedesign.firmware.Target
        Whose rules.
    max_vibrations : float, optional
        Klipper master's vibrations bound (a fraction).

    Returns
    -------
    Fit
    """
    rules = rules_for(target)
    pool = fits
    if rules.max_vibrations and max_vibrations is not None:
        pool = [f for f in fits if f.vibrations <= max_vibrations] or fits
    best = None
    for fit in pool:
        if best is None or fit.score * 1.2 < best.score:
            best = fit
        elif rules.smoothing_ratio is not None:
            if fit.score < best.score and fit.smoothing < rules.smoothing_ratio * best.smoothing:
                best = fit
        elif fit.score * 1.05 < best.score and fit.smoothing * 1.1 < best.smoothing:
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


def _coarse_start(t, name, nt, spectrum, max_smoothing, scv):
    """The best (frequency, damping_ratio) of a 0.5 Hz x 0.025 scan within the bound, or None."""
    z_lo, z_hi = nt.damping_range
    dampings = np.arange(max(z_lo, 0.0), min(z_hi, 0.3) + 1e-9, 0.025).clip(z_lo, z_hi)
    freqs = np.arange(max(_lowest(t, name) - 10.0, nt.frequency_range[0], 1.0), 151.0, 0.5)
    best = None
    for z in dampings:
        if nt.check(float(freqs[0]), float(z)):
            continue
        v, s = named_scan(t, name, spectrum, freqs, float(z), scv)
        v = np.where(s <= max_smoothing, v, np.inf)
        i = int(np.argmin(v))
        if np.isfinite(v[i]) and (best is None or v[i] < best[0]):
            best = (float(v[i]), float(freqs[i]), float(z))
    return best


def best_named(target, spectrum: PrinterSpectrum, max_smoothing: float, scv=5.0) -> Fit | None:
    """The named shaper (type, frequency, damping_ratio) of least vibrations at a smoothing bound.

    A vectorised scan (0.5 Hz, damping_ratio in steps of 0.025 within what the type accepts,
    up to 0.3) finds the best point of each type; Nelder-Mead then refines it, and only refined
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
        start = _coarse_start(t, name, nt, spectrum, max_smoothing, scv)
        if start is None:
            continue
        first = _fit(t, name, start[1], start[2], spectrum, scv)
        res = minimize(
            _penalised(t, name, spectrum, scv, max_smoothing),
            [first.frequency, first.damping_ratio],
            method="Nelder-Mead",
            options={"xatol": 1e-3, "fatol": 1e-7, "maxiter": 120},
        )
        refined = first
        if not nt.check(*res.x):
            fit = _fit(t, name, res.x[0], res.x[1], spectrum, scv)
            if fit.smoothing <= max_smoothing and fit.vibrations < first.vibrations:
                refined = fit
        if refined.smoothing <= max_smoothing and (
            best is None or refined.vibrations < best.vibrations
        ):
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
