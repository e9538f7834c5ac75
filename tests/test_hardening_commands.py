"""Time-optimal commands: strong actuators that outrun the default grid, and sample caps that
are not infeasibility (the chattering floating oscillators are fixed examples of the property
test in test_command_time_optimal.py)."""

from __future__ import annotations

import numpy as np
import pytest
from cli_helpers import assert_bad_input, run, write

from shapedesign.command import time_optimal
from shapedesign.command._bounds import SampleCapError
from shapedesign.plants import TwoMass


def test_a_strong_actuator_gets_a_grid_fine_enough_for_its_move():
    # With u_max = 1e6 the default grid (60 samples a period) held the move at its 4-sample
    # minimum, 0.296 s, with the input far below u_max: the grid, not the actuator, decided.
    res = time_optimal(TwoMass(1.0, 1.0, 1.0), distance=1.0, u_max=1e6)
    assert res.status == "optimal" and res.success and res.refined, res.message
    assert res.final_time < 0.145  # the continuous optimum, about 0.140 s
    assert res.grid_final_time / res.sample_time >= 30
    assert np.all(np.abs(res.levels) == 1e6)  # bang-bang at the limit
    assert res.verification.passed and res.verification.terminal_error < 1e-6


def test_a_fixed_coarse_grid_says_that_it_sets_the_final_time():
    res = time_optimal(TwoMass(1.0, 1.0, 1.0), distance=1.0, u_max=1e6, sample_time=0.074)
    assert res.status == "optimal" and res.grid_input.size == 4
    assert "the sample grid, not the actuator, sets the final time" in res.message


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"sample_time": 1e-4}, ["sample_time 0.0001 s", "at least 2.82843 s", "max_samples"]),
        (
            {"distance": 1e6, "max_final_time": 5000.0},
            ["sample_time 0.074048 s", "at least 2828.43 s", "max_samples 4000", "296.192 s"],
        ),
    ],
)
def test_a_sample_cap_is_not_reported_as_infeasible(kwargs, words):
    args = {"distance": 1.0, "u_max": 1.0} | kwargs
    with pytest.raises(SampleCapError) as info:
        time_optimal(TwoMass(1.0, 1.0, 1.0), **args)
    for word in words:
        assert word in str(info.value)
    assert "larger sample_time" in str(info.value)


def test_cli_sample_cap_exits_2_naming_sample_time(tmp_path):
    problem = write(
        tmp_path / "c.yaml",
        "kind: command\nplant: {type: two_mass, m1: 1, m2: 1, k: 1}\ndistance: 1\nu_max: 1\n"
        "sample_time: 1.0e-4\n",
    )
    out = tmp_path / "c.json"
    assert_bad_input(run("solve", problem, "--json", out), "c.yaml", "sample_time 0.0001 s")
    assert not out.exists()
