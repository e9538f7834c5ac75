"""Measurements in, vibration modes out: printer spectra, accelerometer dumps and ring-downs.

* :mod:`.read` — the file formats (:func:`read_measurement`), with errors naming file, line
  and column;
* :mod:`.peaks` — resonant peaks of a spectrum: frequency, damping and confidence ranges;
* :mod:`.ringdown` — modes of a time response by the matrix pencil method, refined by a
  damped-sinusoid least-squares fit;
* :mod:`.problem` — an identification written as a problem file, ready to solve.
"""

from __future__ import annotations

from .read import (
    MeasurementError,
    PowerSpectrum,
    TimeResponse,
    read_measurement,
    spectrum_from_acceleration,
)

__all__ = [
    "MeasurementError",
    "PowerSpectrum",
    "TimeResponse",
    "read_measurement",
    "spectrum_from_acceleration",
]
