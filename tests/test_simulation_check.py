"""Residual vibration measured on a simulated plant, independent of the formula (Fig. 9.15).

A damped second-order plant ``x'' + 2 zeta w x' + w^2 x = w^2 u`` is driven by the shaped step
(a staircase whose levels are the shaper's partial sums) and integrated numerically with
scipy's ``solve_ivp``. After the last impulse the deviation ``e = x - u_final`` is a free damped
oscillation; its amplitude ``sqrt(e^2 + ((e' + zeta w e) / w_d)^2)`` divided by that of the
unshaped step, taken the same time after its own (single) impulse, is the measured ``V``. The
only thing shared with :mod:`shapedesign.sensitivity` is the answer.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from strategies import shapers

from shapedesign import library
from shapedesign.sensitivity import residual_vibration
from shapedesign.shaper import Shaper

RATIOS = np.linspace(0.6, 1.4, 9)  # plant frequency / design frequency
# Delays after the last impulse at which the amplitude is measured (fractions of a period).
PROBES = (0.0, 0.37, 1.21)


def _plant(omega, zeta, level):
    def rhs(_t, y):
        return [y[1], omega * omega * (level - y[0]) - 2.0 * zeta * omega * y[1]]

    return rhs


def simulate_steps(levels, switch_times, omega, zeta, t_end):
    """State ``(x, x')`` at ``t_end`` for a staircase input; exact switching instants."""
    y = np.zeros(2)
    edges = [*switch_times[1:], t_end]
    for level, t0, t1 in zip(levels, switch_times, edges, strict=True):
        t1 = min(t1, t_end)
        if t1 > t0:
            sol = solve_ivp(
                _plant(omega, zeta, level), (t0, t1), y, method="DOP853", rtol=1e-11, atol=1e-13
            )
            y = sol.y[:, -1]
    return y


def _amplitude(state, target, omega, zeta):
    e, de = state[0] - target, state[1]
    omega_d = omega * math.sqrt(1.0 - zeta * zeta)
    return math.hypot(e, (de + zeta * omega * e) / omega_d)


def measured_vibration(shaper: Shaper, plant_frequency: float, plant_damping: float) -> list:
    """Simulated V at each probe time after the last impulse (one number per probe)."""
    omega = 2.0 * math.pi * plant_frequency
    target = float(shaper.partial_sums[-1])
    out = []
    for probe in PROBES:
        delay = probe / plant_frequency
        shaped = simulate_steps(
            shaper.partial_sums, shaper.times, omega, plant_damping, shaper.duration + delay
        )
        unshaped = simulate_steps([target], [0.0], omega, plant_damping, delay)
        out.append(
            _amplitude(shaped, target, omega, plant_damping)
            / _amplitude(unshaped, target, omega, plant_damping)
        )
    return out


CASES = [
    ("zv", library.zv(1.0), 0.0),
    ("zvd", library.zvd(1.0), 0.0),
    ("ei", library.ei(1.0), 0.0),
    ("zvd damped", library.zvd(1.0, 0.1), 0.1),
    ("ei damped fit", library.ei(1.0, 0.1), 0.1),
    ("um-zv (negative)", library.um_zv(1.0), 0.0),
    ("sna damped", library.sna(1.0, 0.05, negative=0.4), 0.05),
]


@pytest.mark.parametrize(("label", "shaper", "zeta"), CASES, ids=[c[0] for c in CASES])
def test_simulated_vibration_equals_formula(label, shaper, zeta):
    for r in RATIOS:
        measured = measured_vibration(shaper, r, zeta)
        expected = residual_vibration(shaper, r, zeta)
        # The free oscillation after the last impulse keeps its relative size: every probe
        # measures the same V, to integration accuracy (the acceptance bar is 1e-3).
        np.testing.assert_allclose(measured, expected, atol=1e-6, err_msg=f"{label}, r = {r}")


def test_model_error_in_damping():
    # Designed for zeta = 0.05, the real plant has zeta = 0.15 and a 20 % frequency error.
    s = library.zvd(2.0, 0.05)
    measured = measured_vibration(s, 2.4, 0.15)
    np.testing.assert_allclose(measured, residual_vibration(s, 2.4, 0.15), atol=1e-6)


def test_fig_9_15_robust_shapers_win_at_30_percent_error():
    # Fig. 9.15 (b): with a 30 % frequency error ZV leaves far more vibration than the
    # robust shapers; the very robust one (two-hump EI) almost none.
    v = {
        n: measured_vibration(library.get_shaper(n, frequency=1.0), 1.3, 0.0)[0]
        for n in ("zv", "zvd", "ei", "ei2")
    }
    assert v["zv"] == pytest.approx(abs(math.cos(0.65 * math.pi)), abs=1e-6)
    assert v["zv"] > v["zvd"] > v["ei"] > v["ei2"]
    assert v["ei2"] < 0.05
    # Fig. 9.15 (a): with a perfect model every shaper leaves (numerically) nothing.
    for n in ("zv", "zvd", "ei2"):
        assert measured_vibration(library.get_shaper(n, frequency=1.0), 1.0, 0.0)[0] < 1e-6


@settings(max_examples=15)
@given(
    shapers(max_impulses=4, max_duration=1.5),
    st.floats(0.3, 3.0),
    st.floats(0.0, 0.3),
)
def test_random_shapers_simulate_like_the_formula(shaper, f, zeta):
    target = float(shaper.partial_sums[-1])
    if abs(target) < 0.05:
        return  # no net motion: the unshaped reference step is (almost) zero
    # Scale so the reference step is a unit step; V is a ratio, so it does not change.
    s = Shaper(shaper.amplitudes / target, shaper.times)
    measured = measured_vibration(s, f, zeta)
    np.testing.assert_allclose(measured, residual_vibration(s, f, zeta), rtol=1e-5, atol=1e-6)


def test_plotted_response_matches_integration():
    # The response plot_shaped_response draws (plants.simulate, exact ZOH) against solve_ivp.
    pytest.importorskip("matplotlib")
    from shapedesign import plotting

    dt, f, zeta = 1e-3, 2.0, 0.1
    s = library.zvd(f, zeta).discretize(dt, "phase", frequency=f, damping_ratio=zeta)
    fig = plotting.plot_shaped_response(s, f, zeta, sample_time=dt, show_unshaped=False)
    (line,) = fig.axes[1].get_lines()
    t, y = line.get_xdata(), line.get_ydata()
    k = s.sample_indices(dt)
    omega = 2 * math.pi * f
    for n in (50, 260, len(t) - 1):
        # The command's levels switch at the impulse samples.
        state = simulate_steps(s.partial_sums, k * dt, omega, zeta, t[n])
        assert y[n] == pytest.approx(state[0], abs=1e-9)
    import matplotlib.pyplot as plt

    plt.close(fig)
