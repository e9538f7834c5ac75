"""From a measured printer spectrum to the best shaper its firmware can load.

* :mod:`.score` — the printer calibration's figures: vibrations, smoothing, max_accel;
* :mod:`.builtins` — a firmware's named shapers fitted as its calibration does;
* :mod:`.cone`, :mod:`.polish`, :mod:`.optimize` — the designed optimum, within the
  firmware's :mod:`.limits`;
* :mod:`.core` — :func:`tune`, tying them together;
* :mod:`.problem` — ``kind: tune`` problem files; :mod:`.display` — the table, the console
  report and the figure's data (drawn by :func:`shapedesign.plotting.plot_tune`);
  :mod:`.report` — the ``shapedesign tune`` run.
"""

from __future__ import annotations

from .core import Candidate, TuneError, TuneResult, printer_spectrum, tune
from .score import PrinterSpectrum, max_accel, smoothing, vibrations

__all__ = [
    "tune",
    "TuneResult",
    "Candidate",
    "TuneError",
    "PrinterSpectrum",
    "printer_spectrum",
    "vibrations",
    "smoothing",
    "max_accel",
]
