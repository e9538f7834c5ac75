"""Shaped commands on simulated machines: the crane button press and the XY painting square.

Crane (seed §9.2.1, Fig. 9.7-9.9): a 2 m cable (0.352 Hz), a trolley speed loop with a 50 ms
time constant, a button held for 2 s at 0.5 m/s; simulated with the nonlinear pendulum.
XY stage (seed §9.2.7, Fig. 9.18-9.20): end-point modes of 2 Hz (x) and 3 Hz (y), 5 % damping
(assumed values: the seed gives none), a 3 in x 3 in square at 5 in/s with sharp corners.
"""

import numpy as np
import pytest

from shapedesign import library
from shapedesign.command import corner_overshoot, path_deviation, pulse, shape, square_path
from shapedesign.plants import Crane, XYStage, simulate
from shapedesign.sensitivity import residual_vibration

CRANE = Crane(2.0, input="velocity", velocity_time_constant=0.05)
PRESS = pulse(0.5, 2.0, duration=16.0, sample_time=0.02)
LENGTHS = (1.6, 1.8, 2.0, 2.2, 2.4)  # design length +-20 %


def _sway(crane, command):
    return simulate(crane, command.values, command.time, method="LSODA").residual_vibration


@pytest.fixture(scope="module")
def unshaped():
    return {length: _sway(CRANE.with_length(length), PRESS) for length in LENGTHS}


def _ratios(shaper, unshaped):
    shaped = shape(PRESS, shaper)
    return {L: _sway(CRANE.with_length(L), shaped) / unshaped[L] for L in LENGTHS}


def test_unshaped_button_press_sways():
    # Linear theory: a 0.5 m/s pulse of 2 s leaves sway (v / w) 2 |sin(w T / 2)|.
    w = np.sqrt(9.81 / 2.0)
    expected = 0.5 / w * 2 * abs(np.sin(w * 2.0 / 2))
    assert _sway(CRANE, PRESS) == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("name", ["zv", "zvd"])
def test_shaped_press_removes_sway_at_design_length(name, unshaped):
    shaper = getattr(library, name)(CRANE.frequency)
    ratio = _sway(CRANE, shape(PRESS, shaper)) / unshaped[2.0]
    assert ratio < 0.05
    assert ratio < 2e-3  # a zero-vibration shaper: only the pendulum's nonlinearity is left


def test_ei_leaves_its_tolerance_at_design_length(unshaped):
    """EI keeps V = Vtol at the design frequency by construction (Singhose et al. 1994):
    the 5 % EI leaves 5 % there, a 3 % EI stays below 5 %."""
    ei5 = library.ei(CRANE.frequency)
    ratio5 = _sway(CRANE, shape(PRESS, ei5)) / unshaped[2.0]
    assert ratio5 == pytest.approx(0.05, rel=0.02)
    ei3 = library.ei(CRANE.frequency, tolerance=0.03)
    assert _sway(CRANE, shape(PRESS, ei3)) / unshaped[2.0] < 0.05


@pytest.mark.parametrize(
    ("label", "shaper"),
    [
        ("ZVD", library.zvd(CRANE.frequency)),
        ("EI 3 %", library.ei(CRANE.frequency, tolerance=0.03)),
    ],
)
def test_robust_shapers_stay_under_five_percent_over_twenty_percent_length(label, shaper, unshaped):
    ratios = _ratios(shaper, unshaped)
    assert max(ratios.values()) < 0.05, (label, ratios)


def test_zv_is_not_robust_and_matches_linear_theory(unshaped):
    """Off design the sway ratio is the shaper's V at the actual pendulum frequency."""
    zv = library.zv(CRANE.frequency)
    ratios = _ratios(zv, unshaped)
    assert ratios[1.6] > 0.15 and ratios[2.4] > 0.1
    for length in (1.6, 2.4):
        f = np.sqrt(9.81 / length) / (2 * np.pi)
        assert ratios[length] == pytest.approx(residual_vibration(zv, f), abs=0.01)


STAGE = XYStage(2.0, 3.0, 0.05, 0.05)
SQUARE = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]


@pytest.fixture(scope="module")
def square():
    return square_path(3.0, speed=5.0, sample_time=0.002, settle=1.5)


@pytest.mark.parametrize("name", ["zv", "zvd", "ei"])
def test_shaped_square_corner_overshoot_is_fifty_times_smaller(name, square):
    """Both axes get the same two-mode shaper, which keeps the path's shape (Fig. 9.20)."""
    make = getattr(library, name)
    shaper = make(2.0, 0.05) * make(3.0, 0.05)
    raw = simulate(STAGE, square.values, square.time)
    shaped_cmd = shape(square, shaper)
    shaped = simulate(STAGE, shaped_cmd.values, shaped_cmd.time)
    raw_overshoot = corner_overshoot(raw.outputs, SQUARE)
    shaped_overshoot = corner_overshoot(shaped.outputs, SQUARE)
    assert raw_overshoot > 0.4  # inches: the unshaped end point swings well outside
    assert shaped_overshoot < raw_overshoot / 50
    # The path also stays closer overall, although shaping rounds the corners inward.
    assert path_deviation(shaped.outputs, SQUARE, closed=True).max() < (
        path_deviation(raw.outputs, SQUARE, closed=True).max()
    )
    # And the end point follows its shaped command instead of ringing about it.
    tracking = np.linalg.norm(shaped.outputs - shaped_cmd.values, axis=1).max()
    assert tracking < 0.5 * np.linalg.norm(raw.outputs - square.values, axis=1).max()
    assert shaped.residual_vibration < 0.05 * raw.residual_vibration + 1e-9


def test_path_deviation_allows_a_repeated_closing_vertex():
    """A square given with its first corner repeated, closed or not, gives finite distances."""
    from shapedesign.command import path_deviation

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    points = np.array([[0.5, -0.2], [1.3, 0.5], [0.5, 0.5], [-0.1, 0.9]])
    expected = [0.2, 0.3, 0.5, 0.1]
    for closed in (False, True):
        np.testing.assert_allclose(path_deviation(points, square, closed=closed), expected)
