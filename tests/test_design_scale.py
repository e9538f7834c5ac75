"""Scale of the designer's programs: sparse assembly, no N x N intermediate (issues 11, 15)."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.design.formulation import build_program, requirements, zero_vibration_rows
from shapedesign.sensitivity import mode_moments
from shapedesign.solvers.clarabel_direct import to_clarabel


def _peak_mb(fn):
    tracemalloc.start()
    try:
        out = fn()
        return out, tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def test_zero_vibration_rows_are_the_moments_coefficients():
    # Row k applied to any amplitudes gives the Chebyshev combination sum_j c_kj M_j of
    # mode_moments' M_j, T_k(2x - 1) = sum_j c_kj x^j (no identity pushed through).
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 2.0, 40))
    t[0] = 0.0
    a = rng.normal(size=40)
    rows = zero_vibration_rows(t, 1.3, 0.07, 3)
    moments = mode_moments(a, t, 1.3, 0.07, 3)
    basis = np.polynomial.Chebyshev.basis
    power = np.polynomial.Polynomial
    coef = np.zeros((4, 4))
    for k in range(4):
        c = basis(k, domain=[0.0, 1.0]).convert(kind=power).coef
        coef[k, : c.size] = c
    np.testing.assert_allclose(rows[:4] @ a, (coef @ moments).real, atol=1e-12)
    np.testing.assert_allclose(rows[4:] @ a, (coef @ moments).imag, atol=1e-12)


@pytest.mark.parametrize(
    "extra",
    [
        {"modes": [{"frequency": 1.0, "zero_vibration": True, "derivatives": 2}]},
        {"amplitudes": {"min": -1.0, "max": 1.0}, "partial_sums": {"min": 0.0, "max": 1.0}},
        {"partial_sums": {"min": 0.2, "max": 1.0}},
    ],
)
def test_fine_grid_program_is_built_in_memory_linear_in_n(extra):
    # N = 40000: one dense N x N float array would be 12.8 GB; N x K kernels stay ~10 MB.
    problem = {"modes": [{"frequency": {"min": 0.9, "max": 1.1}, "tolerance": 0.05}]}
    problem.update(extra)
    spec = sd.ShaperSpec(**problem)
    req = requirements(spec).subset(np.arange(requirements(spec).frequency.size) < 3)
    n = 40_000
    kind = "minimax" if req.has_band else "sparse"
    program, peak = _peak_mb(lambda: build_program(req, n, 1e-4, kind, cumulative=True))
    data, peak_clarabel = _peak_mb(lambda: to_clarabel(program))
    assert peak < 60 and peak_clarabel < 80, (peak, peak_clarabel)
    A = data[2]
    # Bounds and differences: a few non-zeros per row; the kernel rows are dense by nature.
    kernel = 3 * req.frequency.size * (n + 2) + (program.A_eq.shape[0]) * (n + 1)
    assert A.nnz < kernel + 8 * (n + 1)


def _solver_pair(problem):
    from shapedesign.design.search import GridSolver
    from shapedesign.solvers import get

    req = requirements(sd.ShaperSpec(**problem))
    return GridSolver(req, get("clarabel"), {}), GridSolver(req, get("clarabel"), {})


@pytest.mark.parametrize(
    ("problem", "n", "dt"),
    [
        # A damped band (minimax) just above and below its shortest length on a fine grid.
        (
            {
                "modes": [
                    {
                        "frequency": {"min": 0.8, "max": 1.2},
                        "damping_ratio": {"min": 0.0, "max": 0.05},
                        "tolerance": 0.05,
                    }
                ]
            },
            900,
            1e-3,
        ),
        ({"modes": [{"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}]}, 700, 1e-3),
        # Zero vibration only: the time-weighted ("sparse") program, equalities priced.
        ({"modes": [{"frequency": 2.0, "zero_vibration": True, "derivatives": 2}]}, 800, 1e-3),
        # ... and shorter than the ZVDD (0.75 s): infeasible, proved by Farkas pricing.
        ({"modes": [{"frequency": 2.0, "zero_vibration": True, "derivatives": 2}]}, 600, 1e-3),
    ],
)
def test_column_generation_reaches_the_whole_grid_optimum(problem, n, dt, monkeypatch):
    from shapedesign.design import columns

    generated, whole = _solver_pair(problem)
    mask = np.zeros(n + 1, dtype=bool)
    mask[5::11] = True
    for zero_mask, last_sign in ((None, 0), (mask, 1)):
        a = generated.solve(n, dt, zero_mask=zero_mask, last_sign=last_sign)
        monkeypatch.setattr(columns, "COLUMN_THRESHOLD", 10**9)
        b = whole.solve(n, dt, zero_mask=zero_mask, last_sign=last_sign)
        monkeypatch.setattr(columns, "COLUMN_THRESHOLD", 400)
        assert a.columns is not None and b.columns is None
        assert a.status == b.status
        assert a.columns.size < (n + 1) / 2  # a fraction of the grid
        if n * dt < 0.75 and "derivatives" in str(problem):
            assert a.status == "infeasible"
            continue
        assert a.status == "optimal"
        assert a.level == pytest.approx(b.level, rel=1e-6, abs=1e-9)
        assert a.objective == pytest.approx(b.objective, rel=1e-6, abs=1e-9)
        assert a.amplitudes.shape == (n + 1,) and a.amplitudes.sum() == pytest.approx(1.0)
        if zero_mask is not None:
            assert np.all(a.amplitudes[mask] == 0.0)


def _band(lo, hi, damping=0.0):
    return {"frequency": {"min": lo, "max": hi}, "damping_ratio": damping, "tolerance": 0.05}


def test_sample_grid_runs_condense_to_pairs_at_the_same_length():
    # The crane band on a 1 ms controller grid: the grid optimum spreads two of its impulses
    # over runs of 4-5 adjacent samples (11 impulses at 5.057 s); each run narrowed to the two
    # samples around its centre still verifies at the same length.
    spec = sd.ShaperSpec(modes=[_band(0.16, 0.24, {"min": 0.0, "max": 0.05})], sample_time=0.001)
    result = sd.design(spec)
    shaper = result.shaper
    assert result.success and result.verification.passed
    assert shaper.duration == pytest.approx(5.057, abs=1e-9)
    assert shaper.n_impulses <= 6
    steps = shaper.times / 0.001
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)  # still on the sample grid
    # Runs are at most pairs of adjacent samples.
    gaps = np.diff(np.round(steps).astype(int))
    assert not np.any((gaps[:-1] == 1) & (gaps[1:] == 1))


def test_wide_band_returns_the_verified_polish_when_the_grid_exchange_ends_longer():
    # I = 1.2 at 5 %: the grid optimum fails between its points and its exchange ends at
    # 2.765625 s with 12 impulses; the polish, a little longer than the first grid optimum,
    # verifies at 2.7635 s with 7 impulses and is the answer.
    result = sd.design(sd.ShaperSpec(modes=[_band(0.4, 1.6)]))
    assert result.success and result.statistics["polished"]
    assert result.shaper.n_impulses == 7
    assert result.shaper.duration == pytest.approx(2.7635015, abs=1e-6)
    assert result.shaper.duration < 2.765625
