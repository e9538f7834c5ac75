"""Signed designs are never longer than the positive optimum that their bounds admit.

With amplitudes in ``[a_min <= 0, a_max >= 1]`` every positive shaper is admissible, so the
positive time-optimal shaper bounds the signed one from above (notebook 1's front relies on it).
"""

import pytest

import shapedesign as sd

BAND = {"frequency": {"min": 0.7, "max": 1.3}, "nominal_frequency": 1.0, "tolerance": 0.05}


@pytest.mark.parametrize("lower", [-0.5, -1.0])
def test_signed_wide_band_design_is_no_longer_than_the_positive_optimum(lower):
    positive = sd.design(sd.ShaperSpec(modes=[BAND]))
    signed = sd.design(
        sd.ShaperSpec(
            modes=[BAND],
            amplitudes={"min": lower, "max": 1.0},
            partial_sums={"min": 0.0, "max": 1.0},
        )
    )
    assert positive.success and signed.success and signed.verification.passed
    assert signed.shaper.duration <= positive.shaper.duration * (1 + 1e-6)
    # Shorter than the positive 1.36656 s (issue 24): [-0.5, 1] keeps the partial sums of the
    # 7-impulse 1.16241 s shaper of [-0.5, 1] alone; [-1, 1] is the unity-magnitude 1.1024 s.
    assert signed.shaper.duration <= {-0.5: 1.16242, -1.0: 1.10241}[lower]
    assert signed.shaper.amplitudes.min() >= lower - 1e-6
    assert signed.shaper.partial_sums.min() >= -1e-6
    assert signed.shaper.partial_sums.max() <= 1 + 1e-6


def test_per_impulse_bounds_find_the_shorter_signed_shaper_they_admit():
    # Issue 24: within [-1, 1] (no partial sums) the search fell back to the positive optimum
    # (4 impulses, 1.36656 s). The bounds [-0.5, 1] give a 7-impulse shaper of 1.16241 s,
    # which [-1, 1] admits; it seeds the per-impulse polish (design.admissible).
    spec = sd.ShaperSpec(modes=[BAND], amplitudes={"min": -1.0, "max": 1.0})
    signed = sd.design(spec)
    assert signed.success, signed.message
    assert signed.shaper.duration <= 1.16242 < 1.3665
    assert signed.shaper.amplitudes.min() < 0 and "positive optimum" not in signed.message
    lo, hi = spec.amplitudes.min, spec.amplitudes.max
    assert lo - 1e-9 <= signed.shaper.amplitudes.min() <= signed.shaper.amplitudes.max() <= hi
    dense = sd.ShaperSpec(
        modes=[BAND], amplitudes={"min": -1.0, "max": 1.0}, resolution={"verify_factor": 100}
    )
    assert sd.verify(signed.shaper, dense).passed
