"""The "highs" backend on linear cone programs, and the time-optimal LPs through the registry.

Textbook optima: the Wyndor Glass problem (Hillier & Lieberman, *Introduction to Operations
Research*, §3.1: x = (2, 6), profit 36) and Chvátal's first example (*Linear Programming* 1983,
ch. 2: x = (2, 0, 1), value 13). Floating oscillator m1 = m2 = k = 1, |u| <= 1, distance 1:
final time 4.217867 s, switches 1.002678, 2.108933, 3.215188 s (Wie & Bernstein 1992; derived
independently in tests/test_command_time_optimal.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapedesign import solvers as backends
from shapedesign.command import time_optimal
from shapedesign.command._lp import (
    GridProblem,
    grid_program,
    is_vertex,
    lift,
    solve_grid,
    solve_program,
)
from shapedesign.design import design
from shapedesign.design.formulation import build_program, requirements
from shapedesign.plants import TwoMass
from shapedesign.solvers.highs import linear_program
from shapedesign.spec import ShaperSpec

PLANT = TwoMass(1.0, 1.0, 1.0)
TF, SWITCHES = 4.217867, np.array([1.002678, 2.108933, 3.215188])
# The default grid of time_optimal: the mode period (2 pi / sqrt(2)) over 60 samples.
DT = 2 * np.pi / np.sqrt(2.0) / 60


def lp(q, a_ub=None, b_ub=None, a_eq=None, b_eq=None, lower=0.0, upper=np.inf):
    """``min q x`` under the given rows and bounds."""
    return linear_program(q, a_eq, b_eq, a_ub, b_ub, lower, upper)


WYNDOR = lp([-3.0, -5.0], [[1, 0], [0, 2], [3, 2]], [4, 12, 18])
CHVATAL = lp([-5.0, -4.0, -3.0], [[2, 3, 1], [4, 1, 2], [3, 4, 2]], [5, 11, 8])
# A free variable, a fixed one and an equality: min x0 + x1 + x2, x0 - x1 = 1, x1 >= 0, x2 = 2.
MIXED = lp(
    [1.0, 1.0, 1.0], a_eq=[[1, -1, 0]], b_eq=[1], lower=[-np.inf, 0, 2], upper=[np.inf, np.inf, 2]
)
TEXTBOOK = [(WYNDOR, [2.0, 6.0], -36.0), (CHVATAL, [2.0, 0.0, 1.0], -13.0), (MIXED, [1, 0, 2], 3.0)]


def test_highs_is_registered():
    assert {"highs", "clarabel", "cvxpy"} <= set(backends.available())
    with pytest.raises(ValueError, match="backend"):
        backends.get("simplex-of-my-own")


@pytest.mark.parametrize(("program", "x_opt", "value"), TEXTBOOK)
def test_highs_solves_textbook_lps(program, x_opt, value):
    sol = backends.get("highs")(program)
    assert sol.status == "optimal" and sol.ok, sol.message
    assert sol.objective == pytest.approx(value, abs=1e-9)
    assert np.allclose(sol.x, x_opt, atol=1e-9)
    assert sol.iterations >= 0 and sol.solve_time > 0
    # Interior point with crossover reaches the same vertex.
    ipm = backends.get("highs")(program, method="highs-ipm")
    assert np.allclose(ipm.x, x_opt, atol=1e-7)


@pytest.mark.parametrize(("program", "x_opt", "value"), TEXTBOOK)
def test_highs_and_clarabel_agree_on_textbook_lps(program, x_opt, value):
    sol = backends.get("clarabel")(program)
    assert sol.status == "optimal", sol.message
    assert sol.objective == pytest.approx(value, abs=1e-6)
    assert np.allclose(sol.x, x_opt, atol=1e-6)


def test_infeasible_and_unbounded_lps_are_statuses():
    # x + y <= 1 and x + y >= 3.
    infeasible = lp([1.0, 1.0], [[1, 1], [-1, -1]], [1, -3])
    for name in ("highs", "clarabel"):
        sol = backends.get(name)(infeasible)
        assert sol.status == "infeasible" and sol.x is None and np.isnan(sol.objective)
    unbounded = backends.get("highs")(lp([-1.0, 0.0], [[0, 1]], [1]))
    assert unbounded.status == "error" and "unbounded" in unbounded.message


def test_highs_refuses_cones_and_quadratic_terms_with_a_message():
    band = requirements(
        ShaperSpec(modes=[{"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}])
    )
    coned = build_program(band, 40, 0.025, "minimax")
    sol = backends.get("highs")(coned)
    assert (
        sol.status == "error" and "second-order cones" in sol.message and "clarabel" in sol.message
    )
    quad = lp([1.0, 1.0], lower=-1.0, upper=1.0)
    quad.L = np.eye(2)
    assert "quadratic" in backends.get("highs")(quad).message
    assert backends.get("clarabel")(quad).status == "optimal"  # the same program is fine there
    with pytest.raises(ValueError, match="method"):
        backends.get("highs")(WYNDOR, method="simplex")
    with pytest.raises(ValueError, match="constraints"):
        backends.get("highs")(WYNDOR, constraints=[lambda a: a[0] <= 1])


def test_designer_lp_programs_agree_across_backends():
    """A zero-vibration spec without a band is an LP; both backends reach the same optimum, and
    design() with backend="highs" gives the closed-form ZV and ZVD shapers."""
    for derivatives in (0, 1):
        spec = ShaperSpec(
            modes=[{"frequency": 1.0, "zero_vibration": True, "derivatives": derivatives}]
        )
        program = build_program(requirements(spec), 60, 0.02, "sparse")
        h, c = backends.get("highs")(program), backends.get("clarabel")(program)
        assert h.ok and c.ok
        assert h.objective == pytest.approx(c.objective, abs=1e-6)
        result = design(spec, backend="highs")
        assert result.success, result.message
        ref = [0.5, 0.5] if derivatives == 0 else [0.25, 0.5, 0.25]
        assert np.allclose(result.shaper.amplitudes, ref, atol=1e-9)
        assert result.shaper.duration == pytest.approx(0.5 * (derivatives + 1), abs=1e-9)


@pytest.fixture(scope="module")
def grid_lps():
    """The floating oscillator's grid LPs at the optimal grid size: feasibility and fuel."""
    model = lift(PLANT, 1.0, 0, DT)
    return {
        "feasibility": grid_program(GridProblem(model, DT, 1.0), 57),
        "fuel": grid_program(GridProblem(model, DT, 1.0, fuel_bound=4.5), 60),
    }


def test_highs_and_clarabel_agree_on_the_command_lps(grid_lps):
    program = grid_lps["fuel"]
    h, c = backends.get("highs")(program), backends.get("clarabel")(program)
    assert h.ok and c.ok
    assert h.objective == pytest.approx(c.objective, abs=1e-6)
    # Above the rigid body's minimum fuel in T = 60 samples: pulses J, coast, -J with
    # (J / M)(T - J) = d, M = 2, d = 1, u_max = 1 -> fuel 2 J = T - sqrt(T^2 - 4 M d).
    t = 60 * DT
    assert t - np.sqrt(t**2 - 8.0) < h.objective < 4.5
    assert is_vertex(program, h.x)


def test_interior_solutions_are_moved_to_a_vertex(grid_lps):
    program = grid_lps["feasibility"]
    raw = backends.get("clarabel")(program)
    # Clarabel's analytic-centre-like point: no sample at the limit.
    assert raw.ok and not is_vertex(program, raw.x)
    assert np.all(np.abs(raw.x) < 1 - 1e-6)
    assert is_vertex(program, backends.get("highs")(program).x)
    moved = solve_program(program, "clarabel")
    assert moved.status == "optimal" and moved.solves >= 2 and "moved to a vertex" in moved.message
    assert is_vertex(program, moved.x)
    # Saturated except at as many samples as there are terminal conditions (4).
    assert np.sum(np.abs(np.abs(moved.x) - 1) > 1e-6) <= program.A_eq.shape[0]
    assert np.abs(program.A_eq @ moved.x - program.b_eq).max() < 1e-8
    fuel = solve_program(grid_lps["fuel"], "clarabel")
    assert fuel.objective == pytest.approx(solve_program(grid_lps["fuel"]).objective, abs=1e-6)


@settings(max_examples=20, deadline=None)
@given(
    n=st.integers(3, 12),
    m=st.integers(1, 3),
    seed=st.integers(0, 2**31 - 1),
    feasibility=st.booleans(),
)
def test_random_box_lps_agree_and_end_at_vertices(n, m, seed, feasibility):
    """Feasible by construction (``b = A x0`` with ``x0`` inside the box), bounded by the box.
    With a zero objective (a feasibility LP, like the time-optimal oracle) Clarabel's interior
    point must be moved to a vertex."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(m, n))
    q = np.zeros(n) if feasibility else rng.normal(size=n)
    program = lp(q, a_eq=a, b_eq=a @ rng.uniform(-0.9, 0.9, n), lower=-1.0, upper=1.0)
    h = solve_program(program, "highs")
    c = solve_program(program, "clarabel")
    assert h.status == c.status == "optimal"
    assert h.solves == 1 and is_vertex(program, h.x)
    assert h.objective == pytest.approx(c.objective, abs=1e-6)
    assert is_vertex(program, c.x), c.message
    if feasibility and m < n:
        assert c.solves >= 2
    assert np.abs(a @ c.x - program.b_eq).max() < 1e-7 and np.abs(c.x).max() <= 1 + 1e-9


@pytest.fixture(scope="module")
def nominal():
    return time_optimal(PLANT, distance=1.0, u_max=1.0)


def test_time_optimal_through_the_registry_is_unchanged(nominal):
    assert nominal.success and nominal.refined and nominal.backend == "highs", nominal.message
    assert nominal.final_time == pytest.approx(TF, abs=1e-6)
    assert np.allclose(nominal.switch_times, SWITCHES, atol=1e-6)
    assert nominal.to_dict()["backend"] == "highs"


@pytest.mark.parametrize("robust_derivatives", [0, 1])
def test_clarabel_backend_gives_the_same_command(nominal, robust_derivatives):
    ref = nominal
    if robust_derivatives:
        ref = time_optimal(PLANT, distance=1.0, u_max=1.0, robust_derivatives=1)
    res = time_optimal(
        PLANT, distance=1.0, u_max=1.0, robust_derivatives=robust_derivatives, backend="clarabel"
    )
    assert res.success and res.refined and res.backend == "clarabel", res.message
    assert res.n_switches == 3 + 2 * robust_derivatives
    assert res.final_time == pytest.approx(ref.final_time, abs=1e-7)
    assert np.allclose(res.switch_times, ref.switch_times, atol=1e-7)
    # The same shortest grid: both backends agree on feasibility at every bisection step.
    assert res.grid_final_time == pytest.approx(ref.grid_final_time, abs=1e-12)
    assert res.verification.passed


def test_other_backends_and_options_decide_feasibility_alike():
    model = lift(PLANT, 1.0, 0, DT)
    problem = GridProblem(model, DT, 1.0)
    for backend, options in (("cvxpy", {}), ("highs", {"method": "highs-ipm"})):
        other = GridProblem(model, DT, 1.0, backend=backend, backend_options=options)
        assert solve_grid(other, 57).status == "optimal" == solve_grid(problem, 57).status
        assert solve_grid(other, 56).status == "infeasible" == solve_grid(problem, 56).status
    res = time_optimal(PLANT, 1.0, 1.0, backend_options={"method": "highs-ipm"}, verify=False)
    assert res.final_time == pytest.approx(TF, abs=1e-6)


def test_unknown_backend_is_an_error_naming_backend():
    with pytest.raises(ValueError, match="backend"):
        time_optimal(PLANT, distance=1.0, u_max=1.0, backend="gurobi-please")
    with pytest.raises(ValueError, match="backend_options"):
        time_optimal(PLANT, distance=1.0, u_max=1.0, backend_options=["method"])
    with pytest.raises(ValueError, match="backend"):
        solve_program(grid_program(GridProblem(lift(PLANT, 1.0, 0, DT), DT, 1.0), 57), "nope")


def test_clarabel_backend_on_deflection_limits(nominal):
    """Grid commands (no refinement under a deflection bound): the same shortest grid, and an
    unreachable bound is a status in both."""
    bound = 0.6 * nominal.verification.peak_deflection
    runs = {
        b: time_optimal(PLANT, 1.0, 1.0, deflection_bound=bound, backend=b)
        for b in ("highs", "clarabel")
    }
    assert all(r.success and not r.refined for r in runs.values())
    assert runs["clarabel"].final_time == pytest.approx(runs["highs"].final_time, abs=1e-12)
    assert runs["clarabel"].verification.peak_deflection <= bound * (1 + 1e-6)
    never = time_optimal(
        PLANT, 1.0, 1.0, deflection_bound=1e-4, max_final_time=15.0, backend="clarabel"
    )
    assert never.status == "infeasible" and "no command" in never.message


@settings(max_examples=4, deadline=None)
@given(
    m1=st.floats(0.3, 3.0),
    m2=st.floats(0.3, 3.0),
    k=st.floats(0.3, 3.0),
    robust_derivatives=st.integers(0, 1),
)
def test_backends_agree_on_random_floating_oscillators(m1, m2, k, robust_derivatives):
    plant = TwoMass(m1, m2, k)
    runs = [
        time_optimal(
            plant, 1.0, 1.0, robust_derivatives=robust_derivatives, backend=b, verify=False
        )
        for b in ("highs", "clarabel")
    ]
    assert all(r.refined for r in runs), [r.message for r in runs]
    assert runs[1].n_switches == runs[0].n_switches == 3 + 2 * robust_derivatives
    assert runs[1].final_time == pytest.approx(runs[0].final_time, abs=1e-8)
