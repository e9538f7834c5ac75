"""Statuses that tell the truth: what the library reaches in closed form the designer reaches
too, and a result the machine cannot use is never reported as a success."""

from __future__ import annotations

import numpy as np
import pytest
from cli_helpers import run, write

import shapedesign as sd
from shapedesign.sensitivity import mode_moments


@pytest.mark.parametrize(
    "derivatives, frequency, damping_ratio, extra",
    [
        (7, 1.0, 0.0, {}),
        (8, 1.0, 0.0, {}),
        (7, 2.0, 0.05, {}),
        (8, 1.0, 0.0, {"sample_time": 0.01}),
    ],
)
def test_many_zero_derivatives_give_the_binomial_zvdn_shaper(
    derivatives, frequency, damping_ratio, extra
):
    mode = {
        "frequency": frequency,
        "damping_ratio": damping_ratio,
        "zero_vibration": True,
        "derivatives": derivatives,
    }
    result = sd.design(sd.ShaperSpec(modes=[mode], **extra))
    reference = sd.library.zvdn(derivatives, frequency, damping_ratio)
    assert result.status is sd.DesignStatus.OPTIMAL and result.success, result.message
    assert result.verification.passed
    # The positive time-optimal ZV-D^n shaper is unique: (n + 1) / 2 damped periods, n + 2
    # impulses of binomial amplitudes (Singhose 1990); the designer finds it.
    assert result.shaper.duration == pytest.approx(reference.duration, rel=1e-6)
    assert result.shaper.isclose(reference, atol=1e-6)
    moments = mode_moments(
        result.shaper.amplitudes, result.shaper.times, frequency, damping_ratio, derivatives
    )
    assert np.max(np.abs(moments)) < 1e-7


def test_cli_solves_derivatives_8_with_exit_0(tmp_path):
    problem = write(
        tmp_path / "d8.yaml",
        "modes:\n  - frequency: 1.0\n    zero_vibration: true\n    derivatives: 8\n",
    )
    result = run("solve", problem)
    assert result.exit_code == 0, result.output
    assert "status optimal" in result.stdout and "10 impulses, duration 4.5 s" in result.stdout
