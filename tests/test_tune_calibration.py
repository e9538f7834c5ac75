"""Each release's calibration, pinned against the release's own output on the shipped files.

``tests/data/firmware_conformance.json`` (``calibrate`` block) holds what each release's own
``calibrate_shaper.py`` printed for the four shipped measurements: every fitted type's frequency,
vibrations and smoothing, and the recommendation, for the default run, ``-s 0.1`` and (Klipper
master only) ``-v 5``. The fits here must give the same frequencies and figures to 1e-6.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shapedesign import Shaper, residual_vibration
from shapedesign.firmware import get_target
from shapedesign.measure import read_measurement
from shapedesign.tuning.builtins import calibrate, named_scan, recommend
from shapedesign.tuning.calibration import LEGACY, MASTER, rules_for, scan_frequencies, select
from shapedesign.tuning.score import (
    PrinterSpectrum,
    scaled_smoothing,
    scaled_vibrations,
    smoothing,
    vibrations,
)

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = json.loads((ROOT / "tests" / "data" / "firmware_conformance.json").read_text())
RELEASES = REFERENCE["calibrate"]["releases"]
#: Reference release -> target.
TARGET = {"klipper-master": "klipper", "klipper-0.13": "klipper-0.13", "kalico-main": "kalico"}
RUNS = {
    "default": {},
    "max_smoothing_0.1": {"max_smoothing": 0.1},
    "max_vibrations_0.05": {"max_vibrations": 0.05},
}
FILES = ("ender3_x", "ender3_y", "voron24_x", "switchwire_y")


def _spectrum(name):
    m = read_measurement(ROOT / "problems" / "data" / f"{name}.csv")
    return PrinterSpectrum.from_psd(m.frequencies, m.series("xyz"), m.divided)


SPECTRA = {name: _spectrum(name) for name in FILES}
# Kalico main's numbers equal Klipper v0.13.0's on every file and run (the conformance data's
# cross_release_identical); its default runs are checked, the -s 0.1 runs once for v0.13.0.
CASES = [
    (release, name, run)
    for release in TARGET
    for name in FILES
    for run in RELEASES[release]["files"][f"{name}.csv"]
    if release != "kalico-main" or run == "default"
]


@pytest.mark.parametrize(("release", "name", "run"), CASES)
def test_fits_and_recommendation_equal_the_release(release, name, run):
    reference = RELEASES[release]["files"][f"{name}.csv"][run]
    target = TARGET[release]
    kwargs = RUNS[run]
    fits = calibrate(target, SPECTRA[name], 5.0, **kwargs)
    assert [f.name for f in fits] == [s["name"] for s in reference["shapers"]]
    for fit, ref in zip(fits, reference["shapers"], strict=True):
        assert fit.frequency == pytest.approx(ref["freq"], abs=1e-9), (fit.name, ref)
        assert fit.vibrations == pytest.approx(ref["vibrations"], abs=1e-6), fit.name
        assert fit.smoothing == pytest.approx(ref["smoothing"], abs=1e-6), fit.name
        assert fit.score == pytest.approx(ref["score"], rel=1e-6), fit.name
    pick = recommend(fits, target, kwargs.get("max_vibrations"))
    assert pick.name == reference["recommended"]["name"]
    assert pick.frequency == pytest.approx(reference["recommended"]["freq"], abs=1e-9)


def test_the_rules_differ_where_the_releases_do():
    # Klipper master recommends mzv on voron24_x where v0.13.0 keeps zv (the reworked rules).
    fits = calibrate("klipper", SPECTRA["voron24_x"])
    assert recommend(fits, "klipper").name == "mzv"
    assert recommend(fits, "klipper-0.13").name == "zv"
    assert rules_for("klipper") is MASTER and rules_for("kalico") is LEGACY
    assert "different method" in rules_for("kalico-bleeding-edge").note
    assert "no calibration of its own" in rules_for("rrf-3.6").note


@pytest.mark.parametrize("target", ["klipper", "rrf-3.6", "marlin-ft"])
def test_vectorised_scan_equals_one_shaper_per_frequency(target):
    # The scan scores every frequency in one evaluation; each must equal the score of the type's
    # formula at that frequency (what Klipper executes; Marlin then rounds to its 1 kHz clock).
    t = get_target(target)
    name = "mzv"
    freqs = scan_frequencies(40.0)[::25]
    v, s = named_scan(t, name, SPECTRA["ender3_y"], freqs, 0.1)
    for f, vf, sf in zip(freqs, v, s, strict=True):
        shaper = t.named_type(name).shaper(f, 0.1, clocked=False)
        if target == "klipper":
            assert shaper.normalized() == t.named(name, f, 0.1)
        assert vf == pytest.approx(vibrations(shaper, SPECTRA["ender3_y"]), abs=1e-12)
        assert sf == pytest.approx(smoothing(shaper), abs=1e-12)


def test_select_follows_the_scan_rules():
    v = np.array([0.30, 0.10, 0.105, 0.2, 0.5])
    s = np.array([0.05, 0.07, 0.08, 0.09, 0.2])
    # Least vibrations at index 1; index 2 is within 1.1x but scores worse; index 1 wins.
    assert select(v, s, LEGACY) == 1
    # The smoothing bound stops the scan at index 2 (the first over 0.075): best so far is 1.
    assert select(v, s, LEGACY, max_smoothing=0.075) == 1
    # Master with a bound it cannot meet: the least smoothing under 1.1 v_best + 0.0005.
    assert select(v, s, MASTER, max_vibrations=0.01) == 1
    assert select(np.array([0.1105, 0.1]), np.array([0.05, 0.06]), MASTER, max_vibrations=0.01) == 0
    # The older rules ignore max_vibrations.
    assert select(np.array([0.1105, 0.1]), np.array([0.05, 0.06]), LEGACY, max_vibrations=0.01) == 1


@pytest.mark.parametrize(
    "shape",
    [
        Shaper([0.5, 0.5], [0.0, 0.0125]),  # ZV at 40 Hz
        Shaper([0.25, 0.5, 0.25], [0.0, 0.0125, 0.025]),  # ZVD at 40 Hz
        Shaper([1.2, -0.4, 0.2], [0.0, 0.006, 0.02]),  # signed: bins under the threshold count
    ],
)
def test_one_evaluation_of_the_score_matches_the_sensitivity_module_at_every_scale(shape):
    """``scaled_vibrations`` / ``scaled_smoothing`` (the one evaluation, vectorised over a
    frequency scan) against each scaled shaper scored from scratch: V from
    :func:`shapedesign.residual_vibration`, the calibration's excess-power fraction and Klipper's
    corner offsets written out here."""
    spectrum = SPECTRA["ender3_x"]
    scales = np.array([0.5, 0.8, 1.0, 1.7])
    f, p, thr = spectrum.frequencies, spectrum.weights, spectrum.threshold
    unit = shape.normalized()
    for s, v, smooth in zip(
        scales,
        scaled_vibrations(shape, scales, spectrum),
        scaled_smoothing(shape, scales, 5.0),
        strict=True,
    ):
        scaled = Shaper(unit.amplitudes, unit.times * s)
        left = []
        for z in spectrum.damping_ratios:
            vz = np.ones_like(f)
            vz[f > 0] = residual_vibration(scaled, f[f > 0], z)
            left.append(np.maximum(vz * p - thr, 0.0).sum())
        assert v == pytest.approx(max(left) / np.maximum(p - thr, 0.0).sum(), rel=1e-12)
        a, t = scaled.amplitudes, scaled.times
        d = t - a @ t
        ahead = d >= 0
        r90 = np.sqrt(2.0) * (a[ahead] @ ((5.0 + 2500.0 * d[ahead]) * d[ahead]))
        assert smooth == pytest.approx(max(r90, a @ (2500.0 * d**2)), rel=1e-12)
        assert smoothing(scaled) == pytest.approx(smooth, rel=1e-12)
        assert vibrations(scaled, spectrum) == pytest.approx(v, rel=1e-12)
