"""Reading Klipper's ``[input_shaper]`` text: config entries and the ``shaper_type`` value.

The config file and ``SET_INPUT_SHAPER`` read the same keys; ``SET_INPUT_SHAPER`` lower-cases
its values, the config file uses them as written (Klipper master 84104bbb, v0.13.0, Kalico
main; Kalico bleeding-edge-v2 lower-cases ``shaper_type`` in the config too).

Klipper master's parameterised value (db10e92e, 19da1350, 2026-04-27), restated: the whole
value is a word, optional blanks, ``(``, anything, ``)`` as its last character; without the
brackets it is a plain name. Inside, tokens are an optional ``name =`` followed by a run of
digits and dots; everything else is skipped silently (so ``-`` is dropped and ``1e1`` is two
tokens). A token with a dot is a float, otherwise an int, two dots are refused; unnamed tokens
are positional, and named and positional ones cannot be mixed; a repeated name keeps the last.
"""

from __future__ import annotations

import re

from .base import FirmwareConfigError

__all__ = ["config_entries", "split_type", "PARAMETERS"]

#: The parameters of master's types, in positional order.
PARAMETERS = {"zv": (), "mzv": ("n", "t", "tau"), "zvd": (), "ei": ("v_tol",),
              "2hump_ei": (), "3hump_ei": ()}  # fmt: skip

#: A comment: ``#`` or ``;`` at the start of a line or after a blank (Python's configparser
#: inline comments, as Klipper reads its config; ``mzv(n=4; t=1.2)`` keeps its ``;``).
_COMMENT = re.compile(r"(?:^|(?<=\s))[#;]")
_TOKEN = re.compile(r"(?:(\w+)\s*=\s*)?([0-9.]+)")


def config_entries(text: str) -> dict[str, str]:
    """Keys -> values from config lines (``key: value`` / ``key = value``) and G-code words.

    Parameters
    ----------
    text : str
        An ``[input_shaper]`` section or ``SET_INPUT_SHAPER`` lines; ``#`` and ``;`` start
        comments and an indented line continues the previous key's list.

    Returns
    -------
    dict of str to str
        Lower-case keys. Values of ``SET_INPUT_SHAPER`` words are lower-cased, as the command
        does; config values are kept as written. A key from a ``SET_INPUT_SHAPER`` line is
        also recorded as ``"<key>#gcode"``.
    """
    out: dict[str, str] = {}
    key = None
    for raw in text.splitlines():
        line = _COMMENT.split(raw, 1)[0].rstrip()
        if not line.strip() or line.strip().startswith("["):
            key = None
            continue
        if raw[:1].isspace() and key is not None:  # continuation line of a list
            out[key] += "," + line.strip()
            continue
        command = re.match(r"\s*SET_INPUT_SHAPER\b", line, re.I)
        m = re.match(r"\s*([A-Za-z_][\w]*)\s*[:=]\s*(.*)$", line)
        key = None
        if m and not command:
            key = m.group(1).lower()
            out[key] = m.group(2).strip()
            out.pop(f"{key}#gcode", None)
        elif command:
            for k, v in re.findall(r"\b([A-Za-z_]+)=(\S+)", line):
                out[k.lower()] = v.lower()
                out[f"{k.lower()}#gcode"] = "1"
    return out


def _value(token: str):
    if token.count(".") > 1:
        raise FirmwareConfigError(f"malformed number {token!r} in the shaper parameters")
    return float(token) if "." in token else int(token)


def split_type(value: str, parameterised: bool) -> tuple[str, dict]:
    """The type name and its parameters in a ``shaper_type`` value, as the release reads it.

    Parameters
    ----------
    value : str
        The value (already lower-cased where the release lower-cases it).
    parameterised : bool
        Whether the release reads ``name(...)`` (Klipper master); otherwise the whole value
        is the name.

    Returns
    -------
    tuple of (str, dict)
        The name and ``{parameter: int or float}`` by name (positional values are assigned
        in :data:`PARAMETERS` order).

    Raises
    ------
    FirmwareConfigError
        Two dots in a number, named and positional values mixed, more positional values than
        the type takes, or a parameter the type does not have.
    """
    value = value.strip()
    m = re.match(r"(\w+)\s*\((.*)\)$", value, re.S) if parameterised else None
    if m is None:
        return value, {}
    name, inside = m.group(1), m.group(2)
    named, positional = {}, []
    for key, token in _TOKEN.findall(inside):
        if key:
            named[key] = _value(token)
        else:
            positional.append(_value(token))
    if named and positional:
        raise FirmwareConfigError(
            f"shaper_type {value!r}: named and positional parameters cannot be mixed"
        )
    allowed = PARAMETERS.get(name, ())
    if len(positional) > len(allowed):
        raise FirmwareConfigError(
            f"shaper_type {value!r}: {name} takes at most {len(allowed)} parameter(s) "
            f"({', '.join(allowed) or 'none'}), got {len(positional)}"
        )
    named.update(zip(allowed, positional, strict=False))
    unknown = sorted(set(named) - set(allowed))
    if name in PARAMETERS and unknown:
        raise FirmwareConfigError(
            f"shaper_type {value!r}: {name} has no parameter {', '.join(unknown)} "
            f"(it takes: {', '.join(allowed) or 'none'}; names are case-sensitive)"
        )
    return name, named
