"""What a tune returns: exact renormalisation, the fallback with its reason, the other question.

``max_vibrations`` returns the least smoothing within a vibrations bound (API, problem file);
a design the firmware refuses falls back to the best built-in that loads, saying why.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign.shaper import Shaper
from shapedesign.tuning import choose
from shapedesign.tuning.choose import exact_unit
from shapedesign.tuning.family import best_form, search_space
from shapedesign.tuning.problem import TuneSpec, solve_tune

DATA = Path(__file__).resolve().parents[1] / "problems" / "data"


@given(
    st.lists(st.floats(1e-3, 1.0), min_size=2, max_size=10),
    st.floats(0.9, 1.1),
)
def test_exact_unit_sums_to_one_exactly_and_moves_nothing_else(amplitudes, total):
    a = np.asarray(amplitudes) / np.sum(amplitudes) * total
    shaper = Shaper(a, np.arange(a.size) * 1e-3)
    unit = exact_unit(shaper)
    assert abs(math.fsum(unit.amplitudes) - 1.0) <= 2.0**-53
    assert abs(float(np.sum(unit.amplitudes)) - 1.0) <= 4e-16
    assert np.allclose(unit.amplitudes, a / a.sum(), rtol=1e-12, atol=1e-15)
    assert np.array_equal(unit.times, shaper.times)


def test_a_sum_short_of_one_still_loads():
    # A polish's 0.999716 was once refused: the firmware checks the sum it is given.
    a = np.array([0.3, 0.4, 0.299716])
    config = sd.firmware.emit(exact_unit(Shaper(a, [0.0, 0.005, 0.01])), "rrf-3.6", "x")
    assert sd.firmware.parse(config, "rrf-3.6", "x").amplitudes.sum() == pytest.approx(1.0)


def test_a_refused_design_falls_back_to_the_best_builtin_and_says_why(monkeypatch):
    # Seven pulses: more than RepRapFirmware 3.6's custom list holds.
    seven = Shaper(np.full(7, 1 / 7), np.arange(7) * 2e-3, name="designed")
    monkeypatch.setattr(choose, "design_shaper", lambda *a, **k: seven)
    result = sd.tune(DATA / "voron24_x.csv", firmware="rrf-3.6")
    assert result.success and result.best.kind == "built-in" and result.config
    assert "fell back to the built-in" in result.message and "cannot load" in result.message
    assert result.smoothing <= result.max_smoothing * (1 + 1e-9)
    builtins = [c for c in result.candidates if c.smoothing <= result.max_smoothing * (1 + 1e-9)]
    assert result.vibrations == min(c.vibrations for c in builtins)


def test_nothing_within_the_bound_is_a_failure_with_the_reason():
    result = sd.tune(DATA / "ender3_y.csv", firmware="kalico", max_smoothing=1e-4)
    assert not result.success and "smoothing <= 0.0001 mm" in result.message


def test_max_vibrations_is_the_least_smoothing_within_it():
    # A custom list on RRF 3.6's 750 kHz clock (the design sits on the bound, and the clock's
    # rounding must not push it over); Klipper master's family in tests/test_tune_cli.py.
    bound = 0.02
    result = sd.tune(DATA / "ender3_x.csv", firmware="rrf-3.6", max_vibrations=bound)
    assert result.success and not result.message, result.message
    assert result.best.kind == "designed"
    assert result.vibrations <= bound * (1 + 1e-9)
    assert result.max_smoothing == result.smoothing
    # At least the max_accel of every built-in that keeps the bound (theirs at damping 0.1 are
    # the reference; the candidates are the calibration's fits).
    assert result.extra["max_accel_gain"] >= 1.0 - 1e-9
    for c in result.candidates:
        if c.vibrations <= bound:
            assert c.max_accel <= result.max_accel * (1 + 1e-9)


def test_max_vibrations_in_a_problem_file_reaches_the_tune(tmp_path):
    path = str(DATA / "switchwire_y.csv")
    spec = TuneSpec(kind="tune", measurement=path, firmware="klipper", max_vibrations=0.03)
    solved = solve_tune(spec)
    assert solved.success and solved.max_vibrations == 0.03 and solved.vibrations <= 0.03
    with pytest.raises(ValueError, match="not both"):
        TuneSpec(
            kind="tune",
            measurement="x.csv",
            firmware="klipper",
            max_vibrations=0.03,
            max_smoothing=0.1,
        )
    with pytest.raises(ValueError, match="max_vibrations"):
        TuneSpec(kind="tune", measurement="x.csv", firmware="klipper", max_vibrations=1.5)


@pytest.mark.parametrize(("value", "words"), [(0.0, "max_vibrations"), (1.0, "fraction")])
def test_bad_max_vibrations_is_named(value, words):
    with pytest.raises(sd.tuning.TuneError, match=words):
        sd.tune(DATA / "ender3_x.csv", firmware="klipper", max_vibrations=value)


def test_klipper_master_searches_its_parameterised_family():
    kinds = {(nt.name, nt.n_impulses, tuple(nt.extra)) for nt, _, _ in search_space("klipper")}
    assert ("ei", 3, ("v_tol",)) in kinds
    assert {("mzv", n, ("t",)) for n in range(3, 8)} <= kinds
    assert not any(n > 7 for name, n, _ in kinds if name == "mzv")
    # Kalico main takes no parameters beyond frequency and damping.
    assert all(
        not extra
        for _, _, extra in (
            (nt.name, nt.n_impulses, nt.extra) for nt, _, _ in search_space("kalico")
        )
    )


def test_family_answer_is_what_the_firmware_executes():
    m = sd.measure.read_measurement(DATA / "switchwire_y.csv")
    spectrum = sd.tuning.PrinterSpectrum.from_psd(m.frequencies, m.series("xyz"), m.divided)
    point = best_form("klipper", spectrum, 0.15)
    assert point is not None and point.smoothing <= 0.15
    again = sd.firmware.named(
        "klipper", point.name, point.frequency, point.damping_ratio, **dict(point.params)
    )
    assert again.isclose(point.shaper, atol=1e-12)
    assert sd.tuning.vibrations(again, spectrum) == pytest.approx(point.vibrations, abs=1e-12)
