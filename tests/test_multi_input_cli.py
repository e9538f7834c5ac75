"""The command line on multi-input problems: one impulse table per input, JSON ``shapers``,
verification of the saved result, and clear errors for files that do not fit the problem."""

from __future__ import annotations

import json

import pytest
from cli_helpers import assert_bad_input, run, write

PROBLEM = """\
    name: two-drive-zv
    inputs: 2
    modes:
      - frequency: 2.0            # excited by the first drive only
        zero_vibration: true
        participation: [1.0, 0.0]
      - frequency: 5.0            # excited by both, in opposite senses
        zero_vibration: true
        participation: [-0.5, 0.5]
"""


def test_solve_writes_shapers_and_verify_reads_them(tmp_path):
    problem = write(tmp_path / "p.yaml", PROBLEM)
    out, plot = tmp_path / "r.json", tmp_path / "r.png"
    result = run("solve", problem, "--json", out, "--plot", plot)
    assert result.exit_code == 0, result.output
    assert "input 0:" in result.stdout and "input 1:" in result.stdout
    data = json.loads(out.read_text())
    assert len(data["shapers"]) == 2 and data["shaper"] == data["shapers"][0]
    # Input 0 carries ZV at 2 Hz (0.25 s); input 1 then needs a 5 Hz shaper whose vibration
    # vector equals input 0's there, so the opposite 5 Hz excitations still cancel.
    assert max(data["shapers"][0]["times"]) == pytest.approx(0.25, abs=1e-6)
    assert data["duration"] == max(max(s["times"]) for s in data["shapers"])
    names = {c["name"] for c in data["verification"]["checks"]}
    assert {"mode[0].simulation", "mode[1].simulation", "input[1].dc_gain"} <= names
    assert plot.stat().st_size > 10_000
    again = run("verify", out, "--json", tmp_path / "v.json")
    assert again.exit_code == 0, again.output
    assert json.loads((tmp_path / "v.json").read_text())["shapers"] == data["shapers"]
    assert run("verify", out, problem).exit_code == 0


def test_verify_fails_shapers_that_miss_the_joint_spec(tmp_path):
    problem = write(tmp_path / "p.yaml", PROBLEM)
    out = tmp_path / "r.json"
    assert run("solve", problem, "--json", out).exit_code == 0
    data = json.loads(out.read_text())
    data["shapers"] = data["shapers"][::-1]  # the ZV on the drive that does not excite mode 0
    (tmp_path / "swapped.json").write_text(json.dumps(data))
    result = run("verify", tmp_path / "swapped.json", problem)
    assert result.exit_code == 1
    assert "FAIL mode[0].zero_vibration" in result.stdout


def test_verify_names_the_shapers_field_when_the_count_is_wrong(tmp_path):
    problem = write(tmp_path / "p.yaml", PROBLEM)
    single = tmp_path / "one.json"
    single.write_text(json.dumps({"amplitudes": [0.5, 0.5], "times": [0.0, 0.25]}))
    assert_bad_input(run("verify", single, problem), "one.json", "shapers", "2 shapers")


def test_participation_of_the_wrong_length_is_bad_input(tmp_path):
    problem = write(tmp_path / "p.yaml", PROBLEM.replace("[1.0, 0.0]", "[1.0, 0.0, 2.0]"))
    assert_bad_input(run("solve", problem), "p.yaml", "modes.0.participation", "must list 2")


def test_infeasible_duration_limit_exits_1_with_the_best_effort(tmp_path):
    zero = write(tmp_path / "z.yaml", PROBLEM + "    max_duration: 0.1\n")  # ZV 2 Hz: 0.25 s
    result = run("solve", zero)
    assert result.exit_code == 1, result.output
    assert "cannot be met" in result.stdout and "would be needed" in result.stdout
    band = """\
        inputs: 2
        max_duration: 0.05
        modes:
          - frequency: {min: 4.5, max: 5.5}
            tolerance: 0.05
            participation: [1.0, 1.0]
    """
    out = tmp_path / "r.json"
    result = run("solve", write(tmp_path / "b.yaml", band), "--json", out)
    assert result.exit_code == 1, result.output
    data = json.loads(out.read_text())
    assert data["status"] == "infeasible" and data["success"] is False
    assert "would be needed" in data["message"] and len(data["shapers"]) == 2
    assert data["verification"]["passed"] is False
