"""`shapedesign tune`: exit codes, the JSON contract, the figure, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import shapedesign as sd
from shapedesign.cli import app

DATA = Path(__file__).resolve().parents[1] / "problems" / "data"
runner = CliRunner()


def test_tune_writes_table_config_json_and_plot(tmp_path):
    out, png = tmp_path / "t.json", tmp_path / "t.png"
    args = ["tune", str(DATA / "voron24_x.csv"), "--firmware", "rrf-3.6"]
    result = runner.invoke(app, [*args, "--json", str(out), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert "M593" in result.output and "designed" in result.output
    assert max(len(line) for line in result.output.splitlines()[:14]) <= 80  # the table
    data = json.loads(out.read_text())
    for key in ("shaper", "vibrations", "smoothing", "max_accel", "firmware", "config"):
        assert key in data
    assert data["firmware"] == "rrf-3.6" and data["success"] is True
    assert set(data["shaper"]) >= {"amplitudes", "times"}
    names = [c["name"] for c in data["candidates"]]
    assert names[-1] == "designed" and {"zvd", "mzv", "ei2"} <= set(names)
    executed = sd.firmware.parse(data["config"], "rrf-3.6")
    assert list(executed.amplitudes) == pytest.approx(data["shaper"]["amplitudes"], abs=1e-9)
    assert png.stat().st_size > 10_000


def test_unreachable_smoothing_is_exit_1_with_the_reason(tmp_path):
    out = tmp_path / "t.json"
    args = ["tune", str(DATA / "ender3_y.csv"), "--firmware", "klipper", "--max-smoothing", "1e-4"]
    result = runner.invoke(app, [*args, "--json", str(out)])
    assert result.exit_code == 1
    data = json.loads(out.read_text())
    assert data["success"] is False and "smoothing" in data["message"]
    # The printed line agrees with the exit code.
    assert "error:" in result.output and data["message"] in result.output


def test_max_vibrations_returns_the_least_smoothing_within_it(tmp_path):
    out = tmp_path / "t.json"
    args = ["tune", str(DATA / "switchwire_y.csv"), "--firmware", "klipper"]
    result = runner.invoke(app, [*args, "--max-vibrations", "0.03", "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "error:" not in result.output and "the best built-in at the same vibrations" in (
        result.output
    )
    data = json.loads(out.read_text())
    assert data["success"] is True and data["max_vibrations"] == 0.03
    assert data["vibrations"] <= 0.03 * (1 + 1e-9)
    # No built-in at damping 0.1 keeps 3 % with less smoothing: the gain is at least 1.
    assert data["max_accel_gain"] >= 1.0 - 1e-9
    assert data["max_accel"] == pytest.approx(data["max_accel_gain"] * data["reference_max_accel"])
    # Every built-in that keeps 3 % (the calibration's, and each type at its least smoothing
    # within 3 %) is at most as fast as the answer.
    kept = [c for c in data["candidates"] if c["vibrations"] <= 0.03]
    assert any(c["name"].endswith("<=3%") for c in kept)
    assert all(c["max_accel"] <= data["max_accel"] * (1 + 1e-9) for c in kept)


@pytest.mark.parametrize(
    "extra,words",
    [
        (["--firmware", "rrf"], "ambiguous"),
        (["--firmware", "grbl"], "unknown firmware"),
        (["--firmware", "kalico", "--axis", "w"], "axis"),
        (["--firmware", "kalico", "--scv", "-1"], "scv"),
        (["--firmware", "klipper", "--max-vibrations", "1.5"], "--max-vibrations 1.5"),
        (["--firmware", "klipper", "--max-vibrations", "0"], "--max-vibrations 0"),
        (
            ["--firmware", "klipper", "--max-vibrations", "0.05", "--max-smoothing", "0.1"],
            "not both",
        ),
    ],
)
def test_bad_options_are_exit_2(extra, words):
    result = runner.invoke(app, ["tune", str(DATA / "ender3_x.csv"), *extra])
    assert result.exit_code == 2 and words in result.output


def test_malformed_measurement_is_exit_2_naming_line_and_column(tmp_path):
    bad = tmp_path / "resonances_x.csv"
    bad.write_text("freq,psd_x,psd_y,psd_z,psd_xyz\n0,1,1,1,3\n1.5,1,oops,1,3\n3,1,1,1,3\n")
    out = tmp_path / "t.json"
    result = runner.invoke(app, ["tune", str(bad), "--firmware", "kalico", "--json", str(out)])
    assert result.exit_code == 2
    assert "resonances_x.csv:3: column 3" in result.output and not out.exists()
