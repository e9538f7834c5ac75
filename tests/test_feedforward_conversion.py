"""Feedforward -> command generator conversion (seed §9.3.4) and the ZPETC-as-shaper link."""

import numpy as np
import pytest
from scipy.signal import lfilter

from shapedesign import residual_vibration
from shapedesign.feedforward import (
    DelaySystem,
    Trajectory,
    as_shaper,
    discrete_closed_loop,
    feedforward_to_command,
    reference_from_feedforward,
    simulate_delay_system,
    zpetc,
    zpetc_command_filter,
)

FREQS = np.linspace(0.0, 0.5, 257)


def _zinv_poly(c, f):
    z = np.exp(-2j * np.pi * f)
    return sum(ci * z**i for i, ci in enumerate(c))


def _delay_loop_zpetc():
    system = DelaySystem(gain=3.0)
    b, a, d = discrete_closed_loop(system)
    return system, a, zpetc(b, a, d, margin=0.05, sample_time=system.sample_time)


def test_fir_zpetc_is_a_zero_vibration_shaper_for_the_loop():
    system, a, c = _delay_loop_zpetc()
    conv = as_shaper(c, name="zpetc")
    assert conv.success and conv.status == "ok"
    shaper = conv.shaper
    assert np.isclose(shaper.dc_gain, 1.0, atol=1e-9)  # the loop has unity DC gain
    assert np.isclose(conv.preview_time, c.preview_time)
    assert np.allclose(np.diff(shaper.times), system.sample_time)
    # The FIR contains A_c, so it cancels every closed-loop mode: check with sensitivity.py.
    for p in np.roots(a):
        if p.imag > 1e-9:
            s = np.log(p) / system.sample_time
            wn = abs(s)
            v = residual_vibration(shaper, wn / (2 * np.pi), -s.real / wn)
            assert v < 1e-9
    # And it does what the ZPETC does: shaping y_d equals filtering it, advanced by the preview.
    yd = np.clip(np.arange(80) / 40.0 - 0.25, 0.0, 1.0) ** 2
    shaped = shaper.shape(yd, system.sample_time)
    p = round(conv.preview_time / system.sample_time)
    assert np.allclose(c.filter(yd)[: yd.size - p], shaped[p : yd.size], atol=1e-9)


def test_iir_zpetc_is_not_a_shaper():
    b, a, d = discrete_closed_loop(DelaySystem(gain=3.0))
    conv = as_shaper(zpetc(b, a, d, margin=0.0))
    assert not conv.success and conv.status == "not-fir" and conv.shaper is None


def test_command_filter_reproduces_feedforward_plus_feedback():
    # u = C (r - y) + z^p F r  equals  u = C (Q r - y) when Q = 1 + z^p F / C.
    fb, fa = np.array([2.0, -1.0, 0.3]), np.array([1.0, -0.4])
    cb, ca = np.array([4.0, -3.0]), np.array([1.0, -1.0])  # PI-like: zero at 0.75, pole at 1
    p = 2
    q = feedforward_to_command(fb, fa, cb, ca, preview=p, sample_time=0.01)
    assert q.success and q.status == "ok"
    nu = FREQS[1:]  # skip DC, the integrator's pole
    C = _zinv_poly(cb, nu) / _zinv_poly(ca, nu)
    F = _zinv_poly(fb, nu) / _zinv_poly(fa, nu) * np.exp(2j * np.pi * nu * p)
    lhs = C * q.frequency_response(nu / 0.01)
    assert np.allclose(lhs, C + F, rtol=1e-10)


def test_command_filter_in_the_time_domain():
    # Proportional controller: the filter is r' = r + F r / K; compare with direct filtering.
    fb, fa, K = np.array([1.0, -0.5]), np.array([1.0, -0.2]), 4.0
    q = feedforward_to_command(fb, fa, [K], [1.0])
    r = np.sin(np.linspace(0, 3, 60)) ** 2
    expected = r + lfilter(fb, fa, r) / K
    assert np.allclose(q.filter(r), expected, atol=1e-12)


@pytest.mark.parametrize(
    ("cb", "status"),
    [([1.0, -1.2], "unstable-inverse"), ([0.0, 1.0], "controller-delay")],
)
def test_no_equivalent_command_filter(cb, status):
    q = feedforward_to_command([1.0], [1.0], cb, [1.0])
    assert not q.success and q.status == status
    with pytest.raises(ValueError, match="not usable"):
        q.filter(np.ones(5))
    assert as_shaper(q).status == status


def test_proportional_equivalence_in_the_delay_simulation():
    # With a P controller a sampled feedforward is exactly a modified reference (delay 0, so
    # the feedforward needs no sample before t = 0).
    system = DelaySystem(gain=3.0, delay=0.0)
    path = Trajectory.cosine(0.5)
    ff = simulate_delay_system(system, path, 6.0, feedforward="sampled", mass_error=0.1)
    ref = reference_from_feedforward(
        path.position(ff.sample_time), ff.feedforward_effort[::20], system.gain
    )
    cg = simulate_delay_system(system, path, 6.0, feedforward="none", reference=ref)
    assert np.max(np.abs(cg.output - ff.output)) < 1e-12
    assert np.max(np.abs(cg.effort - ff.effort)) < 1e-9


def test_zpetc_command_filter_matches_zpetc():
    _, _, c = _delay_loop_zpetc()
    cf = zpetc_command_filter(c)
    yd = np.linspace(0, 1, 50) ** 2
    assert np.allclose(cf.filter(yd), c.filter(yd), atol=1e-12)
    assert np.allclose(cf.frequency_response(FREQS), c.frequency_response(FREQS), rtol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="feedforward_effort"):
        reference_from_feedforward(np.ones(4), np.ones(5), 1.0)
    with pytest.raises(ValueError, match="gain"):
        reference_from_feedforward(np.ones(4), np.ones(4), 0.0)
    with pytest.raises(ValueError, match="controller_b"):
        feedforward_to_command([1.0], [1.0], [], [1.0])
    with pytest.raises(ValueError, match="feedforward_a"):
        feedforward_to_command([1.0], [0.0, 1.0], [1.0], [1.0])
    with pytest.raises(ValueError, match="preview"):
        feedforward_to_command([1.0], [1.0], [1.0], [1.0], preview=-1)
    with pytest.raises(ValueError, match="command_filter"):
        as_shaper("zv")
