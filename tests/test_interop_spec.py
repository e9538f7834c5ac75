"""A problem file's plant model (``plant: tf/ss``): modes derived from it, errors, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import PROBLEMS, assert_bad_input, run, write
from scipy import signal

import shapedesign as sd
from shapedesign.spec import ProblemError, load_problem, parse_problem

ARM = {
    "A": [[0, 0, 1, 0], [0, 0, 0, 1], [-500, 300, -12.6, 0.1], [1500, -1500, 0.5, -0.5]],
    "B": [[0], [0], [200], [0]],
    "C": [[0, 1, 0, 0]],
}


def test_state_space_plant_gives_the_modes_of_modes_from():
    spec = parse_problem({"plant": {"ss": ARM, "uncertainty": 0.1}})
    expected = sd.modes_from(
        signal.StateSpace(ARM["A"], ARM["B"], ARM["C"], [[0]]), uncertainty=0.1
    )
    assert spec.modes == list(expected)
    # The servo's own pole pair (damping ratio 0.39) is not a shaper mode; the arm's is.
    (mode,) = spec.modes
    assert mode.nominal_frequency == pytest.approx(6.772117, rel=1e-6)
    assert mode.frequency_range == pytest.approx((0.9 * 6.772117, 1.1 * 6.772117), rel=1e-6)


def test_transfer_function_and_discrete_plants():
    w = 2 * np.pi * 3.0
    spec = parse_problem({"plant": {"tf": {"num": [w * w], "den": [1, 2 * 0.01 * w, w * w]}}})
    assert spec.modes[0].frequency == pytest.approx(3.0, rel=1e-12)
    assert spec.modes[0].damping_ratio == pytest.approx(0.01, rel=1e-10)
    dt = 0.001
    num, den, _ = signal.cont2discrete(([w * w], [1, 2 * 0.01 * w, w * w]), dt)
    num = np.where(np.abs(num) < 1e-12, 0.0, num).ravel()  # c2d leaves a ~1e-17 leading term
    discrete = {"tf": {"num": num.tolist(), "den": list(den)}, "dt": dt}
    spec = parse_problem({"plant": discrete, "sample_time": dt})
    assert spec.modes[0].frequency == pytest.approx(3.0, rel=1e-9)


def test_two_input_state_space_plant_fills_participation():
    k, m = 100.0, 1.0  # two decoupled oscillators at 1.59 Hz, driven by u1 + u2 and u2 - u1
    ss = {
        "A": [[0, 1, 0, 0], [-k / m, -0.1, 0, 0], [0, 0, 0, 1], [0, 0, -4 * k, -0.2]],
        "B": [[0, 0], [1, 1], [0, 0], [-1, 1]],
        "C": [[1, 0, 1, 0]],
    }
    spec = parse_problem({"plant": {"ss": ss}, "inputs": 2, "directions": [1, 1]})
    first, second = (np.array(m.participation) for m in spec.modes)
    # Only ratios and signs matter: the first mode is driven alike, the second in opposition.
    assert first / first[0] == pytest.approx([1.0, 1.0])
    assert second / second[1] == pytest.approx([-1.0, 1.0])


def test_listed_modes_win_and_the_dump_round_trips():
    listed = {"frequency": 9.0, "tolerance": 0.05}
    spec = parse_problem({"plant": {"ss": ARM}, "modes": [listed]})
    assert [m.frequency for m in spec.modes] == [9.0]
    derived = parse_problem({"plant": {"ss": ARM}})
    assert parse_problem(derived.model_dump(mode="json")) == derived


@pytest.mark.parametrize(
    ("plant", "field", "words"),
    [
        ({"tf": {"num": [1], "den": [1, 1]}}, "modes", "real pole"),
        ({"tf": {"num": [1, 2, 3], "den": [1, 1]}}, "plant.tf.num", "proper"),
        ({"tf": {"num": [1], "den": [0, 0]}}, "plant.tf.den", "non-zero"),
        ({"ss": {**ARM, "A": [[0, 1], [1]]}}, "plant.ss.A", "square"),
        ({"ss": {**ARM, "B": [[1]]}}, "plant.ss.B", "4 rows"),
        ({"ss": {**ARM, "C": [[1, 0]]}}, "plant.ss.C", "length 4"),
        ({"ss": {**ARM, "D": [[0, 0]]}}, "plant.ss.D", "1 x 1"),
        ({"ss": ARM, "tf": {"num": [1], "den": [1, 1]}}, "plant", "exactly one"),
        ({}, "plant", "exactly one"),
        ({"ss": ARM, "uncertainty": 1.5}, "plant.uncertainty", "less than 1"),
        ({"ss": ARM, "tolerance": None}, "plant.tolerance", "zero_vibration"),
        ({"ss": ARM, "frequency": 3}, "plant.frequency", "unknown key"),
    ],
)
def test_bad_plant_names_the_field(plant, field, words):
    with pytest.raises(ProblemError, match=words) as info:
        parse_problem({"plant": plant}, path="arm.yaml")
    assert info.value.field == field
    assert str(info.value).startswith("arm.yaml")


def test_shipped_model_problem_solves_from_the_command_line(tmp_path):
    path = PROBLEMS / "flexible_arm_model.yaml"
    spec = load_problem(path)
    assert len(spec.modes) == 1 and spec.plant is not None
    out = tmp_path / "arm.json"
    result = run("solve", path, "--json", out)
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["verification"]["passed"]
    shaper = sd.Shaper.from_dict(data)
    lo, hi = spec.modes[0].frequency_range
    f = np.linspace(lo, hi, 201)
    assert np.max(sd.residual_vibration(shaper, f, spec.modes[0].damping_ratio)) <= 0.05 + 1e-6


def test_bad_plant_in_a_yaml_file_exits_2_with_the_line(tmp_path):
    path = write(
        tmp_path / "bad.yaml",
        """\
        name: bad
        plant:
          ss:
            A: [[0, 1], [-4, 0]]
            B: [[0], [1], [2]]
            C: [[1, 0]]
        """,
    )
    assert_bad_input(run("solve", path), str(path), "plant.ss.B", ":5", "2 rows")
