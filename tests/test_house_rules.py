"""The house rules of issue 12, measured by ``scripts/house_rules.py`` so they stay true.

No import cycle between the package's modules; modules of at most 500 lines; function bodies of
at most 80 lines (docstring excluded); at most three private names imported across modules. The
exceptions still open are listed with their size today: they may shrink, never grow, and a
module or function not listed may not break a rule.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "house_rules.py"
_spec = importlib.util.spec_from_file_location("house_rules", _SCRIPT)
rules = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rules)

# Open exceptions (lines today): none left; a module grown past the limit is split, not listed.
LONG_MODULES: dict[str, int] = {}
LONG_FUNCTIONS = {
    ("shapedesign.realtime.codegen", "generate_schedule_c"): 133,
}
# No private name crosses a module boundary.
PRIVATE_IMPORTS: set[tuple[str, str, str]] = set()


def test_no_import_cycle():
    assert rules.room_cycles() == []


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert rules.import_cycles(graph) == [["a", "b", "c"]]


def test_modules_are_at_most_500_lines():
    for name, lines in rules.long_modules():
        assert name in LONG_MODULES, f"{name} has {lines} lines (limit {rules.MAX_MODULE_LINES})"
        assert lines <= LONG_MODULES[name], f"{name} grew to {lines} lines"


def test_function_bodies_are_at_most_80_lines():
    for module, function, lines in rules.long_functions():
        key = (module, function)
        assert key in LONG_FUNCTIONS, f"{module}.{function} has a {lines}-line body"
        assert lines <= LONG_FUNCTIONS[key], f"{module}.{function} grew to {lines} lines"


def test_private_names_stay_inside_their_modules():
    found = set(rules.private_imports())
    assert found <= PRIVATE_IMPORTS, sorted(found - PRIVATE_IMPORTS)


@pytest.mark.parametrize("name", sorted(LONG_MODULES))
def test_listed_exceptions_are_still_needed(name):
    # A module back under the limit leaves the list.
    assert dict(rules.long_modules()).get(name, 0) > rules.MAX_MODULE_LINES, name
