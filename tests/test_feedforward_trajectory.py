"""Desired trajectories with derivatives (inputs to the plant inversions of seed §9.3)."""

import numpy as np
import pytest

from shapedesign.feedforward import Trajectory


def test_cosine_matches_eq_9_23_and_its_derivatives():
    r = Trajectory.cosine(0.25, amplitude=1.5)
    t = np.linspace(0.0, 8.0, 801)
    w = 2 * np.pi * 0.25
    assert np.allclose(r.position(t), 1.5 * (1 - np.cos(w * t)), atol=1e-15)
    # Derivatives by central differences (independent of the closed forms).
    h = 1e-5
    tt = t[1:-1]
    assert np.allclose(
        (r.position(tt + h) - r.position(tt - h)) / (2 * h), r.velocity(tt), atol=1e-8
    )
    assert np.allclose(
        (r.velocity(tt + h) - r.velocity(tt - h)) / (2 * h), r.acceleration(tt), atol=1e-7
    )
    # At rest before the start.
    assert r.position(-1.0) == 0.0 and r.velocity(-1.0) == 0.0 and r.acceleration(-1.0) == 0.0


def test_velocity_reversals_of_the_cosine():
    rev = Trajectory.cosine(1 / 8).velocity_reversals(20.0)
    assert np.allclose(rev, [4.0, 8.0, 12.0, 16.0], atol=1e-10)


def test_from_samples_interpolates_and_holds():
    t = np.linspace(0.0, 2.0, 41)
    y = np.sin(t) ** 2
    r = Trajectory.from_samples(t, y)
    assert np.allclose(r.position(t), y, atol=1e-12)
    mid = 0.5 * (t[:-1] + t[1:])
    assert np.max(np.abs(r.position(mid) - np.sin(mid) ** 2)) < 1e-6
    assert np.max(np.abs(r.velocity(mid) - np.sin(2 * mid))) < 1e-4
    assert r.position(5.0) == pytest.approx(y[-1]) and r.velocity(5.0) == 0.0
    assert r.position(-1.0) == pytest.approx(y[0])
    assert np.allclose(r.velocity_reversals(2.0), [np.pi / 2], atol=1e-4)


@pytest.mark.parametrize(
    ("times", "positions", "name"),
    [
        (np.linspace(0, 1, 5), np.zeros(5), "times"),  # too few for a quintic
        (np.linspace(0, 1, 8), np.zeros(7), "positions"),
        (np.linspace(1, 2, 8), np.zeros(8), "times"),
        (np.r_[0.0, 0.2, 0.1, 0.3, 0.4, 0.5, 0.6], np.zeros(7), "times"),
        (np.linspace(0, 1, 8), np.r_[np.zeros(7), np.nan], "positions"),
    ],
)
def test_from_samples_bad_input(times, positions, name):
    with pytest.raises(ValueError, match=name):
        Trajectory.from_samples(times, positions)


def test_cosine_bad_input():
    with pytest.raises(ValueError, match="frequency"):
        Trajectory.cosine(-1.0)
    with pytest.raises(ValueError, match="amplitude"):
        Trajectory.cosine(1.0, amplitude=float("nan"))
