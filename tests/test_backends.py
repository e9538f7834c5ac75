"""Backends: the registry, Clarabel against cvxpy on the same programs, user cvxpy additions."""

from __future__ import annotations

import numpy as np
import pytest

from shapedesign import solvers as backends
from shapedesign.design import DesignStatus, design
from shapedesign.design.formulation import build_program, requirements
from shapedesign.sensitivity import residual_vibration
from shapedesign.spec import ShaperSpec

EI_BAND = {"frequency": {"min": 0.800275, "max": 1.199725}, "tolerance": 0.05}


def test_registry_lists_and_finds_backends():
    assert {"clarabel", "cvxpy"} <= set(backends.available())
    assert callable(backends.get("clarabel"))
    with pytest.raises(ValueError, match="backend"):
        backends.get("no-such-solver")


def test_register_a_backend_and_use_it():
    calls = []

    def counting(program, **options):
        calls.append(program.n_variables)
        return backends.get("clarabel")(program, **options)

    backends.register("counting-test", counting)
    try:
        result = design(
            ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}]), backend="counting-test"
        )
        assert result.success and result.backend == "counting-test"
        assert len(calls) == result.statistics["solves"] >= 1
    finally:
        backends.registry._REGISTRY.pop("counting-test", None)
    with pytest.raises(ValueError, match="solve"):
        backends.register("bad", 3)


def _programs():
    band = requirements(ShaperSpec(modes=[EI_BAND]))
    damped = requirements(
        ShaperSpec(
            modes=[
                {
                    "frequency": {"min": 0.8, "max": 1.2},
                    "damping_ratio": {"min": 0.0, "max": 0.1},
                    "tolerance": 0.05,
                }
            ],
            resolution={"damping_points": 3},
        )
    )
    zero = requirements(
        ShaperSpec(
            modes=[{"frequency": 1.0, "zero_vibration": True}],
            amplitudes={"min": -1.0, "max": 1.0},
            partial_sums={"min": 0.0, "max": 1.0},
        )
    )
    weighted = requirements(
        ShaperSpec(
            objective="min-weighted-vibration",
            max_duration=1.0,
            spectrum={"frequencies": [0.8, 1.0, 1.2], "weights": [1.0, 2.0, 1.0]},
        )
    )
    dt = 1.0 / 240.0
    return {
        "minimax": build_program(band, 240, dt, "minimax"),
        "minimax-damped": build_program(damped, 60, 1.0 / 50.0, "minimax"),
        "sparse-signed": build_program(zero, 70, 1.0 / 200.0, "sparse"),
        "weighted": build_program(weighted, 240, dt, "weighted"),
    }


@pytest.mark.parametrize("name", ["minimax", "minimax-damped", "sparse-signed", "weighted"])
def test_clarabel_and_cvxpy_agree_on_the_same_program(name):
    program = _programs()[name]
    a = backends.get("clarabel")(program)
    b = backends.get("cvxpy")(program)
    assert a.status == b.status == "optimal"
    assert a.objective == pytest.approx(b.objective, rel=1e-6, abs=1e-9)
    # Both solutions satisfy the program's constraints.
    for sol in (a, b):
        x = sol.x
        np.testing.assert_allclose(program.A_eq @ x, program.b_eq, atol=1e-7)
        assert np.all(program.A_ub @ x <= program.b_ub + 1e-7)
        lhs = np.linalg.norm(program.body @ x, axis=1)
        assert np.all(lhs <= program.head @ x + program.offset + 1e-7)


def test_clarabel_and_cvxpy_agree_on_optimal_durations():
    spec = ShaperSpec(modes=[EI_BAND])
    a = design(spec, backend="clarabel", polish=False)
    b = design(spec, backend="cvxpy", polish=False)
    assert a.success and b.success
    assert a.statistics["grid_steps"] == b.statistics["grid_steps"]
    assert a.shaper.duration == pytest.approx(b.shaper.duration, abs=1e-12)
    # The grid optimum at the shortest length is nearly degenerate; amplitudes agree less tightly.
    np.testing.assert_allclose(a.shaper.amplitudes, b.shaper.amplitudes, atol=1e-4)


def test_clarabel_and_cvxpy_agree_on_min_vibration_value():
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}}], objective="min-vibration", max_duration=0.9
    )
    a = design(spec, backend="clarabel", polish=False)
    b = design(spec, backend="cvxpy", polish=False)
    assert a.success and b.success
    assert a.objective_value == pytest.approx(b.objective_value, rel=1e-6)


def test_infeasible_program_is_reported_not_raised():
    # Zero vibration at 1 Hz needs 0.5 s; a 0.3 s grid cannot hold it.
    req = requirements(ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}]))
    program = build_program(req, 60, 0.005, "sparse")
    for name in ("clarabel", "cvxpy"):
        sol = backends.get(name)(program)
        assert sol.status == "infeasible" and sol.x is None and not sol.ok


def test_cvxpy_solver_choice_and_bad_solver():
    program = _programs()["minimax"]
    ref = backends.get("clarabel")(program)
    scs = backends.get("cvxpy")(program, solver="SCS", eps=1e-9, max_iters=20000)
    assert scs.status == "optimal"
    assert scs.objective == pytest.approx(ref.objective, rel=1e-3)
    with pytest.raises(ValueError, match="solver"):
        backends.get("cvxpy")(program, solver="NOT-A-SOLVER")


def test_custom_constraint_changes_the_time_optimal_answer():
    spec = ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}])
    plain = design(spec, backend="cvxpy", polish=False)
    # ZV needs two equal impulses T/2 apart; capping the first grid amplitude at 0.4 forces a
    # split over the first samples, one grid step longer.
    custom = design(spec, backend="cvxpy", constraints=[lambda a: a[0] <= 0.4])
    assert plain.success and custom.success
    dt = custom.statistics["time_step"]
    assert plain.shaper.duration == pytest.approx(0.5, abs=1e-12)
    assert custom.shaper.duration == pytest.approx(0.5 + dt, abs=1e-9)
    assert custom.shaper.amplitudes[0] <= 0.4 + 1e-7
    assert not custom.statistics["polished"]  # user expressions live on the grid only


def test_custom_objective_and_constraint_with_times():
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}}], objective="min-vibration", max_duration=1.0
    )
    base = design(spec, backend="cvxpy", polish=False)

    def centroid(a, times):
        # Amplitude-weighted mean delay of at most 0.45 s (EI-like shapers sit at 0.5 s).
        return times @ a <= 0.45

    custom = design(spec, backend="cvxpy", constraints=centroid)
    assert custom.success and base.success
    assert float(custom.shaper.amplitudes @ custom.shaper.times) <= 0.45 + 1e-6
    assert custom.objective_value > base.objective_value
    worst = np.max(residual_vibration(custom.shaper, np.linspace(0.8, 1.2, 2001)))
    assert worst == pytest.approx(custom.objective_value, rel=1e-3)


def test_custom_expressions_need_cvxpy():
    spec = ShaperSpec(modes=[EI_BAND])
    with pytest.raises(ValueError, match="cvxpy"):
        design(spec, backend="clarabel", constraints=[lambda a: a[0] >= 0.3])


def test_solver_errors_become_a_status():
    def broken(program, **options):
        return backends.Solution("error", None, float("nan"), 0, 0.0, "numerical trouble")

    backends.register("broken-test", broken)
    try:
        result = design(ShaperSpec(modes=[EI_BAND]), backend="broken-test")
    finally:
        backends.registry._REGISTRY.pop("broken-test", None)
    assert result.status is DesignStatus.SOLVER_ERROR
    assert not result.success and result.shaper is None
    assert "numerical trouble" in result.message
