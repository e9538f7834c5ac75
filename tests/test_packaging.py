"""The package as users install it: a wheel built offline, installed into a fresh virtualenv.

The wheel must carry the problem files and their data (``shapedesign list`` and ``shapedesign
solve crane`` from any directory), the typing marker and the licence. Nothing here touches the
network: the build uses the installed setuptools (``--no-isolation``) and the install takes the
dependencies from the environment the suite runs in (``--system-site-packages``,
``--no-deps --no-index``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytest.importorskip("build")


def clean_env() -> dict[str, str]:
    """The environment without PYTHONPATH, which would import the checkout, not the wheel."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SHAPEDESIGN_PROBLEMS")}
    env["MPLBACKEND"] = "Agg"
    env["COLUMNS"] = "200"  # rich folds long table cells at 80
    return env


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """Build the wheel from a copy of the sources (the checkout stays free of build output)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    shutil.copytree(ROOT / "shapedesign", src / "shapedesign", ignore=ignore)
    out = tmp_path_factory.mktemp("dist")
    cmd = [sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(out), "."]
    done = subprocess.run(cmd, cwd=src, capture_output=True, text=True, env=clean_env())
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    (path,) = out.glob("shapedesign-*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    """A fresh virtualenv with the wheel installed; returns its bin directory."""
    env_dir = tmp_path_factory.mktemp("venv")
    venv.EnvBuilder(system_site_packages=True, with_pip=False).create(env_dir)
    bindir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / "python"
    # --ignore-installed: the environment may hold an editable install of the checkout.
    cmd = [str(python), "-m", "pip", "install", "--no-deps", "--no-index", "--ignore-installed"]
    done = subprocess.run([*cmd, str(wheel)], capture_output=True, text=True, env=clean_env())
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return bindir


def test_wheel_carries_problems_data_typing_marker_and_licence(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    package = ROOT / "shapedesign"
    shipped = [p for p in (package / "problems").rglob("*") if p.is_file()]
    expected = {p.relative_to(ROOT).as_posix() for p in shipped if "__pycache__" not in p.parts}
    assert "shapedesign/problems/crane.yaml" in expected
    assert expected <= names, sorted(expected - names)
    assert "shapedesign/py.typed" in names
    assert any(n.endswith(".dist-info/LICENSE") for n in names)


def test_installed_wheel_lists_and_solves_shipped_problems_from_anywhere(installed, tmp_path):
    run_dir = tmp_path / "elsewhere"
    run_dir.mkdir()

    def shapedesign(*args):
        exe = installed / "shapedesign"
        return subprocess.run(
            [str(exe), *args], cwd=run_dir, capture_output=True, text=True, env=clean_env()
        )

    where = subprocess.run(
        [str(installed / "python"), "-c", "import shapedesign; print(shapedesign.__file__)"],
        cwd=run_dir,
        capture_output=True,
        text=True,
        env=clean_env(),
    )
    assert Path(where.stdout.strip()).is_relative_to(installed.parent), where.stdout

    listed = shapedesign("list")
    assert listed.returncode == 0, listed.stderr
    assert "INVALID" not in listed.stdout  # every shipped problem (and its data) loads
    for name in ("crane.yaml", "printer_axis_spectrum", "crane_move.yaml"):
        assert name in listed.stdout

    solved = shapedesign("solve", "crane", "--json", "crane.json")
    assert solved.returncode == 0, solved.stdout + solved.stderr
    assert "verification PASSED" in solved.stdout
    assert (run_dir / "crane.json").is_file()

    # A path still works, and a name that is neither a file nor a shipped problem is bad input.
    mine = shutil.copy2(ROOT / "problems" / "crane.yaml", run_dir / "my_crane.yaml")
    assert shapedesign("solve", str(mine)).returncode == 0
    missing = shapedesign("solve", "no_such_problem")
    assert missing.returncode == 2 and "no_such_problem" in missing.stderr


def test_checkout_problems_folder_is_the_shipped_one():
    from shapedesign import problems

    assert (ROOT / "problems").resolve() == problems.FOLDER
    assert problems.find("crane") == problems.FOLDER / "crane.yaml"
    assert problems.find("crane.yaml") == problems.find("crane")
    assert problems.find("crane_move") == problems.FOLDER / "commands" / "crane_move.yaml"
    assert problems.find("commands/crane_move") == problems.find("crane_move")
    for bad in ("", "no_such", "../pyproject", "/etc/passwd"):
        assert problems.find(bad) is None
    assert "crane" in problems.names() and "commands/crane_move" in problems.names()


def test_public_api_type_checks_in_user_code(tmp_path):
    """mypy accepts typical user code against the package's hints (py.typed ships them)."""
    pytest.importorskip("mypy")
    env = {**clean_env(), "MYPYPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "mypy", "--ignore-missing-imports", "--follow-imports=silent"]
    cmd += ["--cache-dir", str(tmp_path / "cache"), str(ROOT / "tests" / "typing_usage.py")]
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stdout + done.stderr
    # The check has teeth: a wrong type in the same code is reported.
    bad = tmp_path / "bad_usage.py"
    bad.write_text((ROOT / "tests" / "typing_usage.py").read_text() + "\nwrong: str = s.duration\n")
    cmd[-1] = str(bad)
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=env)
    assert done.returncode == 1 and 'variable has type "str"' in done.stdout, done.stdout
