"""Multi-parameter sweeps from a problem file's ``sweep:`` section.

A sweep file is a problem file (the *base* problem, valid on its own) with a ``sweep:`` section
that says which variables to sweep and how each point's spec follows from them::

    sweep:
      constants: {g: 9.81}                      # names for the expressions
      grid:                                     # the Cartesian product of these
        cable_length: {start: 2.0, stop: 10.0, num: 17}    # inclusive; or [a, b, c]; or "2:10:17"
        modes.0.tolerance: [0.02, 0.05]         # a dotted spec path is set directly
      points:                                   # optional explicit list (times the grid)
        - {payload_ratio: 0.5}
        - {payload_ratio: 2.0}
      derived:                                  # in order; each may use the ones before
        f: sqrt(g / cable_length) / (2 * pi)
      set:                                      # spec fields from expressions (or numbers)
        modes.0.frequency.min: 0.9 * f
        modes.0.frequency.max: 1.1 * f
      schedule:                                 # optional: gain-scheduled export
        parameter: cable_length
        frequency: f                            # Hz, for the filter's phase timing
        require: {band: 0.09}                   # constants of the requirement checked

A key of ``grid``/``points`` whose first segment is a spec field (``modes``, ``sample_time``,
...) is a spec path; any other key is a variable for the expressions. Strings under ``set`` and
``derived`` are arithmetic expressions (:mod:`.expressions`, no ``eval``); a plant model is
written out the same way (the double-pendulum crane of ``problems/sweeps/crane_schedule.yaml``).
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.ranges import parse_range
from .expressions import ExpressionError, evaluate, names_in
from .rows import UNBUILT

__all__ = ["Sweep", "load_sweep", "has_sweep_section", "parse_sweep", "MAX_POINTS", "set_path"]

#: Largest number of points a sweep may expand to (a typo in a grid should not eat the memory).
MAX_POINTS = 1_000_000
_SECTION_KEYS = ("constants", "grid", "points", "derived", "set", "schedule")


def _error(message: str, path, field: str, node=None):
    from ..spec.reader import ProblemError, node_line

    loc = tuple(int(p) if p.isdigit() else p for p in field.split("."))
    return ProblemError(message, path=path, field=field, line=node_line(node, loc))


def _spec_fields() -> set[str]:
    from ..spec import ShaperSpec

    return set(ShaperSpec.model_fields)


def _axis(values, where: str, path, node) -> list:
    """One grid axis: a list, ``{start, stop, num}`` or ``"START:STOP:COUNT"``."""
    if isinstance(values, str):
        try:
            return parse_range(values).tolist()
        except ValueError as exc:
            raise _error(str(exc), path, where, node) from None
    if isinstance(values, dict):
        if set(values) != {"start", "stop", "num"}:
            raise _error("expected {start, stop, num}, a list or START:STOP:COUNT", path, where)
        try:
            start, stop, num = float(values["start"]), float(values["stop"]), values["num"]
        except (TypeError, ValueError):
            raise _error("start and stop must be numbers", path, where, node) from None
        if not isinstance(num, int) or isinstance(num, bool) or num < 1:
            raise _error(f"num must be an integer >= 1, got {num!r}", path, where, node)
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise _error("start and stop must be finite", path, where, node)
        return np.linspace(start, stop, num).tolist()
    if isinstance(values, list) and values:
        return values
    raise _error("expected a non-empty list, {start, stop, num} or START:STOP:COUNT", path, where)


def set_path(data: dict, dotted: str, value) -> None:
    """Set ``data[a][b][0]...`` from ``"a.b.0..."``, creating missing mappings.

    Parameters
    ----------
    data : dict
        Nested plain data (a problem's mapping), changed in place.
    dotted : str
        The path, mapping keys and list indices separated by dots, e.g.
        ``"modes.0.frequency.min"``; an index must exist, a missing (or None) mapping is
        created.
    value : object
        What to store at the path.

    Raises
    ------
    KeyError
        With a message saying which part of the path does not exist.
    """
    parts = dotted.split(".")
    node = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise KeyError(
                    f"{here}: the list has {len(node)} entries (indices 0-{len(node) - 1})"
                )
            key = int(part)
        elif isinstance(node, dict):
            key = part
            if not last and not isinstance(node.get(key), (dict, list)):
                if key in node and node[key] is not None:
                    raise KeyError(
                        f"{here} is {node[key]!r}, not a mapping; write it as a mapping "
                        "(e.g. {min: ..., max: ...}) in the problem"
                    )
                node[key] = {}
        else:  # pragma: no cover - guarded above
            raise KeyError(f"{here}: cannot index {type(node).__name__}")
        if last:
            node[key] = value
        else:
            node = node[key]


@dataclass
class Sweep:
    """A parsed sweep: the base problem and how every point's spec follows from it.

    Attributes
    ----------
    base : dict
        The base problem's plain data (without ``sweep``).
    variables : list of dict
        Per point, the swept values (grid, points) and the derived values, by name.
    constants : dict of str to float
    derived : dict of str to str
        Name -> expression, in evaluation order.
    assignments : dict of str to object
        Spec path -> expression (str) or literal value.
    schedule : dict
        ``parameter`` and ``frequency`` (an expression) of a gain schedule, or empty.
    source : str
        The file, for messages.
    """

    base: dict
    variables: list[dict]
    constants: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict)
    assignments: dict = field(default_factory=dict)
    schedule: dict = field(default_factory=dict)
    source: str = "sweep"

    @property
    def swept(self) -> list[str]:
        """Names of the swept (not derived) variables."""
        return [k for k in (self.variables[0] if self.variables else {}) if k not in self.derived]

    def values_at(self, swept: dict) -> dict:
        """Swept values completed by the derived ones.

        Parameters
        ----------
        swept : dict
            One point's swept values by name: variables and dotted spec paths, as in a row
            of :attr:`variables` without the derived names.

        Returns
        -------
        dict
            ``swept`` and every derived value, evaluated in order.

        Raises
        ------
        ExpressionError
            When a derived expression fails at this point.
        """
        values = dict(swept)
        for name, text in self.derived.items():
            scope = {**self.constants, **numeric_value(values)}
            values[name] = evaluate(text, scope)
        return values

    def spec_data(self, values: dict) -> dict:
        """The spec of one point (plain data) from its complete variable values.

        Parameters
        ----------
        values : dict
            The point's swept and derived values (:meth:`values_at`); those named by a spec
            path are set directly, the others are the expressions' variables.

        Returns
        -------
        dict
            A copy of :attr:`base` with the point's paths and ``set`` assignments applied.

        Raises
        ------
        ExpressionError, KeyError
            When an expression fails or a path does not exist at this point.
        """
        data = copy.deepcopy(self.base)
        fields = _spec_fields()
        for name, value in values.items():
            if name.split(".")[0] in fields:
                set_path(data, name, value)
        scope = {**self.constants, **numeric_value(values)}
        for target, expr in self.assignments.items():
            set_path(data, target, evaluate(expr, scope) if isinstance(expr, str) else expr)
        return data

    def label(self, index: int) -> str:
        """Where point ``index`` comes from, for messages.

        Parameters
        ----------
        index : int
            The point's position in :attr:`variables`.

        Returns
        -------
        str
            E.g. ``"crane.yaml point 3 (cable_length=4, f=0.249)"``.
        """
        swept = ", ".join(f"{k}={_short(v)}" for k, v in self.variables[index].items())
        return f"{self.source} point {index} ({swept})"

    def specs(self) -> list[dict]:
        """Every point's spec as plain data; a point whose expressions fail gets an invalid
        mapping that names the error (it becomes a row with status ``"invalid"``)."""
        out = []
        for i, point in enumerate(self.variables):
            try:
                values = self.values_at({k: v for k, v in point.items() if k not in self.derived})
                out.append(self.spec_data(values))
            except (ExpressionError, KeyError) as exc:
                out.append({UNBUILT: f"{self.label(i)}: {exc}"})
        return out

    def params(self) -> list[dict]:
        """Per point, the variable values as table columns."""
        return [dict(v) for v in self.variables]


def numeric_value(values: dict) -> dict:
    return {
        k: float(v)
        for k, v in values.items()
        if isinstance(v, (int, float)) and not isinstance(v, bool) and "." not in k
    }


def _short(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _expressions(section, where: str, path, node, allow_literals: bool) -> dict:
    if section is None:
        return {}
    if not isinstance(section, dict):
        raise _error("expected a mapping of name: expression", path, where, node)
    out = {}
    for name, expr in section.items():
        here = f"{where}.{name}"
        if isinstance(expr, str):
            try:
                names_in(expr)
            except ExpressionError as exc:
                raise _error(str(exc), path, here, node) from None
        elif not allow_literals and not isinstance(expr, (int, float)):
            raise _error(f"expected an expression or a number, got {expr!r}", path, here, node)
        out[str(name)] = expr
    return out


def parse_sweep(section, base: dict, path=None, node=None) -> Sweep:
    """Validate a ``sweep:`` section over a base problem (plain data).

    Parameters
    ----------
    section : dict
        The ``sweep:`` mapping as read from YAML (module documentation).
    base : dict
        The base problem's plain data, without ``sweep``.
    path : str or os.PathLike, optional
        The file, named in messages and in the points' labels.
    node : yaml.Node, optional
        The file's parsed YAML document, so a message gives the line of the field.

    Returns
    -------
    Sweep

    Raises
    ------
    ProblemError
        Naming the file and the field (``sweep.grid.cable_length`` ...) and what was expected,
        including an expression that fails at the first point.
    """
    if not isinstance(section, dict):
        raise _error("expected a mapping with grid, points, derived, set", path, "sweep", node)
    for key in section:
        if key not in _SECTION_KEYS:
            raise _error(
                f"unknown key (expected one of {', '.join(_SECTION_KEYS)})",
                path,
                f"sweep.{key}",
                node,
            )
    constants = section.get("constants") or {}
    if not isinstance(constants, dict) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in constants.values()
    ):
        raise _error("expected a mapping of name: number", path, "sweep.constants", node)
    grid = section.get("grid") or {}
    if not isinstance(grid, dict):
        raise _error("expected a mapping of variable: values", path, "sweep.grid", node)
    axes = {str(k): _axis(v, f"sweep.grid.{k}", path, node) for k, v in grid.items()}
    points = section.get("points") or [{}]
    if not isinstance(points, list) or not all(isinstance(p, dict) for p in points):
        raise _error("expected a list of mappings of variable: value", path, "sweep.points", node)
    count = len(points) * math.prod(len(a) for a in axes.values())
    if count > MAX_POINTS:
        raise _error(f"expands to {count} points, more than {MAX_POINTS}", path, "sweep", node)
    if count == 1 and not axes and points == [{}]:
        raise _error("sweeps nothing: give grid or points", path, "sweep", node)
    variables = [
        {**p, **dict(zip(axes, combo, strict=True))}
        for p in points
        for combo in itertools.product(*axes.values())
    ]
    sweep = Sweep(
        base=base,
        variables=variables,
        constants={str(k): float(v) for k, v in constants.items()},
        derived=_expressions(section.get("derived"), "sweep.derived", path, node, False),
        assignments=_expressions(section.get("set"), "sweep.set", path, node, True),
        source=str(path or "sweep"),
    )
    _check_first_point(sweep, path, node)
    sweep.variables = [_complete(sweep, v) for v in variables]
    sweep.schedule = _schedule(section.get("schedule"), sweep, path, node)
    return sweep


def _complete(sweep: Sweep, swept: dict) -> dict:
    try:
        return sweep.values_at(swept)
    except ExpressionError:
        return dict(swept)  # the point's spec() reports the error as an invalid row


def _check_first_point(sweep: Sweep, path, node) -> None:
    """Evaluate everything at the first point, so a typo fails now, naming its field."""
    first = sweep.variables[0]
    values = dict(first)
    for name, text in sweep.derived.items():
        try:
            values[name] = evaluate(text, {**sweep.constants, **numeric_value(values)})
        except ExpressionError as exc:
            raise _error(str(exc), path, f"sweep.derived.{name}", node) from None
    for target, expr in sweep.assignments.items():
        try:
            if isinstance(expr, str):
                evaluate(expr, {**sweep.constants, **numeric_value(values)})
            set_path(copy.deepcopy(sweep.base), target, 0.0)
        except (ExpressionError, KeyError) as exc:
            raise _error(str(exc).strip('"'), path, f"sweep.set.{target}", node) from None


def _schedule(section, sweep: Sweep, path, node) -> dict:
    if section is None:
        return {}
    where = "sweep.schedule"
    if not isinstance(section, dict) or "parameter" not in section:
        raise _error("expected {parameter: NAME, frequency: EXPRESSION}", path, where, node)
    unknown = set(section) - {"parameter", "frequency", "require"}
    if unknown:
        raise _error(f"unknown key {sorted(unknown)[0]!r}", path, where, node)
    parameter = section["parameter"]
    if parameter not in sweep.swept:
        raise _error(
            f"{parameter!r} is not a swept variable (swept: {', '.join(sweep.swept)})",
            path,
            f"{where}.parameter",
            node,
        )
    out = {"parameter": parameter}
    if section.get("frequency") is not None:
        expr = str(section["frequency"])
        try:
            evaluate(expr, {**sweep.constants, **numeric_value(sweep.variables[0])})
        except ExpressionError as exc:
            raise _error(str(exc), path, f"{where}.frequency", node) from None
        out["frequency"] = expr
    require = section.get("require") or {}
    bad = [k for k in require if k not in sweep.constants] if isinstance(require, dict) else [0]
    if bad or not all(isinstance(v, (int, float)) for v in require.values()):
        raise _error(
            "expected a mapping of constant: number (the requirement the schedule is checked "
            "against)",
            path,
            f"{where}.require",
            node,
        )
    out["require"] = {str(k): float(v) for k, v in require.items()}
    return out


def has_sweep_section(path) -> bool:
    """Whether a problem file has a ``sweep:`` section.

    Parameters
    ----------
    path : str or os.PathLike
        The problem file.

    Returns
    -------
    bool
        True for a YAML mapping with a ``sweep`` key, and for a file that cannot be read or
        does not parse (loading it as a sweep then reports why).
    """
    from ..spec import ProblemError, read_problem_yaml

    try:
        data, _ = read_problem_yaml(path)
    except ProblemError:
        return True
    return isinstance(data, dict) and "sweep" in data


def load_sweep(path) -> Sweep:
    """Read a sweep file: its base problem (validated) and its ``sweep:`` section.

    Parameters
    ----------
    path : str or os.PathLike
        A problem file with a ``sweep:`` section.

    Returns
    -------
    Sweep
        Its base is the problem as written (ranges stay ranges), a spectrum file already read.

    Raises
    ------
    ProblemError
        For an unreadable file, malformed YAML, an invalid base problem or sweep section,
        naming the file, the field and its line.
    """
    from ..spec import ProblemError, parse_problem, read_problem_yaml

    data, node = read_problem_yaml(path)
    if not isinstance(data, dict):
        raise ProblemError("expected a mapping of problem fields", path=path)
    if "sweep" not in data:
        raise ProblemError(
            "no sweep: section (or give a one-parameter flag)", path=path, field="sweep"
        )
    data = dict(data)
    section = data.pop("sweep")
    base = parse_problem(data, path=path, node=node)
    # The base as the user wrote it (ranges stay ranges), with a spectrum file already read.
    plain = data if base.spectrum is None else {**data, "spectrum": base.spectrum.model_dump()}
    return parse_sweep(section, plain, path=Path(path), node=node)
