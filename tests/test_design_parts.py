"""The designer's parts: formulation, extraction, search bounds and the continuous polish."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign import solvers as backends
from shapedesign.design.extract import grid_shaper, merge_runs
from shapedesign.design.finish import _collapse
from shapedesign.design.formulation import (
    base_time_step,
    build_program,
    requirements,
    zero_vibration_rows,
)
from shapedesign.design.polish import Polisher
from shapedesign.design.search import GridSolver, duration_lower_bound, search
from shapedesign.sensitivity import residual_vibration
from shapedesign.shaper import Shaper
from shapedesign.spec import ShaperSpec

DAMPED_BAND = ShaperSpec(
    modes=[
        {
            "frequency": {"min": 0.8, "max": 1.2},
            "damping_ratio": {"min": 0.0, "max": 0.1},
            "tolerance": 0.05,
        }
    ],
    resolution={"damping_points": 3},
)


def test_cone_rows_are_the_residual_vibration():
    req = requirements(DAMPED_BAND)
    program = build_program(req, 50, 0.02, "minimax")
    rng = np.random.default_rng(1)
    x = np.zeros(program.n_variables)
    x[:51] = rng.uniform(0.0, 1.0, 51)  # last grid amplitude non-zero: t_N is the last impulse
    v_cone = np.linalg.norm(program.body @ x, axis=1)
    shaper = Shaper(x[:51], program.times)
    v_true = residual_vibration(shaper, req.frequency, req.damping_ratio)
    np.testing.assert_allclose(v_cone, v_true, rtol=1e-12)
    # One cone per design point of the box; the minimax level scales each by its tolerance.
    assert program.head.shape[0] == req.frequency.size == 42 * 3
    np.testing.assert_allclose(program.head[:, program.index["v"]], 0.05)


def test_trailing_zero_makes_the_grid_constraint_optimistic():
    # design.md §2: V_true = exp(zeta omega (t_N - t_n)) V_grid when the last slots are empty.
    req = requirements(DAMPED_BAND)
    program = build_program(req, 60, 0.02, "minimax")
    zvd = sd.library.zvd(1.0, 0.1)
    x = np.zeros(program.n_variables)
    idx = np.round(zvd.times / 0.02).astype(int)
    x[idx] = zvd.amplitudes  # ends at slot 50, grid ends at 60
    v_grid = np.linalg.norm(program.body @ x, axis=1)
    shifted = Shaper(zvd.amplitudes, idx * 0.02)
    v_true = residual_vibration(shifted, req.frequency, req.damping_ratio)
    factor = np.exp(req.damping_ratio * 2 * np.pi * req.frequency * (60 - 50) * 0.02)
    np.testing.assert_allclose(v_true, factor * v_grid, rtol=1e-10, atol=1e-15)
    held = build_program(req, 60, 0.02, "minimax", last_sign=1)
    assert held.lower[60] > 0


def test_zero_vibration_rows_annihilate_zvd():
    for zeta in (0.0, 0.1):
        zvd = sd.library.zvd(1.0, zeta)
        rows = zero_vibration_rows(zvd.times, 1.0, zeta, 1)
        assert rows.shape == (4, 3)
        np.testing.assert_allclose(rows @ zvd.amplitudes, 0.0, atol=1e-12)
        zv = sd.library.zv(1.0, zeta)
        # ZV has no zero derivative: the first-moment rows do not vanish.
        assert np.abs(zero_vibration_rows(zv.times, 1.0, zeta, 1) @ zv.amplitudes).max() > 0.1


def test_signed_sparse_program_and_bounds():
    spec = ShaperSpec(
        modes=[{"frequency": 1.0, "zero_vibration": True}],
        amplitudes={"min": -1.0, "max": 1.0},
        partial_sums={"min": 0.0, "max": 1.0},
    )
    program = build_program(requirements(spec), 67, 0.005, "sparse")
    assert program.kind == "sparse" and "u" in program.index
    sol = backends.get("clarabel")(program)
    assert sol.ok
    a = program.amplitudes(sol.x)
    assert a.sum() == pytest.approx(1.0, abs=1e-9)
    assert np.all(np.cumsum(a) >= -1e-8) and np.all(np.cumsum(a) <= 1 + 1e-8)
    assert np.any(a < -0.5)  # a negative impulse, as UM-ZV has


def test_build_program_rejects_unknown_kind():
    with pytest.raises(ValueError, match="kind"):
        build_program(requirements(DAMPED_BAND), 10, 0.1, "feasibility")


def test_time_step_defaults():
    mode = {"frequency": {"min": 2.0, "max": 4.0}, "tolerance": 0.05}
    assert base_time_step(ShaperSpec(modes=[mode])) == pytest.approx(1 / 800)
    assert base_time_step(ShaperSpec(modes=[mode], sample_time=0.002)) == 0.002
    spec = ShaperSpec(modes=[mode], resolution={"time_step": 0.003})
    assert base_time_step(spec) == 0.003


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(min_value=0.01, max_value=1.0), min_size=2, max_size=6),
    st.integers(min_value=1, max_value=3),
)
def test_merge_runs_keeps_sum_and_first_moment(weights, width):
    # Runs of `width` adjacent slots separated by gaps of empty slots.
    dt = 0.01
    a = []
    for w in weights:
        a += [w / width] * width + [0.0] * 3
    a = np.array(a[:-3])
    t = np.arange(a.size) * dt
    merged = merge_runs(a, t)
    assert merged.n_impulses == len(weights)
    assert merged.amplitudes.sum() == pytest.approx(a.sum(), rel=1e-12)
    # merge_runs shifts the times so the first impulse is at 0: compare moments about it.
    first = a[:width] @ t[:width] / a[:width].sum()
    assert merged.amplitudes @ merged.times == pytest.approx(a @ t - a.sum() * first, abs=1e-12)


def test_merge_runs_splits_at_a_sign_change():
    a = np.array([0.6, 0.0, 0.8, -0.8, 0.0, 0.4])
    merged = merge_runs(a, np.arange(6) * 0.1)
    np.testing.assert_allclose(merged.amplitudes, [0.6, 0.8, -0.8, 0.4])


def test_grid_shaper_drops_round_off_and_keeps_the_sum():
    a = np.array([0.5, 1e-14, 0.0, 0.5 - 1e-14])
    s = grid_shaper(a, np.arange(4) * 0.25)
    assert s.n_impulses == 2
    assert s.dc_gain == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(s.times, [0.0, 0.75])


def test_lower_bound_is_below_known_optima():
    zv = requirements(ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}]))
    assert duration_lower_bound(zv) == pytest.approx(0.5)
    ei = requirements(
        ShaperSpec(modes=[{"frequency": {"min": 0.800275, "max": 1.199725}, "tolerance": 0.05}])
    )
    assert 0.5 < duration_lower_bound(ei) < 1.0
    signed = requirements(
        ShaperSpec(
            modes=[{"frequency": 1.0, "zero_vibration": True}], amplitudes={"min": -1.0, "max": 1.0}
        )
    )
    assert duration_lower_bound(signed) == 0.0


def test_search_finds_the_shortest_grid_and_the_step_below_fails():
    req = requirements(
        ShaperSpec(modes=[{"frequency": {"min": 0.800275, "max": 1.199725}, "tolerance": 0.05}])
    )
    solver = GridSolver(req, backends.get("clarabel"))
    dt = 1 / 240
    found = search(solver, dt, None, 10.0, coarse_factor=4)
    assert found.best.feasible
    n = found.best.n_steps
    assert n * dt == pytest.approx(1.0, abs=2 * dt)
    assert not solver.solve(n - 1, dt).feasible
    limited = search(GridSolver(req, backends.get("clarabel")), dt, 0.9, 10.0, coarse_factor=4)
    assert limited.best is None and limited.longest.level > 1


def test_polish_recovers_exact_zvd_from_a_perturbed_start():
    req = requirements(
        ShaperSpec(
            modes=[
                {"frequency": 1.0, "damping_ratio": 0.1, "zero_vibration": True, "derivatives": 1}
            ]
        )
    )
    start = Shaper([0.3, 0.5, 0.2], [0.0, 0.49, 1.02])
    out = Polisher(req, 3).solve(start)
    assert out.success
    ref = sd.library.zvd(1.0, 0.1)
    np.testing.assert_allclose(out.shaper.amplitudes, ref.amplitudes, atol=1e-8)
    np.testing.assert_allclose(out.shaper.times, ref.times, atol=1e-8)
    with pytest.raises(ValueError, match="start"):
        Polisher(req, 4).solve(start)


def test_polish_exchange_points_tighten_the_band():
    req = requirements(
        ShaperSpec(
            modes=[{"frequency": {"min": 0.800275, "max": 1.199725}, "tolerance": 0.05}],
            resolution={"frequency_points": 4},
        )
    )
    polisher = Polisher(req, 3)
    loose = polisher.solve(sd.library.ei(1.0)).shaper
    # Four points miss the EI's hump at 1 Hz: the polished shaper overshoots the band there.
    f = np.linspace(0.800275, 1.199725, 2001)
    assert np.max(residual_vibration(loose, f)) > 0.05 * (1 + 1e-6)
    worst = f[np.argmax(residual_vibration(loose, f))]
    polisher.add_points([(0, worst, 0.0)])
    tight = polisher.solve(loose).shaper
    assert residual_vibration(tight, worst) <= 0.05 * (1 + 1e-6)
    assert tight.duration > loose.duration


def test_collapse_merges_coincident_impulses():
    s = Shaper([0.25, 0.25, 0.25, 0.25], [0.0, 0.5, 0.5 + 1e-9, 1.0])
    c = _collapse(s)
    assert c.n_impulses == 3
    np.testing.assert_allclose(c.amplitudes, [0.25, 0.5, 0.25])
    assert _collapse(sd.library.zvd(1.0)).isclose(sd.library.zvd(1.0))


def test_constraint_generation_matches_the_full_program():
    spec = ShaperSpec(
        modes=[
            {
                "frequency": {"min": 0.7, "max": 1.3},
                "damping_ratio": {"min": 0.0, "max": 0.1},
                "tolerance": 0.05,
            }
        ]
    )
    req = requirements(spec)
    assert req.frequency.size > 60  # generated, not solved whole
    solver = GridSolver(req, backends.get("clarabel"))
    generated = solver.solve(70, 1 / 60)
    assert solver.active.sum() < req.frequency.size
    program = build_program(req, 70, 1 / 60, "minimax")
    full = backends.get("clarabel")(program)
    assert generated.level == pytest.approx(full.x[program.index["v"]], rel=1e-7)
    # The generated solution meets every point of the box at its level.
    v = residual_vibration(
        Shaper(generated.amplitudes, generated.times), req.frequency, req.damping_ratio
    )
    assert np.max(v / req.scale) <= generated.level * (1 + 1e-7)


# -- the verifier's dense evaluation ---------------------------------------------------------------
def test_impulse_sum_path_matches_the_kernel_matrix():
    # Dense grids sum one kernel column per impulse; small ones take the kernel matrix. Both
    # must give the numbers the cone constraints are built from (vibration_kernels).
    from shapedesign.sensitivity import vibration_kernels, vibration_vector

    shaper = sd.library.ei2(1.3, 0.05)
    f = np.linspace(0.5, 2.0, 300)[None, :]
    z = np.linspace(0.0, 0.3, 40)[:, None]
    vec, dvec = vibration_vector(shaper, f, z)  # 12,000 points: the per-impulse sum
    ff, zz = np.broadcast_arrays(f, z)
    c, s = vibration_kernels(shaper.times, ff, zz)
    np.testing.assert_allclose(vec.real, c @ shaper.amplitudes, atol=1e-13)
    np.testing.assert_allclose(vec.imag, s @ shaper.amplitudes, atol=1e-13)
    # The derivative against central differences, and against the small-grid path.
    h = 1e-6
    up, _ = vibration_vector(shaper, f + h, z, derivative=False)
    down, _ = vibration_vector(shaper, f - h, z, derivative=False)
    np.testing.assert_allclose(dvec, (up - down) / (2 * h), atol=1e-6)
    small_vec, small_d = vibration_vector(shaper, ff[5, :40], zz[5, :40])
    np.testing.assert_allclose(small_vec, vec[5, :40], atol=1e-14)
    np.testing.assert_allclose(small_d, dvec[5, :40], atol=1e-12)


def test_per_impulse_band_optimum_is_reached_from_the_positive_optimum_too():
    # Cross-check of the signed time-optimal band shaper (bounds per impulse): start from the
    # positive optimum (feasible for the signed spec) with small negative impulses between
    # its impulses and polish; it lands on the shaper design() finds from its grid runs.
    from shapedesign.design.finish import Context
    from shapedesign.design.finish import polish_exchange as _polish

    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}],
        amplitudes={"min": -0.5, "max": 1.0},
    )
    found = sd.design(spec)
    assert found.success and found.statistics["per_impulse"]
    positive = sd.design(
        ShaperSpec(modes=[{"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}])
    ).shaper
    a, t = positive.amplitudes, positive.times
    eps = 1e-3
    amps = np.insert(a + eps * (a.size - 1) / a.size, np.arange(1, a.size), -eps)
    times = np.insert(t, np.arange(1, a.size), 0.5 * (t[:-1] + t[1:]))
    ctx = Context(spec, backends.get("clarabel"), {}, True)
    got = _polish(ctx, requirements(spec), Shaper(amps, times), "min-duration", None, True)
    assert got is not None and got[1].passed
    assert got[0].duration < positive.duration
    assert got[0].n_impulses == found.shaper.n_impulses
    np.testing.assert_allclose(got[0].amplitudes, found.shaper.amplitudes, atol=1e-4)
    np.testing.assert_allclose(got[0].times, found.shaper.times, atol=1e-4)


def test_tidy_drops_negligible_impulses_only_when_verification_allows():
    from shapedesign.design.finish import tidy
    from shapedesign.verify.single import verify

    spec = ShaperSpec(modes=[{"frequency": {"min": 0.85, "max": 1.15}, "tolerance": 0.05}])
    ei = sd.library.ei(1.0)
    # EI with a round-off impulse in the middle (taken from the first): still verifies.
    amps = np.r_[ei.amplitudes[0] - 1e-8, 1e-8, ei.amplitudes[1:]]
    times = np.r_[0.0, 0.25, ei.times[1:]]
    noisy = Shaper(amps, times)
    clean, report = tidy(noisy, verify(noisy, spec), spec)
    assert clean.n_impulses == 3 and report.passed and report.shaper is clean
    assert clean.amplitudes.sum() == pytest.approx(1.0, abs=1e-15)
    # A real impulse (above the threshold) stays.
    kept, _ = tidy(ei, verify(ei, spec), spec)
    assert kept is ei
    # A failing best effort is cleaned only when its worst vibration barely moves.
    short = Shaper(np.r_[0.5 - 1e-7, 1e-7, 0.5], np.r_[0.0, 0.1, 0.4])
    before = verify(short, spec)
    after_shaper, after = tidy(short, before, spec)
    assert not after.passed and after_shaper.n_impulses == 2
    assert after.worst_vibration <= before.worst_vibration * (1 + 1e-4)
