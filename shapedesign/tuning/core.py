"""``sd.tune``: a measured spectrum in, the best shaper the target firmware can load out."""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.blas import blas_threads
from ..firmware import emit, get_target, parse
from ..firmware.base import FirmwareLimitError
from ..measure.read import PowerSpectrum, TimeResponse, read_measurement
from ..shaper import Shaper
from .builtins import Fit, best_named, calibrate, recommend
from .optimize import Limits, design_shaper
from .score import PrinterSpectrum, max_accel, smoothing, vibrations

__all__ = ["Candidate", "TuneResult", "TuneError", "tune", "printer_spectrum"]


# Designs redone when the firmware's clock rounding pushes the smoothing over the bound.
_CLOCK_RETRIES = 3


class TuneError(ValueError):
    """Bad input to :func:`tune` (the data, the firmware name, the axis or a bound)."""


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

    def to_dict(self) -> dict:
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
        if self.frequency is not None:
            out["frequency"] = float(self.frequency)
            out["damping_ratio"] = float(self.damping_ratio)
        return out


def _of_best(name: str, empty=None) -> property:
    """A read-only property: the best candidate's ``name``, or ``empty`` without one."""
    return property(
        lambda self: empty if self.best is None else getattr(self.best, name),
        doc=f"The best candidate's ``{name}`` (``{empty!r}`` when there is none).",
    )


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found.

    Attributes
    ----------
    success : bool
        A shaper the firmware loads meets the smoothing bound.
    message : str
    best : Candidate or None
        The designed optimum (or the best named shaper for a named-only firmware).
    candidates : list of Candidate
        The firmware's built-ins as its calibration fits them, then ``best``.
    recommended : str
        Name of the built-in the firmware's calibration would recommend.
    firmware : str
    max_smoothing : float
        The bound used, mm.
    spectrum : PrinterSpectrum
    scv : float
    solve_time : float
        Seconds.
    """

    success: bool
    message: str
    best: Candidate | None
    candidates: list
    recommended: str
    firmware: str
    max_smoothing: float
    spectrum: PrinterSpectrum
    scv: float
    solve_time: float = 0.0
    axis: str = "xyz"
    source: str = ""
    extra: dict = field(default_factory=dict)

    # The public contract (design.md §3) reads the best candidate's figures off the result.
    shaper = _of_best("shaper")
    vibrations = _of_best("vibrations")
    smoothing = _of_best("smoothing")
    max_accel = _of_best("max_accel")
    config = _of_best("config", empty="")

    def to_dict(self) -> dict:
        """JSON-ready: ``shaper``, ``vibrations``, ``smoothing``, ``max_accel``, ``firmware``,
        ``config``, ``candidates`` (and the context: bound, scv, axis, recommendation)."""
        best = self.best.to_dict() if self.best is not None else {}
        return {
            "success": self.success,
            "message": self.message,
            "firmware": self.firmware,
            "shaper": best.get("shaper"),
            "vibrations": best.get("vibrations"),
            "smoothing": best.get("smoothing"),
            "max_accel": best.get("max_accel"),
            "impulses": best.get("impulses"),
            "config": best.get("config", ""),
            "max_smoothing": self.max_smoothing,
            "scv": self.scv,
            "axis": self.axis,
            "source": self.source,
            "recommended": self.recommended,
            "solve_time": self.solve_time,
            "candidates": [c.to_dict() for c in self.candidates],
        }


def printer_spectrum(data, axis: str = "xyz") -> tuple[PrinterSpectrum, str]:
    """A :class:`PrinterSpectrum` from a path, a measurement or ``(frequencies, psd)``.

    Parameters
    ----------
    data : str, os.PathLike, PowerSpectrum, PrinterSpectrum or (frequencies, psd)
        A measurement file (:func:`shapedesign.measure.read_measurement`), a measurement read
        already, or a spectrum in Hz and (mm/s²)²/Hz.
    axis : {"xyz", "x", "y", "z"}
        Series of a measurement with several (``xyz``: the sum of the three).

    Returns
    -------
    spectrum : PrinterSpectrum
    source : str
        The measurement's file, or ``""``.

    Raises
    ------
    TuneError, shapedesign.measure.MeasurementError
        For a time response, a missing series or data that is no spectrum.
    """
    source = ""
    if isinstance(data, (str, Path)):
        source = str(data)
        data = read_measurement(data)
    if isinstance(data, TimeResponse):
        raise TuneError(f"{data.source}: a time response; tune needs a spectrum")
    if isinstance(data, PowerSpectrum):
        try:
            psd = data.series(axis)
        except ValueError as exc:
            raise TuneError(str(exc)) from None
        return PrinterSpectrum.from_psd(data.frequencies, psd, data.divided), data.source
    if isinstance(data, PrinterSpectrum):
        return data, source
    try:
        freqs, psd = (np.asarray(x, dtype=float) for x in data)
    except (TypeError, ValueError):
        raise TuneError(
            "data: expected a file path, a PowerSpectrum or (frequencies, psd)"
        ) from None
    return PrinterSpectrum.from_psd(freqs, psd), source


def _config_axis(source: str, axis: str) -> str:
    if axis in ("x", "y"):
        return axis
    match = re.search(r"(?:^|[_\-.])([xy])(?:[_\-.]|$)", Path(source).stem.lower())
    return match.group(1) if match else "x"


def _candidate(shaper, spectrum, scv, target, axis, name, kind, fit=None) -> Candidate:
    try:
        config = emit(shaper, target, axis)
        executed = parse(config, target, axis)
    except FirmwareLimitError:
        config, executed = "", shaper
    return Candidate(
        name=name,
        shaper=Shaper(executed.amplitudes, executed.times, name=name),
        vibrations=vibrations(executed, spectrum),
        smoothing=smoothing(executed, scv=scv),
        max_accel=max_accel(executed, scv=scv),
        config=config,
        frequency=None if fit is None else fit.frequency,
        damping_ratio=None if fit is None else fit.damping_ratio,
        kind=kind,
    )


def tune(
    data,
    firmware: str = "kalico",
    max_smoothing: float | None = None,
    scv: float = 5.0,
    axis: str = "xyz",
    progress=None,
) -> TuneResult:
    """The shaper of least vibrations that ``firmware`` can load, at a smoothing bound.

    The firmware's named shapers are first fitted to the spectrum the way its calibration
    does (:mod:`.builtins`); the bound defaults to the smoothing of the one it would
    recommend. For a firmware with a custom impulse list the designed optimum
    (:mod:`.optimize`) within its limits follows; for a named-only firmware, the best named
    shaper over type, frequency and damping_ratio. Every figure is that of the shaper the
    firmware executes for the config text (read back through :mod:`shapedesign.firmware`).

    Parameters
    ----------
    data : str, os.PathLike, PowerSpectrum or (frequencies, psd)
        A measurement file (see :func:`shapedesign.measure.read_measurement`) or a spectrum.
    firmware : str
        ``klipper``, ``kalico``, ``rrf-3.5``, ``rrf-3.6`` or ``marlin-ft``.
    max_smoothing : float, optional
        Smoothing bound, mm (Klipper's definition at 5000 mm/s² and ``scv``).
    scv : float
        Square-corner velocity, mm/s (> 0).
    axis : {"xyz", "x", "y", "z"}
        Spectrum series; ``xyz``, the sum of the three, is what the calibration uses.
    progress : callable, optional
        Called with a short text at each stage.

    Returns
    -------
    TuneResult
        ``success`` False (with the reason) when nothing loadable meets the bound.

    Raises
    ------
    TuneError, shapedesign.measure.MeasurementError
        For bad input, naming it.

    Examples
    --------
    >>> import shapedesign as sd
    >>> r = sd.tune("problems/data/ender3_x.csv", firmware="kalico")  # doctest: +SKIP
    >>> r.vibrations, r.smoothing, r.config  # doctest: +SKIP
    """
    # One BLAS thread: these programs are small and dense, and worker threads only fight
    # the solvers on a busy machine (measured 10x slower SVDs and solves with the default).
    with blas_threads(1):
        return _tune(data, firmware, max_smoothing, scv, axis, progress)


def _tune(data, firmware, max_smoothing, scv, axis, progress) -> TuneResult:
    start = time.perf_counter()
    say = progress or (lambda text: None)
    try:
        target = get_target(firmware)
    except ValueError as exc:
        raise TuneError(f"firmware: {exc}") from None
    if axis not in ("x", "y", "z", "xyz"):
        raise TuneError(f"axis: expected x, y, z or xyz, got {axis!r}")
    if not (np.isfinite(scv) and scv > 0):
        raise TuneError(f"scv: expected a square-corner velocity > 0 mm/s, got {scv!r}")
    if max_smoothing is not None and not (np.isfinite(max_smoothing) and max_smoothing > 0):
        raise TuneError(f"max_smoothing: expected a smoothing > 0 mm, got {max_smoothing!r}")
    spectrum, source = printer_spectrum(data, axis)
    if spectrum.excess.sum() <= 0:
        raise TuneError(f"{source or 'data'}: the spectrum is flat; nothing to tune against")
    config_axis = _config_axis(source, axis)
    say(f"fitting {target.name}'s named shapers as its calibration does")
    fits = calibrate(target, spectrum, scv)
    pick = recommend(fits, target)
    bound = float(max_smoothing) if max_smoothing is not None else pick.smoothing
    candidates = [
        _candidate(f.shaper, spectrum, scv, target, config_axis, f.name, "built-in", f)
        for f in fits
    ]
    best, message = _loaded_best(target, spectrum, bound, scv, fits, config_axis, say)
    if best is not None:
        candidates.append(best)
    winner = best
    return TuneResult(
        success=bool(winner is not None and winner.config and not message),
        message=message,
        best=winner,
        candidates=candidates,
        recommended=pick.name,
        firmware=target.name,
        max_smoothing=bound,
        spectrum=spectrum,
        scv=float(scv),
        solve_time=time.perf_counter() - start,
        axis=axis,
        source=source,
    )


def _loaded_best(target, spectrum, bound, scv, fits, axis, say):
    """``(candidate, message)``: the best shaper as the firmware executes it, within the bound.

    A firmware that rounds times to its clock executes a shaper a little off the design; when
    that pushes the smoothing over the bound, the design is redone with the bound lowered by
    twice the excess (at most :data:`_CLOCK_RETRIES` times).
    """
    design_bound = bound
    for _ in range(_CLOCK_RETRIES):
        best = _best(target, spectrum, design_bound, scv, fits, say)
        if best is None:
            return None, f"no shaper {target.name} can load has smoothing <= {bound:.4g} mm"
        name = "designed" if target.accepts_custom else f"{best[0]} (tuned)"
        cand = _candidate(best[1], spectrum, scv, target, axis, name, "designed", best[2])
        if not cand.config:
            return cand, f"{target.name} cannot load the designed shaper"
        excess = cand.smoothing - bound
        if excess <= 1e-9 * bound:
            return cand, ""
        say(f"the firmware's clock moves the smoothing {excess:.2g} mm over: designing again")
        design_bound -= 2.0 * excess
    return cand, (
        f"{target.name} executes the design with smoothing {cand.smoothing:.6g} mm, over the "
        f"bound {bound:.6g} mm"
    )


def _best(target, spectrum, bound, scv, fits: list[Fit], say):
    """``(name, shaper, fit or None)`` of the best loadable shaper at the bound, or None."""
    if not target.accepts_custom:
        say(f"searching {target.name}'s named types over frequency and damping_ratio")
        fit = best_named(target, spectrum, bound, scv)
        return None if fit is None else (fit.name, fit.shaper, fit)
    limits = Limits(
        max_impulses=int(target.max_impulses or 25),
        max_duration=float(target.max_duration or 0.2),
        min_amplitude=float(getattr(target, "min_amplitude", None) or 1e-3),
    )
    starts = [f.shaper for f in fits if f.smoothing <= bound and limits.admits(f.shaper)]
    shaper = design_shaper(spectrum, bound, limits, scv, starts=starts, progress=say)
    return None if shaper is None else ("designed", shaper, None)
