"""``kind: tune`` problem files: ``shapedesign solve`` runs the printer tune, same as the API."""

from __future__ import annotations

import json

import pytest
import yaml
from cli_helpers import PROBLEMS, assert_bad_input, run, write

import shapedesign as sd

TUNE = PROBLEMS / "tunes" / "ender3_x_kalico.yaml"
DATA = PROBLEMS / "data"


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """The shipped tune problem solved through the CLI, and the same tune through the API."""
    folder = tmp_path_factory.mktemp("tune")
    out, png = folder / "t.json", folder / "t.png"
    result = run("solve", TUNE, "--json", out, "--plot", png)
    direct = sd.tune(DATA / "ender3_x.csv", firmware="kalico")
    return result, json.loads(out.read_text()), png, direct


def test_solve_reports_the_table_and_the_config(solved):
    result, data, png, _ = solved
    assert result.exit_code == 0, result.output
    text = result.stdout
    # Kalico main loads named types only: the best is a named form, tuned in every parameter.
    assert "tune for kalico" in text and "tuned " in text and "ei *" in text
    assert "shaper_type_x: " in text and "custom" not in text  # the config text to paste
    assert png.stat().st_size > 10_000


def test_json_numbers_are_those_of_the_tuning_api(solved):
    _, data, _, direct = solved
    assert data["kind"] == "tune" and data["success"] is True and direct.success
    assert data["firmware"] == direct.firmware == "kalico"
    assert data["shaper"]["amplitudes"] == pytest.approx(direct.shaper.amplitudes.tolist())
    assert data["shaper"]["times"] == pytest.approx(direct.shaper.times.tolist())
    for key in ("vibrations", "smoothing", "max_accel", "max_smoothing"):
        assert data[key] == pytest.approx(getattr(direct, key), rel=1e-9), key
    assert data["config"] == direct.config and data["recommended"] == direct.recommended
    got = [(c["name"], c["vibrations"], c["smoothing"]) for c in data["candidates"]]
    want = [(c.name, c.vibrations, c.smoothing) for c in direct.candidates]
    assert got == pytest.approx(want, rel=1e-9) and [g[0] for g in got] == [w[0] for w in want]
    # The spec is echoed with the measurement resolved next to the problem file.
    spec = data["problem"]["spec"]
    assert spec["kind"] == "tune" and spec["firmware"] == "kalico"
    assert spec["measurement"] == str((DATA / "ender3_x.csv").resolve())
    # The firmware executes the config as the JSON's shaper.
    executed = sd.firmware.parse(data["config"], "kalico")
    assert executed.amplitudes.tolist() == pytest.approx(data["shaper"]["amplitudes"], abs=1e-9)


GOOD = {"kind": "tune", "measurement": "ender3_x.csv", "firmware": "kalico"}


@pytest.mark.parametrize(
    "change,words",
    [
        ({"firmware": "grbl"}, [":3: firmware", "unknown firmware"]),
        ({"firmware": "rrf"}, [":3: firmware", "ambiguous"]),
        ({"scv": -1.0}, [":4: scv", "greater than 0"]),
        ({"max_smoothing": 0}, [":4: max_smoothing", "greater than 0"]),
        ({"axis": "w"}, [":4: axis", "'xyz'"]),
        ({"axes": "x"}, [":4: axes", "unknown key"]),
        ({"measurement": "missing.csv"}, [":2: measurement", "missing.csv"]),
        ({"measurement": None}, [":2: measurement", "expected text"]),
    ],
)
def test_bad_field_is_exit_2_naming_file_and_field_and_nothing_is_written(tmp_path, change, words):
    (tmp_path / "ender3_x.csv").write_bytes((DATA / "ender3_x.csv").read_bytes())
    problem = tmp_path / "t.yaml"
    problem.write_text(yaml.safe_dump({**GOOD, **change}, sort_keys=False))
    out, png = tmp_path / "t.json", tmp_path / "t.png"
    result = run("solve", problem, "--json", out, "--plot", png)
    assert_bad_input(result, "t.yaml", *words)
    assert not out.exists() and not png.exists()


def test_unreadable_measurement_names_the_field_and_the_line_of_the_data(tmp_path):
    (tmp_path / "bad.csv").write_text(
        "freq,psd_x,psd_y,psd_z,psd_xyz\n0,1,1,1,3\n1.5,1,oops,1,3\n3,1,1,1,3\n"
    )
    problem = write(tmp_path / "t.yaml", "kind: tune\nmeasurement: bad.csv\nfirmware: klipper\n")
    out = tmp_path / "t.json"
    result = run("solve", problem, "--json", out)
    assert_bad_input(result, "t.yaml", "field measurement", "bad.csv:3: column 3")
    assert not out.exists()


def test_options_a_tune_does_not_take_and_outputs_over_its_data_are_exit_2(tmp_path):
    data = tmp_path / "ender3_x.csv"
    data.write_bytes((DATA / "ender3_x.csv").read_bytes())
    problem = tmp_path / "t.yaml"
    problem.write_text(yaml.safe_dump(GOOD))
    assert_bad_input(run("solve", problem, "--backend", "highs"), "--backend", "no solver")
    before = data.read_bytes()
    assert_bad_input(run("solve", problem, "--json", data), "--json", "input file")
    assert data.read_bytes() == before


def test_schema_and_list_show_the_tune_kind():
    schema = json.loads(run("schema", "--kind", "tune").stdout)
    assert {"measurement", "firmware", "max_smoothing", "scv", "axis"} <= set(schema["properties"])
    shipped = sorted((PROBLEMS / "tunes").glob("*.yaml"))
    assert shipped
    jsonschema = pytest.importorskip("jsonschema")
    for path in shipped:
        jsonschema.validate(yaml.safe_load(path.read_text()), schema)
        assert len([ln for ln in path.read_text().splitlines() if ln.startswith("#")]) >= 3
    listed = run("list")
    assert listed.exit_code == 0 and "INVALID" not in listed.stdout
    assert "ender3-x-kalico" in listed.stdout and "printer tune" in listed.stdout
    assert_bad_input(run("schema", "--kind", "tunes"), "--kind tunes", "tune")
