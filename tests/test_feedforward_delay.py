"""Plant-inversion feedforward for the time-delay system (seed §9.3.1, Fig. 9.22-9.29)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.signal import lfilter

from shapedesign.feedforward import (
    DelaySystem,
    Trajectory,
    cosine_feedforward_amplitude,
    cosine_feedforward_effort,
    discrete_closed_loop,
    simulate_delay_system,
)

COSINE = Trajectory.cosine(0.5)  # r = 1 - cos(pi t), the seed's smooth path (Eq. 9.23)
# A unit step between the first two samples (seed Fig. 9.23); only the feedback sees it.
STEP = Trajectory(
    position=lambda t: np.where(np.asarray(t) >= 0.05, 1.0, 0.0),
    velocity=lambda t: np.zeros_like(np.asarray(t, dtype=float)),
    acceleration=lambda t: np.zeros_like(np.asarray(t, dtype=float)),
    name="step",
)


def _reference_simulation(system, trajectory, duration):
    """Independent check: integrate the plant with solve_ivp between input breakpoints."""
    T, tau, K = system.sample_time, system.delay, system.gain
    m, b = system.mass, system.damping
    n = math.ceil(duration / T - 1e-9)
    u = np.zeros(n + 1)
    breaks = sorted({k * T for k in range(n + 1)} | {k * T + tau for k in range(n + 1)})
    breaks = [t for t in breaks if t <= n * T + 1e-12]
    x = np.zeros(2)
    y_samples = np.zeros(n + 1)
    r0 = float(trajectory.position(0.0))
    for t0, t1 in zip(breaks[:-1], breaks[1:], strict=True):
        k_now = round(t0 / T)
        if abs(t0 - k_now * T) < 1e-12:
            y_samples[k_now] = x[0]
            u[k_now] = K * (float(trajectory.position(k_now * T)) - r0 - x[0])
        idx = math.floor((0.5 * (t0 + t1) - tau) / T)
        w = u[idx] if idx >= 0 else 0.0
        sol = solve_ivp(
            lambda t, s, w=w: [s[1], (w - b * s[1]) / m],
            (t0, t1),
            x,
            rtol=1e-11,
            atol=1e-13,
        )
        x = sol.y[:, -1]
    y_samples[n] = x[0]
    return y_samples + r0


@pytest.mark.parametrize("delay", [0.1, 0.15, 0.0])
def test_feedback_only_matches_independent_integration(delay):
    # Step response of Fig. 9.23 (K = 3) and a fractional delay, against solve_ivp.
    system = DelaySystem(gain=3.0, delay=delay)
    ours = simulate_delay_system(system, STEP, 5.0, feedforward="none")
    ref = _reference_simulation(system, STEP, 5.0)
    assert np.ptp(ref) > 0.5
    assert np.max(np.abs(ours.output[::20] - ref)) < 1e-8


@pytest.mark.parametrize("gain", [1.0, 3.0, 7.0])
def test_perfect_model_tracks_cosine(gain):
    # Fig. 9.26: with the exact inverse the output is the desired path for every gain, even
    # K = 7 whose feedback loop alone is unstable (it is never excited).
    res = simulate_delay_system(DelaySystem(gain=gain), COSINE, 10.0)
    assert res.max_error < 1e-6
    assert res.feedback_effort.max() < 1e-5


def test_stability_of_the_loop_matches_fig_9_23():
    # K = 1 and 3 settle, K = 7 grows (the seed: raising K "soon drives the system unstable").
    radii = {k: DelaySystem(gain=k).spectral_radius for k in (1, 3, 7)}
    assert radii[1] < radii[3] < 1.0 < radii[7]
    res7 = simulate_delay_system(DelaySystem(gain=7.0), COSINE, 10.0, feedforward="none")
    assert res7.status == "unstable" and res7.error_growth(2.0) > 3.0
    # Fig. 9.25: feedback alone tracks the cosine poorly for every gain.
    for k in (1, 3):
        res = simulate_delay_system(DelaySystem(gain=k), COSINE, 10.0, feedforward="none")
        assert res.max_error > 1.0


@pytest.mark.parametrize("frequency", [0.5, 1.0, 2.0])
def test_effort_matches_corrected_closed_form(frequency):
    # Eq. 9.27-9.30: u_ff = C1 sin(w (t + tau) + C2) with C1 = w sqrt(m^2 w^2 + b^2).
    system = DelaySystem(gain=3.0)
    res = simulate_delay_system(system, Trajectory.cosine(frequency), 3.0)
    expected = cosine_feedforward_effort(res.time, frequency, 1.0, 0.5, 0.1)
    assert np.max(np.abs(res.effort - expected)) < 1e-6 * np.max(np.abs(expected))
    c1, c2 = cosine_feedforward_amplitude(frequency, 1.0, 0.5)
    w = 2 * np.pi * frequency
    assert math.isclose(np.max(np.abs(res.effort)), c1, rel_tol=1e-3)
    assert math.isclose(c2, math.atan(w / 0.5), rel_tol=1e-12)  # the seed's C2 is right
    seed_c1 = w * math.sqrt(w**2 + 0.5)  # the seed prints "+ b", not "+ b^2"
    assert abs(c1 - seed_c1) > 1e-4 * c1
    assert math.isclose(c1, w * math.sqrt(w**2 + 0.25), rel_tol=1e-12)


def test_effort_grows_with_frequency_like_fig_9_29():
    amps = [cosine_feedforward_amplitude(f, 1.0, 0.5)[0] for f in (0.5, 1.0, 2.0)]
    assert amps[0] < amps[1] < amps[2]
    assert 150 < amps[2] < 200  # Fig. 9.29: the 2 Hz effort swings close to +-200


def test_model_errors_degrade_and_destabilise():
    runs = {
        (k, e): simulate_delay_system(
            DelaySystem(gain=k), COSINE, 10.0, mass_error=e, damping_error=e
        )
        for k in (1, 7)
        for e in (0.05, 0.10)
    }
    # Fig. 9.27: K = 1 still tracks fairly well with 5 % errors; Fig. 9.28: worse at 10 %.
    assert 1e-3 < runs[1, 0.05].max_error < 0.15
    assert runs[1, 0.10].max_error > 1.5 * runs[1, 0.05].max_error
    assert runs[1, 0.05].error_growth(2.0) < 1.0
    # K = 7 goes unstable: the error keeps growing.
    for e in (0.05, 0.10):
        assert runs[7, e].error_growth(2.0) > 3.0
        assert runs[7, e].final_error > 5 * runs[1, e].final_error
    # The plant is linear: the error is proportional to the model error.
    ratio = runs[7, 0.10].error / np.where(runs[7, 0.05].error == 0, 1, runs[7, 0.05].error)
    big = np.abs(runs[7, 0.05].error) > 1e-3
    assert np.allclose(ratio[big], 2.0, rtol=1e-8)


def test_sampled_feedforward_error_is_second_order_in_the_sample_time():
    errs = []
    for T in (0.1, 0.05):
        res = simulate_delay_system(
            DelaySystem(gain=1.0, sample_time=T), COSINE, 10.0, feedforward="sampled"
        )
        errs.append(res.max_error)
    assert errs[0] < 0.05
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_zero_delay_and_zero_damping_are_handled():
    res = simulate_delay_system(DelaySystem(gain=2.0, delay=0.0, damping=0.0), COSINE, 4.0)
    assert res.max_error < 1e-9
    b, a, d = discrete_closed_loop(DelaySystem(gain=2.0, delay=0.0, damping=0.0))
    assert d == 1 and math.isclose(np.sum(b) / np.sum(a), 1.0, rel_tol=1e-9)


@settings(max_examples=15, deadline=None)
@given(
    mass=st.floats(0.2, 5.0),
    damping=st.floats(0.0, 3.0),
    gain=st.floats(0.0, 5.0),
    delay=st.floats(0.0, 0.3),
)
def test_perfect_model_property(mass, damping, gain, delay):
    system = DelaySystem(mass=mass, damping=damping, gain=gain, delay=delay)
    res = simulate_delay_system(system, COSINE, 4.0, substeps=5)
    assert res.max_error < 1e-6


def test_closed_loop_has_unity_dc_gain_and_matches_simulation():
    system = DelaySystem(gain=3.0, delay=0.15)
    b, a, d = discrete_closed_loop(system)
    assert math.isclose(np.sum(b) / np.sum(a), 1.0, rel_tol=1e-9)
    res = simulate_delay_system(system, STEP, 5.0, feedforward="none")
    r = np.r_[0.0, np.ones(50)]
    y = lfilter(np.concatenate([np.zeros(d), b]), a, r)
    assert np.max(np.abs(res.output[::20] - y)) < 1e-9


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"delay": -0.1}, "delay"),
        ({"mass": 0.0}, "mass"),
        ({"damping": -1.0}, "damping"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"gain": float("nan")}, "gain"),
    ],
)
def test_bad_system_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        DelaySystem(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"feedforward": "magic"}, "feedforward"),
        ({"mass_error": -1.0}, "mass_error"),
        ({"damping_error": "x"}, "damping_error"),
        ({"reference": np.ones((3, 2))}, "reference"),
        ({"substeps": 0}, "substeps"),
    ],
)
def test_bad_simulation_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        simulate_delay_system(DelaySystem(), COSINE, 1.0, **kwargs)


def test_bad_duration_and_frequency():
    with pytest.raises(ValueError, match="duration"):
        simulate_delay_system(DelaySystem(), COSINE, -1.0)
    with pytest.raises(ValueError, match="frequency"):
        cosine_feedforward_amplitude(0.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="trajectory"):
        simulate_delay_system(DelaySystem(), lambda t: t, 1.0)
    with pytest.raises(ValueError, match="gain"):
        discrete_closed_loop(DelaySystem(gain=0.0))


def test_seed_figure_magnitudes_with_near_continuous_feedback():
    # Fig. 9.23-9.24: the K = 7 step response stays within about [-0.5, 3] ... [-1.5, 3.2] and
    # its effort within +-20 over 10 s. That is a loop with 0.1 s total delay (continuous P
    # control); the literal 10 Hz ZOH + 0.1 s transport delay grows faster (module notes).
    near = DelaySystem(gain=7.0, sample_time=0.002)
    res = simulate_delay_system(near, STEP, 10.0, feedforward="none", substeps=1)
    assert 2.5 < res.output.max() < 3.5
    assert 12.0 < res.max_effort < 20.0
    literal = simulate_delay_system(DelaySystem(gain=7.0), STEP, 10.0, feedforward="none")
    assert literal.max_effort > 3 * res.max_effort
    assert near.spectral_radius > 1.0  # still unstable, more slowly


def test_summary_numbers():
    res = simulate_delay_system(DelaySystem(gain=1.0), COSINE, 4.0, mass_error=0.05)
    s = res.summary()
    assert s["status"] == "stable" and s["mass_error"] == 0.05
    assert s["max_error"] == res.max_error > s["rms_error"] > 0
    assert res.time.shape == res.error.shape == res.effort.shape == (4 * 10 * 20 + 1,)
    assert res.sample_error.shape == res.sample_time.shape == (41,)


def _pulse(t):
    t = np.asarray(t, dtype=float)
    return np.where((t >= 0) & (t <= 4.0), 0.5 * np.sin(np.pi * t / 4.0) ** 2, 0.0)


def test_disturbance_response_matches_independent_integration():
    system = DelaySystem(gain=0.0)
    res = simulate_delay_system(system, COSINE, 6.0, feedforward="none", disturbance=_pulse)
    sol = solve_ivp(
        lambda t, s: [s[1], (float(_pulse(t)) - 0.5 * s[1]) / 1.0],
        (0.0, 6.0),
        [0.0, 0.0],
        t_eval=res.time,
        rtol=1e-11,
        atol=1e-13,
        max_step=0.01,
    )
    assert np.ptp(sol.y[0]) > 1.0
    assert np.max(np.abs(res.output - sol.y[0])) < 1e-6


def test_measured_disturbance_feedforward_fig_9_21():
    # Measured tau or more ahead, the disturbance is cancelled exactly; measured late, the
    # cancellation is partial and improves with the preview.
    system = DelaySystem(gain=3.0)
    clean = simulate_delay_system(system, COSINE, 10.0)
    runs = {
        p: simulate_delay_system(
            system, COSINE, 10.0, disturbance=_pulse, disturbance_preview=p
        ).max_error
        for p in (None, 0.0, 0.05, 0.1, 0.3)
    }
    assert clean.max_error < 1e-12
    assert runs[0.1] < 1e-12 and runs[0.3] < 1e-12
    assert runs[None] > 3 * runs[0.0]
    assert runs[0.0] > 1.5 * runs[0.05] > 0


def test_bad_disturbance_arguments():
    with pytest.raises(ValueError, match="disturbance_preview"):
        simulate_delay_system(DelaySystem(), COSINE, 1.0, disturbance_preview=0.1)
    with pytest.raises(ValueError, match="disturbance_preview"):
        simulate_delay_system(
            DelaySystem(), COSINE, 1.0, disturbance=_pulse, disturbance_preview=-0.1
        )
    with pytest.raises(ValueError, match="disturbance"):
        simulate_delay_system(DelaySystem(), COSINE, 1.0, disturbance=np.ones(3))
