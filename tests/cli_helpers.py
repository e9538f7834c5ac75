"""Helpers shared by the command-line tests: run the app in-process, write inputs, check errors."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

from typer.testing import CliRunner

from shapedesign.cli import app

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
runner = CliRunner()


def run(*args):
    """Invoke ``shapedesign ARGS...`` in-process; returns the click Result."""
    return runner.invoke(app, [str(a) for a in args])


def write(path: Path, text: str) -> Path:
    """Write dedented ``text`` to ``path`` and return the path."""
    path.write_text(textwrap.dedent(text))
    return path


def solve_files(paths, folder: Path) -> dict:
    """Solve each problem file with ``solve --json`` into ``folder``.

    Returns ``{file name: (exit code, output, JSON data or None, JSON path)}``.
    """
    solved = {}
    for path in paths:
        target = folder / f"{path.stem}.json"
        result = run("solve", path, "--json", target)
        data = json.loads(target.read_text()) if target.exists() else None
        solved[path.name] = (result.exit_code, result.output, data, target)
    return solved


def assert_bad_input(result, *words):
    """Exit 2 with exactly one ``error:`` line containing every word, and no traceback."""
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert "Traceback" not in result.output


def assert_problem_rejected(problem: Path, text: str, words, **outputs: Path):
    """Write ``text`` to ``problem`` and ``solve`` it with ``--NAME PATH`` for each output:
    exit 2 naming the file and every word, and none of the outputs written."""
    write(problem, text)
    options = [arg for name, path in outputs.items() for arg in (f"--{name}", path)]
    assert_bad_input(run("solve", problem, *options), str(problem), *words)
    assert not [path for path in outputs.values() if path.exists()]
