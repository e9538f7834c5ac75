"""The vibration kernel is written once: its CasADi graph equals the numpy residual vibration.

The polish (CasADi + IPOPT) builds its constraints from :mod:`shapedesign.sensitivity`'s kernel
functions over a CasADi maths namespace; these tests evaluate that graph at random shapers and
mode points and compare it with :func:`residual_vibration` and :func:`mode_moments`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import damping, frequency, shapers

from shapedesign import sensitivity as sens
from shapedesign.sensitivity import mode_moments, residual_vibration, weighted_vibration

ca = pytest.importorskip("casadi")

points = st.lists(st.tuples(frequency, damping), min_size=1, max_size=6)


def _casadi_squared_vibration(n_impulses: int, n_points: int):
    """``V^2`` at ``n_points`` (frequency, damping) pairs as a CasADi function of the impulses."""
    maths = sens.casadi_maths()
    a = ca.SX.sym("a", n_impulses)
    t = ca.SX.sym("t", n_impulses)
    pts = ca.SX.sym("pts", n_points, 2)
    rates = sens.mode_rates(pts[:, 0], pts[:, 1], maths)
    v2 = sens.squared_vibration(a, t, *rates, t[n_impulses - 1], maths)
    return ca.Function("v2", [a, t, pts], [v2])


@given(shapers(max_impulses=6), points)
def test_casadi_kernel_equals_residual_vibration(shaper, pts):
    pts = np.array(pts)
    fn = _casadi_squared_vibration(shaper.n_impulses, len(pts))
    got = np.sqrt(np.asarray(fn(shaper.amplitudes, shaper.times, pts)).ravel())
    want = residual_vibration(shaper, pts[:, 0], pts[:, 1])
    scale = np.abs(shaper.amplitudes).sum()
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * scale)


@given(shapers(max_impulses=6), frequency, damping, st.integers(0, 3))
def test_casadi_moments_equal_mode_moments(shaper, f, zeta, derivatives):
    maths = sens.casadi_maths()
    m = shaper.n_impulses
    a, t = ca.SX.sym("a", m), ca.SX.sym("t", m)
    t_end = shaper.duration
    scale = t_end if t_end > 0 else 1.0
    rates = sens.mode_rates(f, zeta, maths)
    parts = sens.moment_parts(a, t, *rates, t_end, derivatives, maths, scale=scale)
    fn = ca.Function("moments", [a, t], [ca.vertcat(*[ca.vertcat(re, im) for re, im in parts])])
    got = np.asarray(fn(shaper.amplitudes, shaper.times)).ravel()
    want = mode_moments(shaper.amplitudes, shaper.times, f, zeta, derivatives)
    scale = np.abs(shaper.amplitudes).sum()
    np.testing.assert_allclose(got[0::2], want.real, rtol=1e-9, atol=1e-11 * scale)
    np.testing.assert_allclose(got[1::2], want.imag, rtol=1e-9, atol=1e-11 * scale)


@given(shapers(max_impulses=5, positive=True), points, st.floats(0.02, 0.5))
def test_polish_constraints_are_the_residual_vibration(shaper, pts, limit):
    """The NLP the polish hands IPOPT: its band rows are ``(V / limit)^2`` at the true end."""
    from shapedesign.design.polish import _build

    m, k = shaper.n_impulses, len(pts)
    if m < 2:
        return
    nlp = _build(m, k, minimax=False, orders=(), n_spectrum=0)
    g = ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]])
    table = np.column_stack([np.array(pts), np.full(k, limit)])
    x = np.concatenate([shaper.amplitudes, np.diff(shaper.times)])
    p = np.concatenate([table.ravel(order="F"), [1.0]])
    rows = np.asarray(g(x, p)).ravel()[:k]
    v = residual_vibration(shaper, table[:, 0], table[:, 1])
    np.testing.assert_allclose(np.sqrt(rows) * limit, v, rtol=1e-9, atol=1e-12)


@given(shapers(max_impulses=5, positive=True), st.integers(2, 8))
def test_polish_weighted_objective_is_weighted_vibration(shaper, n_spectrum):
    from shapedesign.design.polish import _build

    m = shaper.n_impulses
    if m < 2:
        return
    rng = np.random.default_rng(n_spectrum)
    freqs = rng.uniform(0.5, 20.0, n_spectrum)
    weights = rng.uniform(0.0, 1.0, n_spectrum)
    nlp = _build(m, 1, minimax=False, orders=(), n_spectrum=n_spectrum)
    f = ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])
    x = np.concatenate([shaper.amplitudes, np.diff(shaper.times)])
    p = np.concatenate([[1.0, 0.0, 1.0], [1.0], np.column_stack([freqs, weights]).ravel("F")])
    got = float(f(x, p))
    want = weighted_vibration(shaper, freqs, weights)
    assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-12)


def test_kernel_accepts_amplitudes_and_times():
    amplitudes, times = [0.25, 0.5, 0.25], [0.0, 0.5, 1.0]
    from shapedesign import Shaper

    shaper = Shaper(amplitudes, times)
    f = np.linspace(0.2, 3.0, 7)
    np.testing.assert_array_equal(
        residual_vibration((amplitudes, times), f), residual_vibration(shaper, f)
    )
