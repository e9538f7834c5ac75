"""Reading problem files: YAML 1.2 without surprises, and errors that name the file, field, line.

PyYAML implements YAML 1.1, whose implicit types turn plain text into numbers and booleans a
user did not mean: ``1:30`` is the base-60 number 90, ``017`` is 15, ``yes``/``on`` are true,
``2001-12-14`` a date; and ``1e-3`` (no dot) is *text*. A repeated key silently keeps the last
value. :func:`read_yaml` parses with the YAML 1.2 core schema instead (numbers are decimal
``1``, ``-2.5``, ``1e-3``, ``.inf``, or ``0x``/``0o`` integers; booleans only
``true``/``false``; everything else is text) and refuses duplicate keys.

:func:`problem_error` turns a pydantic ``ValidationError`` into a :class:`ProblemError` whose
message names the user's own key (not pydantic's union members), says what was expected and
what the file holds, and carries the line from the YAML node tree.
"""

from __future__ import annotations

import difflib
import re
import typing
from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, model_validator

__all__ = [
    "ProblemModel",
    "ProblemError",
    "read_yaml",
    "node_line",
    "field_path",
    "problem_error",
    "reject_bool_numbers",
]

#: A problem file is a page of text; anything larger is a mistake (or an attack).
MAX_FILE_BYTES = 4 * 1024 * 1024
#: Nodes a document may expand to through aliases (``&a`` / ``*a``): bounds "billion laughs".
MAX_NODES = 200_000


class ProblemError(ValueError):
    """A problem file or spec that cannot be used; the message names the file and field.

    Attributes
    ----------
    message : str
        What is wrong, without the file and field.
    path : str or None
        Problem file.
    field : str or None
        Dotted field path, e.g. ``modes.0.tolerance``.
    line : int or None
        1-based line in the file, when the YAML parser knows it.
    """

    def __init__(self, message: str, path=None, field=None, line=None):
        self.message = message
        self.path = None if path is None else str(path)
        self.field = field
        self.line = line
        where = self.path or "problem"
        if line is not None:
            where += f":{line}"
        if field:
            where += f": {field}"
        super().__init__(f"{where}: {message}")


# -- YAML 1.2 core schema --------------------------------------------------------------------
class _Loader(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core schema's implicit types (no 1.1 surprises)."""

    yaml_implicit_resolvers: dict = {}


_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
_RESOLVERS = (
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    ("tag:yaml.org,2002:int", _INT.pattern, "-+0123456789"),
    ("tag:yaml.org,2002:float", _FLOAT.pattern, "-+0123456789."),
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:merge", r"^<<$", "<"),
)
for _tag, _pattern, _first in _RESOLVERS:
    _Loader.add_implicit_resolver(_tag, re.compile(_pattern), list(_first))


def _construct_int(loader, node):
    text = loader.construct_scalar(node)
    if not _INT.match(text):  # an explicit !!int tag on something else
        raise yaml.constructor.ConstructorError(
            None, None, f"expected an integer, got {text!r}", node.start_mark
        )
    return int(text, 0) if text[:2] in ("0o", "0x") else int(text, 10)


def _construct_float(loader, node):
    text = loader.construct_scalar(node)
    if not _FLOAT.match(text) and not _INT.match(text):
        raise yaml.constructor.ConstructorError(
            None, None, f"expected a number, got {text!r}", node.start_mark
        )
    if text.lstrip("+-").lower() == ".inf":
        return float("-inf") if text.startswith("-") else float("inf")
    if text.lower() == ".nan":
        return float("nan")
    return float(_construct_int(loader, node)) if _INT.match(text) else float(text)


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_Loader.add_constructor("tag:yaml.org,2002:float", _construct_float)


def _check_nodes(node, path, where=()):
    """Refuse duplicate keys (naming both lines) and alias expansions past :data:`MAX_NODES`."""
    stack, count = [(node, where)], 0
    while stack:
        node, where = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ProblemError(
                f"the document expands to more than {MAX_NODES} nodes (through aliases)",
                path=path,
            )
        if isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for key, value in node.value:
                name = key.value if isinstance(key, yaml.ScalarNode) else str(key.tag)
                line = key.start_mark.line + 1
                if key.tag == "tag:yaml.org,2002:merge":
                    stack.append((value, where))
                    continue
                if name in seen:
                    raise ProblemError(
                        f"duplicate key {name!r} (first given on line {seen[name]})",
                        path=path,
                        field=".".join(map(str, (*where, name))),
                        line=line,
                    )
                seen[name] = line
                stack.append((value, (*where, name)))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, (*where, i)) for i, item in enumerate(node.value))


def parse_yaml(text: str, path=None):
    """Parse YAML text: ``(data, node)``, the plain data and the node tree (for lines).

    Raises
    ------
    ProblemError
        For malformed YAML or a duplicate key, naming ``path`` and the line.
    """
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, None
        _check_nodes(node, path)
        return loader.construct_document(node), node
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc)
        raise ProblemError(f"malformed YAML: {problem}", path=path, line=line) from None
    finally:
        loader.dispose()


def read_yaml(path):
    """Read and parse a YAML problem file: ``(data, node)`` (see :func:`parse_yaml`).

    Parameters
    ----------
    path : str or os.PathLike
        The problem file: UTF-8 text (a byte-order mark is allowed) of at most
        ``MAX_FILE_BYTES`` bytes, read as YAML 1.2 core schema.

    Returns
    -------
    data : object
        The plain data (usually a dict); ``None`` for an empty file.
    node : yaml.Node or None
        The document's node tree, for the lines of later errors (:func:`node_line`).

    Raises
    ------
    ProblemError
        For a missing, unreadable, oversized or non-UTF-8 file, malformed YAML or a duplicate
        key, naming the file (and the line).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ProblemError(
                f"problem file is {size} bytes; expected at most {MAX_FILE_BYTES}", path=path
            )
        text = path.read_text(encoding="utf-8-sig")  # an editor's byte-order mark is fine
    except OSError as exc:
        raise ProblemError(f"cannot read problem file: {exc.strerror or exc}", path=path) from None
    except UnicodeDecodeError as exc:
        reason = f"not UTF-8 text ({exc.reason})"
        raise ProblemError(f"cannot read problem file: {reason}", path=path) from None
    return parse_yaml(text, path)


# -- validation errors -----------------------------------------------------------------------
def node_line(node, loc) -> int | None:
    """1-based line of the YAML node at ``loc`` (a pydantic error location), if it exists.

    Parameters
    ----------
    node : yaml.Node or None
        The document's node tree (:func:`read_yaml`).
    loc : sequence of str or int
        Keys and list indices from the root. The descent stops at the first part the file
        does not hold (a missing key, a pydantic union member's name, an index past the end).

    Returns
    -------
    int or None
        The line of the deepest node reached (the parent's for a missing required field);
        ``None`` without a node tree.
    """
    line = node.start_mark.line + 1 if node is not None else None
    for key in loc:
        if isinstance(node, yaml.MappingNode):
            match = [v for k, v in node.value if k.value == str(key)]
            if not match:
                return line
            node = match[0]
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int):
            if key >= len(node.value):
                return line
            node = node.value[key]
        else:
            continue
        line = node.start_mark.line + 1
    return line


def _is_branch(part) -> bool:
    """A location part pydantic adds for a union member ('float', 'Range', ...)."""
    if not isinstance(part, str):
        return False
    scalars = ("float", "int", "bool", "str", "constrained-float", "constrained-int")
    # A single capital is a key (the state-space matrices A, B, C, D), not a model name.
    return (part[:1].isupper() and len(part) > 1) or "[" in part or part in scalars


def field_path(loc) -> str:
    """The dotted field path of a pydantic location, without pydantic's union members.

    Parameters
    ----------
    loc : sequence of str or int
        A pydantic error location, e.g. ``("modes", 0, "Range", "min")``.

    Returns
    -------
    str
        The path as the file spells it, e.g. ``"modes.0.min"``.
    """
    return ".".join(str(p) for p in loc if not _is_branch(p))


def _model_branch(err) -> bool:
    return any(
        isinstance(p, str) and ((p[:1].isupper() and len(p) > 1) or "[" in p) for p in err["loc"]
    )


def _most_relevant(errors: list[dict]) -> tuple[dict, bool]:
    """The error to show, preferring the union branch that matches the input's type.

    A field such as ``frequency: {min: 1}`` fails both as a number and as a range; the user
    wrote a mapping, so the range's complaint (``max`` missing) is the one to show. Returns the
    error and whether the field also takes a mapping (for the message).
    """
    first = field_path(errors[0]["loc"])
    group = [e for e in errors if field_path(e["loc"]).startswith(first)]
    takes_mapping = any(_model_branch(e) for e in group) and any(
        not _model_branch(e) for e in group
    )
    wrote_mapping = isinstance(errors[0].get("input"), dict)
    for err in group:
        if _model_branch(err) == wrote_mapping:
            return err, takes_mapping
    return errors[0], takes_mapping


def _shown(value) -> str:
    """A YAML value as the user wrote it, for messages."""
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if value is None:
        return "nothing (an empty value)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return f"the text {value!r}"
    return repr(value)


_SEXAGESIMAL = re.compile(r"^[-+]?[0-9]+(?::[0-5]?[0-9])+(?:\.[0-9]*)?$")


def _models_at(model, loc) -> list:
    """The pydantic models a location's parent may hold, descending ``model``'s annotations."""
    models = [model] if isinstance(model, type) and issubclass(model, BaseModel) else []
    for part in loc[:-1]:
        if not isinstance(part, str) or _is_branch(part):
            continue  # a list index or a union member: the same models hold the next key
        fields = [m.model_fields[part] for m in models if part in m.model_fields]
        if fields:  # else a discriminated union's tag (plant.two_mass): the same models
            models = [n for field in fields for n in _annotation_models(field.annotation)]
    return models


def _annotation_models(annotation) -> list:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _annotation_models(arg)]


def _unknown_key(err: dict, errors: list[dict], model) -> str:
    """``unknown key 'frequncy'; did you mean 'frequency'?``: the close match among the keys
    the mapping takes (its model's fields, or the required fields reported missing beside it).
    """
    key, parent = str(err["loc"][-1]), field_path(err["loc"][:-1])
    names = {n for m in _models_at(model, tuple(err["loc"])) for n in m.model_fields}
    names |= {
        str(e["loc"][-1])
        for e in errors
        if e["type"] == "missing" and field_path(e["loc"][:-1]) == parent
    }
    close = difflib.get_close_matches(key, sorted(names), n=1, cutoff=0.6)
    return f"unknown key {key!r}" + (f"; did you mean {close[0]!r}?" if close else "")


def _message(err: dict, takes_mapping: bool) -> str:
    kind, value = err["type"], err.get("input")
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required field is missing"
    number = {"float_type", "float_parsing", "int_type", "int_parsing", "int_from_float"}
    if kind in number:
        what = "a whole number" if kind.startswith("int") else "a number"
        if takes_mapping:
            what += " or a {min, max} mapping"
        text = f"expected {what}, got {_shown(value)}"
        if isinstance(value, str) and _SEXAGESIMAL.match(value):
            text += " (YAML 1.1 would read it as a base-60 number; write the value itself)"
        return text
    if kind in ("bool_type", "bool_parsing"):
        return f"expected true or false, got {_shown(value)}"
    if kind in ("string_type",):
        return f"expected text, got {_shown(value)}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return f"expected a mapping of fields, got {_shown(value)}"
    if kind == "list_type":
        return f"expected a list, got {_shown(value)}"
    return err["msg"].removeprefix("Value error, ").removeprefix("Assertion failed, ")


def problem_error(exc, path=None, node=None, drop_after=None, model=None) -> ProblemError:
    """The :class:`ProblemError` for a pydantic ``ValidationError`` of problem-file data.

    An unknown key beside a missing required field is reported first (a misspelt key leaves
    the field it meant missing); an unknown key's message names the close match among the
    keys its mapping takes.

    Parameters
    ----------
    exc : pydantic.ValidationError
    path : str or os.PathLike, optional
        The file, for the message.
    node : yaml.Node, optional
        The document's node tree (:func:`read_yaml`), for the line.
    drop_after : dict, optional
        ``{field: tags}``: location parts among ``tags`` right after ``field`` are pydantic's
        discriminated-union tags (``plant.two_mass.m1``), not keys of the file.
    model : type of pydantic.BaseModel, optional
        The model validated, whose fields give an unknown key's suggestion.
    """
    errors = exc.errors()
    missing = {field_path(e["loc"][:-1]) for e in errors if e["type"] == "missing"}
    misspelt = [
        e for e in errors if e["type"] == "extra_forbidden" and field_path(e["loc"][:-1]) in missing
    ]
    err, takes_mapping = (misspelt[0], False) if misspelt else _most_relevant(errors)
    loc = tuple(err["loc"]) + getattr(err.get("ctx", {}).get("error"), "field", ())
    for field, tags in (drop_after or {}).items():
        loc = tuple(
            p for i, p in enumerate(loc) if not (i > 0 and loc[i - 1] == field and p in tags)
        )
    unknown = err["type"] == "extra_forbidden"
    message = _unknown_key(err, errors, model) if unknown else _message(err, takes_mapping)
    return ProblemError(
        message,
        path=path,
        field=field_path(loc) or None,
        line=node_line(node, loc),
    )


# -- no booleans for numbers -----------------------------------------------------------------
def _admits_bool(annotation) -> bool:
    if annotation is bool:
        return True
    return any(_admits_bool(a) for a in typing.get_args(annotation))


def reject_bool_numbers(model, data):
    """Refuse ``true``/``false`` given for a numeric field (pydantic would read it as 1/0).

    For a model's ``mode="before"`` validator.

    Parameters
    ----------
    model : type of pydantic.BaseModel
        The model being validated; a field whose annotation admits ``bool`` may hold one.
    data : object
        The raw input; only a dict is checked (its values, and the items of list values).

    Returns
    -------
    object
        ``data`` unchanged.

    Raises
    ------
    ValueError
        For a boolean in a field that does not admit one; its ``field`` attribute is the
        location (``(key,)`` or ``(key, index)``), for :func:`problem_error`.
    """
    if not isinstance(data, dict):
        return data
    for name, value in data.items():
        field = model.model_fields.get(name) if isinstance(name, str) else None
        if field is None or _admits_bool(field.annotation):
            continue
        items = value if isinstance(value, list) else [value]
        for i, item in enumerate(items):
            if isinstance(item, bool):
                where = (name, i) if isinstance(value, list) else (name,)
                error = ValueError(f"expected a number, got {_shown(item)}")
                error.field = where
                raise error
    return data


class ProblemModel(BaseModel):
    """Base of the problem-file models: unknown keys refused, frozen, no booleans for numbers."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _no_bool_numbers(cls, data):
        # pydantic reads true/false as 1/0 for a number; a problem file never means that.
        return reject_bool_numbers(cls, data)
