"""Error wording a newcomer meets first (issue 25 item 7), checked as a user meets it: the
``shapedesign`` command in a subprocess, and the Python calls of the README."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import shapedesign as sd
from shapedesign.problems import find
from shapedesign.spec import ProblemError, parse_problem
from shapedesign.spec.reader import ProblemError as ReaderProblemError


def solve(path, text):
    """Write ``text`` to ``path`` and run ``shapedesign solve PATH`` in a fresh process.

    Returns ``(exit code, stderr)``.
    """
    path.write_text(textwrap.dedent(text))
    done = subprocess.run(
        [sys.executable, "-m", "shapedesign", "solve", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return done.returncode, done.stderr.strip()


def test_misspelt_key_is_named_with_its_close_match(tmp_path):
    problem = tmp_path / "typo.yaml"
    code, err = solve(problem, "modes:\n  - frequncy: 1.0\n    tolerance: 0.05\n")
    assert code == 2
    # The typo itself, on its own line, and the key it was meant to be; not "frequency missing".
    assert err == (
        f"error: {problem}:2: modes.0.frequncy: unknown key 'frequncy'; did you mean 'frequency'?"
    )


def test_tolerance_given_in_percent_says_it_is_a_fraction(tmp_path):
    problem = tmp_path / "percent.yaml"
    code, err = solve(problem, "modes:\n  - frequency: 1.0\n    tolerance: 5\n")
    assert code == 2
    assert f"{problem}:3: modes.0.tolerance:" in err
    assert "a fraction, greater than 0 and less than 1" in err and "for 5 % write 0.05" in err


def test_bad_column_is_blamed_on_the_column_line(tmp_path):
    (tmp_path / "psd.csv").write_text("freq,psd_x,psd_y\n10,1.0,2.0\n20,3.0,4.0\n")
    problem = tmp_path / "weighted.yaml"
    code, err = solve(
        problem,
        """\
        objective: min-weighted-vibration
        max_duration: 0.05
        spectrum:
          file: psd.csv
          frequency_column: freq
          column: psd_q
        """,
    )
    assert code == 2
    assert err.startswith(f"error: {problem}:6: spectrum.column: ")
    assert "no column 'psd_q'" in err and "'psd_x'" in err


def test_bad_frequency_column_and_defaulted_column_lines(tmp_path):
    (tmp_path / "psd.csv").write_text("freq,psd_x\n10,1.0\n20,3.0\n")
    text = "objective: min-weighted-vibration\nmax_duration: 0.05\nspectrum:\n  file: psd.csv\n"
    problem = tmp_path / "p.yaml"
    # The frequency column's own key is blamed when it names a missing column.
    problem.write_text(text + "  column: psd_x\n  frequency_column: hz\n")
    with pytest.raises(ProblemError) as info:
        sd.load_problem(problem)
    assert (info.value.field, info.value.line) == ("spectrum.frequency_column", 6)
    # A column left at its default (psd_xyz) is missing from the file the file: line names.
    problem.write_text(text)
    with pytest.raises(ProblemError) as info:
        sd.load_problem(problem)
    assert (info.value.field, info.value.line) == ("spectrum.file", 4)
    assert "column defaults to 'psd_xyz'" in str(info.value)


@pytest.mark.parametrize(
    ("modes", "expected"),
    [
        (
            [{"frequency": {"min": 2.0, "max": 1.0}, "tolerance": 0.05}],
            "problem: modes.0.frequency: min (2.0) must not exceed max (1.0)",
        ),
        (
            [{"frequency": 1.0, "tolerence": 0.05}],
            "problem: modes.0.tolerence: unknown key 'tolerence'; did you mean 'tolerance'?",
        ),
        (
            [{"frequency": {"min": 1.0, "mx": 2.0}, "tolerance": 0.05}],
            "problem: modes.0.frequency.mx: unknown key 'mx'; did you mean 'max'?",
        ),
        (
            [{"frequency": 1.0, "tolerance": 0.05, "derivatives": 1}],
            "problem: modes.0.derivatives: derivatives needs zero_vibration: true",
        ),
    ],
    ids=["min > max", "typo", "typo in a range", "cross-field"],
)
def test_shaperspec_in_python_reads_as_a_plain_message(modes, expected):
    with pytest.raises(ValueError) as info:
        sd.ShaperSpec(modes=modes)
    assert isinstance(info.value, ReaderProblemError)
    assert str(info.value) == expected
    for internal in ("function-after", "validation error", "errors.pydantic.dev", "Range]"):
        assert internal not in str(info.value)


def test_parse_problem_keeps_the_file_form_of_the_same_errors():
    # Plain data validated as a problem file goes through the same messages (no double wrap).
    with pytest.raises(ProblemError) as info:
        parse_problem({"modes": [{"frequncy": 1.0, "tolerance": 0.05}]}, path="p.yaml")
    assert str(info.value) == (
        "p.yaml: modes.0.frequncy: unknown key 'frequncy'; did you mean 'frequency'?"
    )


def test_unknown_key_without_a_close_match_says_only_that():
    with pytest.raises(ProblemError) as info:
        sd.ShaperSpec(modes=[{"frequency": 1.0, "tolerance": 0.05}], zzz=1)
    assert str(info.value) == "problem: zzz: unknown key 'zzz'"


def test_load_problem_resolves_shipped_names_as_the_cli_does(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no ./crane file: the name must come from the shipped folder
    by_name = sd.load_problem("crane")
    assert by_name == sd.load_problem(find("crane"))
    assert by_name.name == "gantry-crane-hoist"
    # A file of that name in the working directory still wins over the shipped one.
    (tmp_path / "crane").write_text("name: mine\nmodes:\n  - frequency: 1.0\n    tolerance: 0.05\n")
    assert sd.load_problem("crane").name == "mine"


def test_load_problem_names_what_it_cannot_find_or_read(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ProblemError, match="nonesuch: cannot read problem file"):
        sd.load_problem("nonesuch")
    with pytest.raises(ProblemError, match=r"kind: a kind: command problem; load_problem reads"):
        sd.load_problem("crane_move")


def test_command_files_get_the_same_suggestion(tmp_path):
    from shapedesign.spec.command import load_command_problem

    text = find("crane_move").read_text()
    for typo, key, meant in (
        (text.replace("distance:", "distanse:"), "distanse", "distance"),
        (text.replace("cable_length", "cable_lenght"), "plant.cable_lenght", "cable_length"),
    ):
        path = tmp_path / "move.yaml"
        path.write_text(typo)
        with pytest.raises(ProblemError) as info:
            load_command_problem(path)
        assert info.value.field == key
        assert str(info.value).endswith(f"did you mean {meant!r}?")
