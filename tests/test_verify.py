"""The independent verifier against known shapers (reference values: shared closed_forms.md)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign import library
from shapedesign.shaper import Shaper
from shapedesign.spec import ProblemError, ShaperSpec
from shapedesign.verify.single import (
    MOMENT_LIMIT,
    RELATIVE_SLACK,
    VerificationReport,
    dense_grid,
    verify,
    verify_dict,
)


def band_spec(lo, hi, tolerance=0.05, damping=0.0, **extra):
    return ShaperSpec(
        modes=[
            {"frequency": {"min": lo, "max": hi}, "damping_ratio": damping, "tolerance": tolerance}
        ],
        **extra,
    )


def zv_spec(frequency=1.0, damping=0.0, derivatives=0, **extra):
    mode = {
        "frequency": frequency,
        "damping_ratio": damping,
        "zero_vibration": True,
        "derivatives": derivatives,
    }
    return ShaperSpec(modes=[mode], **extra)


def failed_names(report):
    return {c.name for c in report.failed}


def ei_closed_form(v=0.05):
    """Undamped EI from its closed form (Singhose, Seering & Singer 1994), T = 1 s."""
    return Shaper([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4], [0.0, 0.5, 1.0])


# -- tolerance bands ------------------------------------------------------------------------------
def test_ei_passes_its_own_band_and_fails_a_wider_one():
    ei = library.ei(1.0)
    assert ei.isclose(ei_closed_form())
    report = verify(ei, band_spec(0.800275, 1.199725))
    assert report.passed, report.summary()
    assert report.worst_vibration == pytest.approx(0.05, abs=1e-9)
    assert report.insensitivity[0] == pytest.approx(0.399451, abs=2e-6)

    wide = verify(ei, band_spec(0.79, 1.21))
    assert not wide.passed
    assert failed_names(wide) == {"mode[0].vibration"}
    # Undamped EI: V(r) = |A2 + 2 A1 cos(pi r)|; on [0.79, 1.21] the edges are worst.
    expected = abs(0.475 + 0.525 * math.cos(math.pi * 0.79))
    assert wide.worst_vibration == pytest.approx(expected, rel=1e-9)
    assert wide.check("mode[0].vibration").limit == 0.05


def test_worst_points_locate_the_ei_hump():
    report = verify(library.ei(1.0), band_spec(0.800275, 1.199725))
    top = report.worst_points[0]
    assert (top.mode_index, top.damping_ratio, top.tolerance) == (0, 0.0, 0.05)
    assert top.frequency == pytest.approx(1.0, abs=1e-6)
    assert top.vibration == pytest.approx(0.05, abs=1e-12)
    # Hump plus the two band edges (V = 0.05 there too), no duplicates of the hump.
    assert len(report.worst_points) == 3
    edges = sorted(p.frequency for p in report.worst_points[1:])
    assert edges == pytest.approx([0.800275, 1.199725])
    assert top["frequency"] == top.frequency  # plain-data access for the exchange loop


def test_worst_points_locate_both_humps_of_two_hump_ei():
    report = verify(library.ei2(1.0), band_spec(0.63773, 1.36227))
    assert report.passed
    humps = sorted(p.frequency for p in report.worst_points if abs(p.vibration - 0.05) < 1e-9)
    assert humps == pytest.approx([0.826, 1.174], abs=1e-3)


def test_damped_ei_curve_fit_overshoots_its_tolerance():
    # closed_forms.md: the damped EI fit at zeta = 0.1, 5 % has a hump of 0.0506.
    report = verify(library.ei(1.0, 0.1), band_spec(0.8, 1.2, damping=0.1))
    assert failed_names(report) == {"mode[0].vibration"}
    top = report.worst_points[0]
    assert top.vibration == pytest.approx(0.0506, abs=1e-4)
    assert top.frequency == pytest.approx(1.0, abs=0.01)
    assert top.damping_ratio == 0.1
    assert report.worst_vibration == top.vibration


def test_worst_vibration_is_refined_between_grid_points():
    # A band whose dense grid misses 1 Hz: the refined maximum is still EI's 0.05.
    spec = band_spec(0.9, 1.1137)
    freqs, _ = dense_grid(spec.modes[0], spec)
    assert np.min(np.abs(freqs - 1.0)) > 1e-5
    report = verify(library.ei(1.0), spec)
    assert report.worst_vibration == pytest.approx(0.05, abs=1e-10)
    assert report.worst_points[0].frequency == pytest.approx(1.0, abs=1e-5)


def test_damping_range_is_covered():
    spec = band_spec(0.8, 1.2, damping={"min": 0.0, "max": 0.1})
    report = verify(library.ei(1.0, 0.05), spec)
    # The worst point of a mid-damping EI lies on the box's edge in damping.
    top = report.worst_points[0]
    assert top.damping_ratio in (0.0, 0.1)
    direct = sd.residual_vibration(library.ei(1.0, 0.05), top.frequency, top.damping_ratio)
    assert top.vibration == pytest.approx(direct, rel=1e-12)
    assert not report.passed


def test_verification_grid_is_at_least_ten_times_denser():
    for damping in (0.0, {"min": 0.0, "max": 0.1}):
        for factor in (10, 20, 37):
            spec = band_spec(0.8, 1.2, damping=damping, resolution={"verify_factor": factor})
            n_f, n_z = spec.modes[0].grid_counts(spec.resolution)
            report = verify(library.ei(1.0), spec)
            dense_f, dense_z = report.grid_sizes[0]
            assert dense_f == factor * n_f and dense_f >= 10 * n_f
            assert dense_z == (factor * n_z if n_z > 1 else 1)
            freqs, zetas = dense_grid(spec.modes[0], spec)
            assert (freqs.size, zetas.size) == (dense_f, dense_z)
            assert (freqs[0], freqs[-1]) == (0.8, 1.2)
            design_step = 0.4 / (n_f - 1)
            assert np.diff(freqs).max() <= design_step / 10
            if n_z > 1:
                assert np.diff(zetas).max() <= 0.1 / (n_z - 1) / 10


# -- zero vibration and derivatives ---------------------------------------------------------------
@pytest.mark.parametrize("damping", [0.0, 0.1])
def test_zvd_passes_zero_vibration_and_one_derivative_but_zv_does_not(damping):
    spec = zv_spec(1.0, damping, derivatives=1)
    zvd = verify(library.zvd(1.0, damping), spec)
    assert zvd.passed, zvd.summary()
    assert zvd.check("mode[0].derivative_1").value < 1e-12
    zv = verify(library.zv(1.0, damping), spec)
    assert failed_names(zv) == {"mode[0].derivative_1"}
    assert zv.check("mode[0].zero_vibration").passed
    # ZV at zeta = 0: M_1 / t_n = A_2 t_2 / t_2 e^{j pi} -> |M_1| = 0.5.
    if damping == 0.0:
        assert zv.check("mode[0].derivative_1").value == pytest.approx(0.5)


def test_zvdd_needs_two_derivatives():
    spec = zv_spec(2.0, 0.05, derivatives=2)
    assert verify(library.zvdd(2.0, 0.05), spec).passed
    assert failed_names(verify(library.zvd(2.0, 0.05), spec)) == {"mode[0].derivative_2"}


def test_zero_vibration_limit_scales_with_amplitude_magnitude():
    um = library.um_zv(1.0)
    spec = zv_spec(1.0, amplitudes={"min": -1, "max": 1}, partial_sums={"min": 0, "max": 1})
    report = verify(um, spec)
    assert report.passed, report.summary()
    assert report.check("mode[0].zero_vibration").limit == pytest.approx(3 * MOMENT_LIMIT)


def test_rounded_discretisation_leaves_vibration_phase_split_does_not():
    # closed_forms.md: a 37 Hz, zeta = 0.1 ZV rounded to a 1 kHz grid leaves about 4 %.
    spec = zv_spec(37.0, 0.1, sample_time=0.001)
    zv = library.zv(37.0, 0.1)
    rounded = verify(zv.discretize(0.001, "round"), spec)
    assert failed_names(rounded) == {"mode[0].zero_vibration"}
    assert rounded.check("mode[0].zero_vibration").value == pytest.approx(0.04, abs=0.005)
    assert verify(zv.discretize(0.001, "phase", 37.0, 0.1), spec).passed
    assert failed_names(verify(zv, spec)) == {"sample_alignment"}


# -- each structural check fails alone ------------------------------------------------------------
def test_dc_gain():
    scaled = Shaper(library.zvd(1.0).amplitudes * 1.001, library.zvd(1.0).times)
    report = verify(scaled, zv_spec(derivatives=1))
    assert failed_names(report) == {"dc_gain"}
    assert report.check("dc_gain").value == pytest.approx(1e-3)


def test_amplitude_bounds():
    zvd = library.zvd(1.0)
    assert failed_names(verify(zvd, zv_spec(amplitudes={"min": 0, "max": 0.4}))) == {
        "amplitudes.max"
    }
    um = library.um_zv(1.0)
    spec = zv_spec(amplitudes={"min": -0.5, "max": 1.0})
    report = verify(um, spec)
    assert failed_names(report) == {"amplitudes.min"}
    assert report.check("amplitudes.min").value == -1.0
    assert report.check("amplitudes.min").limit == -0.5


def test_partial_sum_bounds():
    um = library.um_zv(1.0)  # partial sums 1, 0, 1
    base = {"amplitudes": {"min": -1, "max": 1}}
    assert verify(um, zv_spec(partial_sums={"min": 0, "max": 1}, **base)).passed
    report = verify(um, zv_spec(partial_sums={"min": 0.5, "max": 1}, **base))
    assert failed_names(report) == {"partial_sums.min"}
    assert report.check("partial_sums.min").value == pytest.approx(0.0, abs=1e-15)
    # An overshooting negative shaper violates the upper bound.
    sna = library.sna(1.0, negative=0.5)  # [0.75, -0.5, 0.75]: partial sums 0.75, 0.25, 1
    over = Shaper([1.25, -0.5, 0.25], [0.0, 0.2, 0.4])
    assert verify(sna, zv_spec(partial_sums={"min": 0, "max": 1}, **base)).passed
    report = verify(
        over, band_spec(0.5, 0.6, tolerance=0.99, partial_sums={"min": 0, "max": 1}, **base)
    )
    assert failed_names(report) == {"amplitudes.max", "partial_sums.max"}


def test_sample_alignment():
    zvd = library.zvd(1.0)
    assert verify(zvd, zv_spec(derivatives=1, sample_time=0.01)).passed
    report = verify(zvd, zv_spec(derivatives=1, sample_time=0.3))
    assert failed_names(report) == {"sample_alignment"}
    assert report.check("sample_alignment").value == pytest.approx(1 / 3)


def test_max_duration_is_touched_exactly_or_exceeded():
    zvd = library.zvd(1.0)
    touching = verify(zvd, zv_spec(derivatives=1, max_duration=1.0))
    assert touching.passed
    report = verify(zvd, zv_spec(derivatives=1, max_duration=0.9))
    assert failed_names(report) == {"duration"}
    assert report.check("duration").value == 1.0


def test_tolerance_slack_is_relative_and_small():
    # Undamped EI designed for a tolerance V has its hump at exactly V (closed form).
    spec = band_spec(0.85, 1.15)
    assert verify(ei_closed_form(0.05 * (1 + 0.5 * RELATIVE_SLACK)), spec).passed
    assert not verify(ei_closed_form(0.05 * (1 + 2 * RELATIVE_SLACK)), spec).passed


def test_times_check_is_reported():
    report = verify(library.zv(1.0), zv_spec())
    times = report.check("times")
    assert times.passed and times.value == pytest.approx(0.5)


# -- objectives without a tolerance ---------------------------------------------------------------
def test_min_vibration_mode_is_information():
    spec = ShaperSpec(
        modes=[{"frequency": {"min": 0.8, "max": 1.2}}],
        objective="min-vibration",
        max_duration=1.0,
    )
    report = verify(library.zvd(1.0), spec)
    check = report.check("mode[0].vibration")
    assert check.passed and check.limit is None and "information" in check.detail
    # Undamped ZVD: V(r) = cos^2(pi r / 2), largest at the band's low edge.
    assert report.worst_vibration == pytest.approx(math.cos(0.4 * math.pi) ** 2, rel=1e-9)
    assert report.worst_points[0].tolerance is None
    assert report.insensitivity == {}


def test_weighted_vibration_is_information():
    spec = ShaperSpec(
        objective="min-weighted-vibration",
        max_duration=1.0,
        spectrum={"frequencies": [1.0, 2.0], "weights": [1.0, 3.0]},
    )
    report = verify(library.zv(1.0), spec)
    check = report.check("weighted_vibration")
    # ZV at 1 Hz: V(1) = 0, V(2) = |cos(pi)| = 1 -> sqrt(3 / 4).
    assert check.passed and check.value == pytest.approx(math.sqrt(0.75))


# -- several modes, plain data, API --------------------------------------------------------------
def test_two_modes_convolved_shaper():
    spec = ShaperSpec(
        modes=[
            {"frequency": {"min": 0.85, "max": 1.15}, "tolerance": 0.05},
            {"frequency": 3.0, "damping_ratio": 0.02, "zero_vibration": True, "derivatives": 1},
        ]
    )
    shaper = library.ei(1.0) * library.zvd(3.0, 0.02)
    report = verify(shaper, spec)
    assert report.passed, report.summary()
    assert {p.mode_index for p in report.worst_points} == {0}
    assert set(report.grid_sizes) == {0}
    assert not verify(library.ei(1.0), spec).passed


def test_plain_data_inputs_and_json_output(tmp_path):
    spec = band_spec(0.800275, 1.199725)
    ei = library.ei(1.0)
    report = verify(ei, spec)
    data = json.loads(json.dumps(report.to_dict()))
    assert data["passed"] is True
    assert data["worst_vibration"] == pytest.approx(0.05)
    assert {c["name"] for c in data["checks"]} >= {"dc_gain", "mode[0].vibration"}
    assert data["worst_points"][0]["mode_index"] == 0
    assert data["shaper"]["times"] == [0.0, 0.5, 1.0]

    result_json = {"status": "optimal", "shaper": ei.to_dict()}
    assert verify_dict(result_json, spec.model_dump()).passed
    assert verify(ei.to_dict(), spec).passed
    problem = tmp_path / "ei.yaml"
    problem.write_text(
        "modes:\n  - frequency: {min: 0.800275, max: 1.199725}\n    tolerance: 0.05\n"
    )
    assert verify(ei, problem).passed
    assert verify(ei, str(problem)).passed


def test_bad_inputs_name_the_argument():
    spec = band_spec(0.8, 1.2)
    with pytest.raises(ValueError, match="shaper"):
        verify("EI", spec)
    with pytest.raises(ValueError, match="spec"):
        verify(library.ei(1.0), 3.0)
    with pytest.raises(ValueError, match="times"):
        verify({"amplitudes": [1.0]}, spec)
    with pytest.raises(ProblemError, match="tolerance"):
        verify(library.ei(1.0), {"modes": [{"frequency": 1.0, "tolerance": -1}]})


def test_summary_and_top_level_export():
    spec = band_spec(0.79, 1.21)
    report = sd.verify(library.ei(1.0), spec)
    assert sd.verify is verify and sd.VerificationReport is VerificationReport
    assert isinstance(report, VerificationReport)
    text = report.summary()
    assert "FAILED" in text and "mode[0].vibration" in text and "0.79" in text
    assert not report and verify(library.ei(1.0), band_spec(0.85, 1.15))


# -- properties -----------------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(
    frequency=st.floats(0.2, 50.0),
    damping=st.floats(0.0, 0.3),
    derivatives=st.integers(0, 3),
)
def test_zvdn_always_verifies_against_its_own_conditions(frequency, damping, derivatives):
    shaper = library.zvdn(derivatives, frequency, damping)
    report = verify(shaper, zv_spec(frequency, damping, derivatives=derivatives))
    assert report.passed, report.summary()


@settings(max_examples=25, deadline=None)
@given(
    low=st.floats(0.5, 0.99),
    high=st.floats(1.01, 1.6),
    damping=st.floats(0.0, 0.2),
    which=st.sampled_from(["ei", "ei2", "zvd", "mzv"]),
    u=st.floats(0.0, 1.0),
)
def test_worst_vibration_bounds_every_point_of_the_box(low, high, damping, which, u):
    shaper = library.get_shaper(which, frequency=1.0)
    report = verify(shaper, band_spec(low, high, tolerance=0.5, damping=damping))
    inside = low + u * (high - low)
    v = sd.residual_vibration(shaper, inside, damping)
    assert v <= report.worst_vibration * (1 + 1e-6) + 1e-12
    assert report.check("mode[0].vibration").passed == (report.worst_vibration <= 0.5 * (1 + 1e-6))


def test_verifier_loads_no_solver(modules_loaded_by):
    heavy = ("cvxpy", "clarabel", "casadi", "matplotlib")
    assert modules_loaded_by("import shapedesign.verify", heavy) == []
