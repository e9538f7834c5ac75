"""Bad input exits 2 with a message naming the option, file or field: never an internal error."""

from __future__ import annotations

import json

import pytest
from cli_helpers import assert_bad_input, run, write

import shapedesign as sd

ZV = "modes:\n  - frequency: 2.0\n    zero_vibration: true\n"
BAND = "modes:\n  - frequency: {min: 0.8, max: 1.2}\n    tolerance: 0.05\n"


@pytest.mark.parametrize("echoed", [None, [1, 2], "text", {"spec": None}, {"spec": [1]}])
def test_verify_of_a_result_whose_problem_is_not_a_mapping_exits_2(tmp_path, echoed):
    problem = write(tmp_path / "p.yaml", ZV)
    out = tmp_path / "r.json"
    assert run("solve", problem, "--json", out).exit_code == 0
    data = json.loads(out.read_text())
    data["problem"] = echoed
    out.write_text(json.dumps(data))
    assert_bad_input(run("verify", out), "r.json", "no problem given and none echoed")


def test_zvdn_with_a_huge_n_exits_2_naming_the_cap():
    assert_bad_input(run("shaper", "zvdn", "-f", 1, "--n", 1000000), "zvdn", "n must be <= 50")
    with pytest.raises(ValueError, match="n must be <= 50"):
        sd.library.zvdn(51, 1.0)
    assert sd.library.zvdn(50, 1.0).n_impulses == 52


def test_highs_on_a_cone_problem_exits_2_naming_the_field_or_the_option(tmp_path):
    problem = write(tmp_path / "band.yaml", BAND + "solver: {backend: highs}\n")
    out = tmp_path / "r.json"
    result = run("solve", problem, "--json", out)
    assert_bad_input(result, "band.yaml", "solver.backend", "linear programs only", "clarabel")
    assert not out.exists()
    plain = write(tmp_path / "plain.yaml", BAND)
    result = run("solve", plain, "--backend", "highs")
    assert_bad_input(result, "--backend highs", "tolerance bands", "second-order cone")
    with pytest.raises(ValueError, match="backend 'highs' solves linear programs only"):
        sd.design(sd.load_problem(plain), backend="highs")
    # A linear problem (zero vibration only) still runs on HiGHS.
    zero = write(tmp_path / "zv.yaml", ZV)
    result = run("solve", zero, "--backend", "highs")
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize(
    "args, words",
    [
        (["solve", "{p}", "--json", "/proc/x/y.json"], ["--json /proc/x/y.json"]),
        (["solve", "{p}", "--plot", "{d}/nodir/fig.png"], ["--plot", "does not exist"]),
        (["schema", "-o", "{d}"], ["--output", "is a directory"]),
        (["shaper", "zv", "-f", 1, "--json", "{d}/p.yaml/a.json"], ["--json", "cannot"]),
    ],
)
def test_unwritable_outputs_exit_2(tmp_path, args, words):
    problem = write(tmp_path / "p.yaml", ZV)
    args = [str(a).format(p=problem, d=tmp_path) for a in args]
    assert_bad_input(run(*args), *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.yaml"]
