"""Zero phase error tracking control (Tomizuka 1987; seed Eq. 9.31-9.37, Fig. 9.39)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import lfilter

from shapedesign.feedforward import (
    DelaySystem,
    Trajectory,
    discrete_closed_loop,
    simulate_delay_system,
    zpetc,
)

FREQS = np.linspace(0.0, 0.5, 1001)  # cycles per sample, DC to Nyquist


def _nmp_closed_loop():
    """Unit-gain P loop around P = 0.1 z^-1 (1 + 1.4 z^-1)(1 - 0.5 z^-1) / (1 - z^-1)(1 - 0.6 z^-1).

    Built here from the plant and controller (not from ZPETC's own algebra): the zero at
    z = -1.4 is non-minimum phase, the one at 0.5 may be cancelled.
    """
    bp = 0.1 * np.convolve([1.0, 1.4], [1.0, -0.5])
    ap = np.convolve([1.0, -1.0], [1.0, -0.6])
    K = 1.0
    # G_c = K z^-1 Bp / (Ap + K z^-1 Bp)
    a = ap.copy()
    a = np.concatenate([a, [0.0]])
    a[1:] += K * bp
    return K * bp, np.trim_zeros(a, "b"), 1


def _lag(y, yd):
    """Least-squares time shift (samples) of y against yd: y(k) ~ yd(k - lag)."""
    slope = np.gradient(yd)
    return float(-np.sum((y - yd) * slope) / np.sum(slope**2))


def _smooth_desired(n=400, rest=20):
    k = np.arange(n) - rest
    x = np.clip(k / 300.0, 0.0, 1.0)
    return x**3 * (10 - 15 * x + 6 * x**2)  # quintic rest-to-rest move


def test_closed_loop_fixture_is_stable_with_nmp_zero():
    b, a, d = _nmp_closed_loop()
    assert np.max(np.abs(np.roots(a))) < 1.0
    assert np.max(np.abs(np.roots(b))) > 1.0


def test_cascade_has_zero_phase_and_unity_dc_gain():
    b, a, d = _nmp_closed_loop()
    c = zpetc(b, a, d)
    assert c.n_unacceptable == 1 and c.acceptable_zeros.size == 1
    assert c.preview == d + 1
    h = c.tracking_response(FREQS)
    assert np.max(np.abs(h.imag)) < 1e-12
    assert abs(h[0] - 1.0) < 1e-12
    # Independent closed form |B^u(e^jw)|^2 / B^u(1)^2 with B^u = 1 + 1.4 z^-1.
    zinv = np.exp(-2j * np.pi * FREQS)
    expected = np.abs(1 + 1.4 * zinv) ** 2 / 2.4**2
    assert np.allclose(h.real, expected, rtol=1e-10, atol=1e-12)


def test_output_is_not_delayed():
    b, a, d = _nmp_closed_loop()
    yd = _smooth_desired()
    bz = np.concatenate([np.zeros(d), b])
    r = zpetc(b, a, d).filter(yd)
    y = lfilter(bz, a, r)
    assert abs(_lag(y, yd)) < 1e-3
    assert np.max(np.abs(y - yd)) < 2e-3
    # Eq. 9.35 (no phase compensation) has unity DC gain but lags; no ZPETC at all lags more.
    y_plain = lfilter(bz, a, zpetc(b, a, d, compensate_phase=False).filter(yd))
    y_none = lfilter(bz, a, yd)
    assert _lag(y_plain, yd) > 0.3
    assert _lag(y_none, yd) > _lag(y_plain, yd)
    assert np.max(np.abs(y_plain - yd)) > 10 * np.max(np.abs(y - yd))


def test_all_acceptable_zeros_give_exact_inversion():
    b, a, d = np.array([1.0, 0.5]), np.array([1.0, -1.2, 0.5]), 2
    c = zpetc(b, a, d)
    assert c.n_unacceptable == 0 and c.preview == 2
    yd = _smooth_desired(200, 10)
    y = lfilter(np.concatenate([np.zeros(d), b]), a, c.filter(yd))
    assert np.max(np.abs(y - yd)) < 1e-12
    assert np.allclose(c.tracking_response(FREQS), 1.0, atol=1e-12)


def test_margin_moves_a_sampling_zero_to_unacceptable():
    b, a, d = discrete_closed_loop(DelaySystem(gain=3.0))
    assert np.isclose(np.roots(b)[0], -0.983, atol=1e-3)
    assert zpetc(b, a, d, margin=0.0).preview == 2
    c = zpetc(b, a, d, margin=0.05, sample_time=0.1)
    assert c.preview == 3 and np.isclose(c.preview_time, 0.3)
    assert c.is_fir


@pytest.mark.parametrize("margin", [0.0, 0.05])
def test_command_generator_in_front_of_the_delay_loop(margin):
    # Seed Fig. 9.39: the ZPETC output is the reference of the sampled closed loop, simulated
    # in continuous time. Margin 0 inverts the loop exactly at the samples; margin 0.05 keeps
    # the zero at -0.983 and still leaves no lag.
    system = DelaySystem(gain=3.0)
    b, a, d = discrete_closed_loop(system)
    c = zpetc(b, a, d, margin=margin, sample_time=system.sample_time)
    n, rest = 120, 10
    k = np.arange(n)
    yd = np.asarray(Trajectory.cosine(0.25).position((k - rest) * 0.1))
    path = Trajectory.from_samples(k * 0.1, yd)
    res = simulate_delay_system(
        system, path, (n - 1) * 0.1, feedforward="none", reference=c.filter(yd)
    )
    plain = simulate_delay_system(system, path, (n - 1) * 0.1, feedforward="none")
    y = res.output[::20]
    assert abs(_lag(y, yd)) < 0.02
    assert np.max(np.abs(res.sample_error)) < 0.05 * np.max(np.abs(plain.sample_error))
    if margin == 0.0:
        assert np.max(np.abs(res.sample_error)) < 1e-9


def test_filter_keeps_a_constant_and_the_shape():
    c = zpetc(*_nmp_closed_loop())
    assert np.allclose(c.filter(np.full(30, 2.5)), 2.5, rtol=0, atol=1e-12)
    assert c.filter(np.arange(7.0)).shape == (7,)


def test_leading_zero_coefficients_are_delay():
    b, a, d = _nmp_closed_loop()
    c = zpetc(np.concatenate([[0.0, 0.0], b]), a, d)
    assert c.delay == d + 2 and c.preview == d + 3


@settings(max_examples=40, deadline=None)
@given(
    poles=st.lists(st.tuples(st.floats(0.05, 0.95), st.floats(0.0, 3.1)), min_size=1, max_size=3),
    zeros=st.lists(st.floats(-3.0, 3.0).filter(lambda z: abs(z - 1) > 0.1), min_size=1, max_size=3),
    delay=st.integers(0, 4),
    margin=st.sampled_from([0.0, 0.1]),
)
def test_zero_phase_property(poles, zeros, delay, margin):
    a = np.array([1.0])
    for radius, angle in poles:
        p = radius * np.exp(1j * angle)
        a = np.convolve(a, np.real(np.poly([p, np.conj(p)])))
    b = np.real(np.poly(zeros)) * 0.3
    c = zpetc(b, a, delay, margin=margin)
    assert c.preview == delay + int(np.sum(np.abs(zeros) >= 1 - margin))
    h = c.tracking_response(FREQS)
    scale = max(1.0, float(np.max(np.abs(h))))
    # Looser than the fixture's 1e-12: the product evaluates A / A, and repeated poles near
    # z = 1 (e.g. a sixfold 0.75) make |A| ~ 1e-4 there, amplifying round-off.
    assert np.max(np.abs(h.imag)) < 1e-10 * scale
    assert abs(h[0] - 1.0) < 1e-9
    assert np.all(h.real > -1e-9)


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [
        (([], [1.0], 1), {}, "b"),
        (([0.0, 0.0], [1.0], 1), {}, "b"),
        (([1.0, 0.5], [1.0, -1.5], 1), {}, "a"),  # pole at z = 1.5: unstable
        (([1.0, 0.5], [1.0, -1.0], 1), {}, "a"),  # integrator: on the unit circle
        (([1.0, 0.5], [0.0, 1.0], 1), {}, "a"),
        (([1.0, 0.5], [1.0, -0.5], -1), {}, "delay"),
        (([1.0, 0.5], [1.0, -0.5], 1.5), {}, "delay"),
        (([1.0, -1.0], [1.0, -0.5], 1), {}, "b"),  # zero at z = 1
        (([1.0, 0.5], [1.0, -0.5], 1), {"margin": 1.0}, "margin"),
        (([1.0, 0.5], [1.0, -0.5], 1), {"sample_time": 0.0}, "sample_time"),
        (([[1.0, 0.5]], [1.0, -0.5], 1), {}, "b"),
    ],
)
def test_bad_input(args, kwargs, name):
    with pytest.raises(ValueError, match=name):
        zpetc(*args, **kwargs)


def test_bad_desired():
    c = zpetc([1.0, 0.5], [1.0, -0.5], 1)
    with pytest.raises(ValueError, match="desired"):
        c.filter(np.ones((4, 2)))
    with pytest.raises(ValueError, match="desired"):
        c.filter([1.0, np.nan])


def test_margin_trades_exactness_for_effort():
    # Cancelling the sampling zero at -0.983 (margin 0) makes the reference ring from sample
    # to sample; keeping it (margin 0.05) costs a small error but a fraction of the effort.
    system = DelaySystem(gain=3.0)
    b, a, d = discrete_closed_loop(system)
    k = np.arange(120)
    yd = np.asarray(Trajectory.cosine(0.25).position((k - 10) * 0.1))
    path = Trajectory.from_samples(k * 0.1, yd)
    out = {}
    for margin in (0.0, 0.05):
        ref = zpetc(b, a, d, margin=margin, sample_time=0.1).filter(yd)
        res = simulate_delay_system(system, path, 11.9, feedforward="none", reference=ref)
        out[margin] = (np.max(np.abs(np.diff(ref))), res.max_effort, res.max_error)
    assert out[0.0][0] > 5 * out[0.05][0]
    assert out[0.0][1] > 3 * out[0.05][1]
    assert out[0.0][2] < 1e-3 < out[0.05][2] < 0.05
