"""``sd.tune``: a measured spectrum in, the best shaper the target firmware can load out."""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.blas import blas_threads
from ..firmware import get_target
from ..measure.read import PowerSpectrum, TimeResponse, read_measurement
from .builtins import calibrate, recommend
from .calibration import rules_for
from .choose import (
    Candidate,
    Question,
    against_builtins,
    candidate,
    equal_vibration_fits,
    loaded_best,
    max_accel_gain,
)
from .score import PrinterSpectrum

__all__ = ["Candidate", "TuneResult", "TuneError", "tune", "printer_spectrum"]


class TuneError(ValueError):
    """Bad input to :func:`tune` (the data, the firmware name, the axis or a bound)."""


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
        A shaper the firmware loads keeps the bound (smoothing, or vibrations).
    message : str
        Why there is no answer, or why a built-in was returned instead of the design.
    best : Candidate or None
        The designed optimum (or the best named form for a named-only firmware), or the
        built-in that answers better or loads where the design does not.
    recommended : str
        Name of the built-in the firmware's calibration would recommend.
    firmware : str
    max_smoothing : float
        The smoothing bound used, mm (for a vibrations bound: the answer's own smoothing).
    spectrum : PrinterSpectrum
    scv : float
    solve_time : float
        Seconds.
    axis : str
        The spectrum series tuned against.
    source : str
        The measurement file, or ``""``.
    max_vibrations : float or None
        The vibrations bound of a ``max_vibrations`` tune.
    extra : dict
        ``calibration`` (whose rules fitted the built-ins), ``note`` (when those are not the
        firmware's own) and, for a vibrations bound, ``reference``, ``reference_max_accel`` and
        ``max_accel_gain`` (the answer's max_accel over the best built-in's at that bound).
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
    max_vibrations: float | None = None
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
            "max_vibrations": self.max_vibrations,
            **{k: v for k, v in self.extra.items() if v != ""},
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


def tune(
    data,
    firmware: str = "kalico",
    max_smoothing: float | None = None,
    scv: float = 5.0,
    axis: str = "xyz",
    progress=None,
    max_vibrations: float | None = None,
) -> TuneResult:
    """The shaper of least vibrations that ``firmware`` can load, at a smoothing bound.

    The firmware's named shapers are first fitted to the spectrum the way its release's
    calibration does (:mod:`.calibration`, :mod:`.builtins`); the bound defaults to the
    smoothing of the one it would recommend. For a firmware with a custom impulse list the
    designed optimum (:mod:`.optimize`) within its limits follows; for a named-only firmware,
    the best named shaper over type, every parameter the release takes, frequency and
    damping_ratio (:mod:`.family`: Klipper master's ``mzv(n, t)`` and ``ei(v_tol)``). With
    ``max_vibrations`` the question turns round: the highest max_accel whose vibrations stay at
    or under it (searched as the least smoothing within it; the built-ins at their least
    smoothing within it compete by max_accel). Every figure is that of the shaper the firmware
    executes for the config text (read back through :mod:`shapedesign.firmware`), and a built-in
    that does better at the bound, or that loads where the design cannot, is returned instead,
    with the reason in ``message``.

    Parameters
    ----------
    data : str, os.PathLike, PowerSpectrum or (frequencies, psd)
        A measurement file (see :func:`shapedesign.measure.read_measurement`) or a spectrum.
    firmware : str
        A target of :data:`shapedesign.firmware.TARGETS` (``klipper``, ``klipper-0.13``,
        ``kalico``, ``kalico-bleeding-edge``, ``rrf-3.5``, ``rrf-3.6``, ``marlin-ft``).
    max_smoothing : float, optional
        Smoothing bound, mm (Klipper's definition at 5000 mm/s² and ``scv``).
    scv : float
        Square-corner velocity, mm/s (> 0).
    axis : {"xyz", "x", "y", "z"}
        Spectrum series; ``xyz``, the sum of the three, is what the calibration uses.
    progress : callable, optional
        Called with a short text at each stage.
    max_vibrations : float, optional
        Vibrations bound (a fraction in (0, 1)): return the least smoothing within it instead.
        Not with ``max_smoothing``.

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
    >>> r = sd.tune("problems/data/ender3_x.csv", firmware="klipper")  # doctest: +SKIP
    >>> r.vibrations, r.smoothing, r.config  # doctest: +SKIP
    """
    # One BLAS thread: these programs are small and dense, and worker threads only fight
    # the solvers on a busy machine (measured 10x slower SVDs and solves with the default).
    with blas_threads(1):
        return _tune(data, firmware, max_smoothing, scv, axis, progress, max_vibrations)


def _checked(firmware, axis, scv, max_smoothing, max_vibrations):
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
    if max_vibrations is not None:
        if not (np.isfinite(max_vibrations) and 0 < max_vibrations < 1):
            raise TuneError(
                f"max_vibrations: expected a fraction in (0, 1) (0.05 = 5 %), got "
                f"{max_vibrations!r}"
            )
        if max_smoothing is not None:
            raise TuneError("max_vibrations: give max_smoothing or max_vibrations, not both")
    return target


def _tune(data, firmware, max_smoothing, scv, axis, progress, max_vibrations) -> TuneResult:
    start = time.perf_counter()
    say = progress or (lambda text: None)
    target = _checked(firmware, axis, scv, max_smoothing, max_vibrations)
    spectrum, source = printer_spectrum(data, axis)
    if spectrum.excess.sum() <= 0:
        raise TuneError(f"{source or 'data'}: the spectrum is flat; nothing to tune against")
    config_axis = _config_axis(source, axis)
    rules = rules_for(target)
    say(f"fitting {target.name}'s named shapers as {rules.release} calibrates")
    fits = calibrate(target, spectrum, scv, max_vibrations=max_vibrations)
    pick = recommend(fits, target, max_vibrations)
    question = Question.of(max_smoothing, max_vibrations, pick)
    # For a vibrations bound, the built-ins at their least smoothing within it compete too.
    refs = []
    if question.max_vibrations is not None:
        refs = equal_vibration_fits(target, spectrum, scv, question.max_vibrations)
    label = "" if question.max_vibrations is None else f" <={100 * question.max_vibrations:g}%"
    candidates = [
        candidate(f.shaper, spectrum, scv, target, config_axis, f.name, "built-in", f) for f in fits
    ] + [
        candidate(f.shaper, spectrum, scv, target, config_axis, f.name + label, "built-in", f)
        for f in refs
    ]
    best, message = loaded_best(target, spectrum, question, scv, fits + refs, config_axis, say)
    best, message = against_builtins(best, message, candidates, question)
    if best is not None and best.kind == "designed":
        candidates.append(best)
    extra = {"calibration": rules.release, "note": rules.note}
    extra.update(max_accel_gain(best, refs, scv))
    return TuneResult(
        success=bool(best is not None and best.config and question.met(best)),
        message=message,
        best=best,
        candidates=candidates,
        recommended=pick.name,
        firmware=target.name,
        max_smoothing=question.smoothing_bound(best),
        spectrum=spectrum,
        scv=float(scv),
        solve_time=time.perf_counter() - start,
        axis=axis,
        source=source,
        max_vibrations=max_vibrations,
        extra=extra,
    )
