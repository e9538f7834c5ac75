"""Closed-form library shapers against shared/reference/closed_forms.md (f = 1 Hz)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign import library
from shapedesign.sensitivity import insensitive_band, insensitivity, residual_vibration

TD01 = 1.0 / math.sqrt(1.0 - 0.01)  # damped period at f = 1 Hz, zeta = 0.1
SNA_T2 = math.acos(1.0 / 3.0) / (2.0 * math.pi)

# (registry name, params, zeta, amplitudes, times) from the reference tables, to 1e-5.
IMPULSES = [
    ("zv", {}, 0.0, [0.5, 0.5], [0, 0.5]),
    ("zv", {}, 0.1, [0.578286, 0.421714], [0, 0.502519]),
    ("zvd", {}, 0.0, [0.25, 0.5, 0.25], [0, 0.5, 1]),
    ("zvd", {}, 0.1, [0.334415, 0.487743, 0.177843], [0, 0.502519, 1.005038]),
    ("zvdd", {}, 0.0, [0.125, 0.375, 0.375, 0.125], [0, 0.5, 1, 1.5]),
    (
        "zvdd",
        {},
        0.1,
        [0.193388, 0.423082, 0.308532, 0.074999],
        [0, 0.502519, 1.005038, 1.507557],
    ),
    ("zvdn", {"n": 3}, 0.0, [0.0625, 0.25, 0.375, 0.25, 0.0625], [0, 0.5, 1, 1.5, 2]),
    ("mzv", {}, 0.0, [0.292893, 0.414214, 0.292893], [0, 0.375, 0.75]),
    ("mzv", {}, 0.1, [0.365128, 0.407489, 0.227383], [0, 0.376889, 0.753778]),
    ("ei", {}, 0.0, [0.2625, 0.475, 0.2625], [0, 0.5, 1]),
    ("ei", {}, 0.1, [0.354881, 0.452998, 0.192121], [0, 0.507240, 1.005038]),
    ("ei2", {}, 0.0, [0.159797, 0.340203, 0.340203, 0.159797], [0, 0.5, 1, 1.5]),
    ("ei3", {}, 0.0, [0.112380, 0.2375, 0.300241, 0.2375, 0.112380], [0, 0.5, 1, 1.5, 2]),
    ("um_zv", {}, 0.0, [1, -1, 1], [0, 1 / 6, 1 / 3]),
    ("um_zv", {}, 0.1, [1, -1, 1], [0, 0.196825, 0.335756]),
    ("um_zvd", {}, 0.0, [1, -1, 1, -1, 1], [0, 0.08945, 0.36613, 0.64277, 0.73228]),
    # t2 = acos(P / (1 + P)) / omega_n with P = 0.5.
    ("sna", {"negative": 0.5}, 0.0, [0.75, -0.5, 0.75], [0, SNA_T2, 2 * SNA_T2]),
]

# (name, params, zeta, I(5%), band low, band high) from the reference.
INSENSITIVITY = [
    ("zv", {}, 0.0, 0.06369, 0.96816, 1.03184),
    ("zv", {}, 0.1, 0.07515, 0.96265, 1.03780),
    ("zvd", {}, 0.0, 0.28713, 0.85643, 1.14357),
    ("zvd", {}, 0.1, 0.34024, 0.83456, 1.17480),
    ("zvdd", {}, 0.0, 0.48038, 0.75981, 1.24019),
    ("zvdd", {}, 0.1, 0.57436, 0.72678, 1.30114),
    ("zvdn", {"n": 3}, 0.0, 0.62713, 0.68644, 1.31356),
    ("ei", {}, 0.0, 0.399451, 0.800275, 1.199725),
    ("ei2", {}, 0.0, 0.72454, 0.63773, 1.36227),
    ("ei3", {}, 0.0, 0.96389, 0.51805, 1.48195),
    ("mzv", {}, 0.0, 0.10350, None, None),
    ("mzv", {}, 0.1, 0.13413, None, None),
    ("um_zv", {}, 0.0, 0.05515, None, None),
]


def _build(name, params, zeta, frequency=1.0):
    return library.get_shaper(name, frequency=frequency, damping_ratio=zeta, **params)


@pytest.mark.parametrize(("name", "params", "zeta", "amps", "times"), IMPULSES)
def test_impulses_match_reference(name, params, zeta, amps, times):
    s = _build(name, params, zeta)
    np.testing.assert_allclose(s.amplitudes, amps, atol=1e-5, rtol=0)
    np.testing.assert_allclose(s.times, times, atol=1e-5, rtol=0)


@pytest.mark.parametrize(("name", "params", "zeta", "width", "low", "high"), INSENSITIVITY)
def test_insensitivity_matches_reference(name, params, zeta, width, low, high):
    s = _build(name, params, zeta)
    assert insensitivity(s, 1.0, zeta, 0.05) == pytest.approx(width, abs=1e-4)
    if low is not None:
        lo, hi = insensitive_band(s, 1.0, zeta, 0.05)
        assert (lo, hi) == pytest.approx((low, high), abs=1e-5)


@pytest.mark.parametrize("n", range(6))
def test_zvdn_undamped_insensitivity_closed_form(n):
    # V(r) = |cos(pi r / 2)|^(n+1), so I(5%) = 2 - (4/pi) acos(0.05^(1/(n+1))).
    expected = 2.0 - 4.0 / math.pi * math.acos(0.05 ** (1.0 / (n + 1)))
    assert insensitivity(library.zvdn(n, 2.5), 2.5) == pytest.approx(expected, abs=1e-6)
    r = np.linspace(0.2, 1.8, 41)
    v = residual_vibration(library.zvdn(n, 2.5), 2.5 * r)
    np.testing.assert_allclose(v, np.abs(np.cos(np.pi * r / 2)) ** (n + 1), atol=1e-12)


@pytest.mark.parametrize("name", list(library.SHAPERS))
@pytest.mark.parametrize("zeta", [0.0, 0.1])
def test_exact_zero_at_design_mode(name, zeta):
    info = library.SHAPERS[name]
    s = info.example(3.7, zeta)
    v = residual_vibration(s, 3.7, zeta)
    exact = info.exact_zero or (zeta == 0.0 and info.exact_zero_undamped)
    if exact:
        assert v < 1e-12
    else:
        assert v > 1e-6  # the metadata must not under-claim either


@pytest.mark.parametrize("name", list(library.SHAPERS))
@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.1, 0.2, 0.3])
def test_registry_metadata_and_unity_gain(name, zeta):
    info = library.SHAPERS[name]
    s = info.example(2.0, zeta)
    assert s.dc_gain == pytest.approx(1.0, abs=1e-12)
    assert bool(np.all(s.amplitudes > 0)) == info.positive
    assert info.citation and info.damped in ("exact", "fit")
    assert s.name
    # Calling the entry and get_shaper build the same shaper.
    again = library.get_shaper(name.upper(), frequency=2.0, damping_ratio=zeta, **info.defaults)
    assert again == s == info(frequency=2.0, damping_ratio=zeta, **info.defaults)


@pytest.mark.parametrize("name", list(library.SHAPERS))
def test_damping_range(name):
    info = library.SHAPERS[name]
    if info.damped == "fit":
        assert info.max_damping_ratio == library.FIT_MAX_DAMPING
        info.example(1.0, library.FIT_MAX_DAMPING)
        with pytest.raises(ValueError, match="damping_ratio must be <= 0.3"):
            info.example(1.0, 0.31)
    else:
        # Exact forms hold for any damping below 1, and so does their zero.
        s = info.example(1.0, 0.9)
        assert info.max_damping_ratio == 1.0
        assert residual_vibration(s, 1.0, 0.9) < 1e-10
        assert s.dc_gain == pytest.approx(1.0, abs=1e-12)


def test_fits_stay_near_their_tolerance_over_their_range():
    # Where the package accepts a fit (zeta <= 0.3), humps stay within 15 % of 5 %.
    f = np.linspace(0.7, 1.3, 3001)
    for fn in (library.ei, library.ei2, library.ei3):
        for zeta in (0.05, 0.15, 0.3):
            v = residual_vibration(fn(1.0, zeta), f, zeta)
            assert v[(f > 0.9) & (f < 1.1)].max() < 0.05 * 1.15


def test_shapers_scale_with_frequency():
    for info in library.SHAPERS.values():
        a, b = info.example(1.0, 0.05), info.example(4.0, 0.05)
        np.testing.assert_allclose(b.amplitudes, a.amplitudes, atol=1e-12)
        np.testing.assert_allclose(b.times, a.times / 4.0, atol=1e-12)


def test_ei_reference_properties():
    s = library.ei(1.0)
    assert residual_vibration(s, 1.0) == pytest.approx(0.05, abs=1e-12)
    assert abs(sd.vibration_derivative(s, 1.0)) < 1e-10
    # Zeros either side of the design frequency.
    for r in (0.859951, 1.140049):
        assert residual_vibration(s, r) < 1e-5
        v = residual_vibration(s, np.array([r - 1e-3, r + 1e-3]))
        assert np.all(v > residual_vibration(s, r))
    # Other tolerances: V(f_n) is the tolerance, the shaper stays at T.
    for tol in (0.01, 0.1, 0.2):
        e = library.ei(1.0, tolerance=tol)
        assert residual_vibration(e, 1.0) == pytest.approx(tol, abs=1e-12)
        assert e.duration == pytest.approx(1.0)


def test_ei_damped_fit_slightly_exceeds_tolerance():
    s = library.ei(1.0, 0.1)
    f = np.linspace(0.7, 1.3, 60001)
    v = residual_vibration(s, f, 0.1)
    core = (f > 0.95) & (f < 1.05)
    assert v[core].max() == pytest.approx(0.0506, abs=1e-4)
    assert library.ei(1.0, 0.1, tolerance=0.05).duration == pytest.approx(TD01, abs=1e-12)


def _humps(shaper, zeta, lo=0.4, hi=1.6):
    f = np.linspace(lo, hi, 240001)
    v = residual_vibration(shaper, f, zeta)
    peak = (v[1:-1] > v[:-2]) & (v[1:-1] > v[2:]) & (v[1:-1] < 0.2)
    return f[1:-1][peak], v[1:-1][peak]


def test_multi_hump_ei_undamped_humps():
    f2, v2 = _humps(library.ei2(1.0), 0.0)
    np.testing.assert_allclose(v2, 0.05, atol=1e-8)
    np.testing.assert_allclose(f2, [0.826, 1.174], atol=1e-3)
    f3, v3 = _humps(library.ei3(1.0), 0.0)
    np.testing.assert_allclose(v3, 0.05, atol=1e-8)
    np.testing.assert_allclose(f3, [0.677, 1.000, 1.323], atol=1e-3)
    assert residual_vibration(library.ei3(1.0), 1.0) == pytest.approx(0.05, abs=1e-12)


def test_three_hump_ei_damped_fit_overshoot():
    # closed_forms.md: the published 3HEI fit reaches 0.0551 at zeta = 0.1.
    _, v = _humps(library.ei3(1.0, 0.1), 0.1)
    assert v.max() == pytest.approx(0.0551, abs=1e-4)
    _, v2 = _humps(library.ei2(1.0, 0.1), 0.1)
    assert 0.045 < v2.max() < 0.055


def test_multi_hump_damped_needs_five_percent():
    with pytest.raises(ValueError, match="tolerance"):
        library.ei2(1.0, 0.1, tolerance=0.03)
    with pytest.raises(ValueError, match="tolerance"):
        library.ei3(1.0, 0.05, tolerance=0.1)
    # Undamped, the closed forms hold for any tolerance: humps at exactly Vtol.
    _, v = _humps(library.ei2(1.0, tolerance=0.1), 0.0)
    np.testing.assert_allclose(v, 0.1, atol=1e-8)


def test_mzv_second_zero():
    assert residual_vibration(library.mzv(1.0), 5.0 / 3.0) < 1e-12


def test_um_shapers_partial_sums_and_residual():
    for zeta in (0.0, 0.1, 0.2):
        for fn in (library.um_zv, library.um_zvd):
            ps = fn(1.0, zeta).partial_sums
            assert np.all((ps >= -1e-12) & (ps <= 1 + 1e-12))
            np.testing.assert_allclose(np.abs(fn(1.0, zeta).amplitudes), 1.0)
    np.testing.assert_allclose(library.um_zv(1.0).partial_sums, [1, 0, 1])
    assert residual_vibration(library.um_zvd(1.0), 1.0) == pytest.approx(2e-4, abs=5e-5)
    # Fits: near zero, not zero, at the design mode (about 2e-4).
    assert 1e-6 < residual_vibration(library.um_zv(1.0, 0.1), 1.0, 0.1) < 5e-4
    assert 1e-6 < residual_vibration(library.um_zvd(1.0, 0.1), 1.0, 0.1) < 5e-4
    assert 1e-6 < residual_vibration(library.ei2(1.0, 0.1), 1.0, 0.1) < 1e-3


def test_sna_with_unit_negative_is_um_zv():
    assert library.sna(2.0, negative=1.0).isclose(library.um_zv(2.0), atol=1e-14)


@given(
    st.floats(0.1, 20.0),
    st.floats(0.0, 0.8),
    st.floats(1e-4, 1.0),
)
def test_sna_properties(frequency, zeta, negative):
    s = library.sna(frequency, zeta, negative=negative)
    assert residual_vibration(s, frequency, zeta) < 1e-10
    assert s.amplitudes[1] == pytest.approx(-negative, rel=1e-9)
    assert s.dc_gain == pytest.approx(1.0, abs=1e-12)
    assert np.all(s.amplitudes[[0, 2]] > 0)
    # Shorter than ZV (half a damped period) thanks to the negative impulse.
    assert s.duration < library.zv(frequency, zeta).duration


def test_sna_undamped_closed_form():
    p = 0.3
    s = library.sna(1.0, negative=p)
    t2 = math.acos(p / (1 + p)) / (2 * math.pi)
    np.testing.assert_allclose(s.times, [0, t2, 2 * t2], atol=1e-14)
    np.testing.assert_allclose(s.amplitudes, [(1 + p) / 2, -p, (1 + p) / 2], atol=1e-14)


def test_get_shaper_errors_list_names():
    with pytest.raises(ValueError, match="valid names: .*zvd.*ei3.*sna"):
        library.get_shaper("nope", frequency=1.0)
    with pytest.raises(ValueError, match="tolerance"):
        library.get_shaper("zv", frequency=1.0, tolerance=0.05)
    with pytest.raises(ValueError, match="frequency"):
        library.get_shaper("zvd")
    assert library.get_shaper("UM-ZV", frequency=1.0) == library.um_zv(1.0)


def test_registry_is_read_only():
    with pytest.raises(TypeError):
        library.SHAPERS["zv"] = library.SHAPERS["zvd"]


# -- bad input ---------------------------------------------------------------------------------
BAD_FREQUENCY = [0.0, -1.0, float("nan"), float("inf"), -float("inf")]
BAD_DAMPING = [-0.1, 1.0, 1.5, float("nan"), float("inf")]


@pytest.mark.parametrize("name", list(library.SHAPERS))
@pytest.mark.parametrize("bad", BAD_FREQUENCY)
def test_library_rejects_bad_frequency(name, bad):
    info = library.SHAPERS[name]
    with pytest.raises(ValueError, match="frequency"):
        info(frequency=bad, **info.defaults)


@pytest.mark.parametrize("name", list(library.SHAPERS))
@pytest.mark.parametrize("bad", BAD_DAMPING)
def test_library_rejects_bad_damping(name, bad):
    info = library.SHAPERS[name]
    with pytest.raises(ValueError, match="damping_ratio"):
        info(frequency=1.0, damping_ratio=bad, **info.defaults)


@pytest.mark.parametrize("name", ["ei", "ei2", "ei3"])
@pytest.mark.parametrize("bad", [0.0, 1.0, -0.05, float("nan"), "x"])
def test_library_rejects_bad_tolerance(name, bad):
    with pytest.raises(ValueError, match="tolerance"):
        library.SHAPERS[name](1.0, tolerance=bad)


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.01, float("nan"), None])
def test_sna_rejects_bad_negative(bad):
    with pytest.raises(ValueError, match="negative"):
        library.sna(1.0, negative=bad)


@pytest.mark.parametrize("bad", [-1, 1.5, "2", True])
def test_zvdn_rejects_bad_n(bad):
    with pytest.raises(ValueError, match="n must"):
        library.zvdn(bad, 1.0)


def test_library_rejects_array_frequency():
    with pytest.raises(ValueError, match="frequency"):
        library.zv([1.0, 2.0])


@pytest.mark.parametrize(
    ("zeta", "negative"), [(0.1, 0.5), (0.05, 0.2), (0.2, 1.0), (0.5, 0.5), (0.9, 0.05)]
)
def test_damped_sna_is_time_optimal(zeta, negative):
    # Independent check: minimise t3 over three impulses [A1, -P, A3] at [0, t2, t3] with
    # unity gain and V = 0 at the mode (SLSQP, started away from the library's answer).
    from scipy.optimize import minimize

    s = library.sna(1.0, zeta, negative=negative)
    sigma, omega_d = 2 * math.pi * zeta, 2 * math.pi * math.sqrt(1 - zeta**2)

    def vector(x):
        a1, a3, t2, t3 = x
        z = a1 - negative * np.exp((sigma + 1j * omega_d) * t2)
        return z + a3 * np.exp((sigma + 1j * omega_d) * t3)

    constraints = [
        {"type": "eq", "fun": lambda x: [vector(x).real, vector(x).imag]},
        {"type": "eq", "fun": lambda x: x[0] - negative + x[1] - 1.0},
    ]
    x0 = np.array([s.amplitudes[0], s.amplitudes[2], s.times[1], s.times[2]]) * [1, 1, 1.1, 1.1]
    best = minimize(lambda x: x[3], x0, constraints=constraints, method="SLSQP", tol=1e-14)
    assert abs(vector(best.x)) < 1e-8
    assert s.duration == pytest.approx(best.x[3], rel=1e-7)
    assert s.amplitudes[1] == -negative
    # The damped optimum is asymmetric: the scaled undamped solution (t3 = 2 t2) is longer.
    assert s.times[2] < 2 * s.times[1]
