"""The Shaper value type: validation, immutability, algebra, sampling and serialisation."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import damping, frequency, shapers

from shapedesign import library
from shapedesign.sensitivity import residual_vibration, vibration_kernels
from shapedesign.shaper import Shaper

# -- validation ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("amplitudes", "times", "pattern"),
    [
        ([0.5, 0.5], [0.0], "equal lengths"),
        ([], [], "amplitudes must not be empty"),
        ([float("nan"), 0.5], [0.0, 1.0], "amplitudes must be finite"),
        ([0.5, 0.5], [0.0, float("inf")], "times must be finite"),
        ([0.5, 0.5], [0.1, 1.0], r"times must start at 0, got times\[0\] = 0.1"),
        ([0.3, 0.3, 0.4], [0.0, 1.0, 0.5], r"times must be strictly increasing.*times\[2\]"),
        ([0.5, 0.5], [0.0, 0.0], "times must be strictly increasing"),
        ([[0.5, 0.5]], [[0.0, 1.0]], "amplitudes must be one-dimensional"),
        (["a", "b"], [0.0, 1.0], "amplitudes must be a sequence of numbers"),
    ],
)
def test_validation_names_the_argument(amplitudes, times, pattern):
    with pytest.raises(ValueError, match=pattern):
        Shaper(amplitudes, times)


def test_frozen_and_read_only():
    s = Shaper([0.25, 0.5, 0.25], [0.0, 0.5, 1.0], name="ZVD")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.amplitudes = np.ones(3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.name = "other"
    with pytest.raises(ValueError, match="read-only"):
        s.amplitudes[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        s.times[1] = 0.7
    # The shaper owns a copy: changing the caller's array does not change it.
    a = np.array([0.5, 0.5])
    s2 = Shaper(a, [0.0, 1.0])
    a[0] = 9.0
    assert s2.amplitudes[0] == 0.5


def test_basic_properties_and_equality():
    s = Shaper([0.25, 0.5, 0.25], [0, 0.5, 1.0], name="ZVD")
    assert (s.duration, s.n_impulses, len(s), s.dc_gain) == (1.0, 3, 3, 1.0)
    np.testing.assert_allclose(s.partial_sums, [0.25, 0.75, 1.0])
    assert s == Shaper([0.25, 0.5, 0.25], [0, 0.5, 1.0])  # the name is a label only
    assert hash(s) == hash(Shaper([0.25, 0.5, 0.25], [0, 0.5, 1.0]))
    assert s != Shaper([0.25, 0.5, 0.25], [0, 0.5, 1.1])
    assert "ZVD" in repr(s)


# -- algebra ---------------------------------------------------------------------------------


@given(shapers(max_impulses=4), shapers(max_impulses=4), frequency, damping)
def test_convolution_multiplies_vibration(a, b, f, zeta):
    ab = a.convolve(b)
    assert ab == a * b
    expected = residual_vibration(a, f, zeta) * residual_vibration(b, f, zeta)
    assert residual_vibration(ab, f, zeta) == pytest.approx(expected, rel=1e-7, abs=1e-10)
    assert ab.duration == pytest.approx(a.duration + b.duration, abs=1e-9)
    assert ab.dc_gain == pytest.approx(a.dc_gain * b.dc_gain, rel=1e-9, abs=1e-9)


def test_convolution_of_two_modes_cancels_both():
    s = library.zv(1.0, 0.05) * library.zvd(3.3, 0.02)
    assert residual_vibration(s, 1.0, 0.05) < 1e-12
    assert residual_vibration(s, 3.3, 0.02) < 1e-12
    # ZV * ZV at one mode is ZVD (coincident impulses merged).
    assert (library.zv(2.0) * library.zv(2.0)).isclose(library.zvd(2.0), atol=1e-14)


def test_convolve_rejects_non_shapers():
    s = library.zv(1.0)
    with pytest.raises(TypeError, match="other must be a Shaper"):
        s.convolve([1.0])
    with pytest.raises(TypeError):
        s * 2.0  # noqa: B018


@given(shapers())
def test_normalized_has_unit_gain(s):
    if abs(s.dc_gain) < 1e-6:
        with pytest.raises(ValueError, match="sum to zero"):
            Shaper(s.amplitudes - s.amplitudes.mean(), s.times).normalized()
        return
    n = s.normalized()
    assert n.dc_gain == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(n.amplitudes * s.dc_gain, s.amplitudes, rtol=1e-12, atol=1e-15)


def test_normalized_rejects_zero_gain():
    with pytest.raises(ValueError, match="sum to zero"):
        Shaper([1.0, -1.0], [0.0, 1.0]).normalized()


def test_from_impulses_sorts_merges_and_drops_zeros():
    s = Shaper.from_impulses([0.25, 0.5, 0.0, 0.25], [1.5, 2.0, 2.2, 1.5])
    assert s == Shaper([0.5, 0.5], [0.0, 0.5])
    with pytest.raises(ValueError, match="equal lengths"):
        Shaper.from_impulses([1.0], [0.0, 1.0])
    with pytest.raises(ValueError, match="all zero"):
        Shaper.from_impulses([0.0, 0.0], [0.0, 1.0])


# -- discretisation --------------------------------------------------------------------------
F37, Z37, DT = 37.0, 0.1, 1e-3


def test_rounding_leaves_four_percent():
    # closed_forms.md: rounding a 37 Hz, zeta = 0.1 ZV onto a 1 kHz grid leaves about 4 %.
    zv = library.zv(F37, Z37)
    rounded = zv.discretize(DT, "round")
    assert rounded.is_aligned(DT)
    np.testing.assert_allclose(rounded.times, [0.0, 0.014])
    assert residual_vibration(rounded, F37, Z37) == pytest.approx(0.0408, abs=5e-4)


def test_phase_preserving_split_keeps_zero_and_gain():
    zv = library.zv(F37, Z37)
    phase = zv.discretize(DT, "phase", frequency=F37, damping_ratio=Z37)
    assert phase.is_aligned(DT)
    assert residual_vibration(phase, F37, Z37) < 1e-12
    assert phase.dc_gain == pytest.approx(1.0, abs=1e-14)
    # Linear splitting keeps the mean time but not the zero; it beats rounding.
    linear = zv.discretize(DT, "linear")
    assert (
        1e-4
        < residual_vibration(linear, F37, Z37)
        < residual_vibration(zv.discretize(DT, "round"), F37, Z37)
    )


@given(shapers(max_impulses=5, max_duration=0.5, positive=True), st.floats(1e-3, 5e-3))
def test_linear_split_keeps_gain_and_mean_time(s, dt):
    d = s.discretize(dt, "linear")
    assert d.is_aligned(dt)
    assert d.dc_gain == pytest.approx(s.dc_gain, abs=1e-12)
    mean = float(s.amplitudes @ s.times)
    assert float(d.amplitudes @ d.times) == pytest.approx(mean, abs=1e-12)


@given(
    shapers(max_impulses=5, max_duration=0.5, positive=True),
    st.floats(1.0, 40.0),
    st.floats(0.0, 0.3),
)
def test_phase_split_keeps_vibration_vector(s, f, zeta):
    dt = 1e-3
    d = s.discretize(dt, "phase", frequency=f, damping_ratio=zeta)
    assert d.is_aligned(dt)
    assert d.dc_gain == pytest.approx(s.dc_gain, abs=1e-10)
    # The residual vibration measured from one common end time is unchanged at the mode.
    t_end = max(s.duration, d.duration)
    c0, s0 = vibration_kernels(s.times, f, zeta, end_time=t_end)
    c1, s1 = vibration_kernels(d.times, f, zeta, end_time=t_end)
    assert float(c1 @ d.amplitudes) == pytest.approx(float(c0 @ s.amplitudes), abs=1e-10)
    assert float(s1 @ d.amplitudes) == pytest.approx(float(s0 @ s.amplitudes), abs=1e-10)


@pytest.mark.parametrize("name", ["zvd", "ei", "mzv", "ei2"])
def test_every_method_aligns_library_shapers(name):
    s = library.get_shaper(name, frequency=7.3, damping_ratio=0.05)
    for method in ("round", "linear", "phase"):
        d = s.discretize(DT, method, frequency=7.3, damping_ratio=0.05)
        assert d.is_aligned(DT)
        assert d.dc_gain == pytest.approx(1.0, abs=1e-12)
        assert d.sample_indices(DT).dtype.kind == "i"


def test_discretize_bad_arguments():
    s = library.zv(F37, Z37)
    with pytest.raises(ValueError, match="method"):
        s.discretize(DT, "cubic")
    with pytest.raises(ValueError, match="frequency"):
        s.discretize(DT, "phase")
    for bad in (0.0, -1e-3, float("nan")):
        with pytest.raises(ValueError, match="sample_time"):
            s.discretize(bad)
    with pytest.raises(ValueError, match="sample_time"):
        s.discretize(0.02, "phase", frequency=F37)  # more than half a period per sample
    with pytest.raises(ValueError, match="not multiples of sample_time"):
        s.sample_indices(DT)


@pytest.mark.parametrize("sample_time", [1e-20, 1e-300, 5e-324])
def test_too_short_a_sample_time_is_refused_without_a_numeric_warning(sample_time):
    # Sample indices past 2^53 are no longer exact (nor int64): a clear error, not a cast of
    # an overflowed index (numpy's RuntimeWarning) or a misaligned shaper.
    aligned = Shaper([0.5, 0.5], [0.0, 0.01])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="sample_time .* too short .* 2\\^53"):
            aligned.discretize(sample_time)
        try:
            aligned.sample_indices(sample_time)
        except ValueError as exc:
            assert "sample_time" in str(exc)
        else:
            raise AssertionError("sample_indices accepted indices past 2^53")


# -- shaping sampled commands ----------------------------------------------------------------


def test_shaped_step_is_partial_sums():
    s = library.zvd(10.0, 0.1).discretize(DT, "phase", frequency=10.0, damping_ratio=0.1)
    k = s.sample_indices(DT)
    out = s.shape(np.ones(5), DT)
    assert out.shape == (5 + k[-1],)
    np.testing.assert_allclose(out[k], s.partial_sums, atol=1e-14)
    assert out[-1] == pytest.approx(1.0, abs=1e-14)


@given(st.lists(st.floats(-5, 5), min_size=1, max_size=40))
def test_shape_agrees_with_numpy_convolution(command):
    s = Shaper([0.3, -0.2, 0.9], [0.0, 0.003, 0.01])
    u = np.array(command)
    out = s.shape(u, DT)
    pulse = np.zeros(11)
    pulse[[0, 3, 10]] = s.amplitudes
    # The command is held at its last value for the shaper's 10 samples of delay.
    held = np.concatenate([u, np.full(10, u[-1])])
    np.testing.assert_allclose(out, np.convolve(held, pulse)[: held.size], atol=1e-12)


def test_shape_two_dimensional_commands():
    s = library.zv(25.0)  # times 0 and 0.02: aligned to 1 kHz
    u = np.column_stack([np.linspace(0, 1, 30), np.ones(30), -np.ones(30)])
    out = s.shape(u, DT)
    assert out.shape == (50, 3)
    for j in range(3):
        np.testing.assert_allclose(out[:, j], s.shape(u[:, j], DT), atol=1e-15)


def test_shape_discretizes_off_grid_shapers():
    s = library.zv(37.0, 0.1)
    np.testing.assert_allclose(
        s.shape(np.ones(3), DT), s.discretize(DT, "linear").shape(np.ones(3), DT)
    )
    with pytest.raises(ValueError, match="command"):
        s.shape(np.zeros((0,)), DT)
    with pytest.raises(ValueError, match="command"):
        s.shape(np.zeros((2, 2, 2)), DT)


# -- serialisation ---------------------------------------------------------------------------
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(shapers(), st.text(max_size=12))
def test_json_round_trip_is_exact(s, name):
    s = Shaper(s.amplitudes, s.times, name=name)
    back = Shaper.from_json(s.to_json())
    assert back == s
    assert back.name == name
    assert np.array_equal(back.amplitudes, s.amplitudes)
    assert np.array_equal(back.times, s.times)
    assert Shaper.from_dict(s.to_dict()) == s


@given(st.lists(finite, min_size=1, max_size=6))
def test_json_round_trip_extreme_floats(values):
    s = Shaper(values, np.arange(len(values)) * math.pi)
    assert Shaper.from_json(s.to_json()) == s


def test_from_dict_accepts_a_result_and_rejects_bad_data():
    s = library.ei(2.0)
    result = {"status": "optimal", "shaper": s.to_dict()}
    assert Shaper.from_dict(result) == s
    assert Shaper.from_json(json.dumps(result)) == s
    with pytest.raises(ValueError, match="missing times"):
        Shaper.from_dict({"amplitudes": [1.0]})
    with pytest.raises(ValueError, match="mapping"):
        Shaper.from_dict([1.0, 0.0])
    with pytest.raises(ValueError, match="not valid"):
        Shaper.from_json("{amplitudes: 1")
    with pytest.raises(ValueError, match="times must start at 0"):
        Shaper.from_json('{"amplitudes": [1.0], "times": [0.5]}')


# -- time spread ------------------------------------------------------------------------------
def test_time_spread_of_symmetric_shapers():
    """ZV at 1 Hz: two halves 0.5 s apart, so the spread is 0.25 s; ZVD: sqrt(0.125) s."""
    assert library.zv(1.0).time_spread == pytest.approx(0.25, abs=1e-12)
    assert library.zvd(1.0).time_spread == pytest.approx(np.sqrt(0.125), abs=1e-12)
    assert Shaper([1.0], [0.0]).time_spread == 0.0


def test_time_spread_is_the_standard_deviation_of_the_shaped_impulse_response():
    """Cross-check: the spread equals the std of the discretised shaped unit impulse."""
    shaper = Shaper([0.2, 0.5, 0.3], [0.0, 0.013, 0.04])
    dt = 0.001
    weights = np.diff(np.concatenate([[0.0], shaper.shape(np.ones(1), dt)]))
    k = np.arange(weights.size) * dt
    mean = weights @ k
    assert shaper.time_spread == pytest.approx(np.sqrt(weights @ (k - mean) ** 2), rel=1e-9)


def test_time_spread_of_signed_shapers():
    """UM-ZV at 1 Hz: +1, -1, +1 at 0, 1/6, 1/3 s, centroid 1/6 s, variance 2 (1/6)^2."""
    assert library.um_zv(1.0).time_spread == pytest.approx(np.sqrt(2.0) / 6.0, abs=1e-4)
    # A negative weighted variance has no spread.
    assert np.isnan(Shaper([-1.0, 3.0, -1.0], [0.0, 1.0, 2.0]).time_spread)
