"""Time-optimal commands that cannot exist fail fast, as a status; the CLI's --backend for them.

The lower bounds of :mod:`shapedesign.command._bounds` are checked against closed forms
(rigid-body bang-bang time ``2 sqrt(d M / u_max)``, fuel-limited coasting ``2 d M / F``, the
spring's pull on the payload ``2 sqrt(d m2 / (k D))``, the crane's ``2 sqrt(d L / (g D))``)
and against the optimiser's own final times, which must never beat them.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from shapedesign.cli import app
from shapedesign.command import _lp, time_optimal
from shapedesign.command._bounds import (
    LP_MEMORY_BYTES,
    SampleCapError,
    default_cap,
    lp_bytes,
    memory_samples,
    time_bounds,
)
from shapedesign.plants import Crane, SpringMass, TwoMass

PLANT = TwoMass(1.0, 1.0, 1.0)
FLOATING = Path(__file__).resolve().parent.parent / "problems" / "commands"
FLOATING = FLOATING / "floating_oscillator.yaml"


def _floating_text(solver: str) -> str:
    """The shipped floating-oscillator problem with its solver section replaced."""
    lines = FLOATING.read_text().splitlines(keepends=True)
    return "".join(ln for ln in lines if not ln.startswith("solver:")) + solver


runner = CliRunner()


@pytest.fixture
def lp_count(monkeypatch):
    """Number of grid LPs solved (the optimiser's only expensive step)."""
    calls = []
    real = _lp.solve_program

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(_lp, "solve_program", counted)
    return calls


def test_unreachable_deflection_bound_without_cap_is_infeasible_before_any_lp(lp_count):
    # Issue: this exact call ran for over 15 minutes and ~2 GB before the bounds existed.
    res = time_optimal(PLANT, distance=1.0, u_max=1.0, deflection_bound=1e-4)
    assert res.status == "infeasible" and not res.success
    assert lp_count == []  # proved from the bound alone, no LP built
    assert "deflection_bound 0.0001" in res.message
    assert "200 s" in res.message  # 2 sqrt(d m2 / (k D)) = 2 sqrt(1e4)
    assert "default cap" in res.message and "max_final_time" in res.message
    assert np.isnan(res.final_time) and res.grid_input.size == 0


def test_explicit_long_cap_stops_at_the_memory_cap_and_says_so(lp_count):
    # 1000 s would be allowed, but the 200 s lower bound needs more samples than the dense LP
    # may hold: not an infeasible move but a grid too fine for the cap, said at once, naming
    # sample_time (a command within 1000 s may well exist).
    with pytest.raises(SampleCapError, match="^sample_time 0.0740") as info:
        time_optimal(PLANT, 1.0, 1.0, deflection_bound=1e-4, max_final_time=1000.0)
    assert lp_count == []
    assert "memory cap" in str(info.value) and "MiB" in str(info.value)
    assert "at least 200 s" in str(info.value)


def test_rigid_body_bound_beyond_max_final_time_is_infeasible(lp_count):
    res = time_optimal(PLANT, 1.0, 1.0, max_final_time=2.0)
    assert res.status == "infeasible" and lp_count == []
    assert f"{2 * np.sqrt(2):.6g} s" in res.message and "u_max" in res.message


def test_loose_deflection_bound_is_solved_and_respects_the_lower_bound():
    bound = 0.01
    res = time_optimal(PLANT, 1.0, 1.0, deflection_bound=bound, verify=False)
    assert res.status == "optimal"
    lower = 2 * np.sqrt(1.0 / bound)  # 20 s: the spring must pull m2 the whole metre
    # The grid enforces the bound at the samples only: allow one sample below the bound.
    assert lower - res.sample_time <= res.final_time <= 1.1 * lower


@given(
    m1=st.floats(0.2, 5.0),
    m2=st.floats(0.2, 5.0),
    k=st.floats(0.2, 20.0),
    d=st.floats(-3.0, 3.0).filter(lambda v: abs(v) > 1e-2),
    u_max=st.floats(0.1, 10.0),
    bound=st.floats(1e-4, 1.0),
    fuel=st.floats(0.1, 10.0),
)
@settings(max_examples=40, deadline=None)
def test_two_mass_bounds_match_closed_forms(m1, m2, k, d, u_max, bound, fuel):
    b = time_bounds(TwoMass(m1, m2, k), d, u_max, bound, fuel)
    mass = m1 + m2
    assert b.rigid == pytest.approx(2 * np.sqrt(abs(d) * mass / u_max), rel=1e-7)
    assert b.fuel == pytest.approx(2 * abs(d) * mass / fuel, rel=1e-7)
    assert b.deflection == pytest.approx(2 * np.sqrt(abs(d) * m2 / (k * bound)), rel=1e-9)


def test_crane_and_spring_mass_bounds():
    crane = time_bounds(Crane(4.0), 2.0, 0.5, deflection_bound=0.01)
    assert crane.rigid == pytest.approx(2 * np.sqrt(2.0 / 0.5), rel=1e-7)
    assert crane.payload_gain == pytest.approx(9.81 / 4.0)
    assert crane.deflection == pytest.approx(2 * np.sqrt(2.0 * 4.0 / (9.81 * 0.01)))
    velocity = time_bounds(Crane(4.0, input="velocity"), 2.0, 0.5)
    assert velocity.rigid == pytest.approx(2.0 / 0.5, rel=1e-4)  # a speed command: d / v_max
    spring = time_bounds(SpringMass(1.0), 0.5, 1.0, deflection_bound=0.1)
    assert spring.rigid == 0.0  # no rigid body: the setpoint holds the mass
    assert spring.payload_gain == pytest.approx((2 * np.pi) ** 2)
    # A damper adds a velocity term: the payload is no longer driven by the deflection alone.
    damped = time_bounds(TwoMass(1.0, 1.0, 1.0, 0.1), 1.0, 1.0, deflection_bound=1e-4)
    assert damped.payload_gain == 0.0 and damped.deflection == 0.0


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"robust_derivatives": 1}, {"fuel_bound": 3.0}, {"deflection_bound": 0.2}],
)
def test_optimal_final_times_never_beat_the_lower_bounds(kwargs):
    res = time_optimal(PLANT, 1.0, 1.0, verify=False, **kwargs)
    assert res.status == "optimal"
    b = time_bounds(PLANT, 1.0, 1.0, kwargs.get("deflection_bound"), kwargs.get("fuel_bound"))
    assert res.final_time >= b.lower - res.sample_time
    cap, how = default_cap(PLANT, b)
    assert res.final_time < cap and "periods of the slowest mode" in how


def test_memory_cap_is_the_largest_grid_within_the_budget():
    for deflection, fuel in [(True, False), (False, True), (True, True)]:
        n = memory_samples(4, deflection, fuel)
        assert lp_bytes(n, 4, deflection, fuel) <= LP_MEMORY_BYTES
        assert lp_bytes(n + 1, 4, deflection, fuel) > LP_MEMORY_BYTES
    # The bytes count what grid_program really builds.
    problem = _lp.GridProblem(
        _lp.lift(PLANT, 1.0, 0, 0.1),
        0.1,
        1.0,
        deflection=(PLANT.deflection_C, PLANT.deflection_D),
        deflection_bound=0.5,
        fuel_bound=3.0,
    )
    program = _lp.grid_program(problem, 50)
    built = 8 * (program.A_ub.size + program.A_eq.size)
    assert built <= lp_bytes(50, 4, True, True)


# -- the command line -----------------------------------------------------------------------
def _solve(*args):
    return runner.invoke(app, ["solve", *map(str, args)])


def test_cli_backend_clarabel_matches_highs(tmp_path):
    results = {}
    for backend in ("highs", "clarabel"):
        out = tmp_path / f"{backend}.json"
        done = _solve(FLOATING, "--backend", backend, "--json", out)
        assert done.exit_code == 0, done.output
        assert f"backend {backend}" in done.stdout
        results[backend] = json.loads(out.read_text())
        assert results[backend]["backend"] == backend
    assert results["clarabel"]["final_time"] == pytest.approx(
        results["highs"]["final_time"], abs=1e-6
    )
    assert results["highs"]["final_time"] == pytest.approx(4.217866, abs=1e-5)


def test_cli_unknown_backend_exits_2_naming_it(tmp_path):
    done = _solve(FLOATING, "--backend", "gurobi")
    assert done.exit_code == 2
    assert "--backend gurobi" in done.stderr and "highs" in done.stderr
    assert "Traceback" not in done.output
    # The same through the problem file's solver section.
    problem = tmp_path / "bad.yaml"
    problem.write_text(_floating_text("solver: {backend: gurobi}\n"))
    done = _solve(problem)
    assert done.exit_code == 2, done.output
    assert "solver.backend" in done.stderr and "gurobi" in done.stderr
    assert str(problem) in done.stderr


def test_cli_solver_section_chooses_the_backend_and_rejects_unknown_keys(tmp_path):
    problem = tmp_path / "clarabel.yaml"
    problem.write_text(_floating_text("solver: {backend: clarabel}\n"))
    out = tmp_path / "out.json"
    done = _solve(problem, "--json", out)
    assert done.exit_code == 0, done.output
    assert json.loads(out.read_text())["backend"] == "clarabel"
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(_floating_text("solver: {backend: highs, tol: 1}\n"))
    done = _solve(wrong)
    assert done.exit_code == 2 and "solver.tol" in done.stderr and "unknown key" in done.stderr


def test_cli_unreachable_deflection_bound_exits_1_with_the_reason(tmp_path):
    problem = tmp_path / "tight.yaml"
    problem.write_text(
        textwrap.dedent(
            """\
            kind: command
            plant: {type: two_mass, m1: 1.0, m2: 1.0, k: 1.0}
            distance: 1.0
            u_max: 1.0
            deflection_bound: 1.0e-4
            """
        )
    )
    out = tmp_path / "tight.json"
    done = _solve(problem, "--json", out)
    assert done.exit_code == 1, done.output
    data = json.loads(out.read_text())
    assert data["status"] == "infeasible" and data["final_time"] is None
    assert "deflection_bound 0.0001" in data["message"] and "200 s" in data["message"]
