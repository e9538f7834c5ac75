"""The verifier can fail an objective-only problem (issue 24 item 5): the ``optimality`` check
certifies a shaper's objective against a convex lower bound and fails it past the margin."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign.problems import FOLDER
from shapedesign.sensitivity import residual_vibration, weighted_vibration
from shapedesign.spec import ProblemError, parse_problem
from shapedesign.verify.multi import verify_inputs
from shapedesign.verify.optimality import ABSOLUTE_ALLOWANCE, DEFAULT_MARGIN
from shapedesign.verify.optimum import objective_bound

#: Every shipped single-input problem without a duration objective.
OBJECTIVE_ONLY = sorted(
    p.stem
    for p in FOLDER.glob("*.yaml")
    if (s := sd.load_problem(p)).objective != "min-duration" and s.inputs == 1
)

DISK = "disk_drive_fixed_duration"  # min-vibration: 88-132 Hz, zeta 0.02, within 12 ms
PRINTER = "printer_axis_spectrum"  # min-weighted-vibration: Ender 3 X spectrum, within 25 ms


def slot_shaper(pairs, step):
    """A positive shaper from ``(weight, slot)`` pairs on a grid of ``step`` s (slot 0 weighs 1
    unless given; a repeated slot keeps its last weight), normalised to unit sum."""
    slots = {0: 1.0, **{k: w for w, k in pairs}}
    a = np.array([slots[k] for k in sorted(slots)])
    return sd.Shaper(a / a.sum(), np.array(sorted(slots)) * step)


def test_the_shipped_objective_only_problems_are_found():
    assert {DISK, PRINTER, "printer_y_axis_rrf"} <= set(OBJECTIVE_ONLY)


@pytest.fixture(scope="module", params=OBJECTIVE_ONLY)
def designed(request):
    spec = sd.load_problem(request.param)
    return spec, sd.design(spec)


def test_designed_shapers_pass_the_optimality_check(designed):
    spec, result = designed
    assert result.success, result.message
    check = result.verification.check("optimality")
    assert check.passed and "gap +" in check.detail
    bound = objective_bound(spec)
    # A lower bound: no shaper of the problem, the designed one included, goes below it.
    assert bound.lower <= check.value
    margin = spec.optimality_margin or DEFAULT_MARGIN
    assert check.value <= (1 + margin) * bound.lower + ABSOLUTE_ALLOWANCE
    # The grid solution's own value sits between the bound and (about) the designed shaper's.
    assert bound.lower <= bound.grid_value <= check.value * 1.01


@pytest.mark.parametrize(
    ("name", "shaper", "gap"),
    [
        (PRINTER, sd.library.zv(120.0), 5.0),  # the issue's shaper: 0.7258 against 0.1203
        (PRINTER, sd.library.ei(45.0, 0.1), 0.5),
        (DISK, sd.library.zv(110.0, 0.02), 5.0),
        (DISK, sd.library.zvd(110.0, 0.02), 2.0),
        (DISK, sd.library.ei(110.0, 0.02), 1.0),
    ],
    ids=["zv 120 Hz", "ei 45 Hz", "zv 110 Hz", "zvd 110 Hz", "ei 110 Hz"],
)
def test_useless_shapers_fail_with_their_gap(name, shaper, gap):
    spec = sd.load_problem(name)
    report = sd.verify(shaper, spec)
    check = report.check("optimality")
    assert not report.passed and not check.passed
    bound = objective_bound(spec).lower
    measured = check.value / bound - 1
    assert measured > gap
    assert f"gap +{100 * measured:.2f} %" in check.detail
    # Every other check passes: only the objective gives these shapers away.
    assert [c.name for c in report.failed] == ["optimality"]


def test_the_issues_zv_scores_as_the_spectrum_says():
    spec = sd.load_problem(PRINTER)
    f = np.asarray(spec.spectrum.frequencies)
    w = np.asarray(spec.spectrum.weights)
    shaper = sd.library.zv(120.0)
    rms = math.sqrt(weighted_vibration(shaper, f, w) / w.sum())
    check = sd.verify(shaper, spec).check("optimality")
    assert check.value == pytest.approx(rms, rel=1e-12)
    assert check.value == pytest.approx(0.7258, abs=1e-4)
    assert objective_bound(spec).lower == pytest.approx(0.12025, abs=2e-5)


def test_weighted_bound_is_tight_against_a_fine_grid_solved_independently():
    import cvxpy as cp  # a dependency of the package: never skipped

    spec = sd.load_problem(PRINTER)
    f = np.asarray(spec.spectrum.frequencies)
    w = np.asarray(spec.spectrum.weights) / np.sum(spec.spectrum.weights)
    t = np.linspace(0.0, spec.max_duration, 301)
    phase = 2 * np.pi * f[:, None] * t[None, :]
    a = cp.Variable(t.size)
    kernel = np.vstack([np.sqrt(w)[:, None] * np.cos(phase), np.sqrt(w)[:, None] * np.sin(phase)])
    problem = cp.Problem(cp.Minimize(cp.sum_squares(kernel @ a)), [a >= 0, cp.sum(a) == 1])
    problem.solve(solver="CLARABEL")
    fine = math.sqrt(problem.value)
    bound = objective_bound(spec).lower
    assert bound <= fine <= bound * 1.001


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.floats(0.01, 1.0), st.integers(0, 1200)), min_size=1, max_size=12))
def test_no_positive_shaper_within_the_duration_beats_the_minimax_bound(pairs):
    # Impulses anywhere in [0, 12 ms] on a 10 us grid (the bound's own grid is 120 us).
    spec = sd.load_problem(DISK)
    shaper = slot_shaper(pairs, 1e-5)
    freqs = np.linspace(88.0, 132.0, 2001)
    worst = float(np.max(residual_vibration(shaper, freqs, 0.02)))
    assert worst >= objective_bound(spec).lower


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=30))
def test_no_shaper_on_the_sample_grid_beats_its_bound(raw):
    spec = parse_problem(
        {
            "modes": [{"frequency": {"min": 8.0, "max": 12.0}}],
            "objective": "min-vibration",
            "max_duration": 0.1,
            "sample_time": 0.004,
        }
    )
    bound = objective_bound(spec)
    assert bound.kind == "sample grid" and bound.slots == 26
    a = np.asarray(raw[: bound.slots], dtype=float)
    if a.sum() == 0:
        a[0] = 1.0
    keep = a > 0
    shaper = sd.Shaper(a[keep] / a.sum(), 0.004 * np.flatnonzero(keep))
    assert sd.verify(shaper, spec).check("optimality").value >= bound.lower


def test_sample_grid_and_signed_bounds_pass_their_designs():
    base = {
        "modes": [{"frequency": {"min": 8.0, "max": 12.0}}],
        "objective": "min-vibration",
        "max_duration": 0.1,
    }
    signed = {"amplitudes": {"min": -0.5, "max": 1.5}}
    for extra in ({"sample_time": 0.004}, {"sample_time": 0.004, **signed}):
        spec = parse_problem({**base, **extra})
        result = sd.design(spec)
        assert result.success, result.message
        check = result.verification.check("optimality")
        assert check.passed and check.limit is not None, check.detail
        assert objective_bound(spec).kind == "sample grid"
    # Signed amplitudes the sign freedom lets beat the positive bound on the same grid.
    positive = objective_bound(parse_problem({**base, "sample_time": 0.004})).lower
    assert objective_bound(parse_problem({**base, "sample_time": 0.004, **signed})).lower < positive


def test_signed_continuous_times_are_reported_as_not_certified():
    spec = parse_problem(
        {
            "modes": [{"frequency": {"min": 0.8, "max": 1.2}}],
            "amplitudes": {"min": -0.5, "max": 1.0},
            "objective": "min-vibration",
            "max_duration": 0.7,
        }
    )
    check = sd.verify(sd.library.zv(1.0), spec).check("optimality")
    assert check.passed and check.limit is None
    assert check.detail.startswith("not certified: signed amplitudes with continuous")


def test_a_design_with_custom_terms_is_not_certified_against_the_problem():
    spec = parse_problem(
        {"modes": [{"frequency": {"min": 0.8, "max": 1.2}}], "objective": "min-vibration",
         "max_duration": 1.0}
    )  # fmt: skip
    custom = sd.design(spec, backend="cvxpy", constraints=lambda a, times: times @ a <= 0.45)
    check = custom.verification.check("optimality")
    assert custom.success and check.limit is None and "cvxpy terms" in check.detail
    # The same shaper checked on its own against the problem is certified, and fails.
    assert not sd.verify(custom.shaper, spec).check("optimality").passed


def test_the_margin_field_decides():
    spec = sd.load_problem(DISK)
    # The optimum of 11 ms checked against the 12 ms problem: 41 % above its bound.
    shaper = sd.design(spec.model_copy(update={"max_duration": 0.011})).shaper
    gap = sd.verify(shaper, spec).check("optimality").value / objective_bound(spec).lower - 1
    assert 0.3 < gap < 0.5
    for margin, passed in ((gap - 0.02, False), (gap + 0.02, True), (None, False)):
        check = sd.verify(shaper, spec.model_copy(update={"optimality_margin": margin})).check(
            "optimality"
        )
        assert check.passed is passed
        assert f"margin {100 * (margin or DEFAULT_MARGIN):g} %" in check.detail


@pytest.mark.parametrize(
    ("value", "words"),
    [
        (-0.1, "optimality_margin is a fraction, at least 0 and at most 1"),
        (5, "for 5 % write 0.05"),
        (".nan", "got nan"),
        (".inf", "got inf"),
        ("5%", "expected a number, got the text '5%'"),
        ("true", "expected a number, got true (a boolean)"),
    ],
)
def test_bad_margins_are_refused_naming_the_line(tmp_path, value, words):
    path = tmp_path / "p.yaml"
    path.write_text(
        "modes:\n  - frequency: {min: 88, max: 132}\nobjective: min-vibration\n"
        f"max_duration: 0.012\noptimality_margin: {value}\n"
    )
    with pytest.raises(ProblemError) as info:
        sd.load_problem(path)
    assert str(info.value).startswith(f"{path}:5: optimality_margin: ")
    assert words in str(info.value)


def test_margin_and_weighted_limit_are_refused_where_nothing_reads_them():
    band = {"modes": [{"frequency": 1.0, "tolerance": 0.05}]}
    with pytest.raises(ProblemError, match="optimality_margin applies to objectives"):
        parse_problem({**band, "optimality_margin": 0.1})
    with pytest.raises(ProblemError, match="max_weighted_vibration needs a spectrum"):
        parse_problem({**band, "max_weighted_vibration": 0.1})


def test_max_weighted_vibration_limits_the_rms():
    spec = sd.load_problem(PRINTER)
    shaper = sd.design(spec.model_copy(update={"firmware": None})).shaper
    rms = sd.verify(shaper, spec).check("weighted_vibration").value
    for limit, passed in ((0.1, False), (0.2, True)):
        check = sd.verify(shaper, spec.model_copy(update={"max_weighted_vibration": limit})).check(
            "weighted_vibration"
        )
        assert (check.limit, check.passed, check.value) == (limit, passed, rms)


def test_cli_verify_shows_the_gap(tmp_path):
    shaper = tmp_path / "zv.json"
    shaper.write_text(json.dumps({"shaper": sd.library.zv(120.0).to_dict()}))
    done = subprocess.run(
        [sys.executable, "-m", "shapedesign", "verify", str(shaper), PRINTER],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 1, done.stderr
    assert (
        "optimality: weighted RMS vibration 0.725807 against its lower bound 0.1202" in done.stdout
    )
    assert "gap +503." in done.stdout and "margin 5 %" in done.stdout
    assert "verification FAILED" in done.stdout


MULTI = {
    "inputs": 2,
    "modes": [
        {"frequency": {"min": 4.0, "max": 6.0}, "participation": [1.0, 0.3]},
        {"frequency": {"min": 9.0, "max": 11.0}, "participation": [-0.5, 1.0]},
    ],
    "objective": "min-vibration",
    "max_duration": 0.15,
}


def designed_check(data):
    """Design the problem ``data``: its spec, the design's optimality check and the bound."""
    spec = parse_problem(data)
    result = sd.design(spec)
    check = result.verification.check("optimality")
    assert result.success and check.passed, (result.message, check.detail)
    return spec, check, objective_bound(spec).lower


def test_several_inputs_are_certified_jointly():
    spec, check, bound = designed_check(MULTI)
    assert bound <= check.value <= bound * 1.01
    # ZV on both inputs fits in the duration and leaves 20 % or more somewhere: it fails.
    report = sd.verify([sd.library.zv(5.0), sd.library.zv(10.0)], spec)
    assert [c.name for c in report.failed] == ["optimality"]


@settings(max_examples=20, deadline=None, derandomize=True)
@given(
    st.lists(
        st.lists(st.tuples(st.floats(0.01, 1.0), st.integers(0, 150)), min_size=1, max_size=5),
        min_size=2,
        max_size=2,
    )
)
def test_no_pair_of_positive_shapers_beats_the_joint_bound(inputs):
    spec = parse_problem(MULTI)
    shapers = [slot_shaper(pairs, 1e-3) for pairs in inputs]
    value = verify_inputs(shapers, spec, simulate=False).check("optimality").value
    assert value >= objective_bound(spec).lower


ZERO_VIBRATION = {
    "modes": [
        {"frequency": {"min": 0.8, "max": 1.2}},
        {"frequency": 1.6, "zero_vibration": True, "derivatives": 1},
    ],
    "objective": "min-vibration",
    "max_duration": 1.2,
}


def test_zero_vibration_conditions_are_part_of_the_bound():
    _, check, bound = designed_check(ZERO_VIBRATION)
    # Without the ZVD condition at 1.6 Hz the band alone reaches 0.036; with it 0.079, and the
    # bound follows it (a relaxation dropping the condition would fail this design by +120 %).
    band_only = objective_bound(
        parse_problem({**ZERO_VIBRATION, "modes": [ZERO_VIBRATION["modes"][0]]})
    )
    assert band_only.lower < 0.5 * bound
    assert bound <= check.value <= bound * 1.005


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.floats(0.01, 1.0), st.integers(0, 57)), min_size=1, max_size=8))
def test_no_zvd_shaper_within_the_duration_beats_the_zero_vibration_bound(pairs):
    # Any positive shaper convolved with ZVD at 1.6 Hz (0.625 s) meets the ZVD conditions.
    spec = parse_problem(ZERO_VIBRATION)
    shaper = slot_shaper(pairs, 0.01) * sd.library.zvd(1.6)
    report = sd.verify(shaper, spec)
    assert report.check("mode[1].zero_vibration").passed
    assert report.check("optimality").value >= objective_bound(spec).lower
