"""Fuzzing the library's public functions with hypothesis: any argument either gives a finite
result or raises ``ValueError``/``TypeError`` naming it; never another exception, never a NaN
passed off as a number."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign.export.files import FORMATS, export_shaper
from shapedesign.spec import ProblemError, parse_problem

ANY_FLOAT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1.0, 0.5, 1.0, 1e-9]),
)
ODD = st.one_of(
    ANY_FLOAT,
    st.integers(-(10**6), 10**6),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.lists(st.floats(-2, 2), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)
FLOAT_LISTS = st.lists(ANY_FLOAT, min_size=0, max_size=6)
ARGUMENT_ERRORS = (ValueError, TypeError)


def small_shapers():
    times = st.lists(st.floats(1e-3, 1.0), min_size=0, max_size=4).map(
        lambda gaps: np.concatenate([[0.0], np.cumsum(gaps)])
    )
    return times.flatmap(
        lambda t: st.lists(st.floats(-1, 1).filter(lambda a: abs(a) > 1e-3), min_size=t.size,
                           max_size=t.size).map(lambda a: sd.Shaper(a, t))
    )  # fmt: skip


def finite(value) -> bool:
    return bool(np.all(np.isfinite(np.asarray(value, dtype=float))))


@given(FLOAT_LISTS, FLOAT_LISTS)
def test_shaper_constructors(amplitudes, times):
    for build in (sd.Shaper, sd.Shaper.from_impulses):
        try:
            s = build(amplitudes, times)
        except ARGUMENT_ERRORS as exc:
            assert str(exc)
            continue
        assert finite(s.amplitudes) and finite(s.times) and s.times[0] == 0.0
        assert np.all(np.diff(s.times) > 0)


@given(small_shapers(), ODD, ODD)
def test_vibration_functions(shaper, frequency, damping_ratio):
    for function in (sd.residual_vibration, sd.vibration_derivative):
        try:
            v = function(shaper, frequency, damping_ratio)
        except ARGUMENT_ERRORS:
            continue
        assert finite(v)
    try:
        ins = sd.insensitivity(shaper, frequency, damping_ratio)
    except ARGUMENT_ERRORS:
        return
    assert math.isfinite(ins) and ins >= 0


@given(st.sampled_from(sorted(sd.library.SHAPERS)), ODD, ODD, ODD, ODD, ODD)
def test_library_shapers(name, frequency, damping_ratio, tolerance, negative, n):
    params = {"frequency": frequency, "damping_ratio": damping_ratio}
    info = sd.library.SHAPERS[name]
    for key, value in (("tolerance", tolerance), ("negative", negative), ("n", n)):
        if key in getattr(info, "parameters", ()):
            params[key] = value
    try:
        s = sd.get_shaper(name, **params)
    except ARGUMENT_ERRORS:
        return
    assert finite(s.amplitudes) and finite(s.times)


@given(small_shapers(), ODD, st.sampled_from(["linear", "round", "phase", "cubic"]), ODD)
def test_discretize_and_filters(shaper, sample_time, method, block):
    try:
        d = shaper.discretize(sample_time, method)
    except ARGUMENT_ERRORS:
        return
    assert d.is_aligned(float(sample_time))
    try:
        f = sd.ShaperFilter(d, sample_time=sample_time)
    except ARGUMENT_ERRORS:
        return
    try:
        y = f.process(block)
    except ARGUMENT_ERRORS:
        y = None
    if y is not None:
        assert finite(y)
    before = f.state.pending.copy()
    try:
        assert math.isfinite(f.step(block))
    except ARGUMENT_ERRORS:
        assert np.array_equal(f.state.pending, before)  # a refused sample changes nothing


@given(small_shapers(), st.sampled_from(sorted(FORMATS)), st.one_of(st.none(), ANY_FLOAT))
def test_export(shaper, fmt, sample_time):
    try:
        text = export_shaper(shaper, fmt, sample_time=sample_time)
    except ARGUMENT_ERRORS:
        return
    assert isinstance(text, str) and "nan" not in text.lower().split()


SPEC_KEYS = st.sampled_from(
    ["modes", "amplitudes", "partial_sums", "sample_time", "objective", "max_duration", "x"]
)


@given(st.dictionaries(SPEC_KEYS, ODD, max_size=4), st.lists(st.dictionaries(
    st.sampled_from(["frequency", "damping_ratio", "tolerance", "zero_vibration",
                     "derivatives", "y"]), ODD, max_size=4), max_size=2))  # fmt: skip
def test_parse_problem_raises_only_problem_errors(data, modes):
    if modes:
        data = {**data, "modes": modes}
    try:
        spec = parse_problem(data)
    except ProblemError as exc:
        assert str(exc).startswith("problem")
        return
    except Exception as exc:  # pragma: no cover - the failure this test looks for
        pytest.fail(f"{type(exc).__name__} leaked from parse_problem({data!r}): {exc}")
    assert all(finite(m.frequency_range) for m in spec.modes)
