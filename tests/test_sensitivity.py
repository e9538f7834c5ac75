"""The residual-vibration function against an independent scalar transcription of Eq. 9.1-9.3."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from strategies import damping, frequency, shapers

from shapedesign import library
from shapedesign.sensitivity import (
    insensitive_band,
    insensitivity,
    mode_moments,
    residual_vibration,
    sensitivity_curve,
    sensitivity_surface,
    vibration_derivative,
    vibration_kernels,
)
from shapedesign.shaper import Shaper


def scalar_vibration(amplitudes, times, f_hz, zeta):
    """Seed Eq. 9.1-9.3 written out term by term: V = e^{-zeta w t_n} sqrt(C^2 + S^2)."""
    w = 2.0 * math.pi * f_hz
    wd = w * math.sqrt(1.0 - zeta * zeta)
    tn = times[-1]
    c = s = 0.0
    for a, t in zip(amplitudes, times, strict=True):
        # Factor e^{-zeta w t_n} inside the sum so long damped shapers do not overflow.
        c += a * math.exp(zeta * w * (t - tn)) * math.cos(wd * t)
        s += a * math.exp(zeta * w * (t - tn)) * math.sin(wd * t)
    return math.sqrt(c * c + s * s)


@given(shapers(), frequency, damping)
def test_matches_scalar_loop(shaper, f, zeta):
    expected = scalar_vibration(shaper.amplitudes.tolist(), shaper.times.tolist(), f, zeta)
    assert residual_vibration(shaper, f, zeta) == pytest.approx(expected, rel=1e-9, abs=1e-12)


@given(shapers(), st.lists(frequency, min_size=1, max_size=5), st.lists(damping, min_size=1))
def test_matches_scalar_loop_on_grids(shaper, fs, zs):
    zs = zs[:4]
    v = residual_vibration(shaper, np.array(fs)[:, None], np.array(zs)[None, :])
    assert v.shape == (len(fs), len(zs))
    a, t = shaper.amplitudes.tolist(), shaper.times.tolist()
    expected = [[scalar_vibration(a, t, f, z) for z in zs] for f in fs]
    np.testing.assert_allclose(v, expected, rtol=1e-9, atol=1e-12)


def test_broadcasting_shapes_and_scalars():
    s = library.zvd(1.0)
    assert isinstance(residual_vibration(s, 1.2), float)
    assert isinstance(residual_vibration(s, np.float64(1.2), np.float64(0.1)), float)
    assert residual_vibration(s, np.linspace(0.5, 1.5, 7)).shape == (7,)
    assert residual_vibration(s, 1.0, np.linspace(0, 0.5, 4)).shape == (4,)
    assert residual_vibration(s, np.ones((2, 1, 3)), np.zeros((5, 1))).shape == (2, 5, 3)
    assert vibration_derivative(s, np.ones((3, 1)), np.zeros(4)).shape == (3, 4)
    c, sn = vibration_kernels(s.times, np.ones(6), np.zeros((2, 1)))
    assert c.shape == sn.shape == (2, 6, 3)


def test_large_grid_evaluates():
    # 1000 x 1000 (frequency, damping) points on a 3-impulse shaper; no timing assertion here
    # (speed lives in benchmarks/), but the chunked path must give the right numbers.
    s = library.zvd(1.0)
    f = np.linspace(0.2, 3.0, 1000)
    z = np.linspace(0.0, 0.9, 1000)
    v = residual_vibration(s, f[None, :], z[:, None])
    assert v.shape == (1000, 1000)
    assert np.all(np.isfinite(v))
    for i, j in [(0, 0), (999, 999), (123, 456), (500, 285)]:
        expected = scalar_vibration(s.amplitudes, s.times, f[j], z[i])
        assert v[i, j] == pytest.approx(expected, rel=1e-10, abs=1e-14)


@given(shapers(max_duration=2.0), st.floats(0.2, 5.0), damping)
def test_derivative_matches_finite_differences(shaper, f, zeta):
    assume(residual_vibration(shaper, f, zeta) > 1e-3)  # |z| is not differentiable at 0
    h = 1e-6 * f
    fd = (residual_vibration(shaper, f + h, zeta) - residual_vibration(shaper, f - h, zeta)) / (
        2 * h
    )
    scale = max(1.0, abs(fd))
    assert vibration_derivative(shaper, f, zeta) == pytest.approx(fd, abs=1e-5 * scale)


def test_derivative_zero_at_zvd_and_ei_design():
    assert abs(vibration_derivative(library.zvd(2.0, 0.1), 2.0, 0.1)) < 1e-12
    assert abs(vibration_derivative(library.ei(2.0), 2.0)) < 1e-12
    # ZV has a kink (V = 0) at its design frequency: 0 is returned there by convention.
    assert vibration_derivative(library.zv(2.0), 2.0) == 0.0


@given(shapers(), frequency, damping, st.floats(0.0, 1.0))
def test_kernels_reproduce_vibration(shaper, f, zeta, extra):
    c, s = vibration_kernels(shaper.times, f, zeta)
    v = math.hypot(float(c @ shaper.amplitudes), float(s @ shaper.amplitudes))
    assert v == pytest.approx(residual_vibration(shaper, f, zeta), rel=1e-9, abs=1e-12)
    # Measured from a later grid end t_N, the kernel is optimistic by e^{-zeta w (t_N - t_n)}
    # (design.md §2).
    t_end = shaper.duration + extra
    c, s = vibration_kernels(shaper.times, f, zeta, end_time=t_end)
    v_grid = math.hypot(float(c @ shaper.amplitudes), float(s @ shaper.amplitudes))
    factor = math.exp(zeta * 2 * math.pi * f * extra)
    assert factor * v_grid == pytest.approx(v, rel=1e-9, abs=1e-12)


def test_mode_moments_vanish_for_zvdn():
    for n in range(4):
        s = library.zvdn(n, 1.5, 0.08)
        m = mode_moments(s.amplitudes, s.times, 1.5, 0.08, derivatives=n + 1)
        np.testing.assert_allclose(np.abs(m[: n + 1]), 0.0, atol=1e-12)
        assert abs(m[n + 1]) > 1e-3  # ZVD^n stops at n derivatives
        assert abs(m[0]) == pytest.approx(residual_vibration(s, 1.5, 0.08), abs=1e-15)


def test_insensitivity_reference_and_band():
    assert insensitivity(library.zvd(3.0), 3.0) == pytest.approx(0.28713, abs=1e-5)
    assert insensitivity(library.ei(3.0), 3.0) == pytest.approx(0.399451, abs=1e-5)
    lo, hi = insensitive_band(library.zvd(3.0), 3.0)
    # The edges are where V meets the tolerance with its relative slack of 1e-6.
    assert residual_vibration(library.zvd(3.0), np.array([lo, hi])) == pytest.approx(
        [0.05 * (1 + 1e-6)] * 2, abs=1e-12
    )
    # A shaper that already exceeds the tolerance at its design point has no band.
    assert insensitivity(library.zv(1.0), 1.3) == 0.0
    assert insensitive_band(library.zv(1.0), 1.3) == (1.3, 1.3)
    # Without slack, EI touching Vtol exactly at f_n could be cut off by rounding.
    assert insensitivity(library.ei(1.0), 1.0, slack=1e-6) > 0.39


def test_curve_and_surface_data():
    s = library.zvd(1.0)
    f, v = sensitivity_curve(s, np.linspace(0.5, 1.5, 11), 0.05)
    assert f.shape == v.shape == (11,)
    np.testing.assert_allclose(v, residual_vibration(s, f, 0.05))
    f, v = sensitivity_curve(s, 1.0)
    assert v.shape == (1,)
    fs, zs, vs = sensitivity_surface(s, np.linspace(0.5, 1.5, 9), np.linspace(0, 0.2, 4))
    assert vs.shape == (4, 9)
    assert vs[2, 3] == pytest.approx(residual_vibration(s, fs[3], zs[2]))


# -- bad input ---------------------------------------------------------------------------------
BAD_FREQUENCY = [0.0, -2.0, float("nan"), float("inf"), [1.0, -1.0], []]
BAD_DAMPING = [-0.01, 1.0, 2.0, float("nan"), float("inf"), [0.1, 1.0]]


@pytest.mark.parametrize("bad", BAD_FREQUENCY)
def test_rejects_bad_frequency(bad):
    s = library.zv(1.0)
    for fn in (residual_vibration, vibration_derivative):
        with pytest.raises(ValueError, match="frequency"):
            fn(s, bad)
    with pytest.raises(ValueError, match="frequency"):
        vibration_kernels(s.times, bad)
    if np.ndim(bad) == 0:
        with pytest.raises(ValueError, match="frequency"):
            insensitivity(s, bad)


@pytest.mark.parametrize("bad", BAD_DAMPING)
def test_rejects_bad_damping(bad):
    s = library.zv(1.0)
    for fn in (residual_vibration, vibration_derivative):
        with pytest.raises(ValueError, match="damping_ratio"):
            fn(s, 1.0, bad)
    if np.ndim(bad) == 0:
        with pytest.raises(ValueError, match="damping_ratio"):
            insensitivity(s, 1.0, bad)


@pytest.mark.parametrize("bad", [0.0, -0.05, float("nan"), float("inf")])
def test_rejects_bad_tolerance(bad):
    with pytest.raises(ValueError, match="tolerance"):
        insensitivity(library.zv(1.0), 1.0, tolerance=bad)


@pytest.mark.parametrize(
    ("amplitudes", "times", "argument"),
    [([], [], "amplitudes"), ([0.5, 0.5], [0.5, 0.0], "times"), ([1.0, 1.0], [0.0, 0.0], "times")],
)
def test_empty_or_unsorted_shapers_are_rejected(amplitudes, times, argument):
    # A shaper reaches residual_vibration / insensitivity only as a validated Shaper.
    with pytest.raises(ValueError, match=argument):
        residual_vibration(Shaper(amplitudes, times), 1.0)
    with pytest.raises(ValueError, match=argument):
        insensitivity(Shaper(amplitudes, times), 1.0)
