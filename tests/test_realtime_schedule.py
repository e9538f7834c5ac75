"""Scheduled (time-varying) shaping: table interpolation, the read-form filter, crane hoisting."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapedesign import library
from shapedesign.plants import Crane, simulate
from shapedesign.realtime import (
    SCHEDULE_INTERPOLATIONS,
    SCHEDULE_TIMINGS,
    ScheduledShaperFilter,
    ShaperFilter,
    ShaperSchedule,
)
from shapedesign.sensitivity import residual_vibration
from shapedesign.shaper import Shaper

G = 9.81
LENGTHS = np.linspace(2.0, 8.0, 7)  # cable lengths of the offline table, metres
# Phase timing sums the mode's phase sample by sample (in extended precision where available):
# its read positions carry that round-off, a few 1e-13 of a sample on x86-64.
PHASE_ATOL = 1e-11


def crane_hz(length):
    """Pendulum frequency sqrt(g/L)/(2 pi) in Hz."""
    return np.sqrt(G / np.asarray(length, dtype=float)) / (2 * np.pi)


def crane_schedule(interpolation="impulse", damping_ratio=0.0, design=library.zvd):
    return ShaperSchedule.from_function(
        LENGTHS, lambda L: design(crane_hz(L), damping_ratio), interpolation, frequency=crane_hz
    )


@pytest.mark.parametrize("timing", SCHEDULE_TIMINGS)
@pytest.mark.parametrize("length", [2.0, 5.0, 8.0, 1.0, 9.5])  # entries, and clipped outside
def test_constant_parameter_is_the_time_invariant_filter(timing, length):
    sched = crane_schedule(damping_ratio=0.05)
    dt = 0.01
    u = np.random.default_rng(0).normal(size=2500)
    y = ScheduledShaperFilter(sched, dt, timing).process(u, length)
    entry = sched.shapers[int(np.argmin(np.abs(LENGTHS - length)))]
    np.testing.assert_allclose(y, ShaperFilter(entry, dt).process(u), rtol=0, atol=PHASE_ATOL)


def test_between_entries_time_and_phase_timing_are_their_own_lti_shapers():
    sched = crane_schedule(damping_ratio=0.05)
    dt, length = 0.01, 3.37
    u = np.random.default_rng(1).normal(size=2000)
    by_time = ScheduledShaperFilter(sched, dt, "time").process(u, length)
    np.testing.assert_allclose(
        by_time, ShaperFilter(sched(length), dt).process(u), rtol=0, atol=1e-12
    )
    # Phase timing puts impulse i at phase_i / omega(L): the ZVD of the true frequency.
    by_phase = ScheduledShaperFilter(sched, dt, "phase").process(u, length)
    exact = library.zvd(float(crane_hz(length)), 0.05)
    np.testing.assert_allclose(
        by_phase, ShaperFilter(exact, dt).process(u), rtol=0, atol=PHASE_ATOL
    )


@pytest.mark.parametrize("interpolation", SCHEDULE_INTERPOLATIONS)
def test_phase_timing_with_entries_that_differ(interpolation):
    """Damping growing along the table (a loaded bed): amplitudes and phases both interpolate."""
    params = np.array([1.0, 2.0, 3.0])
    zetas = [0.0, 0.05, 0.15]
    shapers = [library.ei(2.0 / p, z) for p, z in zip(params, zetas, strict=True)]
    sched = ShaperSchedule(params, shapers, interpolation, frequency=2.0 / params)
    dt, p = 0.005, 2.3
    u = np.random.default_rng(4).normal(size=1500)
    y = ScheduledShaperFilter(sched, dt, "phase").process(u, p)
    # Impulse i at phase phi_i(p) on a mode at f(p) (interpolated between entries) is the
    # time-invariant shaper with times phi_i / (2 pi f(p)).
    amps = sched.impulses([p])[0][0]
    times = sched.phases([p])[0] / (2 * np.pi * sched.frequency([p])[0])
    lti = Shaper.from_impulses(amps, times)
    np.testing.assert_allclose(y, ShaperFilter(lti, dt).process(u), rtol=0, atol=PHASE_ATOL)
    # Per-entry frequencies interpolate linearly: 30 % of the way from the 2 to the 3 entry.
    np.testing.assert_allclose(sched.frequency([p]), 0.7 * (2.0 / 2.0) + 0.3 * (2.0 / 3.0))


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(SCHEDULE_TIMINGS),
    st.sampled_from(SCHEDULE_INTERPOLATIONS),
    st.integers(0, 2**32 - 1),
    st.lists(st.integers(1, 400), min_size=1, max_size=4),
)
def test_step_and_blocks_agree_and_dc_passes(timing, interpolation, seed, sizes):
    rng = np.random.default_rng(seed)
    sched = crane_schedule(interpolation, damping_ratio=0.1)
    n = 900
    u = rng.normal(size=n)
    lengths = np.clip(5.0 + np.cumsum(rng.normal(scale=0.05, size=n)), 1.5, 8.5)
    dt = 0.02
    f = ScheduledShaperFilter(sched, dt, timing)
    stepped = np.array([f.step(v, p) for v, p in zip(u, lengths, strict=True)])
    f.reset()
    out, i, j = [], 0, 0
    while i < n:
        k = sizes[j % len(sizes)]
        out.append(f.process(u[i : i + k], lengths[i : i + k]))
        i, j = i + k, j + 1
    np.testing.assert_allclose(np.concatenate(out), stepped, rtol=0, atol=PHASE_ATOL)
    # A constant command passes unchanged however wildly the parameter jumps.
    f.reset(1.7)
    y = f.process(np.full(n, 1.7), rng.uniform(1.0, 9.0, size=n))
    np.testing.assert_allclose(y, 1.7, rtol=0, atol=1e-12)


@pytest.mark.parametrize("timing", SCHEDULE_TIMINGS)
def test_long_stepping_matches_process(timing):
    """Past several trims of step()'s lists, and switching between step and process."""
    rng = np.random.default_rng(7)
    sched = crane_schedule("blend", damping_ratio=0.05)
    n = 5000
    u = rng.normal(size=n)
    lengths = 5.0 + 3.0 * np.sin(np.linspace(0.0, 12.0, n))
    f = ScheduledShaperFilter(sched, 0.05, timing)
    ref = f.process(u, lengths)
    f.reset()
    mixed = [f.step(v, p) for v, p in zip(u[:3000], lengths[:3000], strict=True)]
    mixed.append(f.process(u[3000:3100], lengths[3000:3100]))
    mixed += [f.step(v, p) for v, p in zip(u[3100:], lengths[3100:], strict=True)]
    np.testing.assert_allclose(np.hstack(mixed), ref, rtol=0, atol=PHASE_ATOL)
    assert f.samples == n
    with pytest.raises(ValueError, match="finite"):
        f.step(np.nan, 5.0)


def test_write_ahead_buffer_would_sag_while_the_read_form_does_not():
    """Why the scheduled filter reads history: Fig. 9.17's write-ahead buffer, fed with delays
    that grow while the payload is lowered, emits fewer shares per sample than it receives."""
    sched = crane_schedule()
    dt, n = 0.01, 2000
    lengths = np.linspace(2.0, 8.0, n)
    amps, times = sched.impulses(lengths)
    # Reference write-ahead implementation: input m writes A_i(m) at m + t_i(m)/dt (linear split).
    out = np.zeros(n + int(times.max() / dt) + 2)
    for m in range(n):
        pos = m + times[m] / dt
        lo = np.floor(pos).astype(int)
        frac = pos - lo
        np.add.at(out, lo, amps[m] * (1 - frac))
        np.add.at(out, lo + 1, amps[m] * frac)
    settled = slice(int(times[0].max() / dt) + 10, n)
    # Sags by sum A_i / (1 + dk_i/dn): about 0.93 here (the last delay grows 0.14 sample/sample).
    assert out[settled].mean() < 0.95
    f = ScheduledShaperFilter(sched, dt, "time")
    f.reset(1.0)
    np.testing.assert_allclose(f.process(np.ones(n), lengths), 1.0, rtol=0, atol=1e-12)


def test_interpolated_switching_has_no_jump_nearest_does():
    sched = {i: crane_schedule(i, damping_ratio=0.05) for i in SCHEDULE_INTERPOLATIONS}
    dt, n = 0.01, 3000
    ramp = 0.5 * dt * np.arange(n)  # trolley position ramp at 0.5 m/s
    lengths = np.linspace(2.0, 8.0, n)  # lowered through the whole table in 30 s
    du = np.abs(np.diff(ramp)).max()
    jumps = {
        i: np.abs(np.diff(ScheduledShaperFilter(s, dt, "time").process(ramp, lengths))).max()
        for i, s in sched.items()
    }
    assert jumps["impulse"] <= 1.05 * du
    assert jumps["blend"] <= 1.05 * du
    assert jumps["nearest"] > 10 * du


def test_table_residual_vibration_between_entries():
    """Interpolation error the schedule leaves, against one shaper designed at the mid length."""
    sweep = np.linspace(2.0, 8.0, 601)
    v = {
        i: crane_schedule(i, damping_ratio=0.05).residual_vibration(sweep, damping_ratio=0.05)
        for i in SCHEDULE_INTERPOLATIONS
    }
    on_entries = np.isin(np.round(sweep, 9), LENGTHS)
    for i in SCHEDULE_INTERPOLATIONS:
        assert v[i][on_entries].max() < 1e-12  # ZVD is exact at every entry
    assert v["impulse"].max() < 1e-3
    assert v["blend"].max() > 10 * v["impulse"].max()
    assert v["nearest"].max() > 10 * v["impulse"].max()
    fixed = library.zvd(float(crane_hz(5.0)), 0.05)
    fixed_v = residual_vibration(fixed, crane_hz(sweep), 0.05)
    assert fixed_v.max() > 0.4 and v["nearest"].max() < 0.05


def _hoist(l0, l1, duration):
    """Smooth cable-length profile L(t) from l0 to l1 over duration s, and its rate."""

    def length(t):
        s = min(max(t / duration, 0.0), 1.0)
        return l0 + (l1 - l0) * (3 * s * s - 2 * s**3)

    def rate(t):
        s = t / duration
        return (l1 - l0) * (6 * s - 6 * s * s) / duration if 0.0 < s < 1.0 else 0.0

    return length, rate


@pytest.mark.parametrize(
    "l0, l1, hoist_time, move_time, design",
    [
        (2.0, 8.0, 20.0, 10.0, library.zvd),  # lowering while moving
        (8.0, 2.0, 8.0, 5.0, library.zvd),  # fast hoisting
        (2.0, 8.0, 20.0, 10.0, library.ei),
    ],
)
def test_crane_hoisting_schedule_beats_fixed_mid_length_shaper(
    l0, l1, hoist_time, move_time, design
):
    """Trolley speed command 0.5 m/s for move_time s while the cable changes (nonlinear model)."""
    length, rate = _hoist(l0, l1, hoist_time)
    crane = Crane(length, input="velocity", cable_rate=rate)
    dt = 0.01
    t = np.arange(0.0, hoist_time + 30.0, dt)
    baseline = np.where(t < move_time, 0.5, 0.0)
    measured = np.array([length(ti) for ti in t])
    sched = crane_schedule(design=design)
    commands = {
        "unshaped": baseline,
        "fixed": ShaperFilter(design(float(crane_hz(5.0))), dt).process(baseline),
        "phase": ScheduledShaperFilter(sched, dt, "phase").process(baseline, measured),
        "time": ScheduledShaperFilter(sched, dt, "time").process(baseline, measured),
    }
    sway = {k: simulate(crane, c, t, method="RK45").residual_vibration for k, c in commands.items()}
    # Every command ends at the same speed (zero): the shaped ones only later.
    for c in commands.values():
        assert c[-1] == pytest.approx(0.0, abs=1e-12)
    assert sway["phase"] < sway["fixed"] / 5
    assert sway["fixed"] > 0.03  # metres of payload sway
    if design is library.ei:
        # EI keeps V = 5 % at its design mode on purpose: the floor is 5 % of the unshaped sway.
        assert sway["phase"] < 0.07 * sway["unshaped"]
    else:
        assert sway["phase"] < sway["time"]
        assert sway["phase"] < 0.01


def test_state_reset_and_restore():
    rng = np.random.default_rng(2)
    sched = crane_schedule()
    u = rng.normal(size=1200)
    lengths = np.linspace(2.5, 7.5, 1200)
    f = ScheduledShaperFilter(sched, 0.01)
    assert f.timing == "phase"
    ref = f.process(u, lengths)
    f.reset()
    assert f.samples == 0
    np.testing.assert_array_equal(f.process(u, lengths), ref)
    f.reset()
    f.process(u[:444], lengths[:444])
    saved = f.state
    f.process(u[:100], lengths[:100])
    f.restore(saved)
    assert f.samples == 444
    np.testing.assert_allclose(
        f.process(u[444:], lengths[444:]), ref[444:], rtol=0, atol=PHASE_ATOL
    )
    other = ScheduledShaperFilter(sched, 0.02)
    with pytest.raises(ValueError, match="state"):
        other.restore(saved)


def test_blend_handles_different_impulse_counts():
    shapers = [library.zv(1.0), library.zvd(0.8), library.zvdd(0.6)]
    with pytest.raises(ValueError, match="shapers"):
        ShaperSchedule([1.0, 2.0, 3.0], shapers)
    sched = ShaperSchedule([1.0, 2.0, 3.0], shapers, "blend")
    mid = sched(1.5)
    expected = Shaper.from_impulses(
        np.concatenate([0.5 * shapers[0].amplitudes, 0.5 * shapers[1].amplitudes]),
        np.concatenate([shapers[0].times, shapers[1].times]),
    )
    assert mid.isclose(expected, atol=1e-12)
    assert sched(0.0) == shapers[0] and sched(7.0) == shapers[2]


def test_bad_input():
    s = library.zvd(1.0)
    with pytest.raises(ValueError, match="parameters"):
        ShaperSchedule([2.0, 1.0], [s, s])
    with pytest.raises(ValueError, match="shapers"):
        ShaperSchedule([1.0, 2.0], [s])
    with pytest.raises(ValueError, match="interpolation"):
        ShaperSchedule([1.0], [s], "spline")
    with pytest.raises(ValueError, match="frequency"):
        ShaperSchedule([1.0, 2.0], [s, s], frequency=[1.0])
    with pytest.raises(ValueError, match="frequency"):
        ShaperSchedule([1.0, 2.0], [s, s], frequency=[1.0, -1.0])
    bare = ShaperSchedule([1.0, 2.0], [s, s])
    with pytest.raises(ValueError, match="timing"):
        ScheduledShaperFilter(bare, 0.01, "phase")
    with pytest.raises(ValueError, match="timing"):
        ScheduledShaperFilter(bare, 0.01, "future")
    with pytest.raises(ValueError, match="schedule"):
        ScheduledShaperFilter(s, 0.01)
    with pytest.raises(ValueError, match="sample_time"):
        ScheduledShaperFilter(bare, -1.0)
    f = ScheduledShaperFilter(bare, 0.01)
    assert f.timing == "time"
    with pytest.raises(ValueError, match="parameters"):
        f.process(np.ones(5), np.ones(4))
    with pytest.raises(ValueError, match="parameters"):
        f.process(np.ones(2), [1.0, np.nan])
    with pytest.raises(ValueError, match="frequency"):
        bare.frequency([1.0])
