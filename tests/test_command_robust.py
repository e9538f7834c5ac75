"""Robust time-optimal commands of two-mass plants (issue 24's campaign) and the two causes of
their slow, grid-bound results: terminal conditions no input can meet, and a chattering start.

The four campaign specs kept the verified grid command after every switch-time solve hit
IPOPT's CPU cap (final times 4.13177, 0.97844, 1.74668 and 1.54496 s). Each is now refined;
the checks here are independent of the refinement: the robust conditions by simulating the
command on plants whose mode is detuned (the residual vibration shrinks like ``eps^(r+1)``), the
reachable subspace by its dimension (the rigid-body states have no frequency derivatives).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from shapedesign.command import time_optimal
from shapedesign.command._bounds import time_bounds
from shapedesign.command._lp import GridProblem, lift, solve_grid, solve_reach
from shapedesign.command._switching import extract_switches
from shapedesign.plants import Crane, SpringMass, TwoMass, simulate

# (m1, m2, k, c), distance, u_max, robust_derivatives, fuel_bound, the campaign's final time.
CAMPAIGN = [
    ((3.931, 2.696, 57.7017, 0.0), 0.9119, 2.63, 2, None, 4.13177),
    ((4.502, 4.963, 492.821, 1.164), 0.9658, 245.0, 3, None, 0.97844),
    ((2.143, 1.068, 181.278, 0.1474), 1.142, 12.77, 3, None, 1.74668),
    ((0.9926, 2.229, 102.231, 0.6093), 0.8384, 11.07, 2, 6.574, 1.54496),
]


@functools.cache
def _solve(index):
    params, distance, u_max, r, fuel, _ = CAMPAIGN[index]
    return time_optimal(
        TwoMass(*params),
        distance,
        u_max,
        robust_derivatives=r,
        fuel_bound=fuel,
        verify_tolerance=1e-6,
    )


@pytest.fixture(scope="module", params=range(len(CAMPAIGN)), ids=[f"case{i}" for i in range(4)])
def campaign(request):
    return CAMPAIGN[request.param], _solve(request.param)


def test_campaign_commands_are_refined_verified_and_no_longer(campaign):
    (params, distance, u_max, r, fuel, before), res = campaign
    assert res.status == "optimal" and res.success and res.refined, res.message
    assert res.final_time <= before * (1 + 1e-9)
    # Never shorter than a necessary bound, nor than the refinement's own grid allows.
    bounds = time_bounds(TwoMass(*params), distance, u_max, fuel_bound=fuel)
    assert res.final_time >= max(bounds.rigid, bounds.fuel)
    assert res.final_time <= res.grid_final_time
    # The last stretch ends at final_time to the ulp (a running sum of the durations could end
    # one ulp later, and a simulation read out at final_time then saw the last level).
    assert res.input(res.final_time) == res.u_final
    assert res.input(np.nextafter(res.final_time, 0.0)) == res.levels[-1]
    assert np.all(np.isin(res.levels, [-u_max, 0.0, u_max] if fuel else [-u_max, u_max]))
    assert res.verification.terminal_error <= 1e-6 * max(1.0, distance)
    if fuel is not None:
        assert res.verification.fuel <= fuel * (1 + 1e-6)


def test_campaign_commands_are_robust_to_the_order_asked(campaign):
    """Detune the mode by eps and 2 eps: the residual vibration of a command with r zero
    frequency derivatives grows like eps^(r+1), so doubling eps multiplies it by 2^(r+1)."""
    (params, distance, *_), res = campaign
    r = res.robust_derivatives
    base = TwoMass(*params)
    t = np.linspace(0.0, res.final_time, 200)
    vib = []
    for eps in (0.01, 0.02):
        plant = base.with_frequency(base.frequency * (1 + eps))
        sim = simulate(plant, res.input, t, breakpoints=res.switch_times, settle_time=t[-1])
        vib.append(sim.residual_vibration / distance)
    assert vib[1] / vib[0] == pytest.approx(2.0 ** (r + 1), rel=0.2)


@pytest.mark.parametrize("r", [0, 1, 2, 3, 4])
def test_the_reachable_subspace_has_no_rigid_body_derivatives_on_any_grid(r):
    """A plant of n states with two rigid-body states (position, velocity) reaches
    n + r (n - 2) lifted directions; a one-mode spring-mass (no rigid body) all 2 (r + 1).
    The sampled Krylov sequence found 9 and 12 directions at r = 2, 3 on the floating
    oscillator (no input meets the spurious ones) and 3 of its 4 at 1e-4 s."""
    for dt in (1e-4, 1e-2, 0.3):
        assert lift(TwoMass(1.0, 1.0, 1.0), 1.0, r, dt).basis.shape == (4 * (r + 1), 4 + 2 * r)
        assert lift(TwoMass(3.9, 2.7, 57.7, 0.4), 1.0, r, dt).basis.shape[1] == 4 + 2 * r
        assert lift(Crane(2.0), 1.0, r, dt).basis.shape[1] == 4 + 2 * r
        assert lift(SpringMass(1.5, 0.05), 1.0, r, dt).basis.shape[1] == 2 * (r + 1)
    basis = lift(TwoMass(1.0, 1.0, 1.0), 1.0, r, 0.1).basis
    assert np.allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-12)


def test_the_farthest_move_reads_the_structure_the_feasibility_vertex_hides():
    """At the shortest grid of the first campaign case the feasibility LP's vertex switches
    more often than the refined optimum; the farthest move in the same samples reaches at least
    the distance and switches exactly as often as the refined command."""
    params, distance, u_max, r, _, _ = CAMPAIGN[0]
    res = _solve(0)
    dt, n = res.sample_time, int(round(res.grid_final_time / res.sample_time))
    problem = GridProblem(lift(TwoMass(*params), distance, r, dt), dt, u_max)
    feasible = solve_grid(problem, n)
    farthest = solve_reach(problem, n)
    assert feasible.feasible and farthest.status == "optimal"
    assert -farthest.objective >= 1.0 - 1e-9
    assert not solve_grid(problem, n - 1).feasible
    vertex_levels, _ = extract_switches(np.clip(feasible.x, -u_max, u_max), dt, u_max)
    reach_levels, _ = extract_switches(np.clip(farthest.x, -u_max, u_max), dt, u_max)
    assert reach_levels.size - 1 == res.n_switches
    assert vertex_levels.size - 1 > res.n_switches
