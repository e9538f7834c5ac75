"""The command line as a newcomer meets it: real processes, real pipes, an 80-column ``COLUMNS``.

Each test runs ``python -m shapedesign`` in a new interpreter (the ``shapedesign`` script does
the same), so what is checked is what a shell shows: a closed pipe, a table written to a file,
``--help`` at 80 columns, a sweep file given to ``solve``, an export of a sampled design.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "COLUMNS": "80", "NO_COLOR": "1", "MPLBACKEND": "Agg"}
ENV.pop("FORCE_COLOR", None)
ENV.pop("TTY_COMPATIBLE", None)
COMMANDS = ("solve", "verify", "shaper", "list", "schema", "export", "sweep", "tune", "identify")


def shapedesign(*args, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """``shapedesign ARGS`` in a new process, its output read through pipes."""
    cmd = [sys.executable, "-m", "shapedesign", *map(str, args)]
    return subprocess.run(cmd, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=300)


def first_line_then_close(*args, cwd: Path) -> tuple[str, int, str]:
    """``shapedesign ARGS | head -1``: read one line, close the pipe, wait for the exit code."""
    cmd = [sys.executable, "-m", "shapedesign", *map(str, args)]
    with subprocess.Popen(
        cmd, cwd=cwd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as proc:
        line = proc.stdout.readline()
        proc.stdout.close()
        stderr = proc.stderr.read()
        code = proc.wait(timeout=300)
    return line, code, stderr


@pytest.fixture(scope="module")
def servo(tmp_path_factory) -> Path:
    """A design on a 1 ms controller grid, solved with its report piped into ``head -1``."""
    folder = tmp_path_factory.mktemp("servo")
    line, code, stderr = first_line_then_close(
        "solve", "discrete_time_servo", "--json", "servo.json", cwd=folder
    )
    assert line.startswith("problem discrete_time_servo")
    assert code == 0, stderr
    assert "Traceback" not in stderr and "wrote servo.json" in stderr
    return folder / "servo.json"


# -- item 2: a closed pipe loses nothing -------------------------------------------------------
def test_output_file_is_written_when_the_report_pipe_closes(servo):
    data = json.loads(servo.read_text())
    assert data["success"] is True and data["shaper"]["times"][-1] == pytest.approx(0.025)


def test_printing_into_a_closed_pipe_is_quiet(tmp_path):
    """``shapedesign list | head -1``: the library table, printed after the problems table has
    been read and the pipe closed, goes nowhere, silently, and the exit code stays 0."""
    line, code, stderr = first_line_then_close("list", cwd=tmp_path)
    assert line.startswith("Problems in ") and code == 0 and stderr == ""


# -- item 5: tables to a pipe keep every character ---------------------------------------------
@pytest.fixture(scope="module")
def listed(tmp_path_factory) -> str:
    """``shapedesign list`` into a pipe at ``COLUMNS=80``, from a folder with no problems/."""
    done = shapedesign("list", cwd=tmp_path_factory.mktemp("anywhere"))
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_tables_to_a_pipe_are_not_cut_at_80_columns(listed):
    text = listed
    assert "…" not in text
    rows = [ln for ln in text.splitlines() if ln.startswith("│")]
    files = {ln.split("│")[1].strip() for ln in rows}
    shipped = ROOT / "shapedesign" / "problems"
    expected = {p.name for p in shipped.glob("*.yaml")}
    expected |= {f"{p.parent.name}/{p.name}" for p in shipped.glob("*/*.yaml")}
    assert expected <= files  # each file name whole, on one row
    # Library shapers: the citation column whole (no ellipsis, no folded second row).
    assert max(len(ln) for ln in rows) > 80


# -- item 3: help a newcomer can read -------------------------------------------------------------
def help_description(text: str) -> list[list[str]]:
    """The paragraphs of a command's description (between the usage line and the first box)."""
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.strip().startswith("Usage:")) + 1
    body = []
    for ln in lines[start:]:
        if ln.lstrip().startswith("╭"):
            break
        body.append(ln.strip())
    paragraphs, current = [], []
    for ln in body:
        if ln:
            current.append(ln)
        elif current:
            paragraphs, current = [*paragraphs, current], []
    return paragraphs + ([current] if current else [])


@pytest.fixture(scope="module")
def helps() -> dict[str, str]:
    """Every command's ``--help`` as printed into a pipe at ``COLUMNS=80`` (one interpreter)."""
    code = (
        "import typer.main\nfrom shapedesign.cli import app, main\n"
        "for name in typer.main.get_command(app).commands:\n"
        "    print(name, flush=True)\n"
        "    assert main([name, '--help']) == 0\n"
        "    print('\\f', flush=True)\n"
    )
    cmd = [sys.executable, "-c", code]
    done = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    pages = [page.split("\n", 1) for page in done.stdout.split("\f\n") if page.strip()]
    return dict(pages)


def test_every_help_at_80_columns_reads_as_text(helps):
    assert set(COMMANDS) <= set(helps)
    for command, text in helps.items():
        assert f"Usage: shapedesign {command}" in text
        assert "<bool>" not in text and "<path>" not in text and "<str>" not in text, command
        assert not re.search(r"\{\w+\}", text), command  # arguments shown as {name}
        assert "``" not in text, command  # reStructuredText markup printed literally
        assert max(len(ln) for ln in text.splitlines()) <= 80, command
        for paragraph in help_description(text):
            # Filled text: only a paragraph's last line may be short (no break mid-sentence).
            assert all(len(ln) >= 50 for ln in paragraph[:-1]), (command, paragraph)


def test_help_lists_choices_and_shipped_names(helps):
    solve = " ".join(helps["solve"].split())
    assert "name of a shipped one" in solve and "crane" in solve
    export = " ".join(helps["export"].split())
    assert "linear" in export and "round" in export
    verify = " ".join(helps["verify"].split())
    fmt = verify[verify.index("--format") :]
    for name in ("json", "csv", "klipper", "kalico", "rrf-3.5", "rrf-3.6", "marlin-ft"):
        assert name in fmt, name


def test_help_format_lists_match_the_registries():
    from shapedesign.cli.app import SHAPER_FORMATS
    from shapedesign.export.files import FORMATS
    from shapedesign.firmware import TARGETS

    assert re.split(r", | or ", SHAPER_FORMATS) == [*FORMATS, *TARGETS]


def test_installed_typer_is_in_the_tested_range():
    from importlib.metadata import version

    from packaging.requirements import Requirement

    pinned = re.findall(r'^\s*"(typer[^"]*)",', (ROOT / "pyproject.toml").read_text(), re.M)
    (typer,) = [Requirement(r) for r in pinned]
    assert typer.specifier and typer.specifier.contains(version("typer"))
    assert not typer.specifier.contains("0.29.5")  # shows <bool> after every flag


# -- item 6: sweep files are found and pointed at --------------------------------------------------
def test_sweep_files_are_listed_named_and_pointed_at(tmp_path, listed):
    done = shapedesign("solve", "sweeps/crane_schedule", cwd=tmp_path)
    assert done.returncode == 2 and done.stdout == ""
    assert "crane_schedule.yaml:26: sweep:" in done.stderr
    assert "run it with shapedesign sweep sweeps/crane_schedule" in done.stderr
    (row,) = [ln for ln in listed.splitlines() if "sweeps/crane_schedule.yaml" in ln]
    assert "crane-schedule" in row and "sweep of 17 designs" in row


def test_sweep_finds_a_shipped_sweep_by_name(tmp_path):
    done = shapedesign("sweep", "crane_schedule", "--jobs", "1", "--out", "t.parquet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    import pandas as pd

    table = pd.read_parquet(tmp_path / "t.parquet")
    assert len(table) == 17 and table["success"].all()


# -- item 9: shipped names in Python, exports of a sampled design ---------------------------------
def test_python_loads_a_shipped_problem_by_the_name_the_command_line_takes():
    import shapedesign as sd

    assert sd.load_problem("crane").name == "gantry-crane-hoist"


def test_csv_of_a_sampled_design_has_no_float_noise_and_its_grid(servo):
    done = shapedesign("export", servo, "--format", "csv")
    assert done.returncode == 0, done.stderr
    assert "design's own grid, sample_time 0.001 s" in done.stderr
    text = done.stdout
    assert text.startswith("# shaper discrete-time-servo:")
    rows = [r.split(",") for r in text.splitlines() if r and not r.startswith("#")]
    assert rows[0] == ["index", "time_s", "amplitude", "sample_index"]
    for _, time_s, _, index in rows[1:]:
        assert time_s == repr(float(f"{int(index) * 0.001:.12g}"))  # 0.013, not 0.013000...01
        assert not re.search(r"0000000|9999999", time_s)
    assert [int(r[3]) for r in rows[1:]] == [0, 12, 13, 25]


def test_c_header_of_a_sampled_design_names_it_and_has_its_taps(servo, tmp_path):
    header = tmp_path / "servo.h"
    done = shapedesign("export", servo, "--format", "c", "-o", header)
    assert done.returncode == 0, done.stderr
    text = header.read_text()
    assert "Input shaper discrete-time-servo written by shapedesign" in text
    assert "(unnamed)" not in text
    assert "#define SHAPER_SAMPLE_TIME_S 0.001" in text and "#define SHAPER_N_TAPS 4" in text
    assert "0.013000000000000001" not in text and "    0.013,\n" in text
    from shapedesign.export.files import parse_c_header

    taps = parse_c_header(text, taps=True)
    data = json.loads(servo.read_text())["shaper"]
    assert taps.amplitudes.tolist() == data["amplitudes"]
    assert taps.times == pytest.approx(data["times"], abs=1e-15)


def test_c_header_without_a_grid_says_it_has_no_taps(tmp_path):
    shaper = tmp_path / "zv.json"
    shaper.write_text(json.dumps({"amplitudes": [0.5, 0.5], "times": [0.0, 0.0125]}))
    done = shapedesign("export", shaper, "--format", "c")
    assert done.returncode == 0, done.stderr
    assert "no --sample-time: the header holds the impulse times in seconds only" in done.stderr
    assert "TAP_INDICES" not in done.stdout
    from cli_helpers import assert_bad_input, run

    bad = run("export", shaper, "--format", "c", "--method", "cubic")
    assert_bad_input(bad, "--method cubic: expected linear or round")


def test_status_of_a_limited_search_is_not_called_plainly_optimal(capsys):
    """A max_impulses search below the optimum is verified but proves nothing: the status line
    says so (its message says "a local search, not a certificate")."""
    import shapedesign as sd
    from shapedesign.cli.kinds import KINDS
    from shapedesign.design import DesignResult, DesignStatus
    from shapedesign.verify.single import verify

    spec = sd.ShaperSpec(
        modes=[{"frequency": {"min": 0.95, "max": 1.05}, "tolerance": 0.05}], max_impulses=3
    )
    shaper = sd.library.zvd(1.0)
    report = verify(shaper, spec)
    assert report.passed
    message = "best shaper found with at most 3 impulses: ... (a local search, not a certificate)"
    for stats, qualified in (({"limited_candidates": 2}, True), ({}, False)):
        result = DesignResult(
            DesignStatus.OPTIMAL, shaper, report, 0.1, "clarabel", message, statistics=stats
        )
        KINDS["shaper"].report(result, spec, Path("limited.yaml"))
        status = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("status")]
        expected = "status optimal within the limits searched (verified, not proven the shortest)"
        assert status[0].startswith(expected) == qualified, status
        assert status[0].startswith("status optimal")
