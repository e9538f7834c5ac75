"""Time-optimal commands never raise on valid input, and their status says what success says.

Two regressions of issue 24: a velocity-input crane whose move ends within its settling margin
(12 speed-loop time constants) made the simulation check read past the end of its own time
grid and raise; a floating oscillator on a 1e-4 s grid lost a reachable direction of its
terminal conditions, so the "optimal" command left the payload where it started (the check
said so, ``success=False``, under status ``optimal``). Then a property over plants x limits x
sample times: whatever the outcome, it is one of the statuses, ``success`` is exactly
``status == "optimal"``, a command comes with its check, and none beats the necessary bounds.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign.command import time_optimal
from shapedesign.command._bounds import SampleCapError, time_bounds
from shapedesign.command.result import STATUSES
from shapedesign.plants import Crane, SpringMass, TwoMass


def _assert_consistent(res):
    """Status, success, command and check agree."""
    assert res.status in STATUSES
    assert res.success == (res.status == "optimal")
    assert res.to_dict()["status"] == res.status.value
    assert res.to_dict()["success"] == res.success
    if res.status in ("optimal", "verification-failed"):
        assert np.isfinite(res.final_time) and res.final_time > 0
        assert res.verification is not None
        assert res.verification.passed == (res.status == "optimal")
        assert np.isfinite(res.input(np.linspace(0.0, res.final_time, 7))).all()
        # The command ends at final_time exactly: from there on it holds the goal.
        assert res.input(res.final_time) == res.u_final
    else:
        assert np.isnan(res.final_time) and res.message


def test_velocity_input_crane_shorter_than_its_settling_margin_does_not_raise():
    crane = Crane(1.0, input="velocity")
    assert crane.settling_margin == pytest.approx(0.6)
    res = sd.time_optimal(crane, 0.02, 0.5)
    _assert_consistent(res)
    assert res.final_time < crane.settling_margin
    # A trolley speed of 0.5 m/s needs 0.04 s for 0.02 m at least.
    assert res.final_time >= time_bounds(crane, 0.02, 0.5).rigid
    # The linear model's command meets the linear check; the nonlinear pendulum swings to
    # about 45 degrees under these accelerations and keeps a residual the check reports.
    assert res.status == "verification-failed" and not res.success
    assert "terminal error" in res.message and res.verification.nonlinear
    linear = sd.time_optimal(crane, 0.02, 0.5, verify_nonlinear=False)
    _assert_consistent(linear)
    assert linear.success and linear.verification.terminal_error < 1e-9
    assert linear.final_time == pytest.approx(res.final_time, rel=1e-12)


def test_fine_grid_strong_actuator_reaches_the_goal_and_says_so():
    res = time_optimal(TwoMass(1, 1, 1), 1.0, u_max=1e6, sample_time=1e-4)
    _assert_consistent(res)
    assert res.status == "optimal" and res.success and res.refined, res.message
    assert res.verification.terminal_error < 1e-9
    # The same continuous optimum as on the automatic grid (about 0.140 s).
    auto = time_optimal(TwoMass(1, 1, 1), 1.0, u_max=1e6)
    assert auto.success and res.final_time == pytest.approx(auto.final_time, rel=1e-7)
    assert np.allclose(res.switch_times, auto.switch_times, atol=1e-9)


def test_a_command_the_check_rejects_is_verification_failed_and_keeps_its_command():
    # A tolerance below the integrator's accuracy: the check cannot pass.
    res = time_optimal(TwoMass(1.0, 1.0, 1.0), 1.0, 1.0, verify_tolerance=1e-18)
    _assert_consistent(res)
    assert res.status == "verification-failed" and not res.success
    assert res.refined and res.n_switches == 3
    assert "the simulation check failed: terminal error" in res.message
    assert res.sampled(0.01).size == int(np.ceil(res.final_time / 0.01 - 1e-9))


@st.composite
def _plants(draw):
    kind = draw(st.sampled_from(["two-mass", "crane", "velocity crane", "spring-mass"]))
    if kind == "two-mass":
        masses = draw(st.tuples(st.floats(0.3, 5.0), st.floats(0.3, 5.0)))
        k = draw(st.floats(0.5, 500.0))
        c = draw(st.sampled_from([0.0, 0.05, 0.5]))
        return TwoMass(*masses, k, c)
    if kind == "spring-mass":
        return SpringMass(draw(st.floats(0.2, 5.0)), draw(st.sampled_from([0.0, 0.05, 0.3])))
    length = draw(st.floats(0.3, 5.0))
    return Crane(length, input="velocity" if kind == "velocity crane" else "acceleration")


@settings(max_examples=12)
@given(
    plant=_plants(),
    distance=st.floats(0.01, 3.0) | st.floats(-3.0, -0.01),
    u_max=st.floats(-1.0, 4.0).map(lambda e: 10.0**e),
    r=st.integers(0, 2),
    limit=st.sampled_from([None, "fuel", "deflection"]),
    per_period=st.sampled_from([None, 6, 16, 40]),
)
def test_commands_have_a_status_that_agrees_with_success(
    plant, distance, u_max, r, limit, per_period
):
    fuel = deflection = None
    rigid = time_bounds(plant, distance, u_max).rigid
    if limit == "fuel":
        fuel = 3.0 * u_max * max(rigid, 0.1)  # within reach, and sometimes tight
    elif limit == "deflection":
        deflection = 0.3 * abs(distance)
    period = 1.0 / plant.frequency
    kwargs = {} if per_period is None else {"sample_time": period / per_period}
    try:
        res = time_optimal(
            plant,
            distance,
            u_max,
            robust_derivatives=r,
            fuel_bound=fuel,
            deflection_bound=deflection,
            max_samples=600,
            **kwargs,
        )
    except SampleCapError as exc:
        # The documented refusal: this sample_time needs more samples than allowed.
        assert "sample_time" in str(exc) and "max_samples" in str(exc)
        return
    _assert_consistent(res)
    if res.status in ("optimal", "verification-failed"):
        bounds = time_bounds(plant, distance, u_max, deflection, fuel)
        assert res.final_time >= max(bounds.rigid, bounds.fuel, bounds.deflection) * (1 - 1e-9)
