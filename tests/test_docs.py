"""The documentation site builds strictly: a broken reference or docstring fails the suite.

``mkdocs build --strict`` turns every warning (an unresolved cross-reference, a docstring
section griffe cannot parse, a link to a missing page) into a failure. The generated pages
(YAML reference from the JSON Schema, command-line help, one API page per public module, the
notebooks) must all be there.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytest.importorskip("mkdocs")
pytest.importorskip("mkdocstrings")


def mkdocs_build(config: Path, site: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)]
    return subprocess.run(cmd, cwd=config.parent, env=env, capture_output=True, text=True)


def load_hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "_hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def text_of(page: Path) -> str:
    return page.read_text(encoding="utf-8")


def test_site_builds_strictly_with_every_generated_page(tmp_path):
    site = tmp_path / "site"
    done = mkdocs_build(ROOT / "mkdocs.yml", site)
    assert done.returncode == 0, done.stderr[-4000:]
    hooks = load_hooks()

    # The YAML reference is generated from the schema: every field of a problem is on it.
    from shapedesign.spec import problem_schema

    yaml_page = text_of(site / "reference" / "yaml" / "index.html")
    schema = problem_schema()
    for model in [schema, *schema["$defs"].values()]:
        for key in model.get("properties", {}):
            assert f"<code>{key}</code>" in yaml_page, key
    assert "Command problems" in yaml_page

    cli_page = text_of(site / "reference" / "cli" / "index.html")
    for command in ("solve", "verify", "list", "schema", "export", "sweep"):
        assert f"shapedesign {command}" in cli_page

    for module in hooks.public_modules():
        page = site / "reference" / "api" / module / "index.html"
        assert page.is_file(), module
    plants = text_of(site / "reference" / "api" / "shapedesign.plants" / "index.html")
    assert "modes_from" in plants and ":func:" not in plants  # Sphinx roles shown as code

    for notebook in hooks.notebooks():
        page = site / "notebooks" / Path(notebook).stem / "index.html"
        assert page.is_file(), notebook
    assert "09_from_a_model.ipynb" in hooks.notebooks()
    # Nothing written into the checkout (no notebook cache).
    assert not (ROOT / ".cache").exists()


def test_broken_reference_fails_the_strict_build(tmp_path):
    """The same plugins on a one-page site: a reference to a missing name is a failure."""
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "index.md").write_text(
        "# Broken\n\nSee [the shaper][shapedesign.Shaper] and [this][shapedesign.no_such_name].\n"
    )
    config = tmp_path / "mkdocs.yml"
    handler = {"python": {"paths": [str(ROOT)], "options": {"docstring_style": "numpy"}}}
    plugins = [{"mkdocstrings": {"handlers": handler}}]
    config.write_text(
        json.dumps({"site_name": "broken", "docs_dir": "docs", "plugins": plugins})
    )  # JSON is YAML
    done = mkdocs_build(config, tmp_path / "site")
    assert done.returncode != 0
    assert "no_such_name" in done.stderr


def test_hooks_render_sphinx_roles_as_code():
    hooks = load_hooks()
    html = ":func:<code>~shapedesign.plants.simulate</code> and :class:<code>Shaper</code>"
    assert hooks.on_page_content(html) == "<code>simulate</code> and <code>Shaper</code>"
    assert textwrap.dedent(hooks.api_page("shapedesign.verify")).startswith(
        "# shapedesign.verify\n\n::: shapedesign.verify"
    )


# Commands design.md §3 announces that may land after a guide describing them.
ANNOUNCED = {"tune", "identify"}


def guide_commands() -> list[tuple[str, list[str]]]:
    """``(page, argv)`` of every ``shapedesign ...`` line in the pages' bash blocks."""
    import re
    import shlex

    found = []
    for page in sorted((ROOT / "docs").rglob("*.md")):
        for block in re.findall(r"```bash\n(.*?)```", page.read_text(encoding="utf-8"), re.S):
            for line in block.splitlines():
                line = line.split(" #")[0].strip()
                if line.startswith("shapedesign "):
                    found.append((page.name, shlex.split(line)[1:]))
    return found


def test_guide_commands_use_commands_and_options_that_exist():
    """Every command a page shows exists, and so does each option and --format value."""
    import typer.main
    from cli_helpers import run

    from shapedesign.cli import app

    commands = set(typer.main.get_command(app).commands)
    shown = guide_commands()
    assert len(shown) > 20
    for page, argv in shown:
        name = argv[0]
        if name not in commands:
            assert name in ANNOUNCED, (page, argv)
            continue
        helped = run(name, "--help")
        assert helped.exit_code == 0, (page, argv)
        for i, arg in enumerate(argv):
            if arg.startswith("-"):
                assert word_in(arg.split("=")[0], helped.stdout), (page, arg)
            if arg == "--format":
                assert word_in(argv[i + 1], helped.stdout), (page, argv[i + 1])


def word_in(word: str, text: str) -> bool:
    """``word`` in ``text`` as a whole word (``rrf`` is not in ``rrf-3.6``)."""
    import re

    return re.search(rf"(?<![\w-]){re.escape(word)}(?![\w-])", text) is not None


def test_guide_python_runs():
    """Each page's Python blocks run, in order, as one script (from the repository root).

    A page showing a feature design.md §3 announces but that has not landed (``sd.tune``,
    ``sd.batch``) is skipped until it has.
    """
    import re

    import shapedesign as sd

    pages = sorted((ROOT / "docs").rglob("*.md"))
    ran = 0
    for page in pages:
        blocks = re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S)
        code = "\n".join(blocks)
        if not code or any(f"sd.{n}" in code and not hasattr(sd, n) for n in ("tune", "batch")):
            continue
        env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}
        done = subprocess.run(
            [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, (page.name, done.stderr[-3000:])
        ran += 1
    assert ran >= 6
