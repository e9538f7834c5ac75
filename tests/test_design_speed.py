"""The public contract's own example (design.md §3) designed on the 1 ms sample grid.

A band mode 0.45-0.55 Hz with damping 0-0.05 under Vtol = 0.05, plus a ZVD at 2 Hz,
zeta = 0.02, positive amplitudes, partial sums in [0, 1]. It used to take minutes (dense
partial-sum rows on a 2000-slot grid); these tests pin what the fast path must still deliver:
a verified shaper, every impulse on the sample grid, no longer than the convolution of the
per-mode designs on the same grid and no shorter than the continuous-time optimum less a sample.
No timing assertions (benchmarks measure speed).
"""

from __future__ import annotations

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.design.formulation import build_program, partial_sum_sides, requirements

SAMPLE = 0.001

EXAMPLE = {
    "name": "crane-si",
    "modes": [
        {
            "frequency": {"min": 0.45, "max": 0.55},
            "damping_ratio": {"min": 0.0, "max": 0.05},
            "tolerance": 0.05,
        },
        {"frequency": 2.0, "damping_ratio": 0.02, "zero_vibration": True, "derivatives": 1},
    ],
    "amplitudes": {"min": 0.0, "max": 1.0},
    "partial_sums": {"min": 0.0, "max": 1.0},
    "sample_time": SAMPLE,
    "multimode": "concurrent",
    "objective": "min-duration",
}


def _spec(**changes):
    data = {k: v for k, v in EXAMPLE.items() if v is not None}
    data.update(changes)
    return sd.ShaperSpec(**{k: v for k, v in data.items() if v is not None})


@pytest.fixture(scope="module")
def sampled():
    return sd.design(_spec())


@pytest.fixture(scope="module")
def continuous():
    return sd.design(_spec(sample_time=None))


def test_example_is_verified_on_the_sample_grid(sampled):
    assert sampled.success, sampled.message
    assert sampled.verification.passed
    assert "0.001 s sample grid (optimal there" in sampled.message
    # The verifier's own check, again, against the spec as the user wrote it.
    assert sd.verify(sampled.shaper, _spec()).passed
    steps = sampled.shaper.times / SAMPLE
    assert np.all(np.abs(steps - np.round(steps)) * SAMPLE <= 1e-12)
    assert np.all(sampled.shaper.amplitudes >= -1e-12)
    assert sampled.shaper.amplitudes.sum() == pytest.approx(1.0, abs=1e-9)
    sums = np.cumsum(sampled.shaper.amplitudes)
    assert np.all((sums >= -1e-9) & (sums <= 1 + 1e-9))


def test_example_no_longer_than_the_convolved_design(sampled):
    convolved = sd.design(_spec(multimode="convolved"))
    assert convolved.success, convolved.message
    steps = convolved.shaper.times / SAMPLE
    assert np.allclose(steps, np.round(steps), atol=1e-9)
    # Concurrent design optimises over a set that contains the convolution.
    assert sampled.shaper.duration <= convolved.shaper.duration + 1e-12
    # And is markedly shorter: EI(band) + ZVD(2 Hz) costs about half a second more.
    assert sampled.shaper.duration < convolved.shaper.duration - 0.1


def test_example_within_a_sample_of_the_continuous_optimum(sampled, continuous):
    assert continuous.success, continuous.message
    # Times free can only do better than the grid; the grid costs at most a few samples.
    assert sampled.shaper.duration >= continuous.shaper.duration - SAMPLE - 1e-12
    assert sampled.shaper.duration <= continuous.shaper.duration + 5 * SAMPLE


def test_example_is_time_optimal_on_the_sample_grid(sampled):
    # One sample shorter, nothing on the grid meets the spec's design points: the minimax level
    # of the full program (generated to exactness from a subset of its 162 cones) exceeds 1.
    from shapedesign.design.search import GridSolver
    from shapedesign.solvers import get

    n = int(round(sampled.shaper.duration / SAMPLE))
    solver = GridSolver(requirements(_spec()), get("clarabel"))
    assert solver.solve(n - 1, SAMPLE).level > 1.0
    assert solver.solve(n, SAMPLE).level <= 1.0


def test_implied_partial_sum_rows_are_left_out():
    # Positive amplitudes with sum 1 keep every partial sum in [0, 1] by themselves.
    assert partial_sum_sides(requirements(_spec())) == (False, False)
    assert partial_sum_sides(requirements(_spec(partial_sums={"min": 0.3, "max": 1.0}))) == (
        False,
        True,
    )
    signed = _spec(amplitudes={"min": -1.0, "max": 1.0})
    assert partial_sum_sides(requirements(signed)) == (True, True)
    assert partial_sum_sides(requirements(_spec(partial_sums=None))) == (False, False)


def test_binding_partial_sum_bound_still_holds():
    # A floor above 0 binds (the first impulse must carry at least 0.3): kept in the program.
    spec = _spec(
        sample_time=0.01,
        partial_sums={"min": 0.3, "max": 1.0},
        modes=[{"frequency": 1.0, "zero_vibration": True, "derivatives": 1}],
    )
    req = requirements(spec)
    program = build_program(req, 150, 0.01, "sparse")
    assert program.A_ub.shape[0] == 150
    result = sd.design(spec)
    assert result.success, result.message
    sums = np.cumsum(result.shaper.amplitudes)
    assert np.all(sums >= 0.3 - 1e-6)
    # The ZVD's first impulse (1/4) is below the floor, so the design is longer than a ZVD.
    assert result.shaper.duration > sd.library.zvd(1.0).duration + 1e-9


@pytest.mark.parametrize(
    ("kind", "amplitudes", "partial_sums"),
    [
        ("minimax", {"min": -1.0, "max": 1.0}, {"min": 0.0, "max": 1.0}),
        ("minimax", {"min": 0.0, "max": 1.0}, {"min": 0.2, "max": 1.0}),
        ("sparse", {"min": -1.0, "max": 1.0}, {"min": 0.0, "max": 1.0}),
        ("weighted", {"min": -1.0, "max": 1.0}, {"min": 0.0, "max": 1.0}),
    ],
)
def test_partial_sum_variables_solve_the_same_program(kind, amplitudes, partial_sums):
    # The change of variables A = D P must leave the optimum where it was: same level (or
    # objective) as the program over the amplitudes, and the same constraints met.
    from shapedesign.solvers import get

    modes = [EXAMPLE["modes"][1]] if kind == "sparse" else EXAMPLE["modes"]
    extra = {}
    if kind == "weighted":
        spectrum = {"frequencies": [0.3, 0.5, 0.8, 1.2], "weights": [1.0, 2.0, 1.0, 0.5]}
        extra = {"objective": "min-weighted-vibration", "spectrum": spectrum, "max_duration": 1.6}
    spec = _spec(
        modes=modes, amplitudes=amplitudes, partial_sums=partial_sums, sample_time=0.02, **extra
    )
    req = requirements(spec)
    solve = get("clarabel")
    n = 80
    mask = np.zeros(n + 1, dtype=bool)
    mask[1::7] = True  # some slots fixed at zero, as a support re-solve does
    for zero_mask, last_sign in ((None, 0), (mask, 1)):
        plain = build_program(req, n, 0.02, kind, last_sign, zero_mask)
        lifted = build_program(req, n, 0.02, kind, last_sign, zero_mask, cumulative=True)
        assert lifted.cumulative and not plain.cumulative
        # The dense lower-triangular rows are gone: a few non-zeros per row remain.
        assert lifted.A_ub.count_nonzero() < plain.A_ub.count_nonzero() / 5
        a, b = solve(plain), solve(lifted)
        assert a.ok and b.ok
        # Loose: with the dense rows Clarabel may stop at "AlmostSolved" (1e-5 off); the
        # partial-sum form solves to full accuracy.
        assert b.objective == pytest.approx(a.objective, rel=1e-4, abs=1e-8)
        amps = lifted.amplitudes(b.x)
        lo, hi = req.amplitude_bounds
        assert np.all((amps >= lo - 1e-7) & (amps <= hi + 1e-7))
        sums = np.cumsum(amps)[:-1]
        assert np.all((sums >= partial_sums["min"] - 1e-7) & (sums <= partial_sums["max"] + 1e-7))
        assert amps.sum() == pytest.approx(1.0, abs=1e-9)
        if zero_mask is not None:
            assert np.all(np.abs(amps[mask]) < 1e-7)
            assert amps[-1] * np.sign(amps[np.abs(amps) > 1e-7][-1]) > 0


def test_signed_example_uses_partial_sum_variables_and_verifies():
    # Unity-magnitude variant of the example on the 1 ms grid (minutes with dense rows).
    spec = _spec(amplitudes={"min": -1.0, "max": 1.0})
    result = sd.design(spec)
    assert result.success, result.message
    steps = result.shaper.times / SAMPLE
    assert np.all(np.abs(steps - np.round(steps)) * SAMPLE <= 1e-12)
    sums = np.cumsum(result.shaper.amplitudes)
    assert np.all((sums >= -1e-7) & (sums <= 1 + 1e-7))
    # Negative impulses buy a much shorter shaper than the positive one.
    assert result.shaper.duration < 1.6


def test_lengthening_for_the_last_amplitude_brackets_then_bisects():
    # From a length well below the optimum, the damped-normalisation lengthening must land on
    # the shortest length feasible with the last-amplitude floor, in O(log) solves.
    from shapedesign import solvers as backends
    from shapedesign.design.finish import _lengthen
    from shapedesign.design.search import GridSolver

    dt = 0.01
    req = requirements(_spec(sample_time=dt))
    solver = GridSolver(req, backends.get("clarabel"))
    start = solver.solve(160, dt, last_sign=1)
    assert not start.feasible
    before = solver.solves
    found = _lengthen(solver, start, 1, None)
    assert found is not None and found.feasible
    assert found.amplitudes[-1] > 0
    assert solver.solves - before <= 12  # a step at a time would take 30 or more
    shorter = solver.solve(found.n_steps - 1, dt, last_sign=1)
    assert not shorter.feasible
    # Within the limit only: nothing feasible in 10 steps gives None.
    assert _lengthen(solver, start, 1, 170) is None
