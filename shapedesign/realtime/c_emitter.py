"""The one C emitter: identifiers, literals, arrays and header guards for generated C99.

:mod:`shapedesign.realtime.codegen` (the streaming filter) and
:func:`shapedesign.export.to_c_header` (the impulse tables) write their C through these
functions, so both follow the same rules:
a name the caller chose must already be a C identifier that is neither a keyword nor reserved
(:func:`identifier`); a prefix derived from free text is turned into one (:func:`macro_prefix`).
Numbers are written with ``repr``, the shortest text that reads back as the same double.
"""

from __future__ import annotations

import re

__all__ = ["C_KEYWORDS", "identifier", "macro_prefix", "literal", "array", "guarded"]

#: C99 keywords: never an identifier.
C_KEYWORDS = frozenset(
    """auto break case char const continue default do double else enum extern float for goto if
    inline int long register restrict return short signed sizeof static struct switch typedef
    union unsigned void volatile while _Bool _Complex _Imaginary""".split()
)
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def identifier(name, what: str = "name") -> str:
    """``name`` when it is a C identifier, not a keyword and not reserved; else ``ValueError``.

    Parameters
    ----------
    name : str
        The identifier.
    what : str
        The argument's name for the message.
    """
    if not isinstance(name, str) or not _IDENTIFIER.match(name) or name in C_KEYWORDS:
        raise ValueError(f"{what} must be a C identifier (not a keyword), got {name!r}")
    if name.startswith("__") or re.match(r"^_[A-Z]", name):
        raise ValueError(f"{what} must not be a reserved identifier, got {name!r}")
    return name


def macro_prefix(text: str) -> str:
    """An upper-case macro prefix made from free text (``"my shaper"`` -> ``"MY_SHAPER"``).

    Parameters
    ----------
    text : str
        Any text; characters outside ``[0-9A-Za-z_]`` become ``_``, a leading digit gets a
        leading ``_``, empty text becomes ``SHAPER``.
    """
    ident = re.sub(r"[^0-9A-Za-z_]", "_", text).upper() or "SHAPER"
    return "_" + ident if ident[0].isdigit() else ident


def literal(x: float, suffix: str = "") -> str:
    """A floating-point literal that C parses to the same double (``repr``) plus ``suffix``.

    Parameters
    ----------
    x : float
        The number.
    suffix : str
        ``""`` for double, ``"f"`` for float.
    """
    return repr(float(x)) + suffix


def array(ctype: str, name: str, count: str, values) -> str:
    """``static const <ctype> <name>[<count>] = {...};`` with one value a line.

    Parameters
    ----------
    ctype : str
        Element type.
    name : str
        Array name.
    count : str
        The size expression (a macro).
    values : iterable of str
        The element texts.
    """
    body = ",\n    ".join(values)
    return f"static const {ctype} {name}[{count}] = {{\n    {body}\n}};\n"


def guarded(guard: str, body: str) -> str:
    """``body`` inside an include guard ``#ifndef guard / #define guard ... #endif``.

    Parameters
    ----------
    guard : str
        The guard macro.
    body : str
        The header's declarations.
    """
    return f"#ifndef {guard}\n#define {guard}\n\n{body}\n#endif /* {guard} */\n"
