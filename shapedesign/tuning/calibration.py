"""Each firmware release's calibration rules, and the frequency scan they run, vectorised.

``calibrate_shaper.py`` (and ``SHAPER_CALIBRATE``) of each release fits every autotuned type by
a scan of frequencies at damping_ratio 0.1 and then recommends one type. The scan is the same in
every Klipper-family release (the types' lowest frequencies 21/23/29/29/39/48 Hz to 150 Hz in
0.2 Hz steps, highest first, scored by :func:`.score.vibrations` and :func:`.score.smoothing`;
with a smoothing bound the scan stops at the first frequency over it and keeps the frequency of
least vibrations so far). What differs between releases (``shared/reference/
firmware_conformance.md``, *Calibration*):

* **within a type** — the pick is the least Klipper score ``smoothing (v^1.5 + 0.2 v + 0.01)``
  among frequencies whose vibrations stay under a limit: ``1.1 v_best`` in Klipper v0.13.0
  and Kalico main, ``1.1 v_best + 0.0005`` in Klipper master 84104bbb. With master's
  ``max_vibrations`` and a type that cannot reach it, the pick is the least smoothing under
  the limit instead;
* **across types** — a later type replaces the recommendation when its score is 20 % lower,
  or (v0.13.0, Kalico main) 5 % lower with 10 % less smoothing, or (master) lower at under
  1.15 times the smoothing. With ``max_vibrations``, master recommends among the types that
  meet it when any does.

Master's rules here are restated from its output on the four shipped measurements (the
conformance data's ``calibrate`` block, which :mod:`tests.test_tune_calibration` pins): every
fitted frequency and every recommendation of the three runs (default, ``-s 0.1``, ``-v 5``)
is reproduced. Kalico bleeding-edge-v2 calibrates by a different method (a velocity-based
score, smoothers) whose numbers are not Klipper's; it is scored here by Klipper master's method,
as is every firmware without a calibration of its own (RepRapFirmware, Marlin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .score import PrinterSpectrum, scaled_smoothing, scaled_vibrations

__all__ = [
    "Rules",
    "RULES",
    "MASTER",
    "LEGACY",
    "rules_for",
    "scan_frequencies",
    "scaled_figures",
    "select",
    "klipper_score",
]

#: Highest frequency of the scan (Hz, exclusive) and its step.
HIGHEST_FREQUENCY = 150.0
STEP = 0.2


@dataclass(frozen=True)
class Rules:
    """One release's calibration rules (module notes).

    Attributes
    ----------
    release : str
        The release the rules are those of.
    types : tuple of str or None
        Types it autotunes, in its order (``None``: every named type of the target).
    vibration_ratio, vibration_offset : float
        A frequency is a candidate when its vibrations are below
        ``ratio * v_best + offset``.
    smoothing_ratio : float or None
        Master's clause: a later type with a lower score replaces the pick when its smoothing
        is below this times the pick's (``None``: the older 5 % / 10 % clause).
    max_vibrations : bool
        The release takes a ``max_vibrations`` bound.
    note : str
        What the rules stand for, when they are not the release's own calibration.
    """

    release: str
    types: tuple | None = ("zv", "mzv", "ei", "2hump_ei", "3hump_ei")
    vibration_ratio: float = 1.1
    vibration_offset: float = 0.0
    smoothing_ratio: float | None = None
    max_vibrations: bool = False
    note: str = ""


#: Klipper master 84104bbb (2026-08-07): reworked recommendation (2025-11), max_vibrations.
MASTER = Rules(
    release="Klipper master 84104bbb",
    vibration_offset=5e-4,
    smoothing_ratio=1.15,
    max_vibrations=True,
)
#: Klipper v0.13.0 and Kalico main: the older rules (identical numbers on every shipped file).
LEGACY = Rules(release="Klipper v0.13.0 / Kalico main")

#: Rules by target name; any other target is scored by Klipper master's method.
RULES = {
    "klipper": MASTER,
    "klipper-0.13": LEGACY,
    "kalico": LEGACY,
    "kalico-bleeding-edge": Rules(
        release="Klipper master 84104bbb (for comparison)",
        types=("mzv", "ei", "2hump_ei"),
        vibration_offset=5e-4,
        smoothing_ratio=1.15,
        max_vibrations=True,
        note="Kalico bleeding-edge-v2 calibrates by a different method (a velocity-based "
        "score and smoothers); its named types are scored by Klipper master's method",
    ),
}


def rules_for(target) -> Rules:
    """The calibration rules of ``target`` (a target or its name).

    Parameters
    ----------
    target : str or shapedesign.firmware.Target

    Returns
    -------
    Rules
        The release's own, or Klipper master's method with every named type for a firmware
        without a calibration of its own (its ``note`` says so).
    """
    name = getattr(target, "name", target)
    if name in RULES:
        return RULES[name]
    return Rules(
        release="Klipper master 84104bbb (for comparison)",
        types=None,
        vibration_offset=MASTER.vibration_offset,
        smoothing_ratio=MASTER.smoothing_ratio,
        max_vibrations=True,
        note=f"{name} has no calibration of its own; its named types are fitted by Klipper "
        "master's method",
    )


def scan_frequencies(lowest: float) -> np.ndarray:
    """The calibration's scan, highest first: ``arange(lowest, 150, 0.2)[::-1]`` (Hz).

    Parameters
    ----------
    lowest : float
        The type's lowest frequency, Hz (21, 23, 29, 29, 39, 48 for Klipper's types).
    """
    return np.arange(lowest, HIGHEST_FREQUENCY, STEP)[::-1]


def klipper_score(vibrations, smoothing):
    """Klipper's ranking score ``smoothing * (v^1.5 + 0.2 v + 0.01)`` (mm).

    Parameters
    ----------
    vibrations : array_like
        Fractions of the vibration left.
    smoothing : array_like
        mm.
    """
    v = np.asarray(vibrations, dtype=float)
    return np.asarray(smoothing, dtype=float) * (v**1.5 + 0.2 * v + 0.01)


def scaled_figures(shaper, scales, spectrum: PrinterSpectrum, scv=5.0):
    """Vibrations and smoothing of ``shaper`` with its times multiplied by each of ``scales``.

    A named type at frequency ``f`` is its shape at ``f0`` with the times scaled by ``f0 / f``
    (every closed form's times are a damping-dependent multiple of ``1 / f``), and ``V`` of the
    scaled shaper at ``f_k`` is ``V`` of the shape at ``s f_k``; so one vectorised evaluation
    of :func:`shapedesign.sensitivity.squared_vibration` scores a whole frequency scan. The
    smoothing rows of :func:`.score.smoothing_rows` scale as ``s`` (the scv term) and ``s^2``.

    Parameters
    ----------
    shaper : Shaper
        The shape (normalised to unit sum here).
    scales : array_like, shape (m,)
        Time scale factors (> 0).
    spectrum : PrinterSpectrum
    scv : float
        Square-corner velocity, mm/s.

    Returns
    -------
    vibrations, smoothing : ndarray, shape (m,)
        Exactly :func:`.score.vibrations` and :func:`.score.smoothing` of each scaled shaper.
    """
    return scaled_vibrations(shaper, scales, spectrum), scaled_smoothing(shaper, scales, scv)


def select(vibrations, smoothing, rules: Rules, max_smoothing=None, max_vibrations=None) -> int:
    """Index of the frequency a release's calibration picks from its scan (module notes).

    Parameters
    ----------
    vibrations, smoothing : array_like, shape (m,)
        Figures along the scan, in scan order (highest frequency first).
    rules : Rules
    max_smoothing : float, optional
        mm; the scan stops at the first frequency over it and keeps the least vibrations so far.
    max_vibrations : float, optional
        Fraction; used only by rules that take it.

    Returns
    -------
    int
    """
    v = np.asarray(vibrations, dtype=float)
    s = np.asarray(smoothing, dtype=float)
    if max_smoothing:
        over = np.flatnonzero(s[1:] > max_smoothing)
        if over.size:
            return int(np.argmin(v[: over[0] + 1]))
    best = int(np.argmin(v))
    limit = rules.vibration_ratio * v[best] + rules.vibration_offset
    if rules.max_vibrations and max_vibrations is not None and v[best] > max_vibrations:
        return int(np.argmin(np.where(v <= limit, s, np.inf)))
    score = klipper_score(v, s)
    masked = np.where(v < limit, score, np.inf)
    least = masked.min()
    if not least < score[best]:
        return best
    # The release walks the scan from the lowest frequency up and keeps strict improvements.
    return int(np.flatnonzero(masked == least)[-1])
