"""Write ``ringdown_arm.csv``: a SYNTHETIC ring-down, generated from the model stated below.

No ring-down measurement with a licence that allows shipping it was found, so this file is
made, not measured, and says so in its own header. It stands for what a laser displacement
sensor at the tip of a long-reach arm records after a move stops: two lightly damped bending
modes over a small sensor offset, with white measurement noise.

The model (SI units: seconds; displacement in mm), sampled at 200 Hz for 6 s, each mode a
complex pole pair ``s_i = w_i (-zeta_i + j sqrt(1 - zeta_i^2))`` with ``w_i = 2 pi f_i``::

    y(t) = c + sum_i Re(A_i exp(j phi_i) exp(s_i t)) + e(t)
         = c + sum_i A_i exp(-zeta_i w_i t) cos(w_i sqrt(1 - zeta_i^2) t + phi_i) + e(t)

    mode 1: f = 1.2 Hz, zeta = 0.02, A = 2.0 mm, phi = 0
    mode 2: f = 4.8 Hz, zeta = 0.01, A = 0.5 mm, phi = -pi / 3
    c = 0.05 mm; e(t) independent normal, standard deviation 0.02 mm (numpy PCG64, seed 2005)

Values are written rounded to 0.0001 mm. Run ``python make_ringdown.py`` in this folder to
write the file again; ``tests/test_newcomer_identify.py`` checks that the shipped file is this
script's output and that ``shapedesign identify`` recovers the two modes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shapedesign.sensitivity.kernel import kernel_parts, mode_rates

#: (frequency Hz, damping ratio, amplitude mm, phase rad) of each mode.
MODES = ((1.2, 0.02, 2.0, 0.0), (4.8, 0.01, 0.5, -math.pi / 3))
OFFSET = 0.05  # mm
NOISE = 0.02  # mm, standard deviation
SAMPLE_TIME = 0.005  # s
DURATION = 6.0  # s
SEED = 2005
FILE = "ringdown_arm.csv"


def model(t) -> np.ndarray:
    """The noise-free response at times ``t`` (s): offset plus each pole pair's free decay, mm.

    Parameters
    ----------
    t : array_like
        Seconds.
    """
    t = np.asarray(t, dtype=float)
    y = np.full_like(t, OFFSET)
    for f, zeta, amplitude, phase in MODES:
        # e^{s t} = e^{-zeta w t} (cos + j sin)(w_d t): the vibration kernel with decay rate
        # -zeta w measured from t = 0 (the one formula, shapedesign.sensitivity.kernel).
        rate, damped = mode_rates(np.array([f]), np.array([zeta]))
        c, s = kernel_parts(t, -rate, damped, 0.0)
        y += amplitude * (math.cos(phase) * c[0] - math.sin(phase) * s[0])
    return y


def ringdown() -> tuple[np.ndarray, np.ndarray]:
    """The model's samples: ``(time s, displacement mm)``, noise included."""
    t = np.arange(round(DURATION / SAMPLE_TIME)) * SAMPLE_TIME
    return t, model(t) + np.random.default_rng(SEED).normal(0.0, NOISE, t.size)


def text() -> str:
    """The CSV: a ``time,value`` header, comment lines saying what the file is, the samples."""
    t, y = ringdown()
    modes = "; ".join(f"{f:g} Hz, damping ratio {z:g}, {a:g} mm" for f, z, a, _ in MODES)
    lines = [
        "time,value",
        "# SYNTHETIC ring-down, not a measurement: written by make_ringdown.py from its model,",
        f"# two damped modes ({modes}), offset {OFFSET:g} mm,",
        f"# white noise of standard deviation {NOISE:g} mm; time in s, value (tip displacement)"
        " in mm.",
    ]
    lines += [f"{ti:.3f},{yi:.4f}" for ti, yi in zip(t, y, strict=True)]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    (Path(__file__).resolve().parent / FILE).write_text(text(), encoding="utf-8")
