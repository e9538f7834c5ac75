"""Plant models and simulate(): closed forms, cross-checks between solvers, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import cont2discrete
from scipy.special import ellipk

from shapedesign import library
from shapedesign.plants import (
    PLANTS,
    Crane,
    SpringMass,
    TwoMass,
    XYStage,
    make_plant,
    simulate,
    zoh_matrices,
)
from shapedesign.sensitivity import residual_vibration


def test_zoh_matrices_match_scipy():
    plant = TwoMass(1.0, 2.0, 3.0, 0.1)
    phi, gamma = zoh_matrices(plant.A, plant.B, 0.07)
    ad, bd, *_ = cont2discrete((plant.A, plant.B, plant.C, plant.D), 0.07, method="zoh")
    assert np.allclose(phi, ad, atol=1e-13) and np.allclose(gamma, bd, atol=1e-13)


def test_spring_mass_step_matches_closed_form():
    f, z = 1.3, 0.1
    plant = SpringMass(f, z)
    t = np.linspace(0.0, 4.0, 801)
    res = simulate(plant, np.ones(t.size), t)
    w = 2 * np.pi * f
    wd = w * np.sqrt(1 - z * z)
    exact = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t))
    assert np.allclose(res.outputs[:, 0], exact, atol=1e-12)
    # A unit step's free oscillation has amplitude 1 / sqrt(1 - zeta^2) at t = 0.
    assert res.residual_vibration == pytest.approx(1 / np.sqrt(1 - z * z), rel=1e-12)


@settings(max_examples=10, deadline=None)
@given(
    ratio=st.floats(0.6, 1.5),
    zeta=st.floats(0.0, 0.2),
    shaper=st.sampled_from([library.zv, library.zvd, library.zvdd]),
)
def test_simulated_residual_equals_vibration_formula(ratio, zeta, shaper):
    """Simulated residual of a shaped step on a mistuned mode is V of sensitivity.py."""
    s = shaper(1.0, zeta)
    plant = SpringMass(ratio, zeta)
    # A callable command with the impulse times as breakpoints: the ODE path, no sampling.
    sums = s.partial_sums
    times = s.times

    def command(t):
        return sums[np.searchsorted(times, t, side="right") - 1]

    t = np.append(np.linspace(0.0, s.duration, 50), s.duration + 0.5)
    res = simulate(
        plant, command, t, breakpoints=times[1:], method="DOP853", rtol=1e-11, atol=1e-13
    )
    expected = residual_vibration(s, ratio, zeta)
    assert res.residual_vibration * np.sqrt(1 - zeta**2) == pytest.approx(expected, abs=1e-7)


def test_two_mass_constant_force_moves_centre_of_mass_as_rigid_body():
    plant = TwoMass(1.0, 3.0, 2.0, 0.2)
    t = np.linspace(0.0, 5.0, 501)
    res = simulate(plant, np.full(t.size, 2.0), t)
    centre = (1.0 * res.states[:, 0] + 3.0 * res.states[:, 1]) / 4.0
    assert np.allclose(centre, 2.0 * t**2 / (2 * 4.0), atol=1e-12)
    # Linear model and stiff ODE agree.
    ode = simulate(plant, lambda _t: 2.0, t)
    assert np.allclose(ode.states, res.states, atol=1e-7)


def test_two_mass_mode_and_with_frequency():
    plant = TwoMass(1.0, 1.0, 1.0, 0.1)
    f, z = plant.modes[0]
    assert f == pytest.approx(np.sqrt(2.0) / (2 * np.pi))
    assert z == pytest.approx(0.1 / (2 * np.sqrt(0.5)))
    eig = np.linalg.eigvals(plant.A)
    assert np.sort(np.abs(eig.imag))[-1] == pytest.approx(2 * np.pi * f * np.sqrt(1 - z * z))
    moved = plant.with_frequency(0.5)
    assert moved.modes[0][0] == pytest.approx(0.5) and moved.modes[0][1] == pytest.approx(z)


def test_crane_frequency_and_linear_model_agree_for_small_sway():
    crane = Crane(2.0)
    assert crane.frequency == pytest.approx(np.sqrt(9.81 / 2.0) / (2 * np.pi))
    t = np.linspace(0.0, 10.0, 1001)
    cmd = np.where(t < 1.0, 0.01, 0.0)
    lin = simulate(crane, cmd, t, nonlinear=False)
    non = simulate(crane, cmd, t)
    assert np.allclose(lin.states[:, 2], non.states[:, 2], atol=1e-7)
    assert non.residual_vibration == pytest.approx(lin.residual_vibration, rel=1e-4)


def test_nonlinear_pendulum_period_matches_elliptic_integral():
    """Large swing: period 4 sqrt(L/g) K(sin(theta0/2)) (exact pendulum)."""
    length, theta0 = 1.5, 1.0
    crane = Crane(length)
    period = 4 * np.sqrt(length / 9.81) * ellipk(np.sin(theta0 / 2) ** 2)
    t = np.linspace(0.0, period, 3)
    res = simulate(crane, np.zeros(t.size), t, x0=[0, 0, theta0, 0], rtol=1e-11, atol=1e-13)
    assert res.states[-1, 2] == pytest.approx(theta0, abs=1e-6)
    assert res.states[1, 2] == pytest.approx(-theta0, abs=1e-6)
    # The energy-based sway amplitude is L sin(theta0) throughout.
    assert np.allclose(res.vibration[:, 0], length * np.sin(theta0), rtol=1e-6)


def test_slow_hoisting_follows_the_adiabatic_invariant():
    """Slowly shortening the cable keeps E / omega: the swing angle grows as L^(-3/4)."""
    crane = Crane(lambda t: 2.0 - t / 40.0, cable_rate=lambda t: -1 / 40.0)
    assert crane.length(20.0) == pytest.approx(1.5)
    t = np.linspace(0.0, 40.0, 2)
    res = simulate(crane, np.zeros(2), t, x0=[0, 0, 0.01, 0], method="RK45", rtol=1e-9)
    angle = np.arcsin(res.vibration[-1, 0] / crane.length(40.0))
    assert angle == pytest.approx(0.01 * 2.0 ** (3 / 4), rel=0.02)
    # A callable constant length reproduces the float model.
    same = simulate(Crane(lambda t: 2.0), np.zeros(2), t, x0=[0, 0, 0.01, 0], method="RK45")
    fixed = simulate(Crane(2.0), np.zeros(2), t, x0=[0, 0, 0.01, 0], method="RK45")
    assert np.allclose(same.states, fixed.states, atol=1e-8)


def test_velocity_input_crane_reaches_commanded_speed():
    crane = Crane(2.0, input="velocity", velocity_time_constant=0.1)
    t = np.linspace(0.0, 3.0, 301)
    res = simulate(crane, np.full(t.size, 0.4), t, nonlinear=False)
    assert res.states[-1, 1] == pytest.approx(0.4 * (1 - np.exp(-30.0)), rel=1e-9)
    assert crane.input_names == ("trolley_velocity",)
    assert crane.settling_margin == pytest.approx(1.2)


def test_xy_stage_axes_are_decoupled_spring_masses():
    stage = XYStage(2.0, 3.0, 0.05, 0.02)
    t = np.linspace(0.0, 2.0, 401)
    cmd = np.column_stack([np.ones(t.size), np.zeros(t.size)])
    res = simulate(stage, cmd, t)
    axis = simulate(SpringMass(2.0, 0.05), np.ones(t.size), t)
    assert np.allclose(res.outputs[:, 0], axis.outputs[:, 0], atol=1e-13)
    assert np.all(res.outputs[:, 1] == 0.0)
    assert res.residual_by_mode[1] == 0.0
    assert stage.modes == [(2.0, 0.05), (3.0, 0.02)]


def test_rest_states_are_equilibria():
    for plant, d in [
        (SpringMass(1.0, 0.1), 0.3),
        (TwoMass(1, 2, 3), 0.3),
        (Crane(2.0), 0.3),
        (Crane(2.0, input="velocity"), 0.3),
        (XYStage(1.0, 2.0), [0.1, 0.2]),
    ]:
        x, u = plant.rest_state(d)
        assert np.allclose(plant.A @ x + plant.B @ u, 0.0)


@pytest.mark.parametrize(
    ("factory", "name"),
    [
        (lambda: SpringMass(-1.0), "frequency"),
        (lambda: SpringMass(1.0, 1.2), "damping_ratio"),
        (lambda: TwoMass(0.0, 1.0, 1.0), "m1"),
        (lambda: TwoMass(1.0, 1.0, 1.0, -0.1), "c"),
        (lambda: Crane(-2.0), "cable_length"),
        (lambda: Crane(2.0, input="torque"), "input"),
        (lambda: XYStage(1.0, 0.0), "y_frequency"),
    ],
)
def test_bad_parameters_name_the_argument(factory, name):
    with pytest.raises(ValueError, match=name):
        factory()


def test_simulate_rejects_bad_input():
    plant = SpringMass(1.0)
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="command"):
        simulate(plant, np.ones(5), t)
    with pytest.raises(ValueError, match="t must"):
        simulate(plant, np.ones(11), t[::-1])
    with pytest.raises(ValueError, match="x0"):
        simulate(plant, np.ones(11), t, x0=[0, 0, 0])
    with pytest.raises(ValueError, match="plant"):
        simulate("crane", np.ones(11), t)


def test_two_mass_under_constant_force_oscillates_about_the_accelerating_equilibrium():
    """Both masses accelerate at F / M; the spring carries m2 F / M, so x2 - x1 -> -m2 F / (k M)."""
    plant = TwoMass(1.0, 3.0, 2.0, 0.5)
    t = np.linspace(0.0, 60.0, 601)
    res = simulate(plant, np.full(t.size, 2.0), t)
    stretch = res.states[:, 1] - res.states[:, 0]
    assert stretch[-1] == pytest.approx(-3.0 * 2.0 / (2.0 * 4.0), abs=1e-9)
    # The amplitude about that equilibrium decays at the mode's rate.
    f, z = plant.modes[0]
    w = 2 * np.pi * f
    assert res.vibration[300, 0] == pytest.approx(res.vibration[0, 0] * np.exp(-z * w * 30.0))


def test_state_space_and_registry():
    plant = make_plant("crane", cable_length=2.0, input="velocity")
    assert isinstance(plant, Crane) and plant.input == "velocity"
    ss = plant.state_space()
    assert np.array_equal(ss.A, plant.A) and np.array_equal(ss.B, plant.B)
    assert set(PLANTS) == {"spring_mass", "two_mass", "crane", "xy_stage"}
    with pytest.raises(ValueError, match="kind"):
        make_plant("boat")
    with pytest.raises(ValueError, match="stiffness"):
        make_plant("two_mass", m1=1.0, m2=1.0, stiffness=1.0)


def test_sample_aligned_rk4_agrees_with_adaptive_piecewise_solve():
    """A smooth sampled command (hundreds of jumps) on the nonlinear crane: both integrators."""
    crane = Crane(2.0, input="velocity")
    t = np.arange(0.0, 8.0, 0.01)
    cmd = np.where(t < 6.0, 0.8 * np.sin(np.pi * t / 3.0) ** 2, 0.0)
    auto = simulate(crane, cmd, t)  # > 200 jumps: RK4 by default
    adaptive = simulate(crane, cmd, t, method="LSODA", rtol=1e-10, atol=1e-12)
    assert np.abs(auto.states - adaptive.states).max() < 1e-5  # states of order 1
    assert auto.residual_vibration == pytest.approx(adaptive.residual_vibration, rel=1e-5)
    # A stiff speed loop (tau = 1 ms) stays stable: the step follows the fastest eigenvalue.
    stiff = simulate(Crane(2.0, input="velocity", velocity_time_constant=0.001), cmd, t)
    assert np.all(np.isfinite(stiff.states)) and stiff.states[-1, 1] == pytest.approx(0, abs=1e-9)
