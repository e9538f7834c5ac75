"""Acceptance checks of issue 4 (the command line) beyond tests/test_cli.py.

Each test exercises the installed CLI end to end and compares what it prints or writes against
numbers computed here independently (closed forms, ``residual_vibration`` on dense grids):
shapers typed in by hand from firmware documentation, input that is not text, writes that fail
half-way, a sweep checked point by point, and the problem-file schema used as a validator.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_helpers import PROBLEMS, assert_bad_input, assert_problem_rejected, run, write

import shapedesign as sd
from shapedesign import library
from shapedesign.shaper import Shaper


def dense_worst(shaper, f_lo, f_hi, zeta, n=20001):
    f = np.linspace(f_lo, f_hi, n)
    return float(np.max(sd.residual_vibration(shaper, f, zeta)))


# -- a firmware shaper typed in by hand ------------------------------------------------------
# RepRapFirmware's ZVD at 40 Hz, damping 0.1, as a user would copy it from a printout with four
# decimals: H are the running sums 1/j and (1 + 2K)/j with j = (1 + K)^2, T the half damped
# periods 0.5 / (f sqrt(1 - zeta^2)) (Singer & Seering 1990; RRF AxisShaper.cpp).
K40 = math.exp(-0.1 * math.pi / math.sqrt(0.99))
RRF_TYPED = 'M593 P"custom" H0.3344:0.8222 T0.012563:0.012563 ; ZVD, 40 Hz, zeta 0.1\n'
PRINTER = """\
name: printer-x
modes:
  - frequency: {{min: {lo}, max: {hi}}}
    damping_ratio: 0.1
    tolerance: 0.05
"""


def test_typed_numbers_are_the_rrf_zvd():
    # The four-decimal numbers above really are the ZVD of K = exp(-zeta pi / sqrt(1 - zeta^2)).
    j = (1 + K40) ** 2
    assert abs(1 / j - 0.3344) < 5e-5 and abs((1 + 2 * K40) / j - 0.8222) < 5e-5
    assert abs(0.5 / (40 * math.sqrt(0.99)) - 0.012563) < 5e-7


def test_verify_a_hand_typed_rrf_shaper(tmp_path):
    typed = tmp_path / "zvd40.g"
    typed.write_text(RRF_TYPED)
    # RepRapFirmware reads H and T as 32-bit floats: the running sums and intervals it executes.
    h1, h2, dt = (float(np.float32(x)) for x in (0.3344, 0.8222, 0.012563))
    expected = Shaper([h1, h2 - h1, 1 - h2], [0.0, dt, 2 * dt])
    narrow = write(tmp_path / "narrow.yaml", PRINTER.format(lo=36, hi=44))
    report = tmp_path / "narrow.json"
    # Running sums and intervals: what RepRapFirmware 3.5 reads (3.6 reads another shaper).
    ok = run("verify", "--firmware", "rrf-3.5", typed, narrow, "--json", report)
    assert ok.exit_code == 0, ok.output
    assert "verification PASSED" in ok.stdout
    data = json.loads(report.read_text())
    assert Shaper.from_dict(data["shaper"]).isclose(expected, atol=1e-12)
    # Worst V over the band, recomputed here on a dense grid: ZVD's +-14 % band holds +-10 %.
    worst = dense_worst(expected, 36.0, 44.0, 0.1)
    assert 0.01 < worst < 0.05
    assert data["verification"]["worst_vibration"] == pytest.approx(worst, rel=1e-4)
    # The same shaper cannot hold a +-25 % band: exit 1, and the report says where it fails.
    wide = write(tmp_path / "wide.yaml", PRINTER.format(lo=30, hi=50))
    bad = run("verify", "--firmware", "rrf-3.5", typed, wide, "--json", report)
    assert bad.exit_code == 1, bad.output
    assert "verification FAILED" in bad.stdout and "worst at f = 30 Hz" in bad.stdout
    data = json.loads(report.read_text())
    assert data["verification"]["passed"] is False
    assert data["verification"]["worst_vibration"] == pytest.approx(
        dense_worst(expected, 30.0, 50.0, 0.1), rel=1e-4
    )


def test_verify_hand_typed_klipper_and_json_shapers(tmp_path):
    # Klipper's shaper_defs writes ZV as A = [1, K], T = [0, T_d / 2], normalised when it runs.
    k = math.exp(-0.1 * math.pi / math.sqrt(0.99))
    half = 0.5 / (45.0 * math.sqrt(0.99))
    cfg = write(
        tmp_path / "printer.cfg",
        "[input_shaper]\nshaper_type_x: custom\n"
        f"shaper_a_x: 1, {k:.4f}\nshaper_t_x: 0, {half:.6f}\n",
    )
    band = write(tmp_path / "zv45.yaml", PRINTER.format(lo=44, hi=46))
    result = run("verify", cfg, band, "--json", tmp_path / "zv.json")
    assert result.exit_code == 0, result.output
    got = Shaper.from_dict(json.loads((tmp_path / "zv.json").read_text())["shaper"])
    assert got.isclose(library.zv(45.0, 0.1), atol=1e-4)  # four typed decimals
    # A plain JSON list typed from a datasheet: undamped ZVD at 40 Hz, checked on +-10 %.
    typed = write(
        tmp_path / "zvd.json", '{"amplitudes": [0.25, 0.5, 0.25], "times": [0, 0.0125, 0.025]}'
    )
    undamped = write(
        tmp_path / "u.yaml", "modes:\n  - frequency: {min: 36, max: 44}\n    tolerance: 0.05\n"
    )
    assert run("verify", typed, undamped).exit_code == 0
    # ZVD's undamped band is 0.85643-1.14357 of 40 Hz (closed_forms.md): 34.2 Hz is outside.
    outside = write(
        tmp_path / "o.yaml", "modes:\n  - frequency: {min: 34.2, max: 40}\n    tolerance: 0.05\n"
    )
    assert run("verify", typed, outside).exit_code == 1


# -- bad input: one message naming file, field and line; never a traceback -------------------
def test_input_that_is_not_text_exits_2(tmp_path):
    problem = tmp_path / "binary.yaml"
    problem.write_bytes(b"modes:\n  - frequency: 1.0 \xff\xfe\n")
    assert_bad_input(run("solve", problem), str(problem), "cannot read problem file", "UTF-8")
    shaper = tmp_path / "binary.json"
    shaper.write_bytes(b"\xff\xfe{}")
    band = write(tmp_path / "band.yaml", "modes:\n  - frequency: 1.0\n    tolerance: 0.05\n")
    assert_bad_input(run("verify", shaper, band), str(shaper), "cannot read shaper file")
    (tmp_path / "psd.csv").write_bytes(b"\x89PNG\r\n\x1a\n\xff\x00\x01")
    spectral = write(
        tmp_path / "spectral.yaml",
        "objective: min-weighted-vibration\nmax_duration: 0.02\n"
        "spectrum: {file: psd.csv, column: psd_x}\n",
    )
    out = tmp_path / "r.json"
    result = run("solve", spectral, "--json", out)
    assert_bad_input(result, f"{spectral}:3: spectrum.file", "cannot read spectrum file", "psd.csv")
    assert not out.exists()


def test_verify_of_a_command_result_says_it_is_not_a_shaper(tmp_path):
    move = tmp_path / "move.yaml"
    move.write_text(
        "kind: command\nplant: {type: spring_mass, frequency: 1.0}\ndistance: 0.1\nu_max: 1\n"
    )
    out = tmp_path / "move.json"
    assert run("solve", move, "--json", out).exit_code == 0
    assert_bad_input(run("verify", out, move), str(out), "kind: command", "not a shaper")


BAD_TOP_LEVEL = [
    # (problem text, words of the one message)
    ("modes:\n  - frequency: 1.0\n    tolerance: 0.05\nsample_time: fast\n", [":4: sample_time"]),
    (
        "modes:\n  - frequency: 1.0\n    damping_ratio: 1.2\n    tolerance: 0.05\n",
        [":3: modes.0.damping_ratio", "less than 1"],
    ),
    (
        "modes:\n  - frequency: 1.0\n    tolerance: 0.05\nmultimode: parallel\n",
        [":4: multimode", "concurrent", "convolved"],
    ),
    (
        "modes:\n  - frequency: 1.0\n    tolerance: 0.05\nsolver: {backend: clarabel, tol: 1}\n",
        [":4: solver.tol", "unknown key"],
    ),
    ("- 1\n- 2\n", ["expected a mapping"]),
    ("modes: [\n", ["malformed YAML"]),
    (
        "objective: min-weighted-vibration\nmax_duration: 0.02\n"
        "spectrum: {file: rows.csv, column: psd_x}\n",
        [":3: spectrum.file", "row 3", "expected numbers"],
    ),
    (
        "objective: min-weighted-vibration\nmax_duration: 0.02\n"
        "spectrum: {file: negative.csv, column: psd_x}\n",
        [":3: spectrum.file", "greater than or equal to 0"],
    ),
]


@pytest.mark.parametrize("text, words", BAD_TOP_LEVEL, ids=[w[0] for _, w in BAD_TOP_LEVEL])
def test_more_bad_problems_exit_2(tmp_path, text, words):
    (tmp_path / "rows.csv").write_text("freq,psd_x\n10,1\n20,abc\n")
    (tmp_path / "negative.csv").write_text("freq,psd_x\n10,1\n20,-3\n")
    outputs = {"json": tmp_path / "r.json", "plot": tmp_path / "r.png"}
    assert_problem_rejected(tmp_path / "p.yaml", text, words, **outputs)


# -- atomic output: a write that fails half-way leaves nothing --------------------------------
EI_BAND = "modes:\n  - frequency: {min: 0.8003, max: 1.1997}\n    tolerance: 0.05\n"


def test_png_write_failing_half_way_leaves_no_file(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    def half_then_fail(self, fname, *args, **kwargs):
        Path(fname).write_bytes(b"\x89PNG\r\n\x1a\n partial")
        raise OSError(28, "No space left on device")

    problem = write(tmp_path / "band.yaml", EI_BAND)
    png = tmp_path / "band.png"
    png.write_bytes(b"old figure")
    monkeypatch.setattr(Figure, "savefig", half_then_fail)
    result = run("solve", problem, "--plot", png)
    assert result.exit_code != 0
    assert png.read_bytes() == b"old figure"  # the old file is untouched...
    assert sorted(p.name for p in tmp_path.iterdir()) == ["band.png", "band.yaml"]  # ...no temp


def test_json_write_failing_half_way_leaves_no_file(tmp_path, monkeypatch):
    real = Path.write_text

    def half_then_fail(self, text, *args, **kwargs):
        if self.name.startswith(".r.json."):
            real(self, text[: len(text) // 2], *args, **kwargs)
            raise OSError(28, "No space left on device")
        return real(self, text, *args, **kwargs)

    problem = write(tmp_path / "band.yaml", EI_BAND)
    out = tmp_path / "r.json"
    monkeypatch.setattr(Path, "write_text", half_then_fail)
    result = run("solve", problem, "--json", out)
    assert result.exit_code != 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["band.yaml"]
    monkeypatch.undo()
    # And without the fault the same run writes a complete file through the same path.
    assert run("solve", problem, "--json", out).exit_code == 0
    data = json.loads(out.read_text())
    assert data["success"] is True and data["duration"] == pytest.approx(1.0, rel=1e-3)


# -- shapedesign shaper NAME --frequency ---------------------------------------------------
@pytest.mark.parametrize(
    "args, reference",
    [
        (["zv", "-f", 2.0], Shaper([0.5, 0.5], [0.0, 0.25])),
        (["zvd", "--frequency", 4.0], Shaper([0.25, 0.5, 0.25], [0.0, 0.125, 0.25])),
        (["um_zv", "-f", 0.5], Shaper([1.0, -1.0, 1.0], [0.0, 1 / 3, 2 / 3])),
        (["sna", "-f", 1.0, "--negative", 0.5], library.sna(1.0, negative=0.5)),
    ],
)
def test_shaper_command_writes_the_closed_form(tmp_path, args, reference):
    out = tmp_path / "s.json"
    result = run("shaper", *args, "--json", out)
    assert result.exit_code == 0, result.output
    written = Shaper.from_json(out.read_text())
    assert written.isclose(reference, atol=1e-12)
    f = float(args[2])
    assert f"duration {reference.duration:.6g} s" in result.stdout
    assert float(sd.residual_vibration(written, f)) < 1e-12


# -- sweep: more insensitivity never costs less duration ------------------------------------
def test_sweep_json_is_monotone_point_by_point(tmp_path):
    problem = write(
        tmp_path / "band.yaml", "modes:\n  - frequency: {min: 1.8, max: 2.2}\n    tolerance: 0.05\n"
    )
    out = tmp_path / "sweep.json"
    result = run("sweep", problem, "--insensitivity", "0.1:0.9:5", "--jobs", 2, "--json", out)
    assert result.exit_code == 0, result.output
    points = json.loads(out.read_text())["points"]
    assert [p["value"] for p in points] == pytest.approx([0.1, 0.3, 0.5, 0.7, 0.9])
    durations = np.array([p["duration"] for p in points])
    assert np.all(np.diff(durations) > 0)  # strictly longer for every wider band here
    for p in points:
        s = Shaper.from_dict(p["shaper"])
        assert s.duration == pytest.approx(p["duration"], rel=1e-12)
        lo, hi = 2.0 * (1 - p["value"] / 2), 2.0 * (1 + p["value"] / 2)
        assert dense_worst(s, lo, hi, 0.0) <= 0.05 * (1 + 1e-4)  # the band really is held
    # Closed-form anchors at 2 Hz: the 0.3995 band is EI's (T = 0.5 s) and nothing shorter
    # than ZV (T/2) holds any band; the 0.9 band needs more than two-hump EI's 0.7245 (0.75 s).
    assert 0.25 < durations[0] < 0.5
    assert durations[-1] > 0.75


# -- schema and list -------------------------------------------------------------------------
def test_schema_validates_every_shipped_problem_and_rejects_a_bad_one(tmp_path):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(run("schema").stdout)
    command_schema = json.loads(run("schema", "--kind", "command").stdout)
    for path in sorted(PROBLEMS.glob("*.yaml")):
        jsonschema.validate(yaml.safe_load(path.read_text()), schema)
    for path in sorted((PROBLEMS / "commands").glob("*.yaml")):
        jsonschema.validate(yaml.safe_load(path.read_text()), command_schema)
    bad = {"modes": [{"frequency": 1.0, "tolerence": 0.05}]}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"modes": [{"frequency": "fast"}]}, schema)


def test_list_names_every_problem_file_and_library_shaper():
    result = run("list")
    assert result.exit_code == 0
    text = result.stdout
    for path in sorted(PROBLEMS.glob("*.yaml")):
        assert sd.load_problem(path).name[:10] in text
    assert "INVALID" not in text
    for name in library.SHAPERS:
        assert f"│ {name} " in text


# -- the installed console script: real process exit codes 0 / 1 / 2 --------------------------
def test_console_script_exit_codes(tmp_path):
    import shutil
    import subprocess
    import sys

    exe = shutil.which("shapedesign")
    cmd = [exe] if exe else [sys.executable, "-m", "shapedesign.cli"]
    ei = tmp_path / "ei.json"
    ei.write_text(library.ei(1.0).to_json())
    band = write(tmp_path / "band.yaml", EI_BAND)
    damped = PROBLEMS / "damping_range.yaml"
    typo = write(tmp_path / "typo.yaml", "modes:\n  - frequency: 1.0\n    tolerence: 0.05\n")

    def code(*args):
        done = subprocess.run([*cmd, *map(str, args)], capture_output=True, text=True)
        assert "Traceback" not in done.stderr, done.stderr
        return done.returncode, done.stderr

    assert code("verify", ei, band)[0] == 0
    assert code("verify", ei, damped)[0] == 1  # EI does not hold zeta up to 0.1
    rc, stderr = code("solve", typo)
    assert rc == 2 and f"{typo}:3: modes.0.tolerence" in stderr
