"""Streaming circular-buffer shaper (seed §9.2.6, Fig. 9.17): step, process, state, multi-axis."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapedesign import library
from shapedesign.realtime import (
    DEFAULT_DISCRETIZE_METHOD,
    FilterState,
    MultiAxisShaperFilter,
    ShaperFilter,
)
from shapedesign.sensitivity import residual_vibration
from shapedesign.shaper import Shaper


@st.composite
def aligned_shapers(draw):
    """Random sample-aligned shaper (negative amplitudes allowed) and its sample time."""
    sample_time = draw(st.sampled_from([1e-3, 0.004, 0.01, 0.1, 0.25]))
    n = draw(st.integers(1, 8))
    later = draw(st.lists(st.integers(1, 80), min_size=n - 1, max_size=n - 1, unique=True))
    delays = np.array([0, *sorted(later)])
    amps = draw(
        st.lists(
            st.floats(-1.5, 1.5, allow_nan=False).filter(lambda a: abs(a) > 1e-3),
            min_size=n,
            max_size=n,
        )
    )
    return Shaper(amps, delays * sample_time), sample_time


def _held(u, d):
    """The command followed by d copies of its last value (what Shaper.shape assumes)."""
    return np.concatenate([u, np.repeat(u[-1:], d)])


def _split(u, sizes):
    """Cut u into consecutive blocks with the given sizes (cycled), last block the rest."""
    blocks, i, j = [], 0, 0
    while i < u.size:
        n = sizes[j % len(sizes)]
        blocks.append(u[i : i + n])
        i, j = i + n, j + 1
    return blocks


@settings(max_examples=60, deadline=None)
@given(
    aligned_shapers(),
    st.integers(1, 300),
    st.lists(st.integers(0, 120), min_size=1, max_size=6).filter(any),
    st.integers(0, 2**32 - 1),
)
def test_step_process_and_offline_shape_agree(shaper_dt, n, sizes, seed):
    shaper, dt = shaper_dt
    u = np.random.default_rng(seed).normal(size=n)
    f = ShaperFilter(shaper, dt)
    assert f.shaper == shaper  # aligned shapers run as given
    x = _held(u, f.delay_samples)
    offline = shaper.shape(u, dt)

    stepped = np.array([f.step(v) for v in x])
    f.reset()
    blocked = np.concatenate([f.process(b) for b in _split(x, sizes)])

    assert offline.shape == stepped.shape == blocked.shape
    np.testing.assert_allclose(stepped, offline, rtol=0, atol=1e-12)
    np.testing.assert_allclose(blocked, offline, rtol=0, atol=1e-12)
    # Same addition order in both paths: identical, not merely close.
    assert np.array_equal(stepped, blocked)


def test_fig_9_17_slots():
    """10 Hz sampling, second impulse at 0.5 s: its share lands five slots ahead (seed §9.2.6)."""
    f = ShaperFilter(library.zv(1.0), sample_time=0.1)  # A = 0.5, 0.5 at 0, 0.5 s
    assert f.delay_samples == 5 and f.buffer_length == 6
    assert f.step(2.0) == 1.0  # A_0 u goes out at once
    # Slot five ahead of the emitted one is the fifth of the next outputs.
    np.testing.assert_array_equal(f.state.pending, [0, 0, 0, 0, 1.0])
    out = [f.step(0.0) for _ in range(7)]
    assert out == [0, 0, 0, 0, 1.0, 0, 0]


def test_zvd_step_response_reaches_setpoint_after_delay():
    f = ShaperFilter(library.zvd(1.0), sample_time=0.1)
    y = f.process(np.ones(15))
    np.testing.assert_allclose(y[:5], 0.25)
    np.testing.assert_allclose(y[5:10], 0.75)
    np.testing.assert_allclose(y[10:], 1.0, atol=1e-15)


def test_reset_behaves_as_new():
    rng = np.random.default_rng(1)
    shaper = library.zvdd(3.3, 0.05)
    f = ShaperFilter(shaper, 1e-3)
    f.process(rng.normal(size=777))
    for _ in range(33):
        f.step(rng.normal())
    f.reset()
    assert f.samples == 0
    u = rng.normal(size=900)
    fresh = ShaperFilter(shaper, 1e-3)
    assert np.array_equal(f.process(u), fresh.process(u))
    f.reset()
    fresh.reset()
    assert [f.step(v) for v in u[:50]] == [fresh.step(v) for v in u[:50]]


def test_reset_to_value_is_at_rest():
    shaper = library.zvd(2.0, 0.1)
    f = ShaperFilter(shaper, 1e-3)
    f.reset(3.5)
    np.testing.assert_allclose(f.process(np.full(800, 3.5)), 3.5, rtol=0, atol=1e-14)
    # Same as a filter that has been fed 3.5 for its whole delay.
    rng = np.random.default_rng(2)
    u = rng.normal(size=400)
    g = ShaperFilter(shaper, 1e-3)
    g.process(np.full(g.delay_samples, 3.5))
    f.reset(3.5)
    np.testing.assert_allclose(f.process(u), g.process(u), rtol=0, atol=1e-14)


@pytest.mark.parametrize("cut", [0, 1, 137, 499, 500, 501, 1200])
def test_state_save_restore_mid_stream(cut):
    rng = np.random.default_rng(cut)
    shaper = Shaper([0.3, -0.2, 0.6, 0.3], [0.0, 0.013, 0.25, 0.5])
    u = rng.normal(size=1500)
    reference = ShaperFilter(shaper, 1e-3).process(u)

    f = ShaperFilter(shaper, 1e-3)
    head = [f.step(v) for v in u[:cut]]
    saved = f.state
    f.process(rng.normal(size=321))  # the filter moves on; the snapshot must not
    f.restore(saved)
    assert f.samples == cut
    tail = f.process(u[cut:])
    assert np.array_equal(np.concatenate([head, tail]), reference)

    # A new filter (a restarted controller) resumes from the JSON text of the state.
    g = ShaperFilter(shaper, 1e-3)
    g.restore(FilterState.from_dict(json.loads(json.dumps(saved.to_dict()))))
    assert np.array_equal(g.process(u[cut:]), reference[cut:])


def test_restore_rejects_foreign_state():
    f = ShaperFilter(library.zvd(2.0), 1e-3)
    with pytest.raises(ValueError, match="state"):
        f.restore(ShaperFilter(library.zvd(2.5), 1e-3).state)
    with pytest.raises(ValueError, match="sample_time"):
        f.restore(ShaperFilter(library.zvd(2.0), 2e-3).state)
    with pytest.raises(ValueError, match="state"):
        f.restore({"pending": []})
    with pytest.raises(ValueError, match="missing"):
        FilterState.from_dict({"pending": []})


def test_default_off_grid_method_is_linear_and_matches_offline():
    shaper = library.zvd(37.0, 0.1)  # impulses between 1 kHz samples
    assert not shaper.is_aligned(1e-3)
    f = ShaperFilter(shaper, 1e-3)
    assert DEFAULT_DISCRETIZE_METHOD == "linear"
    assert f.shaper.isclose(shaper.discretize(1e-3, "linear"))
    assert f.design_shaper is shaper
    assert f.shaper.dc_gain == pytest.approx(1.0, abs=1e-14)
    u = np.random.default_rng(3).normal(size=200)
    np.testing.assert_allclose(
        f.process(_held(u, f.delay_samples)), shaper.shape(u, 1e-3), rtol=0, atol=1e-12
    )


def test_off_grid_methods_residual_vibration():
    """Rounding a 37 Hz, zeta 0.1 ZV to 1 kHz leaves about 4 % (closed_forms.md); phase keeps 0."""
    shaper = library.zv(37.0, 0.1)
    v = {
        m: float(residual_vibration(ShaperFilter(shaper, 1e-3, m, 37.0, 0.1).shaper, 37.0, 0.1))
        for m in ("round", "linear", "phase")
    }
    assert v["round"] == pytest.approx(0.04, abs=0.01)
    assert v["phase"] < 1e-9
    assert v["linear"] < v["round"]


def test_bad_input():
    s = library.zv(1.0)
    with pytest.raises(ValueError, match="sample_time"):
        ShaperFilter(s, 0.0)
    with pytest.raises(ValueError, match="shaper"):
        ShaperFilter([0.5, 0.5], 0.1)
    with pytest.raises(ValueError, match="method"):
        ShaperFilter(library.zv(1.3), 0.1, method="cubic")
    with pytest.raises(ValueError, match="method"):
        ShaperFilter(s, 0.1, method="cubic")  # checked even when nothing needs moving
    f = ShaperFilter(s, 0.1)
    with pytest.raises(ValueError, match="block"):
        f.process(np.ones((3, 2)))
    with pytest.raises(ValueError, match="block"):
        f.process([1.0, np.nan])
    with pytest.raises(ValueError, match="value"):
        f.reset(np.inf)
    assert f.process([]).shape == (0,)


def test_multi_axis_matches_per_axis_offline():
    rng = np.random.default_rng(4)
    shapers = [library.zv(2.0), library.zvd(3.1, 0.05), Shaper([1.2, -0.2], [0.0, 0.05])]
    dt = 1e-3
    m = MultiAxisShaperFilter(shapers, dt)
    assert m.n_axes == 3
    np.testing.assert_array_equal(
        m.delay_samples, [ShaperFilter(s, dt).delay_samples for s in shapers]
    )
    u = rng.normal(size=(600, 3))
    d = int(m.delay_samples.max())
    x = np.vstack([u, np.repeat(u[-1:], d, axis=0)])
    blocked = np.vstack([m.process(b) for b in np.array_split(x, 7)])
    for j, s in enumerate(shapers):
        offline = s.shape(u[:, j], dt)
        np.testing.assert_allclose(blocked[: offline.size, j], offline, rtol=0, atol=1e-12)
        # An axis with a shorter shaper has settled at its last value.
        np.testing.assert_allclose(blocked[offline.size :, j], u[-1, j] * s.dc_gain, atol=1e-12)
    m.reset()
    stepped = np.array([m.step(row) for row in x])
    assert np.array_equal(stepped, blocked)


def test_multi_axis_single_shaper_state_and_errors():
    rng = np.random.default_rng(5)
    s = library.zvd(5.0)
    m = MultiAxisShaperFilter(s, 1e-3, n_axes=2)
    u = rng.normal(size=(500, 2))
    ref = m.process(u)
    np.testing.assert_allclose(ref, s.shape(u, 1e-3)[:500], rtol=0, atol=1e-12)
    m.reset([1.0, -2.0])
    np.testing.assert_allclose(m.process(np.tile([1.0, -2.0], (10, 1))), [[1.0, -2.0]] * 10)
    m.reset()
    m.process(u[:123])
    saved = m.state
    m.process(u[:50])
    m.restore(saved)
    assert np.array_equal(m.process(u[123:]), ref[123:])
    with pytest.raises(ValueError, match="n_axes"):
        MultiAxisShaperFilter(s, 1e-3)
    with pytest.raises(ValueError, match="columns"):
        m.process(np.ones((4, 3)))
    with pytest.raises(ValueError, match="u"):
        m.step([1.0])
    with pytest.raises(ValueError, match="frequency"):
        MultiAxisShaperFilter([s, s], 1e-3, method="phase", frequency=[5.0, 5.0, 5.0])
    with pytest.raises(ValueError, match="state"):
        m.restore(saved[:1])
