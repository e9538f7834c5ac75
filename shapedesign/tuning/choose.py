"""Which candidate a tune returns: the loadable shaper that best answers the question asked.

Two questions (:class:`Question`): the least vibrations at a smoothing bound, or the least
smoothing (the highest max_accel) at a vibrations bound. :func:`candidate` scores a shaper as
the firmware executes it — its amplitudes renormalised exactly first, the config text written
and read back through :mod:`shapedesign.firmware` — and :func:`loaded_best` finds the best
shaper the firmware loads (the design for a custom list, :mod:`.family` for named types),
redesigning when the firmware's clock pushes it over the bound. :func:`against_builtins` then
keeps a built-in that answers the question better, or that loads when the design cannot, and
says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..firmware import emit, parse
from ..firmware.base import FirmwareLimitError
from ..shaper import Shaper
from .builtins import LOWEST_FREQUENCY, Fit, named_scan
from .calibration import scan_frequencies
from .family import best_form
from .optimize import Limits, design_shaper
from .score import max_accel, smoothing, vibrations

__all__ = [
    "Candidate",
    "Question",
    "candidate",
    "exact_unit",
    "loaded_best",
    "against_builtins",
    "max_accel_gain",
    "equal_vibration_fits",
]

# Designs redone when the firmware's clock rounding pushes a figure over the bound.
_CLOCK_RETRIES = 3
# Relative slack of a bound (the figures are computed in doubles).
_SLACK = 1e-9
_VIBRATION_MARGIN = 2e-4
# Vibrations at or under this count as zero (every bin under the threshold).
_ZERO = 1e-9
# Built-ins within the bound that also start the design's polish.
_BUILTIN_STARTS = 2


@dataclass(frozen=True)
class Candidate:
    """One shaper of the comparison, with the printer figures of what the firmware executes.

    Attributes
    ----------
    name : str
        The named type (``"mzv"``) or ``"designed"``.
    shaper : Shaper
        What the firmware executes for ``config``.
    vibrations : float
        Fraction of the spectrum's vibration left (0.05 = 5 %), worst over damping.
    smoothing : float
        mm, Klipper's definition at 5000 mm/s².
    max_accel : float
        mm/s² at which the smoothing reaches 0.12 mm.
    config : str
        Config text for the target (empty when it cannot carry the shaper).
    frequency, damping_ratio : float or None
        Parameters of a named type.
    kind : {"built-in", "designed"}
    reason : str
        Why the firmware refused the shaper (empty when ``config`` holds it).
    """

    name: str
    shaper: Shaper
    vibrations: float
    smoothing: float
    max_accel: float
    config: str
    frequency: float | None = None
    damping_ratio: float | None = None
    kind: str = "built-in"
    reason: str = ""

    def to_dict(self) -> dict:
        """JSON-ready: the name, kind, impulses, the figures, the config (and refusal reason)."""
        out = {
            "name": self.name,
            "kind": self.kind,
            "shaper": {
                "amplitudes": self.shaper.amplitudes.tolist(),
                "times": self.shaper.times.tolist(),
            },
            "impulses": int(self.shaper.n_impulses),
            "vibrations": float(self.vibrations),
            "smoothing": float(self.smoothing),
            "max_accel": float(self.max_accel),
            "config": self.config,
        }
        if self.reason:
            out["reason"] = self.reason
        if self.frequency is not None:
            out["frequency"] = float(self.frequency)
            out["damping_ratio"] = float(self.damping_ratio)
        return out


def exact_unit(shaper: Shaper) -> Shaper:
    """``shaper`` with amplitudes summing to exactly 1 in floating point (what firmware checks).

    Divides by the sum, then moves the largest amplitude by the correctly rounded residual
    ``1 - sum`` (:func:`math.fsum`) until the exact sum is 1 to the last bit, so a design a
    polish left at ``sum = 0.999716`` is not refused by a firmware's sum check.

    Parameters
    ----------
    shaper : Shaper

    Returns
    -------
    Shaper
    """
    a = np.asarray(shaper.amplitudes, dtype=float)
    a = a / math.fsum(a)
    k = int(np.argmax(np.abs(a)))
    for _ in range(3):  # each pass takes the correctly rounded residual off the largest
        a[k] += 1.0 - math.fsum(a)
    return Shaper(a, shaper.times, name=shaper.name)


def candidate(shaper, spectrum, scv, target, axis, name, kind, fit=None) -> Candidate:
    """``shaper`` as ``target`` executes it: renormalised exactly, written, read back, scored.

    Parameters
    ----------
    shaper : Shaper
    spectrum : PrinterSpectrum
    scv : float
        Square-corner velocity, mm/s.
    target : shapedesign.firmware.Target
    axis : str
        Config axis, ``"x"`` or ``"y"``.
    name : str
        The candidate's name (a named type, ``"designed"``).
    kind : {"built-in", "designed"}
    fit : Fit or NamedPoint, optional
        The named form's parameters (frequency, damping; a tuned form's label).

    Returns
    -------
    Candidate
        With empty ``config`` and the firmware's ``reason`` when it refuses the shaper (the
        figures are then those of ``shaper`` itself).
    """
    reason = ""
    try:
        config = emit(exact_unit(shaper), target, axis)
        executed = parse(config, target, axis)
    except (FirmwareLimitError, ValueError) as exc:
        config, executed, reason = "", shaper, str(exc)
    label = getattr(fit, "label", None) or name
    return Candidate(
        name=f"tuned {label}" if kind == "designed" and fit is not None else name,
        shaper=Shaper(executed.amplitudes, executed.times, name=name),
        vibrations=vibrations(executed, spectrum),
        smoothing=smoothing(executed, scv=scv),
        max_accel=max_accel(executed, scv=scv),
        config=config,
        frequency=None if fit is None else fit.frequency,
        damping_ratio=None if fit is None else fit.damping_ratio,
        kind=kind,
        reason=reason,
    )


@dataclass(frozen=True)
class Question:
    """What the tune answers: least vibrations at ``max_smoothing``, or least smoothing at
    ``max_vibrations`` (exactly one is set)."""

    max_smoothing: float | None = None
    max_vibrations: float | None = None

    @classmethod
    def of(cls, max_smoothing, max_vibrations, pick) -> Question:
        """The question of the arguments: by default the smoothing of the calibration's pick."""
        if max_vibrations is not None:
            return cls(max_vibrations=float(max_vibrations))
        bound = pick.smoothing if max_smoothing is None else max_smoothing
        return cls(max_smoothing=float(bound))

    @property
    def objective(self) -> str:
        """What is least: ``"vibrations"`` or ``"smoothing"``."""
        return "vibrations" if self.max_vibrations is None else "smoothing"

    @property
    def bound(self) -> float:
        """The bound: mm of smoothing or the vibrations fraction."""
        return self.max_smoothing if self.max_vibrations is None else self.max_vibrations

    def figure(self, c) -> float:
        """The bounded figure of a candidate.

        Parameters
        ----------
        c : Candidate
        """
        return c.smoothing if self.max_vibrations is None else c.vibrations

    def met(self, c) -> bool:
        """Whether a candidate keeps the bound (as the firmware executes it).

        Parameters
        ----------
        c : Candidate
        """
        return self.figure(c) <= self.bound * (1.0 + _SLACK)

    def key(self, c):
        """Sort key: least vibrations then smoothing, or highest max_accel then least smoothing.

        Parameters
        ----------
        c : Candidate
        """
        if self.max_vibrations is None:
            return (c.vibrations, c.smoothing)
        # The faster printer: the highest max_accel (least smoothing at 5000 mm/s² ranks the
        # same but for the scv term, which can order two shapes the other way).
        return (-c.max_accel, c.smoothing)

    def smoothing_bound(self, best) -> float:
        """The smoothing bound in force (the answer's own smoothing for a vibrations bound).

        Parameters
        ----------
        best : Candidate or None
        """
        if self.max_vibrations is None:
            return self.max_smoothing
        return float("nan") if best is None else best.smoothing

    def describe(self) -> str:
        """``smoothing <= 0.1200 mm`` or ``vibrations <= 5 %``."""
        if self.max_vibrations is None:
            return f"smoothing <= {self.max_smoothing:.4g} mm"
        return f"vibrations <= {100 * self.max_vibrations:.4g} %"


def loaded_best(target, spectrum, question, scv, fits, axis, say):
    """``(candidate, message)``: the best shaper as the firmware executes it, for ``question``.

    A firmware that rounds times to its clock executes a shaper a little off the design; when
    that pushes it over the bound, a smoothing bound is first met by scaling the times, else the
    design is redone for the bound less twice what the clock added to the design's own target
    (at most :data:`_CLOCK_RETRIES` times).

    Parameters
    ----------
    target : shapedesign.firmware.Target
    spectrum : PrinterSpectrum
    question : Question
    scv : float
        Square-corner velocity, mm/s.
    fits : list of Fit
        The calibration's fits (starts of the design and of the family search).
    axis : str
        Config axis, ``"x"`` or ``"y"``.
    say : callable
        Called with a short text at each stage.
    """
    # A vibrations bound is designed for with a margin: a clock's rounding of the times (RRF
    # 3.6's 750 kHz) moves V by about 1e-4 of itself, where the design sits on the bound.
    bound = question.bound * (1.0 - (_VIBRATION_MARGIN if question.max_vibrations else 0.0))
    cand = None
    for _ in range(_CLOCK_RETRIES):
        found = _best(target, spectrum, bound, question.objective, scv, fits, say)
        if found is None:
            return cand, f"no shaper {target.name} can load has {question.describe()}"
        name, shaper, point = found
        cand = candidate(shaper, spectrum, scv, target, axis, name, "designed", point)
        if not cand.config:
            return cand, f"{target.name} cannot load the designed shaper: {cand.reason}"
        excess = question.figure(cand) - question.bound
        if excess <= _SLACK * question.bound:
            return cand, ""
        if question.max_vibrations is None:
            tighter = _shrunk(shaper, cand, spectrum, scv, target, axis, name, point, question)
            if tighter is not None:
                return tighter, ""
        # What the clock added to the design's own target, taken off twice over.
        shift = max(question.figure(cand) - bound, excess)
        say(f"the firmware's clock moves the design {excess:.2g} over the bound: again")
        bound = question.bound - 2.0 * shift
    return cand, (
        f"{target.name} executes the design with {question.figure(cand):.6g}, over the bound "
        f"{question.bound:.6g}"
    )


def _shrunk(shaper, cand, spectrum, scv, target, axis, name, point, question):
    """The design with its times scaled down until the executed smoothing keeps the bound.

    Smoothing grows about as the square of the times, so a clock's rounding that lifts it by
    a relative ``e`` is undone by scaling the times by ``sqrt(bound / smoothing)``; the
    vibrations move by as little. ``None`` when three such steps do not reach the bound (the
    design is then redone) or the firmware refuses the result.
    """
    scale = 1.0
    for _ in range(3):
        scale *= np.sqrt(question.bound / cand.smoothing) * (1.0 - 1e-7)
        trial = Shaper(shaper.amplitudes, shaper.times * scale, name=shaper.name)
        cand = candidate(trial, spectrum, scv, target, axis, name, "designed", point)
        if not cand.config:
            return None
        if question.met(cand):
            return cand
    return None


def _best(target, spectrum, bound, objective, scv, fits, say):
    """``(name, shaper, point or None)`` of the best loadable shaper at the bound, or None."""
    if not target.accepts_custom:
        say(f"searching {target.name}'s named types over every parameter it takes")
        point = best_form(target, spectrum, bound, scv, objective, starts=fits)
        if point is not None and objective == "vibrations" and point.vibrations <= _ZERO:
            # Zero vibrations within the bound: the least smoothing that keeps them zero.
            say("zero vibrations reached: the least smoothing at zero")
            zero = best_form(target, spectrum, 0.0, scv, "smoothing", starts=fits)
            if zero is not None and zero.smoothing < point.smoothing:
                point = zero
        return None if point is None else (point.name, point.shaper, point)
    limits = Limits(
        max_impulses=int(target.max_impulses or 25),
        max_duration=float(target.max_duration or 0.2),
        min_amplitude=float(getattr(target, "min_amplitude", None) or 1e-3),
    )
    # The best few built-ins within the bound start polishes too (never worse than them).
    if objective == "vibrations":
        within = sorted((f for f in fits if f.smoothing <= bound), key=lambda f: f.vibrations)
    else:
        within = sorted((f for f in fits if f.vibrations <= bound), key=lambda f: f.smoothing)
    starts = [f.shaper for f in within if limits.admits(f.shaper)][:_BUILTIN_STARTS]
    if objective == "vibrations":
        shaper = design_shaper(spectrum, bound, limits, scv, starts=starts, progress=say)
    else:
        shaper = design_shaper(
            spectrum, None, limits, scv, starts=starts, progress=say, max_vibrations=bound
        )
    return None if shaper is None else ("designed", shaper, None)


def against_builtins(best, message, builtins, question):
    """``(winner, message)``: the design, or a built-in that answers ``question`` better.

    A built-in that loads and keeps the bound wins when the design did not load or does not
    keep it (the message says why the design was set aside), or when it is better outright.

    Parameters
    ----------
    best : Candidate or None
        The design (or the best named form).
    message : str
        Why ``best`` is no answer (empty when it is one).
    builtins : list of Candidate
        The calibration's fits, as the firmware executes them.
    question : Question
    """
    fine = [c for c in builtins if c.config and question.met(c)]
    if not fine:
        return best, message
    top = min(fine, key=question.key)
    if best is None or not best.config or not question.met(best):
        why = message or f"the design does not keep {question.describe()}"
        return top, f"fell back to the built-in {top.name}: {why}"
    if question.key(top) < question.key(best):
        return top, ""
    return best, message


def equal_vibration_fits(target, spectrum, scv, max_vibrations, keep=2) -> list:
    """The built-ins at their least smoothing within a vibrations bound, best first.

    Each named type at damping_ratio 0.1 at the highest frequency of the calibration's scan
    whose vibrations, as the firmware executes the shaper, keep the bound: what the built-ins
    reach at that quality, the reference of the max_accel gain and a start of the search.

    Parameters
    ----------
    target : shapedesign.firmware.Target
    spectrum : PrinterSpectrum
    scv : float
        Square-corner velocity, mm/s.
    max_vibrations : float
        The vibrations bound (a fraction).
    keep : int
        How many to return (the highest max_accel first).

    Returns
    -------
    list of Fit
    """
    out = []
    for name in target.named_types:
        freqs = scan_frequencies(LOWEST_FREQUENCY.get(name, 20.0))
        v, s = named_scan(target, name, spectrum, freqs, 0.1, scv)
        ok = np.flatnonzero(v <= max_vibrations)
        for i in ok[np.argsort(s[ok])][:3]:  # the clock may lift the least-smoothing few
            shaper = target.named(name, freqs[i], 0.1)
            left = vibrations(shaper, spectrum)
            if left <= max_vibrations:
                f = float(freqs[i])
                out.append(Fit(name, f, 0.1, shaper, left, smoothing(shaper, scv=scv)))
                break
    return sorted(out, key=lambda f: f.smoothing)[:keep]


def max_accel_gain(best, references, scv) -> dict:
    """For a vibrations bound: the answer's max_accel over the best built-in's at that bound.

    Parameters
    ----------
    best : Candidate or None
    references : list of Fit
        The built-ins within the bound (:func:`equal_vibration_fits`).
    scv : float
        Square-corner velocity, mm/s.

    Returns
    -------
    dict
        ``{"reference": name, "reference_max_accel": mm/s², "max_accel_gain": ratio}`` or ``{}``.
    """
    if best is None or not references:
        return {}
    ref = max(references, key=lambda f: max_accel(f.shaper, scv=scv))
    accel = max_accel(ref.shaper, scv=scv)
    gain = best.max_accel / accel if accel > 0 else float("inf")
    label = f"{ref.name} @ {ref.frequency:.1f} Hz"
    return {"reference": label, "reference_max_accel": accel, "max_accel_gain": gain}
