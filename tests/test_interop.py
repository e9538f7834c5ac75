"""python-control / scipy.signal interop: modes of LTI models, shapers as FIR LTI, simulation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

import shapedesign as sd
from shapedesign.plants import LTIPlant, SpringMass, TwoMass, simulate, system_modes

control = pytest.importorskip("control")


def second_order(frequency, damping_ratio, gain=1.0):
    w = 2 * np.pi * frequency
    return control.tf([gain * w * w], [1.0, 2 * damping_ratio * w, w * w])


def scipy_second_order(frequency, damping_ratio, gain=1.0):
    w = 2 * np.pi * frequency
    return signal.lti([gain * w * w], [1.0, 2 * damping_ratio * w, w * w])


def grounded_two_mass(m1, m2, k1, k2, alpha, beta):
    """ground -k1- m1 -k2- m2, force on m1, outputs x1 and x2, Rayleigh damping aM + bK."""
    M = np.diag([m1, m2])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    Cd = alpha * M + beta * K
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ Cd]])
    B = np.array([[0.0], [0.0], [1.0 / m1], [0.0]])
    C = np.hstack([np.eye(2), np.zeros((2, 2))])
    return control.ss(A, B, C, np.zeros((2, 1)))


def two_mass_modes(m1, m2, k1, k2, alpha, beta):
    """Closed form: omega^2 are the roots of m1 m2 l^2 - (m1 k2 + m2 (k1 + k2)) l + k1 k2."""
    lam = np.sort(np.roots([m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2]).real)
    w = np.sqrt(lam)
    return w / (2 * np.pi), alpha / (2 * w) + beta * w / 2


# -- modes of models with known poles --------------------------------------------------------
@pytest.mark.parametrize(
    "make",
    [
        lambda f, z: second_order(f, z),
        lambda f, z: control.ss(second_order(f, z)),
        lambda f, z: scipy_second_order(f, z),
        lambda f, z: scipy_second_order(f, z).to_ss(),
        lambda f, z: SpringMass(f, z),
    ],
    ids=["control.tf", "control.ss", "scipy.tf", "scipy.ss", "SpringMass"],
)
def test_second_order_mode_is_exact(make):
    f, z = 3.7, 0.04
    modes = sd.modes_from(make(f, z))
    assert len(modes) == 1
    assert modes[0].frequency == pytest.approx(f, rel=1e-12)
    assert modes[0].damping_ratio == pytest.approx(z, rel=1e-10)
    assert modes[0].tolerance == 0.05
    (detail,) = modes.included
    # Residue w^2 / (2 j w_d): the unit step rings with amplitude 2 |R / p| = 1 / sqrt(1 - z^2).
    assert detail.amplitude == pytest.approx(1 / np.sqrt(1 - z * z), rel=1e-10)
    assert detail.participation == 1.0
    assert modes.notes == ()


def test_two_mass_modes_are_exact():
    args = (1.0, 0.5, 400.0, 150.0, 0.2, 1e-4)
    f, z = two_mass_modes(*args)
    modes = sd.modes_from(grounded_two_mass(*args))
    np.testing.assert_allclose([m.frequency for m in modes], f, rtol=1e-12)
    np.testing.assert_allclose([m.damping_ratio for m in modes], z, rtol=1e-9)
    # The same poles through a transfer function of one output (x2).
    tf = control.tf(grounded_two_mass(*args)[1, 0])
    again = sd.modes_from(tf)
    np.testing.assert_allclose([m.frequency for m in again], f, rtol=1e-9)
    np.testing.assert_allclose([m.damping_ratio for m in again], z, rtol=1e-7)


def test_rigid_body_mode_is_skipped_with_a_note():
    plant = TwoMass(m1=1.0, m2=2.0, k=100.0, c=0.5)
    ((f, z),) = plant.modes
    for system in (control.ss(plant.A, plant.B, plant.C, plant.D), plant):
        modes = sd.modes_from(system)
        assert len(modes) == 1
        assert modes[0].frequency == pytest.approx(f, rel=1e-12)
        assert modes[0].damping_ratio == pytest.approx(z, rel=1e-10)
        (note,) = modes.notes
        assert note.startswith("0 Hz: rigid-body mode")
        rigid = [m for m in modes.system_modes if not m.included]
        assert rigid[0].frequency == 0.0 and not rigid[0].included
    # A double integrator with a flexible mode, as a transfer function: 1 / (s^2 (s^2 + ...)).
    w = 2 * np.pi * 1.5
    tf = control.tf([w * w], np.polymul([1, 0, 0], [1, 2 * 0.02 * w, w * w]))
    modes = sd.modes_from(tf)
    assert [round(m.frequency, 12) for m in modes] == [1.5]
    assert len(modes.notes) == 1 and "rigid-body" in modes.notes[0]


def test_discrete_model_maps_poles_back_exactly():
    f, z, dt = 12.0, 0.05, 0.001
    discrete = control.c2d(second_order(f, z), dt, "zoh")
    modes = sd.modes_from(discrete)
    assert modes[0].frequency == pytest.approx(f, rel=1e-9)
    assert modes[0].damping_ratio == pytest.approx(z, rel=1e-8)
    # scipy's dlti and the 1 / |z - 1| step amplitude give the same (relative) participation.
    num, den = discrete.num[0][0], discrete.den[0][0]
    assert sd.modes_from(signal.dlti(num, den, dt=dt))[0].frequency == pytest.approx(f, rel=1e-9)
    assert modes.included[0].amplitude == pytest.approx(1 / np.sqrt(1 - z * z), rel=1e-6)


# -- the inclusion rule ----------------------------------------------------------------------
def test_heavy_damping_weak_participation_and_real_poles_are_left_out():
    strong = second_order(2.0, 0.02)
    weak = second_order(7.0, 0.02, gain=0.002)
    damped = second_order(5.0, 0.6)
    lag = control.tf([10.0], [1.0, 10.0])
    modes = sd.modes_from(strong + weak + damped + lag)
    assert [round(m.frequency, 9) for m in modes] == [2.0]
    notes = " | ".join(modes.notes)
    assert "participation" in notes and "damping ratio 0.6" in notes and "real pole" in notes
    weak_mode = next(m for m in modes.system_modes if abs(m.frequency - 7.0) < 1e-6)
    # Relative to the largest step oscillation, the damped mode's 1 / sqrt(1 - 0.6^2) = 1.25.
    assert weak_mode.participation == pytest.approx(0.002 / np.sqrt(1 - 0.02**2) / 1.25, rel=1e-6)
    # Looser thresholds take them in.
    loose = sd.modes_from(strong + weak + damped, max_damping_ratio=0.7, min_participation=0.0)
    assert [round(m.frequency, 9) for m in loose] == [2.0, 5.0, 7.0]


def test_unobserved_mode_has_zero_participation():
    # diag(mode at 2 Hz, mode at 6 Hz), only the first is observed at the output.
    a = control.ss(second_order(2.0, 0.05))
    b = control.ss(second_order(6.0, 0.05))
    system = control.append(a, b)
    only_first = control.ss(system.A, system.B[:, :1], system.C[:1], 0)
    modes = sd.modes_from(only_first)
    assert [round(m.frequency, 9) for m in modes] == [2.0]
    hidden = [m for m in modes.system_modes if not m.included][0]
    assert hidden.amplitude == pytest.approx(0.0, abs=1e-12)


def test_unstable_pole_is_left_out_with_a_note():
    w = 2 * np.pi
    modes = sd.modes_from(control.tf([1.0], [1.0, -0.1 * w, w * w]))
    assert len(modes) == 0 and "unstable" in modes.notes[0]


def test_uncertainty_and_zero_vibration_shape_the_spec_modes():
    modes = sd.modes_from(second_order(2.0, 0.01), uncertainty=0.1, zero_vibration=True)
    (mode,) = modes
    assert mode.frequency_range == pytest.approx((1.8, 2.2))
    assert mode.nominal_frequency == pytest.approx(2.0)
    assert mode.zero_vibration and mode.tolerance == 0.05
    spec = sd.ShaperSpec(modes=modes)
    result = sd.design(spec)
    assert result.success and result.verification.passed


def test_mimo_transfer_matrix():
    g = control.tf(
        [[[4.0], [1.0]], [[2.0], [1.0, 3.0]]],
        [[[1.0, 0.1, 4.0], [1.0, 0.1, 4.0]], [[1.0, 0.2, 100.0], [1.0, 5.0]]],
    )
    modes = sd.modes_from(g)
    np.testing.assert_allclose([m.frequency for m in modes], [1 / np.pi, 10 / (2 * np.pi)])
    assert modes.included[0].residue.shape == (2, 2)


@settings(max_examples=25, deadline=None)
@given(
    frequency=st.floats(0.05, 500.0),
    damping_ratio=st.floats(0.0, 0.25),
    gain=st.floats(1e-3, 1e3),
)
def test_property_second_order_recovered(frequency, damping_ratio, gain):
    (mode,) = sd.modes_from(scipy_second_order(frequency, damping_ratio, gain))
    assert mode.frequency == pytest.approx(frequency, rel=1e-9)
    assert mode.damping_ratio == pytest.approx(damping_ratio, rel=1e-7, abs=1e-12)


@pytest.mark.parametrize(
    ("system", "error", "words"),
    [
        ([[1, 2], [3, 4]], TypeError, "control.StateSpace"),
        (control.tf([1], [1, 1, 1], True), ValueError, "dt=True"),
    ],
)
def test_bad_systems(system, error, words):
    with pytest.raises(error, match=words):
        sd.modes_from(system)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"uncertainty": 1.0}, "uncertainty"),
        ({"max_damping_ratio": 1.0}, "max_damping_ratio"),
        ({"min_participation": -0.1}, "min_participation"),
        ({"tolerance": None}, "zero_vibration"),
    ],
)
def test_bad_arguments(kwargs, words):
    with pytest.raises(ValueError, match=words):
        sd.modes_from(second_order(1.0, 0.01), **kwargs)


# -- shapers as LTI objects ------------------------------------------------------------------
def test_to_lti_is_the_fir_filter():
    dt = 0.001
    shaper = sd.library.zvd(25.0, 0.05).discretize(dt)
    fir = shaper.to_lti(dt)
    assert isinstance(fir, signal.dlti) and fir.dt == dt
    w = np.linspace(0.1, np.pi / dt, 50)
    _, h = signal.dfreqresp(fir, w * dt)
    k = shaper.sample_indices(dt)
    expected = (shaper.amplitudes[None, :] * np.exp(-1j * np.outer(w * dt, k))).sum(axis=1)
    np.testing.assert_allclose(h, expected, atol=1e-12)
    tf = shaper.to_lti(dt, form="control")
    assert tf.dt == dt
    np.testing.assert_allclose(tf.num[0][0], fir.num, atol=0)
    # An off-grid shaper is moved onto the grid as shape() would move it.
    continuous = sd.library.zvd(25.0, 0.05)
    np.testing.assert_array_equal(continuous.to_lti(dt).num, fir.num)
    with pytest.raises(ValueError, match="form"):
        shaper.to_lti(dt, form="pade")


@pytest.mark.parametrize("frequency, damping_ratio", [(4.0, 0.03), (1.3, 0.0)])
def test_shaped_response_through_python_control_matches_simulate(frequency, damping_ratio):
    """Shaper as an FIR dlti in series with the ZOH plant, run by python-control, against
    simulate() on the same model and on the library's own SpringMass: equal to 1e-9."""
    dt = 0.002
    plant = second_order(frequency, damping_ratio)
    shaper = sd.library.zvd(frequency, damping_ratio).discretize(dt)
    t = np.arange(0.0, 3.0, dt)
    step = np.ones_like(t)
    chain = control.series(
        control.ss(shaper.to_lti(dt, form="control")), control.c2d(control.ss(plant), dt)
    )
    through_control = control.forced_response(chain, t, step).outputs
    command = shaper.shape(step, dt)[: t.size]
    ours = simulate(plant, command, t)
    np.testing.assert_allclose(ours.outputs[:, 0], through_control, rtol=0, atol=1e-9)
    own_plant = simulate(SpringMass(frequency, damping_ratio), command, t)
    np.testing.assert_allclose(own_plant.outputs[:, 0], through_control, rtol=0, atol=1e-9)
    assert ours.residual_vibration == pytest.approx(own_plant.residual_vibration, abs=1e-9)


def test_simulated_residual_vibration_matches_the_formula_per_mode():
    """Simulation against V: each mode's amplitude after the shaper's last impulse, relative to
    the unshaped step's at t = 0, is V(f_i, zeta_i) of that mode."""
    args = (1.0, 0.5, 400.0, 150.0, 0.2, 1e-4)
    system = grounded_two_mass(*args)
    (f1, f2), (z1, z2) = two_mass_modes(*args)
    dt = 0.0005
    shaper = (sd.library.zv(f1, z1) * sd.library.zv(f2, z2)).discretize(dt)
    t = np.arange(0.0, 2.0, dt)
    unshaped = simulate(system, np.ones_like(t), t)
    shaped = simulate(system, shaper.shape(np.ones_like(t), dt)[: t.size], t)
    k = int(shaper.sample_indices(dt)[-1])
    ratio = shaped.vibration[k] / unshaped.vibration[0]
    expected = [sd.residual_vibration(shaper, f, z) for f, z in ((f1, z1), (f2, z2))]
    np.testing.assert_allclose(ratio, np.ravel(expected), rtol=1e-6, atol=1e-12)
    assert isinstance(sd.plants.as_plant(system), LTIPlant)


def test_discrete_model_simulates_on_its_grid_like_the_continuous_one():
    """c2d (ZOH) of a model, stepped on its own grid, equals the continuous model held over the
    same samples: outputs and each mode's vibration, for a shaped command."""
    dt, f, z = 0.002, 4.0, 0.03
    continuous = second_order(f, z)
    discrete = control.c2d(control.ss(continuous), dt)
    shaper = sd.library.zvd(f, z).discretize(dt)
    t = np.arange(0.0, 1.5, dt)
    command = shaper.shape(np.ones_like(t), dt)[: t.size]
    a = simulate(continuous, command, t)
    as_scipy = signal.dlti(discrete.A, discrete.B, discrete.C, discrete.D, dt=dt)
    for model in (discrete, as_scipy):
        b = simulate(model, command, t)
        np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=1e-10)
        np.testing.assert_allclose(b.vibration, a.vibration, rtol=0, atol=1e-9)
        assert b.residual_vibration == pytest.approx(a.residual_vibration, abs=1e-9)
    with pytest.raises(ValueError, match="sample time 0.002"):
        simulate(discrete, np.ones(10), np.arange(10) * 0.001)
    with pytest.raises(ValueError, match="sampled command"):
        simulate(discrete, lambda ti: 1.0, t)


def test_simulate_rejects_unknown_systems():
    t = np.arange(0.0, 1.0, 0.01)
    with pytest.raises(ValueError, match="plant: system must be"):
        simulate("crane", np.ones_like(t), t)


def test_simulate_model_without_flexible_modes():
    t = np.arange(0.0, 1.0, 0.01)
    result = simulate(control.tf([5.0], [1.0, 5.0]), np.ones_like(t), t)
    assert result.residual_vibration == 0.0 and result.vibration.shape == (t.size, 0)
    np.testing.assert_allclose(result.outputs[-1, 0], 1 - np.exp(-5 * t[-1]), rtol=1e-12)


def test_system_modes_lists_every_pole_pair():
    found = system_modes(TwoMass(1.0, 1.0, 50.0, 0.1))
    assert [m.included for m in found] == [False, True]


def test_multi_input_model_gives_each_mode_its_input_gains():
    """The dual-drive gantry: translation driven alike by both drives, racking oppositely
    (its docstring's gains [1/2, 1/2] and [-1/2, 1/2]); the derived modes design as a
    two-input spec."""
    from shapedesign.plants import DualDriveGantry
    from shapedesign.plants.participation import input_modes

    gantry = DualDriveGantry()
    modes = input_modes(gantry, uncertainty=0.1)
    w_t = np.sqrt(2 * gantry.stiffness / gantry.mass)
    w_r = np.sqrt(gantry.stiffness * gantry.span**2 / (2 * gantry.yaw_inertia))
    np.testing.assert_allclose(
        [m.nominal_frequency for m in modes], np.array([w_t, w_r]) / (2 * np.pi)
    )
    translation, racking = (np.array(m.participation) for m in modes)
    np.testing.assert_allclose(translation / translation[0], [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(racking / racking[1], [-1.0, 1.0], atol=1e-12)
    spec = sd.ShaperSpec(inputs=2, directions=[1.0, 1.0], modes=modes)
    result = sd.design(spec)
    assert result.success and result.verification.passed
    assert sd.modes_from(gantry)[0].participation is None  # modes_from leaves gains alone
