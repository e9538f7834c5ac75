"""Regenerate printer_resonances.csv: a synthetic resonance measurement of a 3D-printer toolhead.

The columns follow the CSV a printer's resonance test writes (``freq, psd_x, psd_y, psd_z,
psd_xyz``): power spectral density of the measured acceleration, (mm/s^2)^2/Hz, per axis and
summed. Each axis is modelled as a few lightly damped modes driven by white-noise acceleration,
``|H(f)|^2 = 1 / ((1 - r^2)^2 + (2 zeta r)^2)`` with ``r = f / f_n`` (the base-excited
oscillator's magnitude squared), plus a floor and 10 % seeded multiplicative noise so the curve
looks measured. Run ``python problems/data/make_printer_spectrum.py`` to rewrite the file.
"""

from pathlib import Path

import numpy as np

# (frequency Hz, damping ratio, peak scale) per axis.
MODES = {
    "psd_x": [(45.0, 0.06, 1.0), (78.0, 0.05, 0.12)],
    "psd_y": [(38.0, 0.07, 0.8), (61.0, 0.05, 0.2)],
    "psd_z": [(92.0, 0.08, 0.05)],
}
FLOOR = 40.0  # (mm/s^2)^2/Hz
SCALE = 2.0e3  # (mm/s^2)^2/Hz at a peak of scale 1


def psd(freq, modes, rng):
    out = np.full_like(freq, FLOOR)
    for fn, zeta, scale in modes:
        r = freq / fn
        out += SCALE * scale * (2 * zeta) ** 2 / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    return out * (1.0 + 0.1 * rng.standard_normal(freq.size)).clip(0.7, 1.3)


def main():
    rng = np.random.default_rng(2024)
    freq = np.arange(10.0, 150.5, 1.0)
    cols = {name: psd(freq, modes, rng) for name, modes in MODES.items()}
    cols["psd_xyz"] = cols["psd_x"] + cols["psd_y"] + cols["psd_z"]
    lines = [
        "# synthetic resonance measurement (problems/data/make_printer_spectrum.py); "
        "PSD in (mm/s^2)^2/Hz",
        "freq,psd_x,psd_y,psd_z,psd_xyz",
    ]
    for i, f in enumerate(freq):
        lines.append(
            ",".join([f"{f:.1f}"] + [f"{cols[c][i]:.3f}" for c in list(MODES) + ["psd_xyz"]])
        )
    Path(__file__).with_name("printer_resonances.csv").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
