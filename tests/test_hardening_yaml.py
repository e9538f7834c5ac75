"""Problem files mean what they say: YAML 1.2 numbers, no duplicate keys, no booleans for
numbers, messages in the user's own words, and text printed as typed."""

from __future__ import annotations

import pytest
from cli_helpers import assert_bad_input, run, write

from shapedesign.spec import load_problem, parse_problem
from shapedesign.spec.reader import MAX_NODES, ProblemError, parse_yaml

ZERO = "    zero_vibration: true\n"


@pytest.mark.parametrize(
    "text, line, field, words",
    [
        (
            "modes:\n  - frequency: 2.0\n    frequency: 3.0\n" + ZERO,
            3,
            "modes.0.frequency",
            ["duplicate key 'frequency'", "first given on line 2"],
        ),
        (
            "modes:\n  - frequency: 2.0\n" + ZERO + "name: a\nname: b\n",
            5,
            "name",
            ["duplicate key 'name'", "line 4"],
        ),
        (
            "modes:\n  - frequency: true\n" + ZERO,
            2,
            "modes.0.frequency",
            ["expected a number", "got true (a boolean)"],
        ),
        (
            "modes:\n  - frequency: 1:30\n" + ZERO,
            2,
            "modes.0.frequency",
            ["expected a number", "'1:30'", "base-60"],
        ),
        (
            "modes:\n  - frequency: {min: 1}\n    tolerance: 0.05\n",
            2,
            "modes.0.frequency.max",
            ["required field is missing"],
        ),
        (
            "modes:\n  - frequency: 2\n" + ZERO + "    derivatives: true\n",
            4,
            "modes.0.derivatives",
            ["expected a number", "true"],
        ),
        (
            "modes:\n  - frequency: 2\n" + ZERO + "sample_time: false\n",
            4,
            "sample_time",
            ["expected a number", "false"],
        ),
        (
            "modes:\n  - frequency: [1, 2]\n" + ZERO,
            2,
            "modes.0.frequency",
            ["expected a number or a {min, max} mapping, got a list"],
        ),
        (
            "modes:\n  - frequency: 2\n" + ZERO + "amplitudes: {min: 0, max: yes}\n",
            4,
            "amplitudes.max",
            ["expected a number", "'yes'"],
        ),
    ],
)
def test_yaml_surprises_are_refused_with_field_and_line(tmp_path, text, line, field, words):
    problem = write(tmp_path / "p.yaml", text)
    with pytest.raises(ProblemError) as info:
        load_problem(problem)
    assert info.value.field == field and info.value.line == line, str(info.value)
    for word in words:
        assert word in str(info.value)
    assert "Value error" not in str(info.value)
    out = tmp_path / "r.json"
    assert_bad_input(run("solve", problem, "--json", out), f"p.yaml:{line}: {field}", *words)
    assert not out.exists()


def test_yaml_12_numbers_parse_as_numbers():
    data, _ = parse_yaml("a: 1e-3\nb: 017\nc: .5\nd: -2\ne: 0x10\nf: 1.0e+2\ng: 2001-12-14\n")
    assert data == {"a": 1e-3, "b": 17, "c": 0.5, "d": -2, "e": 16, "f": 100.0, "g": "2001-12-14"}
    assert isinstance(data["a"], float) and isinstance(data["b"], int)
    assert parse_yaml("a: ~\nb:\nc: .inf\nd: TRUE\ne: on\n")[0] == {
        "a": None,
        "b": None,
        "c": float("inf"),
        "d": True,
        "e": "on",
    }


def test_merge_keys_still_work_and_do_not_count_as_duplicates():
    text = "base: &b {tolerance: 0.05}\nmode:\n  <<: *b\n  frequency: 1.0\n"
    assert parse_yaml(text)[0]["mode"] == {"tolerance": 0.05, "frequency": 1.0}


def test_an_alias_bomb_is_refused_quickly():
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 7)]
    with pytest.raises(ProblemError, match=f"more than {MAX_NODES} nodes"):
        parse_yaml("\n".join(lines))


def test_a_byte_order_mark_is_accepted_in_yaml_and_in_the_spectrum_csv(tmp_path):
    (tmp_path / "psd.csv").write_bytes("\ufefffreq,psd_xyz\n10,1\n20,4\n30,1\n".encode())
    problem = tmp_path / "w.yaml"
    text = "objective: min-weighted-vibration\nmax_duration: 0.1\nspectrum: {file: psd.csv}\n"
    problem.write_bytes(("\ufeff" + text).encode())
    spec = load_problem(problem)
    assert spec.spectrum.frequencies == [10.0, 20.0, 30.0]
    assert spec.spectrum.weights == [1.0, 4.0, 1.0]


def test_spectrum_errors_carry_no_pydantic_prefix(tmp_path):
    (tmp_path / "zero.csv").write_text("freq,psd_xyz\n10,0\n20,0\n")
    problem = write(
        tmp_path / "w.yaml",
        "objective: min-weighted-vibration\nmax_duration: 0.1\nspectrum: {file: zero.csv}\n",
    )
    with pytest.raises(ProblemError) as info:
        load_problem(problem)
    assert "weights must not all be zero" in str(info.value)
    assert "Value error" not in str(info.value)


def test_python_data_with_booleans_for_numbers_is_refused_too():
    with pytest.raises(ProblemError, match=r"modes\.0\.frequency: expected a number"):
        parse_problem({"modes": [{"frequency": True, "zero_vibration": True}]})
    with pytest.raises(ProblemError, match=r"spectrum\.weights\.1: expected a number"):
        parse_problem(
            {
                "objective": "min-weighted-vibration",
                "max_duration": 1.0,
                "spectrum": {"frequencies": [1.0, 2.0], "weights": [1.0, True]},
            }
        )
    # A boolean where one is meant still works, and numbers stay numbers.
    spec = parse_problem({"modes": [{"frequency": 2, "zero_vibration": True}]})
    assert spec.modes[0].frequency == 2.0


def test_command_problems_refuse_booleans_and_duplicates(tmp_path):
    base = "kind: command\nplant: {type: two_mass, m1: 1, m2: 1, k: 1}\nu_max: 1\n"
    problem = write(tmp_path / "c.yaml", base + "distance: true\n")
    assert_bad_input(run("solve", problem), "c.yaml:4: distance", "expected a number", "true")
    problem = write(tmp_path / "c.yaml", base.replace("k: 1", "k: true") + "distance: 1\n")
    assert_bad_input(run("solve", problem), "c.yaml:2: plant.k", "expected a number")
    problem = write(tmp_path / "c.yaml", base + "distance: 1\ndistance: 2\n")
    assert_bad_input(run("solve", problem), "c.yaml:5: distance", "duplicate key")


@pytest.mark.parametrize("name", ["a:b:c", "x :smile: y", "[bold]loud[/bold]"])
def test_names_print_as_typed_not_as_emoji_or_markup(tmp_path, name):
    problem = write(tmp_path / "p.yaml", f"name: '{name}'\nmodes:\n  - frequency: 2.0\n" + ZERO)
    result = run("solve", problem)
    assert result.exit_code == 0, result.output
    assert f"({name})" in result.stdout
