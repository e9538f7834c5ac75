"""The house rules of issue 12, measured by ``scripts/house_rules.py`` so they stay true.

No import cycle between the package's modules; modules of at most 500 lines; functions of at most
80 lines from their ``def`` (docstring excluded); at most three private names (or private modules)
imported across modules. The exceptions still open are listed with their size today: they may
shrink, never grow, and a module or function not listed may not break a rule.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

_SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "house_rules.py"
_spec = importlib.util.spec_from_file_location("house_rules", _SCRIPT)
rules = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rules)

# Open exceptions (lines today): none left; a module grown past the limit is split, not listed.
LONG_MODULES: dict[str, int] = {}
LONG_FUNCTIONS: dict[tuple[str, str], int] = {}
# The two RRF releases share their M593 syntax through one private module (at most three allowed).
PRIVATE_IMPORTS = {
    ("shapedesign.firmware.rrf35", "shapedesign.firmware", "_m593"),
    ("shapedesign.firmware.rrf36", "shapedesign.firmware", "_m593"),
}


def test_no_import_cycle():
    assert rules.room_cycles() == []


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert rules.import_cycles(graph) == [["a", "b", "c"]]


def _package(root: Path, files: dict[str, str]) -> Path:
    """A package ``pkg`` under ``root`` with these files (relative path -> source)."""
    for name, text in {"__init__.py": "", **files}.items():
        path = root / "pkg" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return root / "pkg"


def test_an_import_inside_a_function_closes_a_cycle(tmp_path):
    pkg = _package(
        tmp_path,
        {"a.py": "def f():\n    from .b import g\n", "b.py": "from .a import f\n"},
    )
    assert rules.room_cycles(pkg) == [["pkg.a", "pkg.b"]]


def test_an_import_under_type_checking_does_not(tmp_path):
    a = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .b import g\n"
    pkg = _package(tmp_path, {"a.py": a, "b.py": "from .a import f\n"})
    assert rules.room_cycles(pkg) == []


def test_from_a_package_import_a_submodule_names_the_submodule(tmp_path):
    # The package's __init__ importing its submodules is no cycle; reading one of its own names
    # (NAME, not a module) from a submodule is.
    files = {
        "__init__.py": "from .a import f\nNAME = 1\n",
        "a.py": "from . import b\n",
        "b.py": "",
        "sub/__init__.py": "from .. import a\n",
    }
    pkg = _package(tmp_path, files)
    graph = rules.import_graph(pkg)
    assert graph["pkg.a"] == {"pkg.b"}
    assert graph["pkg.sub"] == {"pkg.a"}
    assert rules.room_cycles(pkg) == []
    (pkg / "b.py").write_text("def g():\n    from . import NAME\n", encoding="utf-8")
    assert rules.room_cycles(pkg) == [["pkg", "pkg.a", "pkg.b"]]


def test_a_lazy_getattr_import_counts(tmp_path):
    init = (
        "import importlib\n"
        "VERSION = 1\n"
        '_LAZY = {"g": "c"}\n'
        "def __getattr__(name):\n"
        '    return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)\n'
    )
    pkg = _package(tmp_path, {"__init__.py": init, "c.py": "from . import VERSION\n"})
    assert rules.import_graph(pkg)["pkg"] == {"pkg.c"}
    assert rules.room_cycles(pkg) == [["pkg", "pkg.c"]]


def test_modules_are_at_most_500_lines():
    for name, lines in rules.long_modules():
        assert name in LONG_MODULES, f"{name} has {lines} lines (limit {rules.MAX_MODULE_LINES})"
        assert lines <= LONG_MODULES[name], f"{name} grew to {lines} lines"


def test_function_bodies_are_at_most_80_lines():
    found = {(module, function): lines for module, function, lines in rules.long_functions()}
    for key, lines in found.items():
        assert key in LONG_FUNCTIONS, f"{'.'.join(key)} has a {lines}-line body"
        assert lines <= LONG_FUNCTIONS[key], f"{'.'.join(key)} grew to {lines} lines"
    # A function back under the limit leaves the list.
    assert set(LONG_FUNCTIONS) <= set(found), sorted(set(LONG_FUNCTIONS) - set(found))


def test_private_names_stay_inside_their_modules():
    found = set(rules.private_imports())
    assert found <= PRIVATE_IMPORTS, sorted(found - PRIVATE_IMPORTS)
    assert len(PRIVATE_IMPORTS) <= rules.MAX_PRIVATE_IMPORTS


def test_listed_exceptions_are_still_needed():
    # A module back under the limit leaves the list.
    long = dict(rules.long_modules())
    assert [name for name in LONG_MODULES if long.get(name, 0) <= rules.MAX_MODULE_LINES] == []


def test_the_top_floor_holds_the_entry_points_and_the_value_type():
    assert rules.top_floor() == []
    assert sorted(p.stem for p in rules.PACKAGE.glob("*.py")) == sorted(rules.TOP_FLOOR)


def test_every_room_has_a_rank_and_imports_none_above_it():
    rooms = {p.name for p in rules.PACKAGE.iterdir() if (p / "__init__.py").exists()}
    assert rooms - {"problems"} <= set(rules.RANKS), sorted(rooms - set(rules.RANKS))
    assert rules.rank_violations() == []


def test_rank_exceptions_are_still_needed():
    graph = rules.import_graph()
    used = {
        (rules.room_of(a), rules.room_of(b))
        for a, imported in graph.items()
        for b in imported
        if rules.room_of(a) != rules.room_of(b)
    }
    assert rules.RANK_EXCEPTIONS <= used


def test_a_lower_room_importing_a_higher_one_is_found(tmp_path):
    files = {"core/__init__.py": "", "core/a.py": "from ..cli import main\n", "cli/__init__.py": ""}
    files |= {"cli/b.py": "from ..core import a\n", "shaper.py": "", "newroom/__init__.py": ""}
    files["newroom/c.py"] = "from ..core import a\n"
    pkg = _package(tmp_path, files)
    assert rules.rank_violations(pkg) == [
        ("pkg.core.a", "pkg.cli"),
        ("pkg.newroom.c", "pkg.core.a"),
    ]


def test_no_vibration_kernel_is_written_outside_sensitivity():
    assert rules.kernel_copies() == []


def test_a_hand_written_kernel_is_found(tmp_path):
    direct = "import numpy as np\ndef v(t, s, w):\n    return np.exp(-s * t) * np.cos(w * t)\n"
    named = (
        "import casadi as ca\n"
        "def v(t, s, w, a):\n"
        "    decay = ca.exp(s * t)\n"
        "    return ca.mtimes(decay * ca.sin(w * t), a)\n"
    )
    fine = "import numpy as np\ndef k(z):\n    return np.exp(-z) * 2.0 + np.cos(z)\n"
    files = {"a.py": direct, "b.py": named, "c.py": fine, "sensitivity/__init__.py": direct}
    pkg = _package(tmp_path, files)
    assert rules.kernel_copies(pkg) == [("pkg.a", 3), ("pkg.b", 4)]
