"""Time-optimal rest-to-rest commands, checked against independently derived solutions.

Floating oscillator m1 = m2 = k = 1, |u| <= 1, distance 1 (the benchmark of Wie & Bernstein
1992; Liu & Wie 1992 for the robust variant). The bang-bang input is a sum of force steps
``a_i`` at ``t_i``; by the antisymmetry of the rest-to-rest solution about ``t_f / 2`` the
conditions reduce to a few scalar equations solved here with ``fsolve``:

* rigid body: ``sum_i a_i (t_f - t_i)^2 = 2 M d`` (velocity is zero by the symmetry);
* flexible mode: ``S(w) = sum_i a_i cos(w (t_i - t_f/2)) = 0`` and, robust, ``dS/dw = 0``.
"""

import json

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from shapedesign.command import time_optimal
from shapedesign.command._lp import GridProblem, lift, solve_grid, terminal_conditions
from shapedesign.plants import Crane, SpringMass, TwoMass, XYStage, simulate

OMEGA = np.sqrt(2.0)
PLANT = TwoMass(1.0, 1.0, 1.0)


def _conditions(times, derivatives, omega=OMEGA, mass_distance=2.0):
    """Residuals of the reduced conditions for steps +1, -2, +2, ..., -2, +1 at ``times``:
    the rigid-body displacement, then ``d^k S / dw^k = 0`` for ``k = 0..derivatives``."""
    t = np.asarray(times)
    amps = np.array([1.0] + [-2.0 if k % 2 == 0 else 2.0 for k in range(len(t) - 2)] + [1.0])
    tf = t[-1]
    s = t - tf / 2
    rigid = np.sum(amps * (tf - t) ** 2) - 2 * mass_distance  # 2 M d (M = 2, d = 1)
    # d^k/dw^k cos(w s) = s^k cos(w s + k pi / 2)
    flex = [np.sum(amps * s**k * np.cos(omega * s + k * np.pi / 2)) for k in range(derivatives + 1)]
    return [rigid, *flex]


def _reference(derivatives, guess, **plant):
    """Antisymmetric switch times ``t_1 .. t_{r+1}, t_f/2, t_f - t_{r+1} .. t_f - t_1``."""

    def times(z):
        *first, tf = z
        first = list(first)
        return [0.0, *first, tf / 2, *[tf - x for x in first[::-1]], tf]

    z = fsolve(lambda z: _conditions(times(z), derivatives, **plant), guess, xtol=1e-12)
    return np.array(times(z)[1:-1]), z[-1]


def _nominal_reference():
    return _reference(0, [1.0, 4.0])


def _robust_reference():
    return _reference(1, [0.7, 1.7, 6.0])


def _simulate_independently(levels, durations, tf, plant=PLANT):
    """LSODA on the plant's ODE, piecewise between the switches."""
    x = np.zeros(4)
    for level, h in zip(levels, durations, strict=True):
        sol = solve_ivp(
            lambda _t, s, u=level: plant.ode(_t, s, np.array([u])),
            (0.0, h),
            x,
            method="LSODA",
            rtol=1e-11,
            atol=1e-13,
        )
        x = sol.y[:, -1]
    assert np.sum(durations) == pytest.approx(tf)
    return x


@pytest.fixture(scope="module")
def nominal():
    return time_optimal(PLANT, distance=1.0, u_max=1.0)


@pytest.fixture(scope="module")
def robust():
    return time_optimal(PLANT, distance=1.0, u_max=1.0, robust_derivatives=1)


def test_reference_equations_are_consistent():
    switches, tf = _nominal_reference()
    assert 0 < switches[0] < tf / 2
    # Rigid-body bang-bang (no flexibility) is faster: 2 sqrt(M d / u_max).
    assert tf > 2 * np.sqrt(2.0)


def test_floating_oscillator_bang_bang_with_three_switches(nominal):
    assert nominal.status == "optimal" and nominal.success, nominal.message
    assert nominal.refined
    assert nominal.n_switches == 3
    assert np.array_equal(nominal.levels, [1.0, -1.0, 1.0, -1.0])
    ref_switches, ref_tf = _nominal_reference()
    assert nominal.final_time == pytest.approx(ref_tf, abs=1e-7)
    assert np.allclose(nominal.switch_times, ref_switches, atol=1e-7)
    # Antisymmetry about t_f / 2.
    s = nominal.switch_times
    assert np.allclose(s + s[::-1], nominal.final_time, atol=1e-8)
    # The grid optimum can only be longer, by less than one sample.
    assert nominal.final_time <= nominal.grid_final_time < nominal.final_time + nominal.sample_time


def test_floating_oscillator_ends_at_rest_in_a_stiff_simulation(nominal):
    x = _simulate_independently(nominal.levels, nominal.durations, nominal.final_time)
    assert abs(x[0] - 1.0) < 1e-4 and abs(x[1] - 1.0) < 1e-4
    assert abs(x[2]) < 1e-4 and abs(x[3]) < 1e-4
    v = nominal.verification
    assert v.passed and v.method == "Radau" and v.terminal_error < 1e-8
    assert v.residual_vibration < 1e-8
    # Bang-bang: the fuel is the final time.
    assert v.fuel == pytest.approx(nominal.final_time)


def test_robust_variant_has_five_switches_and_is_longer(nominal, robust):
    assert robust.status == "optimal" and robust.success, robust.message
    assert robust.n_switches == 5
    assert np.array_equal(robust.levels, [1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    ref_switches, ref_tf = _robust_reference()
    assert robust.final_time == pytest.approx(ref_tf, abs=1e-7)
    assert np.allclose(robust.switch_times, ref_switches, atol=1e-7)
    s = robust.switch_times
    assert np.allclose(s + s[::-1], robust.final_time, atol=1e-8)
    assert robust.final_time > nominal.final_time
    x = _simulate_independently(robust.levels, robust.durations, robust.final_time)
    assert np.allclose(x, [1.0, 1.0, 0.0, 0.0], atol=1e-4)


def test_second_order_robust_command_has_seven_switches(robust):
    res = time_optimal(PLANT, distance=1.0, u_max=1.0, robust_derivatives=2)
    assert res.status == "optimal" and res.success and res.refined, res.message
    assert res.n_switches == 7
    ref_switches, ref_tf = _reference(2, [0.5, 1.4, 2.6, 7.5])
    assert res.final_time == pytest.approx(ref_tf, abs=1e-6)
    assert np.allclose(res.switch_times, ref_switches, atol=1e-6)
    assert res.final_time > robust.final_time


@pytest.mark.parametrize("damping", [0.0, 0.2])
def test_robust_command_is_insensitive_to_the_frequency(damping, nominal, robust):
    """Residual vibration grows like eps for the nominal command and like eps^2 for the robust
    (damped too: A and B stay quadratic in the frequency at a fixed damping ratio)."""
    base = TwoMass(1.0, 1.0, 1.0, damping)
    if damping:
        nominal = time_optimal(base, distance=1.0, u_max=1.0)
        robust = time_optimal(base, distance=1.0, u_max=1.0, robust_derivatives=1)
        assert nominal.success and robust.success and robust.n_switches == 5
    out = {}
    for label, res in (("nominal", nominal), ("robust", robust)):
        for eps in (0.02, 0.04):
            plant = base.with_frequency(base.frequency * (1 + eps))
            t = np.linspace(0.0, res.final_time, 400)
            sim = simulate(plant, res.input, t, breakpoints=res.switch_times, settle_time=t[-1])
            out[label, eps] = sim.residual_vibration
    assert out["nominal", 0.04] / out["nominal", 0.02] == pytest.approx(2.0, rel=0.1)
    assert out["robust", 0.04] / out["robust", 0.02] == pytest.approx(4.0, rel=0.15)
    assert out["robust", 0.04] < 0.2 * out["nominal", 0.04]


def test_crane_time_optimal_and_its_nonlinear_check():
    """Trolley acceleration steps: the same reduced conditions with M = 1, w = sqrt(g / L)."""
    crane = Crane(2.0)
    res = time_optimal(crane, distance=1.0, u_max=1.0, verify_nonlinear=False)
    assert res.success and res.n_switches == 3, res.message
    ref_switches, ref_tf = _reference(0, [0.7, 2.8], omega=np.sqrt(9.81 / 2.0), mass_distance=1.0)
    assert res.final_time == pytest.approx(ref_tf, abs=1e-7)
    assert np.allclose(res.switch_times, ref_switches, atol=1e-7)
    assert res.verification.terminal_error < 1e-8 and not res.verification.nonlinear
    # On the nonlinear pendulum the linear design leaves a small swing (about 0.1 rad peaks).
    non = time_optimal(crane, distance=1.0, u_max=1.0)
    assert non.verification.nonlinear
    assert 1e-5 < non.verification.state_errors["theta"] < 1e-2
    assert not non.verification.passed and "terminal error" in non.verification.messages[0]


def test_spring_mass_position_command_matches_phase_plane_solution():
    """x'' + w^2 x = w^2 r, |r| <= R: two circular arcs in the (x, v / w) plane."""
    f, big_r, d = 1.0, 1.5, 1.0
    res = time_optimal(SpringMass(f), distance=d, u_max=big_r)
    assert res.status == "optimal" and res.success, res.message
    w = 2 * np.pi * f
    # Arc about (R, 0) through the origin meets the arc about (-R, 0) through (d, 0).
    xp = ((d + big_r) ** 2 - big_r**2) / (4 * big_r)
    yp = np.sqrt(big_r**2 - (xp - big_r) ** 2)
    t1 = (np.pi - np.arctan2(yp, xp - big_r)) / w
    tf = t1 + np.arctan2(yp, xp + big_r) / w
    assert np.array_equal(res.levels, [big_r, -big_r])
    assert res.switch_times[0] == pytest.approx(t1, abs=1e-8)
    assert res.final_time == pytest.approx(tf, abs=1e-8)
    assert res.u_final == d


def test_fuel_bound_gives_bang_off_bang(nominal):
    res = time_optimal(PLANT, distance=1.0, u_max=1.0, fuel_bound=3.0)
    assert res.status == "optimal" and res.success, res.message
    assert 0.0 in res.levels
    assert res.verification.fuel <= 3.0 + 1e-9
    assert res.final_time > nominal.final_time
    # Coasting arcs separate the pulses.
    assert np.array_equal(res.levels, [1, 0, -1, 0, 1, 0, -1])


def test_deflection_bound_holds_in_dense_simulation(nominal):
    free_peak = nominal.verification.peak_deflection
    bound = 0.6 * free_peak
    res = time_optimal(PLANT, distance=1.0, u_max=1.0, deflection_bound=bound)
    assert res.status == "optimal" and res.success, res.message
    assert res.verification.peak_deflection <= bound * (1 + 1e-6)
    assert res.final_time > nominal.final_time
    assert res.verification.terminal_error < 1e-8


def test_unreachable_deflection_bound_is_infeasible_not_an_exception():
    res = time_optimal(PLANT, distance=1.0, u_max=1.0, deflection_bound=1e-4, max_final_time=15.0)
    assert res.status == "infeasible"
    assert not res.success
    assert "no command" in res.message
    assert np.isnan(res.final_time) and res.switch_times.size == 0
    with pytest.raises(ValueError, match="status"):
        res.input(0.0)


def test_goal_that_needs_more_than_u_max_is_infeasible():
    res = time_optimal(SpringMass(1.0), distance=2.0, u_max=1.0)
    assert res.status == "infeasible" and "u_max" in res.message


def test_sampled_input_keeps_each_interval_impulse(nominal):
    dt = 0.01
    samples = nominal.sampled(dt)
    assert samples.size == int(np.ceil(nominal.final_time / dt))
    assert np.sum(samples) * dt == pytest.approx(
        np.sum(nominal.levels * nominal.durations), abs=1e-12
    )
    assert np.all(np.abs(samples) <= 1.0 + 1e-12)
    assert nominal.input(nominal.final_time + 1.0) == 0.0
    json.dumps(nominal.to_dict())


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"distance": 0.0}, "distance"),
        ({"u_max": -1.0}, "u_max"),
        ({"robust_derivatives": 1.5}, "robust_derivatives"),
        ({"deflection_bound": 0.0}, "deflection_bound"),
        ({"fuel_bound": float("nan")}, "fuel_bound"),
        ({"sample_time": -0.1}, "sample_time"),
        ({"plant": XYStage(1.0, 2.0)}, "plant"),
        ({"plant": "two-mass"}, "plant"),
    ],
)
def test_bad_arguments_name_themselves(kwargs, name):
    args = {"plant": PLANT, "distance": 1.0, "u_max": 1.0} | kwargs
    with pytest.raises(ValueError, match=name):
        time_optimal(**args)


# Chattering grid optima (the exact optimum has pulses shorter than a sample) that once stopped
# the switch-time refinement at IPOPT's iteration cap; kept as fixed examples.
CHATTERING = [
    (
        0.9388847836264247,
        0.3946712935868091,
        2.3795640734625123,
        2.860993056558702,
        0.8393717863344126,
    ),
    (
        0.6680335570086823,
        0.6056174301115153,
        2.944911172210457,
        2.8364556479965697,
        0.8460007734516536,
    ),
    (3.0, 0.3, 2.072065652874276, 2.1892233691028835, 2.0),
    (2.102177678383874, 0.3, 3.0, 2.88744535345785, 0.5),
]


def _chattering_examples(test):
    for m1, m2, k, distance, u_max in CHATTERING:
        test = example(m1=m1, m2=m2, k=k, distance=distance, u_max=u_max)(test)
    return test


@settings(max_examples=16, deadline=None)
@_chattering_examples
@given(
    m1=st.floats(0.3, 3.0),
    m2=st.floats(0.3, 3.0),
    k=st.floats(0.3, 3.0),
    distance=st.floats(0.2, 3.0),
    u_max=st.floats(0.5, 2.0),
)
def test_undamped_floating_oscillators_give_verified_antisymmetric_commands(
    m1, m2, k, distance, u_max
):
    plant = TwoMass(m1, m2, k)
    res = time_optimal(plant, distance=distance, u_max=u_max)
    assert res.status == "optimal" and res.success and res.refined, res.message
    s = res.switch_times
    assert s.size % 2 == 1
    assert np.allclose(s + s[::-1], res.final_time, atol=1e-7 * res.final_time)
    # Slower than the rigid body, never slower than the grid it came from.
    assert res.final_time > 2 * np.sqrt((m1 + m2) * distance / u_max)
    assert res.final_time <= res.grid_final_time + 1e-12
    assert np.all(np.abs(res.levels) == u_max)


def test_nearly_resonant_floating_oscillator_refines_to_the_three_switch_reference():
    """A rigid-body move of nearly one mode period: the grid optimum chatters and IPOPT leaves
    pulses shorter than a sample that are not in the optimum; folded away, the command is the
    reference's three switches (with middle pulses of 2 ms)."""
    m1, m2, k, distance, u_max = CHATTERING[1]
    res = time_optimal(TwoMass(m1, m2, k), distance=distance, u_max=u_max)
    assert res.status == "optimal" and res.success and res.refined, res.message
    assert res.n_switches == 3 and "folded away" in res.message
    omega = np.sqrt(k * (1 / m1 + 1 / m2))
    ref_switches, ref_tf = _reference(
        0, [2.0, 4.1], omega=omega, mass_distance=(m1 + m2) * distance / u_max
    )
    assert res.final_time == pytest.approx(ref_tf, abs=1e-8)
    assert np.allclose(res.switch_times, ref_switches, atol=1e-8)


def test_lp_oracle_agrees_with_an_independent_clarabel_solve():
    """Feasibility at the optimal grid size and just below it, HiGHS against Clarabel."""
    import clarabel
    from scipy import sparse

    res = time_optimal(PLANT, distance=1.0, u_max=1.0, robust_derivatives=1, refine=False)
    n_opt = int(round(res.grid_final_time / res.sample_time))
    model = lift(PLANT, 1.0, 1, res.sample_time)
    for n, feasible in ((n_opt, True), (n_opt - 1, False)):
        assert (solve_grid(GridProblem(model, res.sample_time, 1.0), n).status == "optimal") is (
            feasible
        )
        _, _, a_eq, rhs, _ = terminal_conditions(model, res.sample_time, n)
        settings_ = clarabel.DefaultSettings()
        settings_.verbose = False
        a = sparse.csc_matrix(np.vstack([a_eq, np.eye(n), -np.eye(n)]))
        b = np.concatenate([rhs, np.ones(2 * n)])
        cones = [clarabel.ZeroConeT(a_eq.shape[0]), clarabel.NonnegativeConeT(2 * n)]
        sol = clarabel.DefaultSolver(
            sparse.csc_matrix((n, n)), np.zeros(n), a, b, cones, settings_
        ).solve()
        assert (str(sol.status) == "Solved") is feasible, sol.status
        if feasible:
            u = np.asarray(sol.x)
            assert np.abs(a_eq @ u - rhs).max() < 1e-7 and np.abs(u).max() <= 1 + 1e-7
