"""Baseline commands: closed-form durations, limits respected, shaping keeps them (or not)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapedesign import library
from shapedesign.command import (
    Command,
    check_limits,
    corner_overshoot,
    path_deviation,
    pulse,
    s_curve,
    s_curve_segments,
    shape,
    square_path,
    step,
    trapezoid,
    trapezoid_segments,
)


def test_trapezoid_duration_and_limits():
    d, v, a = 2.0, 0.5, 1.0
    durations, acc = trapezoid_segments(d, v, a)
    assert durations.sum() == pytest.approx(d / v + v / a)
    cmd = trapezoid(d, v, a, sample_time=0.001)
    assert cmd.values[-1] == pytest.approx(d, abs=1e-12)
    assert cmd.duration == pytest.approx(d / v + v / a, abs=0.001)
    check = check_limits(cmd, max_velocity=v, max_acceleration=a)
    assert check.passed, check.violations
    assert check.peaks["velocity"][0] == pytest.approx(v, rel=1e-3)


def test_short_trapezoid_is_triangular():
    durations, _ = trapezoid_segments(0.1, 1.0, 2.0)
    assert durations[1] == 0.0
    assert durations.sum() == pytest.approx(2 * np.sqrt(0.1 / 2.0))
    durations, acc = trapezoid_segments(-0.1, 1.0, 2.0)
    assert acc[0] == -2.0


def test_s_curve_full_profile_duration():
    """Seven segments: T = d / v + v / a + a / j when v and a are both reached."""
    d, v, a, j = 3.0, 1.0, 2.0, 10.0
    durations, _ = s_curve_segments(d, v, a, j)
    assert durations.sum() == pytest.approx(d / v + v / a + a / j)
    cmd = s_curve(d, v, a, j, sample_time=0.002)
    assert cmd.values[-1] == pytest.approx(d, abs=1e-12)
    check = check_limits(cmd, max_velocity=v, max_acceleration=a, max_jerk=j)
    assert check.passed, check.violations


def test_s_curve_without_constant_acceleration():
    """v < a^2 / j: the acceleration peaks at sqrt(v j) and T = d / v + 2 sqrt(v / j)."""
    d, v, a, j = 3.0, 0.2, 2.0, 10.0
    durations, _ = s_curve_segments(d, v, a, j)
    assert durations[1] == 0.0
    assert durations.sum() == pytest.approx(d / v + 2 * np.sqrt(v / j))


@settings(max_examples=40, deadline=None)
@given(
    d=st.floats(0.01, 5.0),
    v=st.floats(0.1, 2.0),
    a=st.floats(0.2, 5.0),
    j=st.floats(1.0, 50.0),
    sign=st.sampled_from([-1.0, 1.0]),
)
def test_s_curve_reaches_distance_within_limits(d, v, a, j, sign):
    durations, jerk = s_curve_segments(sign * d, v, a, j)
    assert np.all(durations >= 0)
    cmd = s_curve(sign * d, v, a, j, sample_time=0.002)
    assert cmd.values[-1] == pytest.approx(sign * d, rel=1e-9, abs=1e-12)
    assert check_limits(cmd, max_velocity=v, max_acceleration=a, max_jerk=j, tolerance=1e-6).passed
    # The jerk limit can only slow a move down.
    assert durations.sum() >= trapezoid_segments(d, v, a)[0].sum() - 1e-12


def test_pulse_is_a_button_press():
    cmd = pulse(0.5, 2.0, duration=5.0, sample_time=0.01)
    assert cmd.quantity == "velocity"
    assert np.sum(cmd.values) * cmd.sample_time == pytest.approx(1.0)
    assert cmd(1.999) == 0.5 and cmd(2.0) == 0.0
    # As a velocity command, max_position does not apply; max_acceleration sees the jump.
    check = check_limits(cmd, max_position=0.1, max_velocity=0.5, max_acceleration=1.0)
    assert not check.passed and "acceleration" in check.violations[0]


def test_square_path_is_on_the_square_at_constant_speed():
    cmd = square_path(3.0, speed=6.0, sample_time=0.001)
    assert cmd.values.shape[1] == 2
    assert cmd.duration == pytest.approx(12.0 / 6.0, abs=1e-3)
    corners = [[0, 0], [3, 0], [3, 3], [0, 3]]
    assert path_deviation(cmd.values, corners, closed=True).max() < 1e-12
    speed = np.linalg.norm(np.diff(cmd.values, axis=0), axis=1) / cmd.sample_time
    assert np.median(speed) == pytest.approx(6.0)
    accel = square_path(3.0, speed=6.0, sample_time=0.001, max_acceleration=50.0)
    assert check_limits(accel, max_velocity=6.0, max_acceleration=50.0).passed
    assert np.allclose(accel.values[-1], [0.0, 0.0])


def test_positive_shapers_keep_limits_negative_ones_break_them():
    cmd = trapezoid(1.0, 0.5, 2.0, sample_time=0.001)
    for shaper in (library.zv(2.0), library.zvd(2.0, 0.1), library.ei(2.0)):
        shaped = shape(cmd, shaper)
        assert shaped.values[-1] == pytest.approx(1.0)
        assert shaped.values.shape[0] == cmd.values.shape[0] + round(shaper.duration / 0.001)
        assert check_limits(shaped, max_velocity=0.5, max_acceleration=2.0).passed
    # A short (triangular) move shorter than the shaper: a positive shaper averages the
    # accelerations, the unity-magnitude shaper [1, -1, 1] adds the first copy's deceleration
    # to the second copy's negated acceleration: up to twice the limit.
    short = trapezoid(0.01, 0.5, 2.0, sample_time=0.001)
    assert check_limits(shape(short, library.zvd(2.0)), max_acceleration=2.0).passed
    check = check_limits(shape(short, library.um_zv(2.0)), max_acceleration=2.0)
    assert not check.passed and "acceleration" in check.violations[0]
    assert check.peaks["acceleration"][0] == pytest.approx(4.0, rel=1e-6)


def test_path_deviation_and_corner_overshoot_on_hand_examples():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    points = np.array([[0.5, -0.2], [1.3, 1.4], [0.5, 0.5], [0.5, 0.9]])
    dev = path_deviation(points, square, closed=True)
    assert np.allclose(dev, [0.2, 0.5, 0.5, 0.1])
    assert corner_overshoot(points, square) == pytest.approx(0.5)
    assert corner_overshoot(points[2:], square[::-1]) == 0.0


def test_command_helpers_and_bad_input():
    cmd = step(2.0, duration=0.01, sample_time=0.001)
    assert cmd.values.size == 11 and cmd.extended(0.02).values.size == 21
    # A position command holds its first sample before t = 0.
    assert np.all(cmd.derivative(1) == 0)
    assert pulse(0.5, 0.1, sample_time=0.01).derivative(1)[0] == pytest.approx(50.0)
    with pytest.raises(ValueError, match="sample_time"):
        Command([1.0, 2.0], sample_time=0.0)
    with pytest.raises(ValueError, match="quantity"):
        Command([1.0, 2.0], sample_time=0.1, quantity="torque")
    with pytest.raises(ValueError, match="max_velocity"):
        trapezoid(1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="max_jerk"):
        s_curve(1.0, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="distance"):
        trapezoid(float("nan"), 1.0, 1.0)
    with pytest.raises(ValueError, match="speed"):
        square_path(3.0, speed=0.0)
    with pytest.raises(ValueError, match="shaper"):
        shape(cmd, [0.5, 0.5])
    with pytest.raises(ValueError, match="max_acceleration"):
        check_limits(cmd, max_acceleration=-1.0)
