"""Monte-Carlo robustness: sampled plants follow their distributions, the vibration agrees with
an ODE simulation of the shaped step, the pass fraction matches the shaper's insensitive band,
and the study is the same on the Dask cluster as in this process."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from scipy.integrate import solve_ivp

import shapedesign as sd
from shapedesign.batch import PlantDistribution, robustness

SPREAD = {
    "modes": [
        {
            "frequency": {"normal": {"mean": 1.0, "std": 0.08, "min": 0.8}},
            "damping_ratio": {"uniform": {"min": 0.0, "max": 0.1}},
        },
        {"frequency": {"lognormal": {"median": 3.0, "sigma": 0.05}}, "damping_ratio": 0.02},
    ]
}


def test_samples_follow_their_distributions():
    rng = np.random.default_rng(7)
    f, z = PlantDistribution.from_dict(SPREAD).sample(200_000, rng)
    assert f.shape == z.shape == (200_000, 2)
    # The truncated normal's moments from scipy (an independent implementation).
    ref = stats.truncnorm((0.8 - 1.0) / 0.08, np.inf, loc=1.0, scale=0.08)
    assert f[:, 0].min() >= 0.8
    assert f[:, 0].mean() == pytest.approx(ref.mean(), abs=4 * ref.std() / math.sqrt(2e5))
    assert f[:, 0].std() == pytest.approx(ref.std(), rel=0.01)
    assert np.median(f[:, 1]) == pytest.approx(3.0, rel=2e-3)
    assert np.log(f[:, 1]).std() == pytest.approx(0.05, rel=0.01)
    assert 0.0 <= z[:, 0].min() and z[:, 0].max() <= 0.1 and np.all(z[:, 1] == 0.02)
    assert z[:, 0].mean() == pytest.approx(0.05, abs=1e-3)


def _simulated_vibration(shaper, f, z):
    """V by simulating x'' + 2 z w x' + w^2 x = w^2 u for the shaped and the unshaped step.

    Eq. 9.1 measures the residual against the vibration of a single impulse *of the same age*
    (its factor exp(-z w t_n)): at a time t after the last impulse the ratio of the two
    simulated envelopes is V exp(z w t_n).
    """
    w = 2 * np.pi * f
    wd = w * math.sqrt(1 - z * z)
    t_end = shaper.duration + 0.3 / f

    def envelope(amplitudes, times):
        def rhs(t, y):
            u = sum(a for a, ti in zip(amplitudes, times, strict=True) if t >= ti)
            return [y[1], w * w * (u - y[0]) - 2 * z * w * y[1]]

        # Integrate piecewise so every step of the input is a breakpoint.
        y, edges = [0.0, 0.0], [*times, t_end]
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            if b > a:
                y = solve_ivp(rhs, (a, b), y, rtol=1e-11, atol=1e-13, method="DOP853").y[:, -1]
        e, de = y[0] - 1.0, y[1]
        return math.hypot(e, (de + z * w * e) / wd)

    ratio = envelope(shaper.amplitudes, shaper.times) / envelope([1.0], [0.0])
    return ratio * math.exp(-z * w * shaper.duration)


def test_vibration_agrees_with_a_simulation_of_the_shaped_step():
    shaper = sd.library.ei(1.0, 0.05) * sd.library.zv(3.0, 0.02)
    study = robustness(shaper, SPREAD, n=50, seed=3, workers=0)
    for i in (0, 17, 42):
        for j in range(2):
            f, z = study.frequencies[i, j], study.damping_ratios[i, j]
            simulated = _simulated_vibration(shaper, f, z)
            assert study.vibrations[i, j] == pytest.approx(simulated, rel=1e-7, abs=1e-10)
    np.testing.assert_array_equal(study.worst, study.vibrations.max(axis=1))


def test_pass_fraction_is_the_share_of_the_insensitive_band():
    # Frequencies uniform on [0.5, 1.5] Hz: the EI shaper keeps V <= 5 % on its insensitive
    # band [lo, hi] (and nowhere else in that range), so P(V <= 5 %) = hi - lo.
    ei = sd.library.ei(1.0)
    lo, hi = sd.insensitive_band(ei, 1.0, 0.0, 0.05)
    spread = {"modes": [{"frequency": {"uniform": {"min": 0.5, "max": 1.5}}}]}
    study = robustness(ei, spread, n=40_000, seed=11, workers=0, chunk_samples=7_000)
    p, low, high = study.probability_below(0.05)
    expected = hi - lo
    assert abs(p - expected) < 4 * math.sqrt(expected * (1 - expected) / 40_000)
    assert low < p < high and high - low < 0.02
    summary = study.summary(tolerance=0.05)
    assert summary["n"] == 40_000 and summary["max"] == pytest.approx(study.worst.max())
    assert summary["median"] <= summary["p95"] <= summary["p99"] <= summary["max"]


def test_same_plants_wherever_the_chunks_run(dask_client):
    shaper = sd.library.zvd(1.0)
    here = robustness(shaper, SPREAD, n=30_000, seed=5, workers=0, chunk_samples=4_000)
    there = robustness(shaper, SPREAD, n=30_000, seed=5, client=dask_client, chunk_samples=4_000)
    np.testing.assert_array_equal(here.frequencies, there.frequencies)
    np.testing.assert_array_equal(here.vibrations, there.vibrations)
    other = robustness(shaper, SPREAD, n=30_000, seed=6, workers=0, chunk_samples=4_000)
    assert not np.array_equal(here.frequencies, other.frequencies)


@pytest.mark.parametrize(
    "spread, words",
    [
        ({"modes": []}, "at least one mode"),
        ({"modes": [{"damping_ratio": 0.0}]}, "modes[0].frequency is required"),
        ({"modes": [{"frequency": -1.0}]}, "modes[0].frequency must lie in the valid range"),
        ({"modes": [{"frequency": {"gauss": {}}}]}, "modes[0].frequency must be a number or"),
        ({"modes": [{"frequency": {"normal": {"mean": 1.0}}}]}, "normal needs mean, std"),
        ({"modes": [{"frequency": {"normal": {"mean": 1, "std": 0}}}]}, "normal.std must be > 0"),
        (
            {"modes": [{"frequency": 1.0, "damping_ratio": {"uniform": {"min": 0, "max": 1.5}}}]},
            "damping_ratio.uniform needs 0 <= min < max <= 1",
        ),
        (
            {"modes": [{"frequency": {"lognormal": {"median": -1, "sigma": 0.1}}}]},
            "lognormal.median must be > 0",
        ),
        ({"modes": [{"frequency": 1.0, "stiffness": 2.0}]}, "mapping of frequency and damping"),
    ],
)
def test_bad_distributions_name_the_field(spread, words):
    with pytest.raises(ValueError) as info:
        robustness(sd.library.zv(1.0), spread, n=10)
    assert words in str(info.value) and "plant_distribution" in str(info.value)


def test_bad_counts_are_refused():
    for kwargs, words in (({"n": 0}, "n must be"), ({"chunk_samples": 1.5}, "chunk_samples")):
        with pytest.raises(ValueError, match=words):
            robustness(sd.library.zv(1.0), {"modes": [{"frequency": 1.0}]}, **kwargs)
