"""The documentation a newcomer follows: install lines that work from a clone, the same main
job command in the README and on the site, every problem kind in the YAML reference, a
figure in the from-a-model guide, and the C generator described as what it is.

The pages are checked as the site builds them: the Markdown sources and the pages the docs
hook generates (``docs/_hooks.py``); ``tests/test_docs.py`` builds the whole site strictly.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted((ROOT / "docs").rglob("*.md")) + [ROOT / "README.md"]


def load_hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "_hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def first_bash_block(text: str, heading: str) -> list[str]:
    """The commands (comments and blank lines dropped) of the first bash block after
    ``heading``."""
    after = text[text.index(heading) :]
    block = re.search(r"```bash\n(.*?)```", after, re.S).group(1)
    commands = [ln.split("#")[0].strip() for ln in block.splitlines()]
    return [c for c in commands if c]


def test_no_page_installs_a_distribution_that_is_not_published():
    """``pip install shapedesign`` fails (it is not on PyPI): every install is from the clone
    (``-e .``, ``-e ".[extra]"``) or from the wheel the page says how to build."""
    for page in PAGES:
        for line in page.read_text(encoding="utf-8").splitlines():
            for match in re.finditer(r"pip install ([^`\n#&]*)", line):
                target = match.group(1).strip()
                assert not re.match(r"""["']?shapedesign\b""", target), (page.name, line)
                assert target.startswith(("-e .", '-e ".[', "dist/", '".[')), (page.name, line)


def test_wheel_line_names_the_file_the_build_writes():
    text = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    version = re.search(r'^version = "([^"]+)"', (ROOT / "pyproject.toml").read_text(), re.M)
    wheel = f"dist/shapedesign-{version.group(1)}-py3-none-any.whl"
    assert "pip wheel --no-deps -w dist ." in text and f"pip install {wheel}" in text


def test_readme_and_getting_started_give_the_same_main_job_and_it_runs():
    readme = first_bash_block((ROOT / "README.md").read_text(encoding="utf-8"), "## Quick start")
    site = first_bash_block(
        (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8"), "## Install"
    )
    assert readme == site == ["pip install -e . && shapedesign solve problems/crane.yaml"]
    # The package is installed here; the command after the install, from the clone's root.
    argv = site[0].split(" && ")[1].split()[1:]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, "-m", "shapedesign", *argv],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert "verification PASSED" in done.stdout


def test_yaml_reference_documents_every_problem_kind():
    from shapedesign.cli.kinds import KINDS

    hooks = load_hooks()
    assert set(hooks.KIND_TITLES) == set(KINDS)
    page = hooks.yaml_reference()
    tune = page[page.index("## Printer tunes (kind: tune)") :]
    for key in ("measurement", "firmware", "max_smoothing", "scv", "axis"):
        assert f"| `{key}` |" in tune, key
    assert "`--kind tune`" in page


def test_from_a_model_guide_shows_the_figure_the_site_draws():
    hooks = load_hooks()
    text = (ROOT / "docs" / "guides" / "from-a-model.md").read_text(encoding="utf-8")
    images = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert images == ["flexible-arm-model.png"]
    assert hooks.FIGURES["guides/flexible-arm-model.png"] == ("solve", "flexible_arm_model")
    assert "shapedesign solve flexible_arm_model --plot" in text


def test_realtime_guide_says_generate_c_returns_code_to_write():
    text = (ROOT / "docs" / "guides" / "realtime-and-c.md").read_text(encoding="utf-8")
    section = text[text.index("## C for the controller") : text.index("## Printer firmware")]
    assert "returns the C code as an object" in section and ".write(folder)" in section
    assert "writes a self-contained" not in section

    import shapedesign as sd

    source = sd.generate_c(sd.library.zv(40.0, 0.05), sample_time=0.0005, name="x_axis_shaper")
    assert (source.header_name, source.source_name) == ("x_axis_shaper.h", "x_axis_shaper.c")
    assert callable(source.write) and "#include" in source.source
