"""sd.tune on the shipped real measurements, checked by an evaluation written from the README.

The independent evaluation below restates ``shared/data/resonances/README.md`` with plain numpy
(it does not use :mod:`shapedesign.sensitivity` or :mod:`shapedesign.tuning.score`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.measure import read_measurement
from shapedesign.tuning.builtins import calibrate
from shapedesign.tuning.score import PrinterSpectrum

DATA = Path(__file__).resolve().parents[1] / "problems" / "data"
FILES = ("ender3_x", "ender3_y", "voron24_x", "switchwire_y")


def _weights(path):
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    f, psd = rows[:, 0], rows[:, 4]
    p = psd / (f + 0.1)
    low = f < 10.0
    p[low] *= np.exp(1.0 - (10.0 / (f[low] + 0.1)) ** 2)
    keep = f <= 200.0
    return f[keep], p[keep]


def independent_vibrations(amplitudes, times, path) -> float:
    f, p = _weights(path)
    a = np.asarray(amplitudes, float) / np.sum(amplitudes)
    t = np.asarray(times, float)
    thr = p.max() / 20.0
    worst = 0.0
    for zeta in (0.075, 0.1, 0.15):
        omega = 2 * math.pi * f[:, None]
        wd = omega * math.sqrt(1 - zeta**2)
        w = a * np.exp(-zeta * omega * (t[-1] - t))
        v = np.hypot((w * np.cos(wd * t)).sum(1), (w * np.sin(wd * t)).sum(1))
        left = np.maximum(v * p - thr, 0).sum() / np.maximum(p - thr, 0).sum()
        worst = max(worst, left)
    return worst


def independent_smoothing(amplitudes, times, scv=5.0, accel=5000.0) -> float:
    a = np.asarray(amplitudes, float) / np.sum(amplitudes)
    t = np.asarray(times, float)
    d = t - a @ t
    after = d >= 0
    off90 = math.sqrt(2) * np.sum(a[after] * (scv + accel / 2 * d[after]) * d[after])
    off180 = np.sum(a * accel / 2 * d**2)
    return max(off90, off180)


@pytest.fixture(scope="module")
def builtins():
    """Klipper's zv, mzv and ei as its calibration fits them, per file."""
    out = {}
    for name in FILES:
        m = read_measurement(DATA / f"{name}.csv")
        spectrum = PrinterSpectrum.from_psd(m.frequencies, m.series("xyz"))
        fits = {f.name: f for f in calibrate("klipper", spectrum)}
        out[name] = {k: fits[k] for k in ("zv", "mzv", "ei")}
    return out


def test_builtin_figures_agree_with_the_independent_evaluation(builtins):
    for name, fits in builtins.items():
        for fit in fits.values():
            s = fit.shaper
            path = DATA / f"{name}.csv"
            assert fit.vibrations == pytest.approx(
                independent_vibrations(s.amplitudes, s.times, path), abs=1e-9
            )
            assert fit.smoothing == pytest.approx(
                independent_smoothing(s.amplitudes, s.times), rel=1e-12
            )


# (file, Klipper built-in whose smoothing is the bound, target). Custom lists of <= 5 pulses
# (Kalico bleeding-edge, RepRapFirmware 3.6) and Klipper master's parameterised family; the
# built-ins leave more than 1 % (the ratio: at most the worst case, 0.88 for a custom list)
# except where noted.
CASES = [
    ("ender3_x", "zv", "kalico-bleeding-edge"),
    ("ender3_y", "zv", "rrf-3.6"),
    ("voron24_x", "mzv", "rrf-3.6"),  # the built-in leaves 0: the design must too
    ("ender3_x", "mzv", "klipper"),
    ("switchwire_y", "zv", "klipper"),
    ("voron24_x", "zv", "klipper-0.13"),  # under 1 %: never worse (named types only)
]


@pytest.mark.parametrize("name,builtin,target", CASES)
def test_best_loadable_beats_the_builtin_at_its_smoothing(builtins, name, builtin, target):
    fit = builtins[name][builtin]
    path = DATA / f"{name}.csv"
    result = sd.tune(path, firmware=target, max_smoothing=fit.smoothing)
    assert result.success, result.message
    s = result.shaper
    assert s.n_impulses <= (10 if target.startswith("klipper") else 5)
    # Reported figures are those of the returned impulses, by the README's definitions.
    ours = independent_vibrations(s.amplitudes, s.times, path)
    assert result.vibrations == pytest.approx(ours, abs=2e-3)
    assert result.smoothing == pytest.approx(independent_smoothing(s.amplitudes, s.times), abs=2e-3)
    # The bound holds as the firmware executes the config (its clock, its normalisation).
    axis = "y" if name.endswith("_y") else "x"
    executed = sd.firmware.parse(result.config, target, axis)
    assert executed.isclose(s, atol=1e-9)
    assert independent_smoothing(executed.amplitudes, executed.times) <= fit.smoothing * (1 + 1e-9)
    if fit.vibrations > 0.01:
        assert ours <= (0.9 if target.startswith("klipper") else 0.88) * fit.vibrations
    assert ours <= fit.vibrations + 1e-9


def test_a_measurement_not_tuned_against_keeps_the_rules():
    # Another CC0 resonance test of the same Ender 3 (bassco/klipper-configs,
    # ender3/resonances_y_20210130_221343.csv), never used while tuning the search.
    path = Path(__file__).resolve().parent / "data" / "ender3_y_20210130.csv"
    m = read_measurement(path)
    spectrum = PrinterSpectrum.from_psd(m.frequencies, m.series("xyz"))
    fits = {f.name: f for f in calibrate("klipper", spectrum)}
    for builtin, target in (("mzv", "klipper"), ("zv", "rrf-3.6")):
        fit = fits[builtin]
        result = sd.tune(path, firmware=target, max_smoothing=fit.smoothing)
        assert result.success, result.message
        s = result.shaper
        ours = independent_vibrations(s.amplitudes, s.times, path)
        assert independent_smoothing(s.amplitudes, s.times) <= fit.smoothing * (1 + 1e-9)
        assert ours <= (0.9 if target == "klipper" else 0.88) * fit.vibrations, (builtin, target)
