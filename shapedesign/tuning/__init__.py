"""From a measured printer spectrum to the best shaper its firmware can load.

* :mod:`.score` — the printer calibration's figures: vibrations, smoothing, max_accel;
* :mod:`.calibration` — each release's calibration rules and its vectorised frequency scan;
  :mod:`.builtins` — a firmware's named shapers fitted as its release's calibration does;
* :mod:`.cone`, :mod:`.polish`, :mod:`.optimize` — the designed optimum of a custom list,
  within the firmware's :mod:`.limits`; :mod:`.family` — the best named form (Klipper
  master's ``mzv(n, t)`` and ``ei(v_tol)``, every parameter a release takes);
* :mod:`.choose` — the question (a smoothing or a vibrations bound), the executed candidates,
  the fallback; :mod:`.core` — :func:`tune`, tying them together;
* :mod:`.problem` — solving ``kind: tune`` problems (the model is
  :mod:`shapedesign.spec.tune`); :mod:`.display` — the table, the console report and the
  figure's data (drawn by :func:`shapedesign.plotting.plot_tune`); :mod:`.report` — both.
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
