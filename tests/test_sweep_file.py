"""Sweep files: grids and point lists over spec paths and variables, derived values through the
safe expression evaluator, errors that name the field, and the `shapedesign sweep` command."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cli_helpers import PROBLEMS, assert_bad_input, run, write
from hypothesis import given
from hypothesis import strategies as st

from shapedesign.batch.expressions import ExpressionError, evaluate, names_in
from shapedesign.batch.sweeps import load_sweep, parse_sweep, set_path
from shapedesign.spec import ProblemError

pd = pytest.importorskip("pandas")

BASE = {"modes": [{"frequency": {"min": 0.9, "max": 1.1}, "tolerance": 0.05}]}
CRANE = PROBLEMS / "sweeps" / "crane_schedule.yaml"


# -- expressions ---------------------------------------------------------------------------
def test_expressions_compute_the_crane_frequency():
    f = evaluate("sqrt(g / L) / (2 * pi)", {"g": 9.81, "L": 4.0})
    assert f == pytest.approx(math.sqrt(9.81 / 4.0) / (2 * math.pi), rel=1e-15)
    assert evaluate("max(1, x) if x > 0 else -x", {"x": -3}) == 3.0
    assert evaluate("2 ** 0.5 * hypot(3, 4) % 3", {}) == pytest.approx(2**0.5 * 5 % 3)
    assert names_in("sqrt(g / L) * pi") == {"g", "L", "pi"}


@pytest.mark.parametrize(
    "text, words",
    [
        ("__import__('os').system('true')", "unknown function"),
        ("().__class__", "not allowed"),
        ("x[0]", "Subscript is not allowed"),
        ("lambda: 1", "Lambda is not allowed"),
        ("max(1, key=2)", "Call is not allowed"),
        ("open('f')", "unknown function 'open'"),
        ("y + 1", "unknown name 'y'"),
        ("10 ** 10 ** 10", "range"),
        ("sqrt(-1)", "domain"),
        ("1 / 0", "division by zero"),
        ("(-8) ** 0.5", "10"),  # complex: not a number here
        ("1 +", "does not parse"),
        ("'text'", "Constant is not allowed"),
        ("x" * 1001, "longer than"),
    ],
)
def test_expressions_refuse_everything_but_arithmetic(text, words):
    with pytest.raises(ExpressionError) as info:
        evaluate(text, {"x": 1.0})
    assert words in str(info.value) or text[:10] in str(info.value)


def _trees(depth: int = 3):
    """(text, value) pairs of random arithmetic, the value computed alongside the text."""
    leaves = st.floats(0.1, 100.0).map(lambda v: (repr(v), v))
    ops = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b}

    def extend(children):
        binary = st.tuples(children, st.sampled_from(sorted(ops)), children).map(
            lambda t: (f"({t[0][0]} {t[1]} {t[2][0]})", ops[t[1]](t[0][1], t[2][1]))
        )
        root = children.map(lambda c: (f"sqrt(abs({c[0]}))", math.sqrt(abs(c[1]))))
        return binary | root

    return st.recursive(leaves, extend, max_leaves=8)


@given(_trees())
def test_expressions_agree_with_python_arithmetic(tree):
    text, value = tree
    assert evaluate(text, {}) == pytest.approx(value, rel=1e-12, abs=1e-12)


# -- sweep sections ---------------------------------------------------------------------------
def test_grid_points_derived_and_paths():
    section = {
        "constants": {"g": 9.81},
        "points": [{"label_value": 1.0}, {"label_value": 2.0}],
        "grid": {"L": {"start": 2.0, "stop": 8.0, "num": 3}, "modes.0.tolerance": [0.02, 0.05]},
        "derived": {"f": "sqrt(g / L) / (2 * pi)", "f2": "2 * f"},
        "set": {
            "modes.0.frequency.min": "0.9 * f",
            "modes.0.frequency.max": "1.1 * f",
            "sample_time": 0.001,
        },
    }
    sweep = parse_sweep(section, BASE, path="s.yaml")
    assert len(sweep.variables) == 2 * 3 * 2 and sweep.swept == [
        "label_value",
        "L",
        "modes.0.tolerance",
    ]
    first = sweep.variables[0]
    assert first["L"] == 2.0 and first["f2"] == pytest.approx(2 * first["f"])
    specs = sweep.specs()
    f = math.sqrt(9.81 / 2.0) / (2 * math.pi)
    assert specs[0]["modes"][0]["frequency"] == pytest.approx({"min": 0.9 * f, "max": 1.1 * f})
    assert [s["modes"][0]["tolerance"] for s in specs[:2]] == [0.02, 0.05]
    assert specs[0]["sample_time"] == 0.001 and BASE["modes"][0]["tolerance"] == 0.05
    assert "s.yaml point 3 (label_value=1, L=5" in sweep.label(3)
    # Axes as a string and as a list; a point whose expression fails becomes an invalid spec.
    other = parse_sweep({"grid": {"x": "1:3:3"}, "derived": {"y": "sqrt(2 - x)"}}, BASE)
    assert [v["x"] for v in other.variables] == [1.0, 2.0, 3.0]
    assert other.specs()[:2] == [BASE, BASE]
    assert list(other.specs()[2]) == ["unbuilt"] and "domain" in other.specs()[2]["unbuilt"]


def test_set_path_creates_mappings_and_names_what_is_missing():
    data = {"modes": [{"frequency": 1.0}], "a": None}
    set_path(data, "resolution.time_step", 0.01)
    set_path(data, "a.b", 1.0)
    assert data["resolution"] == {"time_step": 0.01} and data["a"] == {"b": 1.0}
    with pytest.raises(KeyError, match="modes.2: the list has 1 entries"):
        set_path(data, "modes.2.tolerance", 0.1)
    with pytest.raises(KeyError, match="modes.0.frequency is 1.0, not a mapping"):
        set_path(data, "modes.0.frequency.min", 0.5)


@pytest.mark.parametrize(
    "section, field, words",
    [
        ({"grid": {"x": [1]}, "sets": {}}, "sweep.sets", "unknown key"),
        ({"grid": {"x": {"start": 1, "stop": 2}}}, "sweep.grid.x", "start, stop, num"),
        ({"grid": {"x": {"start": 1, "stop": 2, "num": 0}}}, "sweep.grid.x", "num must be"),
        ({"grid": {"x": "1:2"}}, "sweep.grid.x", "START:STOP:COUNT"),
        ({"grid": {"x": []}}, "sweep.grid.x", "non-empty list"),
        ({"grid": {"x": [1]}, "derived": {"y": "x +"}}, "sweep.derived.y", "does not parse"),
        ({"grid": {"x": [1]}, "derived": {"y": "z * 2"}}, "sweep.derived.y", "unknown name"),
        (
            {"grid": {"x": [1]}, "set": {"modes.3.tolerance": "x"}},
            "sweep.set.modes.3.tolerance",
            "list has 1 entries",
        ),
        (
            {"grid": {"x": [1]}, "set": {"modes.0.tolerance": "x.real"}},
            "sweep.set.modes.0.tolerance",
            "not allowed",
        ),
        ({"grid": {"x": list(range(1001)), "y": list(range(1001))}}, "sweep", "more than"),
        ({}, "sweep", "sweeps nothing"),
        (
            {"grid": {"x": [1]}, "schedule": {"parameter": "y"}},
            "sweep.schedule.parameter",
            "not a swept variable",
        ),
        (
            {
                "grid": {"x": [1]},
                "constants": {"c": 1},
                "schedule": {"parameter": "x", "require": {"d": 1}},
            },
            "sweep.schedule.require",
            "constant: number",
        ),
        ({"points": [3]}, "sweep.points", "list of mappings"),
    ],
)
def test_bad_sections_name_the_field(section, field, words):
    with pytest.raises(ProblemError) as info:
        parse_sweep(section, BASE, path="bad.yaml")
    assert info.value.field == field and words in str(info.value)
    assert str(info.value).startswith("bad.yaml")


def test_shipped_crane_schedule_derives_the_double_pendulum_frequencies():
    sweep = load_sweep(CRANE)
    assert sweep.swept == ["cable_length"] and len(sweep.variables) == 17
    # Independent check: the linearised double pendulum (hook mass 1 on the cable L, payload
    # mass R on the rigging l, absolute swing angles): M q'' + K q = 0 with
    # M = [[(1+R) L^2, R L l], [R L l, R l^2]], K = diag((1+R) g L, R g l).
    g, rig, ratio = 9.81, 0.8, 2.0
    for values in sweep.variables[::4]:
        L = values["cable_length"]
        m = np.array([[(1 + ratio) * L**2, ratio * L * rig], [ratio * L * rig, ratio * rig**2]])
        k = np.diag([(1 + ratio) * g * L, ratio * g * rig])
        w2 = np.sort(np.linalg.eigvals(np.linalg.solve(m, k)).real)
        np.testing.assert_allclose(
            [values["hoist_frequency"], values["payload_frequency"]],
            np.sqrt(w2) / (2 * np.pi),
            rtol=1e-10,
        )
    spec = sweep.specs()[0]
    assert spec["multimode"] == "convolved"
    assert spec["modes"][0]["frequency"]["max"] == pytest.approx(
        1.08 * sweep.variables[0]["hoist_frequency"]
    )


def test_load_sweep_errors_name_the_file(tmp_path):
    plain = write(tmp_path / "plain.yaml", "modes: [{frequency: 1.0, tolerance: 0.05}]\n")
    with pytest.raises(ProblemError, match="plain.yaml: sweep: no sweep: section"):
        load_sweep(plain)
    bad_base = write(tmp_path / "b.yaml", "modes: [{frequency: -1.0}]\nsweep: {grid: {x: [1]}}\n")
    with pytest.raises(ProblemError, match="b.yaml:1: modes.0.frequency"):
        load_sweep(bad_base)


# -- the command ------------------------------------------------------------------------------
SMALL = """\
    # Three cable lengths, one with a typo'd expression domain: sqrt of a negative number.
    modes: [{frequency: {min: 0.2, max: 0.3}, tolerance: 0.05}]
    sweep:
      constants: {g: 9.81}
      grid: {cable_length: [2.0, 4.0, -1.0]}
      derived: {f: sqrt(g / abs(cable_length)) / (2 * pi)}
      set:
        modes.0.frequency.min: 0.9 * f
        modes.0.frequency.max: (1.1 if cable_length > 0 else 0.5) * f
      schedule: {parameter: cable_length, frequency: f}
"""


def test_sweep_command_writes_table_and_fails_on_a_bad_point(tmp_path):
    problem = write(tmp_path / "small.yaml", SMALL)
    table, js = tmp_path / "t.parquet", tmp_path / "t.json"
    result = run("sweep", problem, "--jobs", "1", "--out", table, "--json", js)
    assert result.exit_code == 1, result.output
    assert "1 points failed: {'invalid': 1}" in result.stderr
    rows = pd.read_parquet(table)
    assert rows["cable_length"].tolist() == [2.0, 4.0, -1.0]
    assert rows["status"].tolist() == ["optimal", "optimal", "invalid"]
    assert "modes.0.frequency" in rows.loc[2, "error"] and "point 2" in rows.loc[2, "error"]
    data = json.loads(js.read_text())
    assert [r["status"] for r in data["rows"]] == ["optimal", "optimal", "invalid"]
    # Run again: everything comes from the table, nothing is designed.
    again = run("sweep", problem, "--jobs", "1", "--out", table)
    assert "(0 designed, on in-process)" in again.output.replace("\n", " ")


def test_sweep_command_exports_the_checked_schedule(tmp_path, dask_client):
    out = tmp_path / "c"
    result = run(
        "sweep",
        CRANE,
        "--scheduler",
        dask_client.scheduler.address,
        "--schedule-c",
        out,
        "--between",
        "1",
    )
    assert result.exit_code == 0, result.output
    assert "17 points (17 designed, on tcp://" in result.output.replace("\n", " ")
    assert "schedule over cable_length: 17 entries, interpolation impulse" in result.output
    header = (out / "crane_schedule.h").read_text()
    assert "#define CRANE_SCHEDULE_N_ENTRIES 17u" in header
    assert "#define CRANE_SCHEDULE_N_IMPULSES 9u" in header
    assert "crane_schedule_frequency" in header


def test_sweep_command_bad_input(tmp_path):
    problem = write(tmp_path / "small.yaml", SMALL)
    assert_bad_input(run("sweep", problem, "--jobs", "0"), "--jobs 0")
    assert_bad_input(run("sweep", problem, "--plot", tmp_path / "p.png"), "--plot")
    assert_bad_input(
        run(
            "sweep",
            PROBLEMS / "crane.yaml",
            "--insensitivity",
            "0.1:0.2:2",
            "--out",
            tmp_path / "t.parquet",
        ),
        "--out",
        "sweep: section",
    )
    assert_bad_input(
        run("sweep", PROBLEMS / "crane.yaml"), "crane.yaml", "no sweep: section", "--tolerance"
    )
    assert_bad_input(
        run("sweep", problem, "--out", tmp_path / "missing" / "t.parquet"), "--out", "missing"
    )
    assert_bad_input(
        run("sweep", problem, "--scheduler", "tcp://127.0.0.1:9", "--jobs", "1"),
        "--scheduler",
        "127.0.0.1:9",
    )


def test_readme_batch_example_runs(monkeypatch):
    import re
    import textwrap

    readme = (PROBLEMS.parent / "README.md").read_text()
    (example,) = [b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "sd.batch" in b]
    monkeypatch.chdir(PROBLEMS.parent)
    names: dict = {}
    exec(compile(textwrap.dedent(example), "README.md", "exec"), names)  # noqa: S102
    table, study = names["table"], names["study"]
    assert len(table) == 17 and table["success"].all()
    assert study.summary(0.05)["probability_below"][0] > 0.99
