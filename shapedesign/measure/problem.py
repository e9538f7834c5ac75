"""An identification written as a problem file: modes with frequency and damping ranges.

The ranges come from the identification's uncertainty (:mod:`.peaks`, :mod:`.ringdown`), so
the shaper designed from the file is robust over what the measurement cannot rule out. The
problem asks for the shortest shaper keeping every mode's vibration within 5 % over its box.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .peaks import spectrum_peaks
from .read import PowerSpectrum, read_measurement
from .ringdown import ringdown_modes

__all__ = ["Identification", "identify", "problem_text"]

#: Vibration allowed over each identified mode's box.
TOLERANCE = 0.05


@dataclass(frozen=True)
class Identification:
    """Identified modes (strongest first), how they were found and from what."""

    modes: list
    method: str
    source: str


def identify(data, axis: str = "xyz", max_modes: int = 3) -> Identification:
    """Identify the vibration modes of a measurement.

    Parameters
    ----------
    data : str, os.PathLike, PowerSpectrum or TimeResponse
    axis : str
        Spectrum series (``xyz``, ``x``, ``y``, ``z``).
    max_modes : int
        Most modes kept (strongest first).

    Returns
    -------
    Identification
        ``modes`` are :class:`~.peaks.Peak` or :class:`~.ringdown.RingdownMode` objects, each
        with ``frequency``, ``damping_ratio``, ``frequency_range`` and ``damping_range``.
    """
    from ..core.blas import blas_threads

    if isinstance(data, (str, Path)):
        data = read_measurement(data)
    with blas_threads(1):
        return _identify(data, axis, max_modes)


def _identify(data, axis, max_modes) -> Identification:
    if isinstance(data, PowerSpectrum):
        peaks = spectrum_peaks(data.frequencies, data.series(axis), max_peaks=max_modes)
        return Identification(peaks, "spectrum peaks (modal fit)", data.source)
    modes = ringdown_modes(data.time, data.value)[:max_modes]
    return Identification(modes, "ring-down (matrix pencil + least squares)", data.source)


def problem_text(ident: Identification, name: str | None = None) -> str:
    """YAML problem text for the identified modes (min-duration, 5 % over each box).

    Parameters
    ----------
    ident : Identification
        The modes; each one's ``frequency_range`` (Hz) and ``damping_range`` become the
        mode's ranges, its fit a comment.
    name : str, optional
        The problem's ``name``; default ``identified-<file stem>``.

    Returns
    -------
    str
        A problem file with ``objective: min-duration`` and tolerance 0.05 on every mode.
    """
    stem = Path(ident.source).stem or "measurement"
    lines = [
        f"# Modes identified from {ident.source} by {ident.method}:",
        "# frequency and damping ranges are the identification's confidence ranges.",
        f"name: {name or 'identified-' + stem}",
        f"description: Shortest shaper with <= {TOLERANCE:.0%} vibration over the identified "
        "ranges",
        "modes:",
    ]
    for m in ident.modes:
        f_lo, f_hi = m.frequency_range
        z_lo, z_hi = m.damping_range
        lines += [
            f"  - frequency: {{min: {f_lo:.6g}, max: {f_hi:.6g}}}   # Hz, fit {m.frequency:.5g}",
            f"    damping_ratio: {{min: {z_lo:.6g}, max: {z_hi:.6g}}}   "
            f"# fit {m.damping_ratio:.4g}",
            f"    tolerance: {TOLERANCE}",
        ]
    lines += ["objective: min-duration", ""]
    return "\n".join(lines)
