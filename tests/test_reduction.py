"""Fewer impulses than the time-optimal shaper has (:mod:`shapedesign.design.reduction`).

Cross-checks: the reduced shaper passes the independent verifier on a grid far denser than the
design's, it is never shorter than the unlimited optimum (a lower bound on every shaper of the
spec) and costs little over it; the windows and the window start keep what they must (each
impulse's own slot free, the grid solution's mass and first moment).
"""

import importlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign.spec import parse_problem

reduction = importlib.import_module("shapedesign.design.reduction")
_context = importlib.import_module("shapedesign.design.context")
_formulation = importlib.import_module("shapedesign.design.formulation")
_search = importlib.import_module("shapedesign.design.search")


def _band(lo, hi):
    return {"frequency": {"min": lo, "max": hi}, "damping_ratio": 0.0, "tolerance": 0.05}


TWO_MODES = [_band(0.9, 1.1), _band(4.0, 4.9)]


def _reduce(spec, shaper, limit):
    """``reduce_impulses`` from ``shaper`` as the limits path calls it."""
    ctx = _context.Context(spec, sd.solvers.get(spec.solver.backend), {}, True)
    req = _formulation.requirements(spec)
    solver = _search.GridSolver(req, ctx.backend, {})
    return reduction.reduce_impulses(ctx, solver, shaper, limit, _formulation.base_time_step(spec))


@pytest.fixture(scope="module")
def two_modes():
    spec = parse_problem({"modes": TWO_MODES})
    free = sd.design(spec)
    return spec, free, _reduce(spec, free.shaper, 6)


def test_two_modes_lose_an_impulse_for_a_fraction_of_a_percent(two_modes):
    _, free, found = two_modes
    assert free.success and free.shaper.n_impulses == 7
    assert set(found) and max(found) < 7 and min(found) <= 6
    for n, (shaper, report) in found.items():
        assert shaper.n_impulses == n and report.passed
        # The unlimited optimum bounds every shaper of the spec.
        assert shaper.duration >= free.shaper.duration
    # One impulse fewer costs well under 1 % (measured: 0.99482 s to 1.00075 s, +0.6 %).
    best = min(shaper.duration for shaper, _ in found.values())
    assert best <= 1.01 * free.shaper.duration


def test_the_reduced_shapers_pass_a_dense_independent_check(two_modes):
    _, _, found = two_modes
    dense = parse_problem({"modes": TWO_MODES, "resolution": {"verify_factor": 100}})
    for shaper, _ in found.values():
        report = sd.verify(shaper, dense)
        assert report.passed, report.worst_vibration
        assert np.all(shaper.amplitudes > 0) and shaper.dc_gain == pytest.approx(1)


def test_the_reduction_keeps_within_max_duration(two_modes):
    _, free, found = two_modes
    six = min((s for s, _ in found.values() if s.n_impulses <= 6), key=lambda s: s.duration)
    cap = six.duration * (1 + 1e-3)
    spec = parse_problem({"modes": TWO_MODES, "max_duration": cap})
    capped = _reduce(spec, free.shaper, 6)
    assert capped
    for shaper, report in capped.values():
        assert shaper.duration <= cap * (1 + 1e-9) and report.passed
    # The cap is inactive at the 6-impulse shaper found: the same shaper as without it.
    assert any(s.isclose(six, atol=1e-9) for s, _ in capped.values())


def test_max_impulses_returns_the_shortest_candidate_the_reduction_included(two_modes):
    _, free, found = two_modes
    limited = sd.design(parse_problem({"modes": TWO_MODES, "max_impulses": 6}))
    assert limited.success, limited.message
    assert limited.shaper.n_impulses <= 6 and "at most 6 impulses" in limited.message
    assert limited.statistics["unlimited_impulses"] == 7
    reduced = min(s.duration for s, _ in found.values() if s.n_impulses <= 6)
    assert free.shaper.duration <= limited.shaper.duration <= reduced * (1 + 1e-9)


def test_symmetric_shapers_drop_single_impulses_of_one_half_and_mirror_pairs():
    shaper = sd.Shaper([0.1, 0.2, 0.4, 0.2, 0.1], [0.0, 0.2, 0.5, 0.8, 1.0])
    drops = reduction._drops(shaper)
    singles = [d for d in drops if len(d) == 1]
    pairs = [d for d in drops if len(d) == 2]
    assert singles == [(0,), (1,), (2,)]  # lightest first, one of each mirror pair
    assert pairs == [(0, 4), (1, 3)]
    skewed = sd.Shaper([0.1, 0.2, 0.4, 0.3], [0.0, 0.2, 0.5, 1.0])
    assert reduction._drops(skewed) == [(0,), (1,), (3,), (2,)]


@st.composite
def increasing_times(draw):
    gaps = draw(st.lists(st.floats(0.01, 1.0), min_size=1, max_size=12))
    return np.concatenate([[0.0], np.cumsum(gaps)])


@settings(deadline=None)
@given(increasing_times(), st.floats(1e-4, 5e-3))
def test_every_window_holds_its_own_slot_and_nothing_far_away(times, dt):
    n = int(np.ceil(times[-1] / dt))
    held = reduction.window_mask(times, n, dt)
    grid = np.arange(n + 1) * dt
    nearest = np.rint(np.minimum(times, grid[-1]) / dt).astype(int)
    assert held.shape == (n + 1,) and not held[-1]
    assert not held[nearest].any()
    # A slot more than half the gap to the neighbour (and the minimum width) away is held.
    gaps = np.diff(times)
    nearer = np.minimum(np.r_[gaps[:1], gaps], np.r_[gaps, gaps[-1:]])
    reach = np.max(np.maximum(reduction._WINDOW_FRACTION * nearer, reduction._WINDOW_SLOTS * dt))
    far = np.min(np.abs(grid[:, None] - times[None, :]), axis=1) > reach + dt
    assert held[far].all()


@settings(deadline=None)
@given(increasing_times(), st.integers(0, 2**32 - 1))
def test_the_window_start_keeps_each_windows_mass_and_first_moment(times, seed):
    rng = np.random.default_rng(seed)
    grid = np.linspace(0.0, times[-1], 4 * times.size + 1)
    amplitudes = rng.random(grid.size) * (rng.random(grid.size) < 0.5)
    amplitudes[0] += 1e-3  # at least one impulse
    start = reduction.window_start(amplitudes, grid, times)
    # Independently: each grid impulse goes to its nearest window centre, one loop at a time.
    mass, moment = {}, {}
    for a, g in zip(amplitudes, grid, strict=True):
        if a > 0:
            k = int(np.argmin(np.abs(times - g)))
            mass[k] = mass.get(k, 0.0) + a
            moment[k] = moment.get(k, 0.0) + a * g
    keys = sorted(mass)
    expected_a = np.array([mass[k] for k in keys])
    expected_t = np.array([moment[k] / mass[k] for k in keys])
    assert start.n_impulses == len(keys) <= times.size
    np.testing.assert_allclose(start.amplitudes, expected_a, rtol=1e-12)
    # A shaper starts at t = 0: the centres up to that shift.
    np.testing.assert_allclose(start.times, expected_t - expected_t[0], rtol=1e-9, atol=1e-12)


def test_a_few_impulse_firmware_limit_keeps_the_polished_starts():
    # Three printer bands on RRF 3.6 (custom lists of at most five impulses): the reduction
    # from the 7-impulse optimum ends at 0.1659 s, the merged start polishes to 0.10575 s.
    bands = [dict(_band(lo, hi), damping_ratio=0.05) for lo, hi in ((25, 35), (50, 65), (90, 110))]
    result = sd.design(parse_problem({"modes": bands, "firmware": "rrf-3.6"}))
    assert result.success, result.message
    # 0.10577 s: solved 0.1 % inside the tolerances so that it passes on RRF's 750 kHz clock.
    assert result.shaper.n_impulses <= 5 and result.shaper.duration <= 0.10578
    sd.firmware.emit(result.shaper, "rrf-3.6")  # loads
