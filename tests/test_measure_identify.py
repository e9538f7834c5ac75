"""Identification: simulated ring-downs and noisy spectra recovered within their stated ranges,
the main peaks of real measurements, and identify -> problem file -> solve."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import shapedesign as sd
from shapedesign.cli import app
from shapedesign.measure import read_measurement
from shapedesign.measure.peaks import spectrum_peaks
from shapedesign.measure.ringdown import ringdown_modes

DATA = Path(__file__).resolve().parents[1] / "problems" / "data"
runner = CliRunner()


def _inside(value, bounds):
    return bounds[0] <= value <= bounds[1]


@pytest.mark.parametrize("noise", [0.0, 0.01, 0.05])
@pytest.mark.parametrize("seed", [0, 1])
def test_ring_down_modes_recovered_within_ranges(noise, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(0, 2.0, 1e-3)
    truth = [(5.0, 0.02, 1.0, 0.3), (13.0, 0.05, 0.5, 1.0), (31.0, 0.01, 0.2, -0.5)]
    y = 0.7 + sum(
        a * np.exp(-z * 2 * np.pi * f * t) * np.cos(2 * np.pi * f * np.sqrt(1 - z * z) * t + ph)
        for f, z, a, ph in truth
    )
    modes = ringdown_modes(t, y + noise * rng.standard_normal(t.size))
    assert len(modes) == 3
    for (f, z, _, _), m in zip(
        sorted(truth), sorted(modes, key=lambda m: m.frequency), strict=True
    ):
        assert _inside(f, m.frequency_range) and _inside(z, m.damping_range)
        assert m.frequency_range[1] - m.frequency_range[0] < 0.02 * f  # and the ranges are tight


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_noisy_spectrum_peaks_recovered_within_ranges(seed):
    rng = np.random.default_rng(seed)
    f = np.arange(0, 200, 1.5625)
    truth = [(42.0, 0.06, 1.0), (77.0, 0.04, 0.4)]
    p = 1e-3 + sum(
        a * (2 * z) ** 2 / ((1 - (f / fi) ** 2) ** 2 + (2 * z * f / fi) ** 2) for fi, z, a in truth
    )
    # A Welch estimate of 40 averages scatters like chi-square / 40.
    peaks = spectrum_peaks(f, p * rng.chisquare(40, f.size) / 40)
    assert len(peaks) == 2
    for (fi, z, _), pk in zip(truth, sorted(peaks, key=lambda q: q.frequency), strict=True):
        assert _inside(fi, pk.frequency_range) and _inside(z, pk.damping_range)


@pytest.mark.parametrize("name", ["ender3_x", "ender3_y", "voron24_x", "switchwire_y"])
def test_real_measurement_main_peak(name):
    m = read_measurement(DATA / f"{name}.csv")
    f, p = m.frequencies, m.series("xyz")
    main = spectrum_peaks(f, p)[0]
    df = f[1] - f[0]
    assert abs(main.frequency - f[np.argmax(p)]) <= 1.5 * df
    assert 0.01 < main.damping_ratio < 0.3
    assert main.frequency_range[0] < main.frequency < main.frequency_range[1]


def test_identify_writes_a_problem_that_solves(tmp_path):
    t = np.arange(0, 3.0, 2e-3)
    y = np.exp(-0.03 * 2 * np.pi * 2.0 * t) * np.cos(2 * np.pi * 2.0 * t)
    data = tmp_path / "ring.csv"
    data.write_text("time,value\n" + "\n".join(f"{a},{b}" for a, b in zip(t, y, strict=True)))
    problem = tmp_path / "p.yaml"
    result = runner.invoke(app, ["identify", str(data), "-o", str(problem)])
    assert result.exit_code == 0, result.output
    spec = sd.load_problem(problem)
    mode = spec.modes[0]
    assert _inside(2.0, mode.frequency_range) and _inside(0.03, mode.damping_range)
    designed = sd.design(spec)
    assert designed.success and designed.verification.passed
    f = np.linspace(*mode.frequency_range, 50)
    assert np.max(sd.residual_vibration(designed.shaper, f, 0.03)) <= 0.05 + 1e-6


def test_identify_bad_file_is_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,value\n0,1\n0.1,x\n")
    result = runner.invoke(app, ["identify", str(bad)])
    assert result.exit_code == 2 and "bad.csv:3: column 2" in result.output
