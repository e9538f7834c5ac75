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
    assert signed.shaper.amplitudes.min() >= lower - 1e-6
    assert signed.shaper.partial_sums.min() >= -1e-6
    assert signed.shaper.partial_sums.max() <= 1 + 1e-6
