"""design(spec) end to end: known optima from specs alone, every objective, failures as values.

References: closed forms of shapedesign.library (Smith 1957, Singer & Seering 1990, Singhose,
Seering & Singer 1994, Singhose et al. 1997) and /work/shared/reference/closed_forms.md.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign import solvers as backends
from shapedesign.design import DesignResult, DesignStatus, design
from shapedesign.sensitivity import residual_vibration
from shapedesign.shaper import Shaper
from shapedesign.spec import Bounds, ShaperSpec


def _band(lo, hi, tol=0.05, **extra):
    return ShaperSpec(modes=[{"frequency": {"min": lo, "max": hi}, "tolerance": tol}], **extra)


def _assert_verified(result: DesignResult):
    assert isinstance(result, DesignResult)
    assert result.success, result.message
    assert result.status is DesignStatus.OPTIMAL
    assert result.verification is not None and result.verification.passed
    assert result.solve_time > 0


# -- known time-optimal shapers from the tolerance band alone ----------------------------------
@pytest.mark.parametrize(
    ("band", "duration", "reference"),
    [
        ((0.800275, 1.199725), 1.0, sd.library.ei),
        ((0.63773, 1.36227), 1.5, sd.library.ei2),
        ((0.51805, 1.48195), 2.0, sd.library.ei3),
    ],
    ids=["EI", "two-hump EI", "three-hump EI"],
)
def test_band_gives_multi_hump_ei_duration(band, duration, reference):
    result = design(_band(*band))
    _assert_verified(result)
    assert result.shaper.duration == pytest.approx(duration, rel=1e-3)
    assert result.objective_value == pytest.approx(result.shaper.duration)
    # Equal ripple: the optimum touches the tolerance somewhere in the band.
    assert result.verification.worst_vibration == pytest.approx(0.05, rel=1e-3)
    # It is never longer than the closed form, which also meets the band.
    ref = reference(1.0)
    assert sd.verify(ref, _band(*band)).check("mode[0].vibration").value < 0.05 * 1.0001
    assert result.shaper.duration <= ref.duration * (1 + 1e-3)


def test_ei_band_reproduces_ei_impulses():
    result = design(_band(0.800275, 1.199725))
    ei = sd.library.ei(1.0)
    assert result.shaper.n_impulses == 3
    np.testing.assert_allclose(result.shaper.amplitudes, ei.amplitudes, atol=1e-3)
    np.testing.assert_allclose(result.shaper.times, ei.times, atol=1e-3)
    # Certified: the design grid (T/200) holds no feasible shaper a step shorter.
    dt = 1.0 / (200 * 1.199725)
    certified = result.statistics["certified_steps"] * dt
    assert result.shaper.duration - 2 * dt < certified < result.shaper.duration


@pytest.mark.parametrize("zeta", [0.0, 0.1])
@pytest.mark.parametrize("n", [0, 1, 2])
def test_zero_vibration_and_derivatives_reproduce_zv_family(n, zeta):
    spec = ShaperSpec(
        modes=[{"frequency": 1.0, "damping_ratio": zeta, "zero_vibration": True, "derivatives": n}]
    )
    result = design(spec)
    _assert_verified(result)
    ref = sd.library.zvdn(n, 1.0, zeta)
    assert result.shaper.n_impulses == ref.n_impulses
    np.testing.assert_allclose(result.shaper.amplitudes, ref.amplitudes, atol=1e-4)
    np.testing.assert_allclose(result.shaper.times, ref.times, atol=1e-4)


def test_unity_magnitude_zero_vibration():
    spec = ShaperSpec(
        modes=[{"frequency": 1.0, "zero_vibration": True}],
        amplitudes={"min": -1.0, "max": 1.0},
        partial_sums={"min": 0.0, "max": 1.0},
    )
    result = design(spec)
    _assert_verified(result)
    ref = sd.library.um_zv(1.0)
    assert result.shaper.duration == pytest.approx(1.0 / 3.0, abs=1e-4)
    np.testing.assert_allclose(result.shaper.amplitudes, ref.amplitudes, atol=1e-4)
    np.testing.assert_allclose(result.shaper.times, ref.times, atol=1e-4)
    # Negative impulses buy time: a third shorter than the positive ZV.
    assert result.shaper.duration < sd.library.zv(1.0).duration


# -- multi-mode ---------------------------------------------------------------------------------
TWO_MODES = [
    {"frequency": {"min": 0.9, "max": 1.1}, "tolerance": 0.05},
    {"frequency": {"min": 2.5, "max": 3.0}, "tolerance": 0.05},
]


def test_concurrent_never_longer_than_convolved():
    concurrent = design(ShaperSpec(modes=TWO_MODES, multimode="concurrent"))
    convolved = design(ShaperSpec(modes=TWO_MODES, multimode="convolved"))
    _assert_verified(concurrent)
    _assert_verified(convolved)
    assert concurrent.shaper.duration <= convolved.shaper.duration + 1e-9
    # The convolution is the product of the single-mode designs (seed §9.2.5).
    singles = [design(ShaperSpec(modes=[m])).shaper for m in TWO_MODES]
    assert convolved.shaper.duration == pytest.approx(sum(s.duration for s in singles), rel=1e-9)
    assert isinstance(convolved.statistics["grid_steps"], list)


def test_zero_vibration_mode_with_band_mode():
    spec = ShaperSpec(
        modes=[
            {"frequency": {"min": 0.9, "max": 1.1}, "tolerance": 0.05},
            {"frequency": 4.0, "damping_ratio": 0.02, "zero_vibration": True},
        ]
    )
    result = design(spec)
    _assert_verified(result)
    assert abs(residual_vibration(result.shaper, 4.0, 0.02)) < 1e-6


# -- damping ranges and sample grids ---------------------------------------------------------------
def test_damping_range_verifies_over_the_box():
    spec = ShaperSpec(
        modes=[
            {
                "frequency": {"min": 0.8, "max": 1.2},
                "damping_ratio": {"min": 0.0, "max": 0.1},
                "tolerance": 0.05,
            }
        ]
    )
    result = design(spec)
    _assert_verified(result)
    # Robust to damping costs time: longer than the undamped band's optimum (about 1.002 s).
    assert result.shaper.duration > 1.002
    f = np.linspace(0.8, 1.2, 401)
    for z in (0.0, 0.05, 0.1):
        assert np.max(residual_vibration(result.shaper, f, z)) <= 0.05 * (1 + 1e-6)


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_sample_grid_puts_every_impulse_on_a_sample(zeta):
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}, "damping_ratio": zeta, "tolerance": 0.05}],
        sample_time=0.01,
    )
    result = design(spec)
    _assert_verified(result)
    assert result.shaper.is_aligned(0.01)
    assert result.statistics["time_step"] == pytest.approx(0.01)
    assert not result.statistics["polished"]
    # On a 10 ms grid the optimum cannot beat the continuous one (about 1.002 s at zeta = 0).
    assert result.shaper.duration >= 0.99
    assert result.shaper.duration <= 1.1


def test_sample_grid_zero_vibration_is_exact_on_the_grid():
    # ZV at 37 Hz, zeta = 0.1 on a 1 kHz grid: rounding a continuous ZV leaves 4 %
    # (closed_forms.md); designing on the grid leaves nothing.
    spec = ShaperSpec(
        modes=[{"frequency": 37.0, "damping_ratio": 0.1, "zero_vibration": True}],
        sample_time=0.001,
    )
    result = design(spec)
    _assert_verified(result)
    assert result.shaper.is_aligned(0.001)
    assert residual_vibration(result.shaper, 37.0, 0.1) < 1e-6
    rounded = sd.library.zv(37.0, 0.1).discretize(0.001, method="round")
    assert residual_vibration(rounded, 37.0, 0.1) > 0.01


# -- other objectives ----------------------------------------------------------------------------
def test_min_vibration_at_fixed_duration():
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}}],
        objective="min-vibration",
        max_duration=0.9,
    )
    result = design(spec)
    _assert_verified(result)
    assert result.shaper.duration <= 0.9 * (1 + 1e-9)
    worst = result.verification.worst_vibration
    assert worst == pytest.approx(result.objective_value, rel=1e-3)
    # Shorter than EI, so it cannot reach 5 % over the band, but does far better than ZVD
    # squeezed into the same time.
    assert 0.05 < worst < 0.2
    zvd = sd.library.zvd(1.0 / 0.9)
    assert worst < np.max(residual_vibration(zvd, np.linspace(0.8, 1.2, 801)))


def test_min_vibration_longer_duration_does_better():
    def worst(duration):
        spec = ShaperSpec(
            modes=[{"frequency": {"min": 0.8, "max": 1.2}}],
            objective="min-vibration",
            max_duration=duration,
        )
        return design(spec).objective_value

    assert worst(1.2) < worst(0.9)


def test_min_weighted_vibration_over_a_spectrum():
    freqs = [0.8, 0.9, 1.0, 1.1, 1.2]
    weights = [1.0, 2.0, 4.0, 2.0, 1.0]
    spec = ShaperSpec(
        objective="min-weighted-vibration",
        max_duration=1.0,
        spectrum={"frequencies": freqs, "weights": weights},
    )
    result = design(spec)
    _assert_verified(result)
    assert result.shaper.duration <= 1.0 + 1e-9
    w = np.array(weights) / sum(weights)
    v = residual_vibration(result.shaper, np.array(freqs))
    assert result.objective_value == pytest.approx(float(w @ v**2), rel=1e-9)
    # Optimal: no worse than EI or ZVD of the same duration on the same weighted measure.
    for ref in (sd.library.ei(1.0), sd.library.zvd(1.0)):
        assert result.objective_value <= float(w @ residual_vibration(ref, np.array(freqs)) ** 2)


# -- failures are values -------------------------------------------------------------------------
def test_infeasible_duration_reports_what_is_achievable():
    result = design(_band(0.8, 1.2, max_duration=0.8))
    assert result.success is False
    assert result.status is DesignStatus.INFEASIBLE
    assert "smallest tolerance reachable is" in result.message
    reachable = float(result.message.split("reachable is ")[1].split()[0])
    # The best shaper within 0.8 s is attached and really has that worst vibration.
    assert result.shaper is not None and result.shaper.duration <= 0.8 + 1e-9
    assert result.verification is not None and not result.verification.passed
    assert result.verification.worst_vibration == pytest.approx(reachable, rel=1e-2)
    assert reachable > 0.05
    # And how long it would have to be (the optimum is about 1.002 s).
    assert "would be needed" in result.message


def test_zero_vibration_too_short_is_infeasible():
    spec = ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}], max_duration=0.4)
    result = design(spec)
    assert result.status is DesignStatus.INFEASIBLE
    assert not result.success
    assert "0.4" in result.message


def test_result_to_dict_is_json_ready():
    import json

    result = design(ShaperSpec(modes=[{"frequency": 2.0, "zero_vibration": True}]))
    data = json.loads(json.dumps(result.to_dict()))
    assert data["status"] == "optimal" and data["success"] is True
    assert data["duration"] == pytest.approx(0.25)
    assert data["verification"]["passed"] is True
    assert set(data["shaper"]) >= {"amplitudes", "times"}
    assert data["statistics"]["solves"] >= 1


def test_polish_off_keeps_grid_times():
    result = design(_band(0.800275, 1.199725), polish=False)
    _assert_verified(result)
    dt = result.statistics["time_step"]
    k = result.shaper.times / dt
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    # Within a grid step or two of the continuous optimum.
    assert 1.0 <= result.shaper.duration <= 1.0 + 3 * dt


def test_design_accepts_a_mapping_and_rejects_other_input():
    result = design({"modes": [{"frequency": 1.0, "zero_vibration": True}]})
    assert result.success
    with pytest.raises(ValueError, match="spec"):
        design(42)
    with pytest.raises(ValueError, match="backend"):
        design({"modes": [{"frequency": 1.0, "zero_vibration": True}]}, backend="nope")


def test_top_level_exports_without_loading_solvers(modules_loaded_by):
    assert sd.design is design
    assert sd.DesignStatus is DesignStatus
    assert sd.DesignResult is DesignResult
    assert modules_loaded_by("import shapedesign", ("clarabel", "cvxpy", "casadi")) == []


@settings(max_examples=8, deadline=None)
@given(
    st.floats(min_value=0.2, max_value=50.0),
    st.floats(min_value=0.0, max_value=0.3),
)
def test_zero_vibration_design_is_the_zv_shaper(frequency, zeta):
    spec = ShaperSpec(
        modes=[{"frequency": frequency, "damping_ratio": zeta, "zero_vibration": True}]
    )
    result = design(spec)
    assert result.success, result.message
    ref = sd.library.zv(frequency, zeta)
    assert result.shaper.n_impulses == 2
    np.testing.assert_allclose(result.shaper.times, ref.times, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(result.shaper.amplitudes, ref.amplitudes, atol=1e-7)


def test_min_vibration_with_an_unreachable_tolerance_is_infeasible():
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.5, "max": 1.5}, "tolerance": 0.01}],
        objective="min-vibration",
        max_duration=1.0,
    )
    result = design(spec)
    assert result.status is DesignStatus.INFEASIBLE
    assert result.objective_value > 1.0  # the worst V over the tolerance
    assert result.shaper is not None and result.shaper.duration <= 1.0 + 1e-9
    assert result.verification.worst_vibration == pytest.approx(
        0.01 * result.objective_value, rel=1e-3
    )
    assert "smallest tolerance reachable" in result.message


def test_time_optimal_design_scales_with_frequency():
    # Residual vibration depends on f t only: a 100x higher band gives a 100x shorter shaper.
    low = design(_band(0.8, 1.2))
    high = design(_band(80.0, 120.0))
    _assert_verified(high)
    assert high.shaper.duration == pytest.approx(low.shaper.duration / 100.0, rel=1e-5)
    np.testing.assert_allclose(high.shaper.amplitudes, low.shaper.amplitudes, atol=1e-5)


def test_negative_impulses_shorten_the_band_shaper():
    positive = design(_band(0.8, 1.2))
    signed = design(_band(0.8, 1.2, amplitudes={"min": -0.5, "max": 1.0}))
    _assert_verified(signed)
    # Bounds per impulse (design/runs.py): a few alternating impulses, the negative ones at
    # the bound, not runs of saturated grid slots.
    s = signed.shaper
    assert signed.statistics["per_impulse"] and s.n_impulses <= 9
    assert np.all(s.amplitudes >= -0.5 - 1e-9) and np.all(s.amplitudes <= 1.0 + 1e-9)
    np.testing.assert_array_equal(np.sign(s.amplitudes), (-1.0) ** np.arange(s.n_impulses))
    assert s.amplitudes.min() == pytest.approx(-0.5, abs=1e-6)
    # Symmetric in time and amplitude, like the EI family.
    np.testing.assert_allclose(s.amplitudes, s.amplitudes[::-1], atol=1e-5)
    np.testing.assert_allclose(s.times + s.times[::-1], s.duration, atol=1e-5)
    # Negative impulses buy time, though far less than per-slot bounds on a grid suggest.
    assert s.duration < 0.95 * positive.shaper.duration
    per_slot = design(_band(0.8, 1.2, amplitudes={"min": -0.5, "max": 1.0}), polish=False)
    assert per_slot.shaper.n_impulses > 50 and per_slot.shaper.duration < s.duration


def test_weighted_vibration_with_a_hard_band():
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 2.5, "max": 3.0}, "tolerance": 0.05}],
        objective="min-weighted-vibration",
        max_duration=1.0,
        spectrum={"frequencies": [0.8, 1.0, 1.2], "weights": [1.0, 2.0, 1.0]},
    )
    result = design(spec)
    _assert_verified(result)
    f = np.linspace(2.5, 3.0, 501)
    assert np.max(residual_vibration(result.shaper, f)) <= 0.05 * (1 + 1e-6)
    # The hard band costs weighted vibration compared with the spectrum alone.
    free = design(spec.model_copy(update={"modes": []}))
    assert free.success and free.objective_value < result.objective_value


def test_convolved_signed_shapers_can_fail_verification():
    # Each factor keeps |A| <= 1, but convolving two signed shapers sums coincident products:
    # the result breaks the amplitude bounds, and design() says so instead of hiding it. On a
    # fixed grid (bounds per slot, runs of saturated slots) products coincide at many times.
    spec = ShaperSpec(
        modes=[
            {"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05},
            {"frequency": 3.0, "zero_vibration": True},
        ],
        amplitudes={"min": -1.0, "max": 1.0},
        multimode="convolved",
    )
    result = design(spec, polish=False)
    assert result.status is DesignStatus.VERIFICATION_FAILED
    assert not result.success and result.shaper is not None
    failed = {c.name for c in result.verification.failed}
    assert failed & {"amplitudes.min", "amplitudes.max"}
    assert "amplitudes" in result.message
    # The vibration requirements themselves hold: only the bounds fail.
    assert not any(name.startswith("mode") for name in failed)
    # Polished, each factor is a few alternating impulses within the bounds (UM-ZV at 3 Hz)
    # and here no products coincide: the convolution verifies.
    polished = design(spec)
    _assert_verified(polished)
    assert polished.shaper.n_impulses <= 21


# -- bounds per impulse: negative shapers (Singhose, Singer & Seering 1997) -----------------------
@pytest.mark.parametrize(
    ("negative", "zeta"), [(0.25, 0.0), (0.5, 0.0), (1.0, 0.0), (0.25, 0.1), (0.5, 0.1)]
)
def test_negative_zero_vibration_is_the_sna_shaper(negative, zeta):
    # Zero vibration, amplitudes in [-P, 1], partial sums free: the shortest shaper whose
    # impulses each obey the bounds is SNA (P = 1: the undamped UM-ZV), not a run of saturated
    # grid slots (which would be less than half as long and over 30 "impulses").
    spec = ShaperSpec(
        modes=[{"frequency": 1.0, "damping_ratio": zeta, "zero_vibration": True}],
        amplitudes={"min": -negative, "max": 1.0},
    )
    result = design(spec)
    _assert_verified(result)
    ref = sd.library.sna(1.0, zeta, negative)  # damped: solved from optimality conditions
    assert result.shaper.duration == pytest.approx(ref.duration, rel=1e-6)
    np.testing.assert_allclose(result.shaper.amplitudes, ref.amplitudes, atol=1e-6)
    np.testing.assert_allclose(result.shaper.times, ref.times, atol=1e-6)
    assert result.statistics["per_impulse"]
    per_slot = design(spec, polish=False)
    assert per_slot.success and per_slot.shaper.duration < 0.5 * ref.duration


# -- clean impulse lists -------------------------------------------------------------------------
WEIGHTED = ShaperSpec(
    objective="min-weighted-vibration",
    max_duration=1.0,
    spectrum={"frequencies": [0.8, 0.9, 1.0, 1.1, 1.2], "weights": [1.0, 2.0, 4.0, 2.0, 1.0]},
)


def test_weighted_vibration_has_a_clean_support_and_no_worse_objective():
    from shapedesign.design.finish import PRUNE_TOLERANCE
    from shapedesign.design.formulation import base_time_step, requirements
    from shapedesign.design.search import GridSolver

    # The full design-grid optimum, every slot free: the value clean-up must keep.
    req = requirements(WEIGHTED)
    dt = base_time_step(WEIGHTED)
    grid = GridSolver(req, backends.get("clarabel")).solve(
        int(1.0 / dt + 1e-9), dt, kind="weighted"
    )
    full = float(
        req.weights
        @ residual_vibration(Shaper(grid.amplitudes, grid.times), req.weights_frequency) ** 2
    )
    assert np.sum(np.abs(grid.amplitudes) > 1e-9) > 10  # the raw optimum is spread out
    for polish in (True, False):
        result = design(WEIGHTED, polish=polish)
        _assert_verified(result)
        assert np.all(np.abs(result.shaper.amplitudes) > 1e-6)
        assert result.shaper.n_impulses <= 6
        assert result.objective_value <= full * (1 + PRUNE_TOLERANCE)
    # Polished, the pairs of adjacent grid impulses become single impulses: a symmetric
    # four-impulse shaper, as good as the grid optimum or better.
    assert result.shaper.n_impulses <= 6
    polished = design(WEIGHTED)
    assert polished.statistics["polished"] and polished.shaper.n_impulses == 4
    np.testing.assert_allclose(
        polished.shaper.amplitudes, polished.shaper.amplitudes[::-1], atol=1e-6
    )
    assert polished.objective_value <= full * (1 + 1e-9)


def test_convolved_applies_to_min_duration_only():
    for objective, extra in (
        ("min-vibration", {}),
        ("min-weighted-vibration", {"spectrum": {"frequencies": [1.0], "weights": [1.0]}}),
    ):
        spec = ShaperSpec(
            modes=[
                {"frequency": {"min": 0.8, "max": 1.2}},
                {"frequency": 3.0, "zero_vibration": True},
            ],
            objective=objective,
            max_duration=1.2,
            multimode="convolved",
            **extra,
        )
        with pytest.raises(ValueError, match="multimode"):
            design(spec)
        # The concurrent problem is the one to solve.
        assert design(spec.model_copy(update={"multimode": "concurrent"})).success
    # One mode has nothing to convolve: allowed for every objective.
    one = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}}],
        objective="min-vibration",
        max_duration=1.0,
        multimode="convolved",
    )
    assert design(one).success


# -- best efforts of infeasible specs are clean shapers too ----------------------------------------
def _reachable(result):
    return float(result.message.split("reachable is ")[1].split()[0])


@pytest.mark.parametrize(
    "spec",
    [
        ShaperSpec(modes=TWO_MODES, max_duration=0.7),
        ShaperSpec(
            modes=[{"frequency": {"min": 0.5, "max": 1.5}, "tolerance": 0.01}],
            objective="min-vibration",
            max_duration=1.0,
        ),
        _band(0.8, 1.2, amplitudes={"min": -0.5, "max": 1.0}, max_duration=0.6),
    ],
    ids=["two modes", "min-vibration", "signed"],
)
def test_infeasible_best_effort_is_a_few_clean_impulses(spec):
    result = design(spec)
    assert result.status is DesignStatus.INFEASIBLE
    s = result.shaper
    assert s is not None and s.duration <= spec.max_duration * (1 + 1e-9)
    assert s.n_impulses <= 9 and np.all(np.abs(s.amplitudes) > 1e-6)
    lo, hi = spec.amplitudes.min, spec.amplitudes.max
    assert np.all(s.amplitudes >= lo - 1e-9) and np.all(s.amplitudes <= hi + 1e-9)
    # Re-verified: the report is the attached shaper's, and the message quotes it.
    report = result.verification
    assert report.shaper is s and not report.passed
    assert set(c.name for c in report.failed) <= {"mode[0].vibration", "mode[1].vibration"}
    tol = spec.modes[0].tolerance
    assert report.worst_vibration == pytest.approx(_reachable(result), rel=1e-3)
    assert report.worst_vibration > tol


def test_signed_min_vibration_keeps_each_impulse_within_bounds():
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}}],
        amplitudes={"min": -0.5, "max": 1.0},
        objective="min-vibration",
        max_duration=0.7,
    )
    result = design(spec)
    _assert_verified(result)
    s = result.shaper
    assert result.statistics["per_impulse"] and 3 <= s.n_impulses <= 9
    assert np.all(s.amplitudes >= -0.5 - 1e-9) and np.all(s.amplitudes <= 1.0 + 1e-9)
    assert s.duration <= 0.7 * (1 + 1e-9)
    # Better than the positive optimum of the same duration, which the sign freedom contains.
    positive = design(spec.model_copy(update={"amplitudes": Bounds(min=0.0, max=1.0)}))
    assert result.objective_value < positive.objective_value


def test_amplitude_cap_below_one_bounds_each_polished_impulse():
    # a_max = 0.2 forces at least five impulses; five at exactly 0.2 is then the only choice,
    # and the shortest such shaper is longer than the 4-impulse optimum without the cap.
    spec = _band(0.8, 1.2, amplitudes={"min": 0.0, "max": 0.2})
    result = design(spec)
    _assert_verified(result)
    s = result.shaper
    assert result.statistics["per_impulse"] and s.n_impulses == 5
    np.testing.assert_allclose(s.amplitudes, 0.2, atol=1e-6)
    np.testing.assert_allclose(s.times + s.times[::-1], s.duration, atol=1e-5)
    assert s.duration > design(_band(0.8, 1.2)).shaper.duration
