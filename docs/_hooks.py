"""MkDocs hooks: the pages generated from the code at build time, so none can go stale.

- ``reference/yaml.md``: the problem-file reference, from the JSON Schema that
  ``shapedesign schema`` prints (shaper problems, ``kind: command`` and ``kind: tune``);
- ``reference/cli.md``: every command's ``--help``;
- the guides' figures (:data:`FIGURES`), drawn by ``shapedesign solve ... --plot``;
- ``reference/api/<module>.md``: one mkdocstrings page per public module, found by walking the
  package (a module another engineer adds appears without editing this site);
- ``notebooks/*.ipynb``: the repository's notebooks, rendered (not executed) by mkdocs-jupyter.

The nav's "API reference" and "Notebooks" sections are filled in from what was found.
"""

from __future__ import annotations

import json
import os
import pkgutil
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "shapedesign"
# Not API: the command line has its own page, its support module is internal, problems is data.
_NOT_API = {"cli", "cli_support", "problems"}


def _run(*args: str) -> str:
    """Output of ``python -m shapedesign.cli ARGS`` run on this checkout."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "100", "NO_COLOR": "1"}
    env["TERM"] = "dumb"
    done = subprocess.run(
        [sys.executable, "-m", f"{PACKAGE}.cli", *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"shapedesign {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout


#: Figures the guides show, drawn at build time by the command line: page uri -> its arguments.
FIGURES = {
    "guides/flexible-arm-model.png": ("solve", "flexible_arm_model"),
}


def figure(uri: str) -> bytes:
    """The PNG of :data:`FIGURES` ``[uri]``: ``shapedesign ARGS --plot`` into a temporary file."""
    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / Path(uri).name
        _run(*FIGURES[uri], "--plot", str(target))
        return target.read_bytes()


def public_modules() -> list[str]:
    """Dotted names of the public modules: the package's top-level modules and subpackages."""
    found = pkgutil.iter_modules([str(ROOT / PACKAGE)])
    names = sorted(m.name for m in found if not m.name.startswith("_") and m.name not in _NOT_API)
    return [PACKAGE, *(f"{PACKAGE}.{n}" for n in names)]


def notebooks() -> list[str]:
    return sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb"))


# -- the YAML reference -----------------------------------------------------------------------
def _type_of(prop: dict, defs: dict) -> str:
    if "$ref" in prop:
        name = prop["$ref"].rsplit("/", 1)[-1]
        return f"[{name}](#{name.lower()})" if name in defs else name
    if "anyOf" in prop:
        return " or ".join(_type_of(p, defs) for p in prop["anyOf"])
    if "enum" in prop:
        return " / ".join(f"`{v}`" for v in prop["enum"])
    if "const" in prop:
        return f"`{prop['const']}`"
    kind = prop.get("type", "any")
    if kind == "array":
        return f"list of {_type_of(prop.get('items', {}), defs)}"
    bounds = [
        f"{sym} {prop[key]}"
        for key, sym in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="))
        if key in prop
    ]
    bounds += [f"< {prop['exclusiveMaximum']}"] if "exclusiveMaximum" in prop else []
    return kind + (f" ({', '.join(bounds)})" if bounds else "")


def _model_table(title: str, model: dict, defs: dict) -> list[str]:
    lines = [f"### {title}", ""]
    if model.get("description"):
        # The model's docstring summary (its first paragraph); the rest is for the API pages.
        lines += [" ".join(model["description"].split("\n\n")[0].split()), ""]
    lines += ["| key | type | default | meaning |", "|---|---|---|---|"]
    required = set(model.get("required", ()))
    for key, prop in model.get("properties", {}).items():
        if key in required:
            default = "required"
        else:
            default = json.dumps(prop["default"]) if "default" in prop else "see its table"
        text = " ".join(prop.get("description", "").split()).replace("|", "\\|")
        kind = _type_of(prop, defs).replace("|", "\\|")
        lines.append(f"| `{key}` | {kind} | {default} | {text} |")
    return [*lines, ""]


#: The problem kinds the reference documents, in its order, with their section titles.
KIND_TITLES = {
    "shaper": "Shaper problems",
    "command": "Command problems",
    "tune": "Printer tunes (kind: tune)",
}


def yaml_reference() -> str:
    """The problem-file reference page, from ``shapedesign schema`` (both kinds)."""
    out = [
        "# Problem files (YAML reference)",
        "",
        "Generated at build time from the JSON Schema that `shapedesign schema` prints",
        "(`--kind command` for time-optimal command problems, `--kind tune` for printer tunes",
        "from a measurement). A file's `kind` picks which; unknown keys are errors; frequencies",
        "are in Hz, times in seconds, lengths in mm. Save the schema for editor completion with",
        "`shapedesign schema -o problem.schema.json`.",
        "",
    ]
    for kind, title in KIND_TITLES.items():
        schema = json.loads(_run("schema", "--kind", kind))
        defs = schema.get("$defs", {})
        out += [f"## {title}", ""]
        out += _model_table(schema.get("title", kind), schema, defs)
        for name, model in sorted(defs.items()):
            if model.get("properties"):
                out += _model_table(name, model, defs)
        out += [
            f'??? note "The JSON Schema ({kind})"',
            "",
            "    ```json",
            *("    " + ln for ln in json.dumps(schema, indent=2).splitlines()),
            "    ```",
            "",
        ]
    return "\n".join(out)


def cli_reference() -> str:
    """Every command's ``--help``, in the order the command line lists them."""
    sys.path.insert(0, str(ROOT))
    try:
        import typer.main

        from shapedesign.cli import app

        commands = list(typer.main.get_command(app).commands)
    finally:
        sys.path.remove(str(ROOT))
    out = ["# Command line", "", "Generated at build time from `shapedesign COMMAND --help`.", ""]
    out += ["```text", _run("--help").rstrip(), "```", ""]
    for name in commands:
        out += [f"## shapedesign {name}", "", "```text", _run(name, "--help").rstrip(), "```", ""]
    return "\n".join(out)


def api_page(module: str) -> str:
    title = "shapedesign (top level)" if module == PACKAGE else module
    options = "    options:\n      show_submodules: false\n"
    return f"# {title}\n\n::: {module}\n{options}"


# -- hooks ------------------------------------------------------------------------------------
# Sphinx roles in the docstrings (:func:`~a.b`), rendered by Markdown as ":func:<code>~a.b</code>":
# shown as code, with a leading "~" meaning the last name only, as Sphinx does.
_ROLE = re.compile(
    r":(?:py:)?(?:func|meth|class|mod|attr|data|obj|exc|const):<code>(~?)([^<]*)</code>"
)


def _role_as_code(match: re.Match) -> str:
    short, name = match.groups()
    return f"<code>{name.rsplit('.', 1)[-1] if short else name}</code>"


def on_page_content(html, **kwargs):
    return _ROLE.sub(_role_as_code, html)


def _page_uri(module: str) -> str:
    return f"reference/api/{module}.md"


def on_config(config):
    """Fill the nav's generated sections."""
    for section in config["nav"]:
        if not isinstance(section, dict):
            continue
        ((title, items),) = section.items()
        if title == "API reference":
            section[title] = [{m: _page_uri(m)} for m in public_modules()]
        elif title == "Notebooks":
            section[title] = [f"notebooks/{n}" for n in notebooks()]
    return config


@event_priority(100)  # before mkdocs-jupyter's on_files turns the notebooks into pages
def on_files(files, config):
    generated = {
        "reference/yaml.md": yaml_reference(),
        "reference/cli.md": cli_reference(),
        **{_page_uri(m): api_page(m) for m in public_modules()},
    }
    generated.update({uri: figure(uri) for uri in FIGURES})
    for uri, content in generated.items():
        files.append(File.generated(config, uri, content=content))
    for name in notebooks():
        files.append(
            File(
                f"notebooks/{name}",
                src_dir=str(ROOT),
                dest_dir=config["site_dir"],
                use_directory_urls=config["use_directory_urls"],
            )
        )
    return files
