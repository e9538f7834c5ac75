"""Every public function documents each of its parameters (numpydoc ``Parameters`` section).

In the style of python-control's ``docstrings_test.py``: walk the public modules, take the
names each exports in ``__all__`` (functions, classes and the public methods of those classes)
and check that the docstring's ``Parameters`` section names every parameter of the signature.
A class documents its constructor's parameters in its own docstring (or ``__init__``'s).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re

import pytest

import shapedesign

# Modules whose names start with "_" are private and skipped, so is the command-line glue.
_SKIP_PREFIXES = ("shapedesign.cli",)


def _public_modules():
    names = ["shapedesign"]
    for info in pkgutil.walk_packages(shapedesign.__path__, "shapedesign."):
        parts = info.name.split(".")
        if any(p.startswith("_") for p in parts) or info.name.startswith(_SKIP_PREFIXES):
            continue
        names.append(info.name)
    return names


def _documented(doc: str) -> set[str]:
    """Parameter names listed in the ``Parameters`` (and ``Other Parameters``) sections."""
    names: set[str] = set()
    lines = inspect.cleandoc(doc or "").splitlines()
    inside = False
    for i, line in enumerate(lines):
        underline = i + 1 < len(lines) and set(lines[i + 1].strip()) == {"-"}
        if underline:
            inside = line.strip() in ("Parameters", "Other Parameters")
            continue
        if not inside or set(line.strip()) == {"-"}:
            continue
        if line and not line[0].isspace():
            head = line.split(" : ")[0] if " : " in line else line
            for name in head.split(","):
                names.add(name.strip().lstrip("*"))
    return names


def _parameters(obj) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [n for n in sig.parameters if n not in ("self", "cls")]


def _targets():
    seen = set()
    for name in _public_modules():
        module = importlib.import_module(name)
        for export in getattr(module, "__all__", ()):
            obj = getattr(module, export, None)
            if obj is None or id(obj) in seen:
                continue
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not getattr(obj, "__module__", "").startswith("shapedesign"):
                continue
            seen.add(id(obj))
            yield f"{obj.__module__}.{obj.__qualname__}", obj
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if attr.startswith("_") or not inspect.isfunction(member):
                        continue
                    # Through the class, so an override inherits its base's docstring.
                    yield f"{obj.__module__}.{obj.__qualname__}.{attr}", getattr(obj, attr)


def _missing(obj) -> list[str]:
    if inspect.isclass(obj):
        if issubclass(obj, BaseException) or _is_data(obj):
            return []
        params = _parameters(obj)
        doc = (obj.__doc__ or "") + "\n" + (getattr(obj.__init__, "__doc__", "") or "")
    else:
        params = _parameters(obj)
        doc = inspect.getdoc(obj) or ""
    if not params:
        return []
    documented = _documented(doc)
    return [p for p in params if p not in documented]


def _is_data(cls) -> bool:
    """Dataclasses, enums and pydantic models document their fields as attributes."""
    import enum

    if dataclasses.is_dataclass(cls) or issubclass(cls, enum.Enum):
        return True
    return hasattr(cls, "model_fields")


TARGETS = dict(_targets())


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_every_parameter_is_documented(name):
    missing = _missing(TARGETS[name])
    assert not missing, f"{name}: parameters not in its docstring's Parameters section: {missing}"


def test_the_walk_finds_the_public_api():
    # A sanity check of the walk itself: the contract's functions are among the targets.
    for name in ("residual_vibration", "insensitivity", "design", "verify", "zvd"):
        assert any(re.search(rf"\.{name}$", t) for t in TARGETS), name
