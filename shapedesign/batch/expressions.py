"""A safe evaluator for the arithmetic of sweep files (``f = sqrt(g / L) / (2 * pi)``).

Sweep files derive spec fields from swept variables. Their expressions are parsed with
:mod:`ast` and evaluated by walking the tree over an allow-list: numbers, the names of
variables and constants, ``+ - * / // % **``, unary ``+ -``, comparisons and ``a if c else b``,
and calls of the functions in :data:`FUNCTIONS`. Attribute access, subscripts, keywords,
lambdas, comprehensions and any other name are refused, so a YAML file can never run code. All
numbers are floats (``10 ** 10 ** 10`` overflows at once instead of building a huge integer)
and every result must be finite.
"""

from __future__ import annotations

import ast
import math
import operator

__all__ = ["FUNCTIONS", "CONSTANTS", "ExpressionError", "evaluate", "names_in"]

#: Functions an expression may call.
FUNCTIONS = {
    "sqrt": math.sqrt,
    "exp": math.exp,
    "log": math.log,
    "log10": math.log10,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "asin": math.asin,
    "acos": math.acos,
    "atan": math.atan,
    "atan2": math.atan2,
    "hypot": math.hypot,
    "abs": abs,
    "min": min,
    "max": max,
}
#: Constants every expression knows (a sweep file's own ``constants`` may add more).
CONSTANTS = {"pi": math.pi, "e": math.e}

_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_COMPARE = {
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
}
_MAX_LENGTH = 1000


class ExpressionError(ValueError):
    """An expression that does not parse, uses something not allowed, or has no finite value."""


def _parse(text: str) -> ast.Expression:
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError(f"expected an arithmetic expression, got {text!r}")
    if len(text) > _MAX_LENGTH:
        raise ExpressionError(f"expression longer than {_MAX_LENGTH} characters")
    try:
        return ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"{text!r} does not parse: {exc.msg}") from None


def names_in(text: str) -> set[str]:
    """Names an expression reads (variables and constants, not the functions it calls).

    Parameters
    ----------
    text : str
        An arithmetic expression, e.g. ``"sqrt(g / cable_length) / (2 * pi)"``.

    Returns
    -------
    set of str
        E.g. ``{"g", "cable_length", "pi"}``.

    Raises
    ------
    ExpressionError
        When ``text`` is empty, too long or does not parse.
    """
    tree = _parse(text)
    called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and id(n) not in called}


def evaluate(text: str, names: dict[str, float]) -> float:
    """The value of an arithmetic expression over ``names`` (plus :data:`CONSTANTS`).

    Parameters
    ----------
    text : str
        E.g. ``"sqrt(g / cable_length) / (2 * pi)"``.
    names : dict of str to float
        Values of the variables the expression may use.

    Returns
    -------
    float

    Raises
    ------
    ExpressionError
        For a syntax error, an unknown name or function, a construct outside the allow-list
        (attributes, subscripts, keywords, ...), a math domain error or a non-finite value; the
        message quotes the expression.
    """
    scope = {**CONSTANTS, **{k: float(v) for k, v in names.items()}}
    try:
        value = float(_eval(_parse(text).body, scope, text))
    except ExpressionError:
        raise
    except (ArithmeticError, ValueError, TypeError) as exc:
        raise ExpressionError(f"{text!r}: {exc}") from None
    if not math.isfinite(value):
        raise ExpressionError(f"{text!r} is not finite ({value})")
    return value


def _eval(node, scope: dict, text: str):
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        if isinstance(node.value, bool):
            raise ExpressionError(f"{text!r}: booleans are not numbers here")
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id not in scope:
            known = ", ".join(sorted(scope)) or "none"
            raise ExpressionError(f"{text!r}: unknown name {node.id!r} (known: {known})")
        return scope[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](_eval(node.left, scope, text), _eval(node.right, scope, text))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_eval(node.operand, scope, text))
    if isinstance(node, ast.Compare) and all(type(op) in _COMPARE for op in node.ops):
        left = _eval(node.left, scope, text)
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            right = _eval(right_node, scope, text)
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True
    if isinstance(node, ast.IfExp):
        branch = node.body if _eval(node.test, scope, text) else node.orelse
        return _eval(branch, scope, text)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        if node.func.id not in FUNCTIONS:
            raise ExpressionError(
                f"{text!r}: unknown function {node.func.id!r} "
                f"(allowed: {', '.join(sorted(FUNCTIONS))})"
            )
        return FUNCTIONS[node.func.id](*(_eval(a, scope, text) for a in node.args))
    raise ExpressionError(f"{text!r}: {type(node).__name__} is not allowed in an expression")
