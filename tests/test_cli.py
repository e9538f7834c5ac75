"""The command line: exit codes, messages for bad input, JSON results, exports, atomic output."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from cli_helpers import PROBLEMS, assert_bad_input, assert_problem_rejected, run, runner, write

from shapedesign import export, firmware, library
from shapedesign.cli import app
from shapedesign.shaper import Shaper
from shapedesign.spec import ProblemError

# The undamped EI band at 5 %: EI (duration 1 s at 1 Hz) is its time-optimal shaper.
EI_BAND = """\
name: ei-band
modes:
  - frequency: {min: 0.8003, max: 1.1997}
    tolerance: 0.05
"""


# -- fast commands: no solver --------------------------------------------------------------
def test_help_and_list_load_no_solver_or_plotting(modules_loaded_by):
    code = "from shapedesign.cli import main; assert main(['list']) == 0"
    assert modules_loaded_by(code, ("cvxpy", "casadi", "matplotlib", "clarabel")) == []
    listed = run("list")
    for path in PROBLEMS.glob("*.yaml"):
        assert path.name[:12] in listed.stdout  # long names may be folded by the table
    helped = run("--help")
    assert helped.exit_code == 0
    for command in ("solve", "verify", "shaper", "sweep", "list", "schema", "export"):
        assert command in helped.stdout


def test_list_shows_library_durations_and_insensitivities():
    result = run("list")
    assert result.exit_code == 0
    rows = {ln.split()[1]: ln for ln in result.stdout.splitlines() if ln.startswith("│ ")}
    # Reference values at 1 Hz, undamped (shared/reference/closed_forms.md).
    assert "1.0000" in rows["zvd"] and "0.2871" in rows["zvd"]
    assert "1.0000" in rows["ei"] and "0.3995" in rows["ei"]
    assert "1.5000" in rows["ei2"] and "0.7245" in rows["ei2"]
    assert "2.0000" in rows["ei3"] and "0.9639" in rows["ei3"]
    assert "0.3333" in rows["um_zv"]


def test_schema_prints_and_writes(tmp_path):
    result = run("schema")
    assert result.exit_code == 0
    schema = json.loads(result.stdout)
    assert {"modes", "amplitudes", "objective", "sample_time"} <= set(schema["properties"])
    out = tmp_path / "schema.json"
    assert run("schema", "-o", out).exit_code == 0
    assert json.loads(out.read_text()) == schema
    command = json.loads(run("schema", "--kind", "command").stdout)
    assert {"plant", "distance", "u_max", "robust_derivatives"} <= set(command["properties"])
    assert_bad_input(run("schema", "--kind", "plant"), "--kind plant", "shaper, command or tune")


def test_shaper_prints_and_writes_library_shaper(tmp_path):
    out = tmp_path / "zvd.json"
    result = run("shaper", "zvd", "--frequency", 2.0, "--damping-ratio", 0.1, "--json", out)
    assert result.exit_code == 0
    assert "I(0.05) = 0.3402" in result.stdout  # ZVD, zeta = 0.1 (closed_forms.md)
    assert Shaper.from_json(out.read_text()).isclose(library.zvd(2.0, 0.1), atol=1e-15)
    ei = run("shaper", "ei", "-f", 1.0, "--tolerance", 0.05)
    assert ei.exit_code == 0 and "I(0.05) = 0.3995" in ei.stdout


def test_shaper_bad_input():
    assert_bad_input(run("shaper", "zzv", "-f", 1.0), "unknown shaper 'zzv'", "zvd")
    assert_bad_input(run("shaper", "zvd", "-f", -1.0), "shaper zvd", "frequency")
    assert_bad_input(run("shaper", "zvd", "-f", 1.0, "--tolerance", 0.05), "tolerance")
    assert_bad_input(run("shaper", "zvd", "-f", 1.0, "--damping-ratio", 1.0), "damping_ratio")
    missing = run("shaper", "zvd")
    assert missing.exit_code == 2 and "--frequency" in missing.output


# -- verify --------------------------------------------------------------------------------
def test_verify_passes_and_fails_with_exit_codes(tmp_path):
    shaper = tmp_path / "ei.json"
    shaper.write_text(export.to_json(library.ei(1.0)))
    band = write(tmp_path / "band.yaml", EI_BAND)
    ok = run("verify", shaper, band, "--json", tmp_path / "report.json")
    assert ok.exit_code == 0, ok.output
    assert "verification PASSED" in ok.stdout
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["verification"]["passed"] is True
    assert abs(report["verification"]["worst_vibration"] - 0.05) < 1e-6
    # The same EI does not cover the damping-range problem (zeta up to 0.1).
    bad = run("verify", shaper, PROBLEMS / "damping_range.yaml")
    assert bad.exit_code == 1
    assert "verification FAILED" in bad.stdout and "FAIL mode[0].vibration" in bad.stdout


@pytest.mark.parametrize("fmt", ["csv", "c"])
def test_verify_reads_export_formats(tmp_path, fmt):
    suffix = export.FORMATS[fmt].suffix
    path = tmp_path / f"ei{suffix}"
    path.write_text(export.export_shaper(library.ei(1.0), fmt))
    result = run("verify", path, write(tmp_path / "band.yaml", EI_BAND))
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize("target", ["kalico", "rrf-3.5", "rrf-3.6"])
def test_verify_reads_firmware_configs(tmp_path, target):
    path = tmp_path / f"ei{firmware.TARGETS[target].suffix}"
    path.write_text(firmware.emit(library.ei(10.0), target))
    band = write(
        tmp_path / "band.yaml", EI_BAND.replace("0.8003", "8.003").replace("1.1997", "11.997")
    )
    result = run("verify", "--firmware", target, path, band)
    assert result.exit_code == 0, result.output


def test_verify_bad_shaper_files(tmp_path):
    band = write(tmp_path / "band.yaml", EI_BAND)
    missing = tmp_path / "nope.json"
    assert_bad_input(run("verify", missing, band), str(missing), "cannot read")
    broken = write(tmp_path / "broken.json", '{"amplitudes": [0.5, 0.5],\n "times": [0, 0.5}\n')
    assert_bad_input(run("verify", broken, band), f"{broken}:2:", "malformed JSON")
    no_times = write(tmp_path / "no_times.json", '{"amplitudes": [1.0]}')
    assert_bad_input(run("verify", no_times, band), str(no_times), "field times", "missing")
    wrong = write(tmp_path / "wrong.json", '{"shaper": {"amplitudes": "x", "times": [0]}}')
    assert_bad_input(run("verify", wrong, band), "field shaper.amplitudes", "list of numbers")
    order = write(tmp_path / "order.json", '{"amplitudes": [0.5, 0.5], "times": [0, 0]}')
    assert_bad_input(run("verify", order, band), "field shaper", "strictly increasing")
    empty = write(tmp_path / "empty.json", "")
    assert_bad_input(run("verify", empty, band), str(empty), "empty")
    failed = write(tmp_path / "failed.json", '{"status": "infeasible", "shaper": null}')
    assert_bad_input(run("verify", failed, band), "no shaper", "infeasible")
    ok = tmp_path / "ok.json"
    ok.write_text(export.to_json(library.ei(1.0)))
    assert_bad_input(run("verify", ok), "no problem given")


# -- bad problem files (exit 2 before any design) -------------------------------------------
BAD_PROBLEMS = [
    # (file text, words the one message must contain)
    ("modes:\n  - frequency: 1.0\n\ttolerance: 0.05\n", [":3: malformed YAML", "cannot start"]),
    ("modes:\n  - frequency: 1.0\n    tolerence: 0.05\n", [":3: modes.0.tolerence", "unknown key"]),
    ("modes:\n  - frequency: fast\n    tolerance: 0.05\n", [":2: modes.0.frequency", "number"]),
    ("modes:\n  - frequency: 1.0\n    tolerance: 1.5\n", [":3: modes.0.tolerance", "less than 1"]),
    (
        "modes:\n  - frequency: {min: 1.2, max: 0.8}\n    tolerance: 0.05\n",
        [":2: modes.0.frequency", "must not exceed"],
    ),
    ("modes:\n  - tolerance: 0.05\n", ["modes.0.frequency", "missing"]),
    ("", ["problem file is empty"]),
    (
        "objective: min-weighted-vibration\nmax_duration: 0.02\nspectrum: {file: none.csv}\n",
        [":3: spectrum.file", "cannot read spectrum file"],
    ),
    (
        "objective: min-weighted-vibration\nmax_duration: 0.02\nspectrum: {file: empty.csv}\n",
        [":3: spectrum.file", "no data rows"],
    ),
    (
        "objective: min-weighted-vibration\nmax_duration: 0.02\n"
        "spectrum: {file: spectrum.csv, column: psd_q}\n",
        [":3: spectrum.column", "no column 'psd_q'"],
    ),
]


@pytest.mark.parametrize("text, words", BAD_PROBLEMS, ids=[w[0] for _, w in BAD_PROBLEMS])
def test_solve_bad_problem_exits_2_naming_file_field_line(tmp_path, text, words):
    (tmp_path / "empty.csv").write_text("freq,psd_x\n")
    (tmp_path / "spectrum.csv").write_text("freq,psd_x\n10,1\n20,2\n")
    assert_problem_rejected(tmp_path / "problem.yaml", text, words, json=tmp_path / "result.json")


def test_solve_missing_file_and_bad_outputs(tmp_path):
    missing = tmp_path / "missing.yaml"
    assert_bad_input(run("solve", missing), str(missing), "cannot read problem file")
    problem = write(tmp_path / "band.yaml", EI_BAND)
    nodir = tmp_path / "nodir" / "out.png"
    out = tmp_path / "out.json"
    assert_bad_input(
        run("solve", problem, "--json", out, "--plot", nodir), "--plot", "does not exist"
    )
    assert not out.exists()  # checked before any work, so nothing was written
    assert_bad_input(run("solve", problem, "--json", tmp_path), "--json", "is a directory")


def test_debug_shows_the_exception(tmp_path):
    problem = write(tmp_path / "p.yaml", "modes:\n  - frequency: 1.0\n    tolerence: 0.05\n")
    result = runner.invoke(app, ["solve", str(problem), "--debug"])
    assert isinstance(result.exception, ProblemError)
    assert result.exception.field == "modes.0.tolerence" and result.exception.line == 3


# -- export --------------------------------------------------------------------------------
def test_export_command_formats_round_trip(tmp_path):
    src = tmp_path / "zv.json"
    s = library.zv(50.0 / np.sqrt(0.99), 0.1)  # half a damped period of 10 ms: Marlin's clock
    src.write_text(export.to_json(s))
    for fmt in ("json", "csv", "c"):
        result = run("export", src, "--format", fmt)
        assert result.exit_code == 0, result.output
        assert export.parse_shaper(result.stdout, fmt).isclose(s, atol=1e-11)
    for target in firmware.TARGETS:  # every firmware carries a damped ZV (Klipper by name)
        result = run("export", src, "--format", target, "--axis", "y")
        assert result.exit_code == 0, result.output
        executed = firmware.parse(result.stdout, target, axis="y")
        assert np.allclose(executed.amplitudes, s.amplitudes, atol=1e-6)
        assert np.max(np.abs(executed.times - s.times)) <= firmware.TARGETS[target].time_tolerance(
            s
        )
    header = tmp_path / "zv.h"
    assert run("export", src, "--format", "c", "--sample-time", 0.001, "-o", header).exit_code == 0
    taps = export.parse_c_header(header.read_text(), taps=True)
    assert taps.is_aligned(0.001) and taps.isclose(s.discretize(0.001), atol=1e-15)


def test_export_refuses_what_the_firmware_cannot_load(tmp_path):
    six = tmp_path / "zvdddd.json"
    six.write_text(export.to_json(library.zvdn(4, 40.0, 0.1)))
    out = tmp_path / "shaper.g"
    refused = run("export", six, "--format", "rrf-3.6", "-o", out)
    assert refused.exit_code == 1 and refused.stdout == ""
    assert "6 impulses, at most 5" in refused.stderr and "no firmware target" in refused.stderr
    assert not out.exists()
    ei = tmp_path / "ei.json"
    ei.write_text(export.to_json(library.ei(40.0, 0.1)))
    named_only = run("export", ei, "--format", "marlin-ft")
    assert named_only.exit_code == 1 and "only its named shapers" in named_only.stderr
    unnormalised = tmp_path / "half.json"
    unnormalised.write_text(Shaper([0.5, 0.2], [0.0, 0.01]).to_json())
    assert "sum to 0.7" in run("export", unnormalised, "--format", "rrf-3.6").stderr


def test_export_bad_input(tmp_path):
    src = tmp_path / "zv.json"
    src.write_text(export.to_json(library.zv(40.0)))
    assert_bad_input(run("export", src, "--format", "yaml"), "--format yaml", "rrf-3.6")
    assert_bad_input(run("export", src, "--format", "rrf"), "--format rrf", "rrf-3.5 or rrf-3.6")
    assert_bad_input(
        run("export", src, "--format", "rrf-3.6", "--sample-time", 0.001), "--sample-time"
    )
    assert_bad_input(run("export", src, "--format", "c", "--sample-time", -1), "--sample-time -1")
    assert_bad_input(run("export", src, "--format", "kalico", "--axis", "q"), "--axis q")
    out = tmp_path / "x.g"
    assert_bad_input(
        run("export", src, "--format", "c", "--method", "cubic", "--sample-time", 0.3, "-o", out),
        "method",
    )
    assert not out.exists()


# -- sweep argument checks (no design needed) -------------------------------------------------
def test_sweep_bad_arguments(tmp_path):
    problem = write(tmp_path / "band.yaml", EI_BAND)
    assert_bad_input(run("sweep", problem), "exactly one of", "--insensitivity")
    both = run("sweep", problem, "--insensitivity", "0.1:0.5:3", "--tolerance", "0.01:0.1:3")
    assert_bad_input(both, "exactly one of")
    assert_bad_input(
        run("sweep", problem, "--insensitivity", "0.1-0.5"),
        "--insensitivity 0.1-0.5",
        "START:STOP:COUNT",
    )
    assert_bad_input(run("sweep", problem, "--insensitivity", "0.1:0.5:0"), "START:STOP:COUNT")
    assert_bad_input(run("sweep", problem, "--tolerance", "0.05", "--jobs", 0), "--jobs 0")
    assert_bad_input(
        run("sweep", problem, "--insensitivity", "0.5,2.5"), "insensitivity must lie in (0, 2)"
    )
    assert_bad_input(
        run("sweep", problem, "--tolerance", "0.05,1.5"), "tolerance = 1.5", "modes.0.tolerance"
    )


def test_shaped_json_values_are_plain_numbers(tmp_path):
    # allow_nan=False in the writer: a JSON result never holds NaN or Infinity.
    src = tmp_path / "ei.json"
    src.write_text(export.to_json(library.ei(1.0)))
    out = tmp_path / "r.json"
    run("verify", src, write(tmp_path / "band.yaml", EI_BAND), "--json", out)
    text = out.read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)
    assert np.isclose(data["duration"], 1.0)


# -- solve: infeasible, backends, plots, atomic outputs ---------------------------------------
TOO_TIGHT = """\
name: too-tight
modes:
  - frequency: {min: 0.5, max: 1.5}
    tolerance: 0.01
max_duration: 0.5
"""


def test_infeasible_problem_exits_1_with_status_in_json(tmp_path):
    problem = write(tmp_path / "tight.yaml", TOO_TIGHT)
    out = tmp_path / "tight.json"
    result = run("solve", problem, "--json", out)
    assert result.exit_code == 1, result.output
    assert "status infeasible" in result.stdout
    data = json.loads(out.read_text())
    assert data["status"] == "infeasible" and data["success"] is False
    assert "0.5 s" in data["message"]  # says what was asked and what was reachable
    if data["verification"] is not None:
        assert data["verification"]["passed"] is False


def test_solve_table_shows_six_digits_and_vibration_in_percent(tmp_path):
    problem = write(tmp_path / "band.yaml", EI_BAND)
    out = tmp_path / "band.json"
    result = run("solve", problem, "--json", out)
    assert result.exit_code == 0, result.output
    shaper = json.loads(out.read_text())["shaper"]
    rows = [ln for ln in result.stdout.splitlines() if ln.count("│") >= 4]
    cells = [[c.strip() for c in ln.split("│")[1:-1]] for ln in rows]
    impulses = [c for c in cells if c[0].isdigit() and len(c) == 4]
    assert len(impulses) == len(shaper["amplitudes"])
    for (_, t, a, _), t_full, a_full in zip(
        impulses, shaper["times"], shaper["amplitudes"], strict=True
    ):
        assert t == f"{t_full:.6g}" and a == f"{a_full:.6g}"  # JSON keeps full precision
        assert len(a.lstrip("-0.").replace(".", "")) <= 6
    worst = re.search(r"worst vibration (\d+\.\d\d) % \(tolerance 5 %\)", result.stdout)
    assert worst is not None, result.stdout
    assert float(worst.group(1)) <= 5.0 + 1e-6
    assert "V <= 5 %" in result.stdout


def test_backend_option(tmp_path):
    problem = write(tmp_path / "band.yaml", EI_BAND)
    out = tmp_path / "cvxpy.json"
    result = run("solve", problem, "--backend", "cvxpy", "--json", out)
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["backend"] == "cvxpy"
    assert data["duration"] == pytest.approx(1.0, rel=1e-3)  # EI's duration at 1 Hz
    assert_bad_input(run("solve", problem, "--backend", "gurobi"), "--backend gurobi", "clarabel")


def test_solve_plot_is_a_png_and_a_failed_plot_leaves_no_files(tmp_path, monkeypatch):
    problem = write(tmp_path / "band.yaml", EI_BAND)
    png, out = tmp_path / "band.png", tmp_path / "band.json"
    result = run("solve", problem, "--plot", png, "--json", out)
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(out.read_text())["success"] is True
    png.unlink()
    out.unlink()

    from shapedesign.cli.kinds import KINDS

    def broken(result, spec):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(KINDS["shaper"], "figure", broken)
    failed = run("solve", problem, "--plot", png, "--json", out)
    assert failed.exit_code == 3
    assert "internal error: RuntimeError: figure failed" in failed.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["band.yaml"]


def test_command_problem_bad_input(tmp_path):
    base = "kind: command\nplant: {type: two_mass, m1: 1, m2: 1, k: 1}\ndistance: 1\nu_max: 1\n"
    cases = [
        (base.replace("command", "comand"), [":1: kind", "'command' or 'tune'"]),
        (base.replace("two_mass", "three_mass"), [":2: plant", "two_mass, spring_mass or crane"]),
        (base.replace("k: 1", "k: -1"), [":2: plant.k", "greater than 0"]),
        (base.replace("u_max: 1\n", ""), ["u_max", "required field is missing"]),
        (base + "robust: 1\n", [":5: robust", "unknown key"]),
    ]
    for k, (text, words) in enumerate(cases):
        problem = write(tmp_path / f"c{k}.yaml", text)
        assert_bad_input(run("solve", problem), str(problem), *words)
    problem = write(tmp_path / "ok.yaml", base)
    # --backend applies to kind: command too (its grid LPs); an unknown name is bad input.
    assert_bad_input(run("solve", problem, "--backend", "gurobi"), "--backend gurobi", "highs")
    # verify and sweep take shaper problems only.
    shaper = tmp_path / "ei.json"
    shaper.write_text(export.to_json(library.ei(1.0)))
    assert_bad_input(run("verify", shaper, problem), str(problem), "kind")


def test_infeasible_command_exits_1(tmp_path):
    problem = write(
        tmp_path / "slow.yaml",
        "kind: command\nplant: {type: two_mass, m1: 1, m2: 1, k: 1}\n"
        "distance: 1\nu_max: 1\nmax_final_time: 2.0\n",
    )
    out = tmp_path / "slow.json"
    result = run("solve", problem, "--json", out)
    assert result.exit_code == 1, result.output
    data = json.loads(out.read_text())
    assert data["status"] == "infeasible" and data["success"] is False
    assert data["final_time"] is None  # NaN in the result, null in JSON


def test_blas_threads_limited_through_the_libraries_own_calls(monkeypatch):
    import ctypes
    import sys as _sys

    from shapedesign.core.blas import limit_blas_threads

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    if not _sys.platform.startswith("linux"):
        assert limit_blas_threads(1) == []
        return
    changed = limit_blas_threads(1)
    assert changed, "numpy's bundled OpenBLAS is loaded and found"
    for path in changed:
        lib = ctypes.CDLL(path)
        getter = next(
            getattr(lib, n)
            for n in (
                "scipy_openblas_get_num_threads64_",
                "scipy_openblas_get_num_threads",
                "openblas_get_num_threads64_",
                "openblas_get_num_threads",
            )
            if hasattr(lib, n)
        )
        assert getter() == 1
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    assert limit_blas_threads(1) == []  # the user's choice wins
