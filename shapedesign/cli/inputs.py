"""What the command line reads: shaper files in any format, and where shipped problems live.

Problem files are read by their kind's handler (:mod:`.kinds`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from .errors import InputError

__all__ = [
    "load_shaper_file",
    "load_input_shapers",
    "shaper_format",
    "find_problems_dir",
    "problem_path",
    "json_error",
    "echoed_spec",
]


def json_error(path: Path, exc: json.JSONDecodeError) -> InputError:
    """The bad-input error of malformed JSON in ``path``, with its line and column.

    Parameters
    ----------
    path : Path
        The file.
    exc : json.JSONDecodeError
        The parser's error.
    """
    return InputError(f"{path}:{exc.lineno}: malformed JSON: {exc.msg} (column {exc.colno})")


def shaper_format(fmt: str, option: str = "--format") -> str:
    """``fmt`` checked against the file formats and firmware targets (InputError naming them)."""
    from ..export.files import FORMATS
    from ..firmware import TARGETS

    key = str(fmt).strip().lower()
    if key == "rrf":
        raise InputError(
            f"{option} rrf: RepRapFirmware 3.5 and 3.6 read the same M593 line as different "
            "shapers; expected rrf-3.5 or rrf-3.6"
        )
    if key not in FORMATS and key not in TARGETS:
        raise InputError(f"{option} {fmt}: expected one of {', '.join([*FORMATS, *TARGETS])}")
    return key


def load_shaper_file(path: Path, fmt: str | None = None, axis: str | None = None):
    """A shaper from a file: JSON (a shaper or a ``solve --json`` result), an export format, or
    a firmware config (the shaper that firmware executes, :func:`shapedesign.firmware.parse`).

    The format comes from ``fmt`` or the suffix (``.json``, ``.csv``, ``.h``; ``.cfg`` is read
    as a Kalico bleeding-edge ``[input_shaper]`` section, the release that also reads custom
    lists; G-code needs ``fmt``: ``rrf-3.5``,
    ``rrf-3.6`` or ``marlin-ft`` read it differently). ``axis`` selects the config's axis.
    Returns ``(shaper, data)`` with ``data`` the parsed JSON mapping (or ``None``).

    Raises
    ------
    InputError
        Naming the file, the field and what was expected.
    """
    from ..export.files import parse_shaper
    from ..firmware import TARGETS, FirmwareConfigError
    from ..firmware import parse as firmware_parse
    from ..shaper import Shaper

    by_suffix = {".json": "json", ".csv": "csv", ".h": "c", ".cfg": "kalico-bleeding-edge"}
    if fmt is None and path.suffix.lower() in (".g", ".gcode", ".nc"):
        raise InputError(
            f"{path}: G-code needs --format (or --firmware) rrf-3.5, rrf-3.6 or marlin-ft: "
            "they execute the same text differently"
        )
    fmt = shaper_format(fmt) if fmt else by_suffix.get(path.suffix.lower(), "json")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read shaper file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        reason = f"not UTF-8 text ({exc.reason})"
        raise InputError(f"{path}: cannot read shaper file: {reason}") from None
    if not text.strip():
        raise InputError(f"{path}: shaper file is empty")
    if fmt in TARGETS:
        try:
            return firmware_parse(text, fmt, axis), None
        except (FirmwareConfigError, ValueError) as exc:
            raise InputError(f"{path}: {fmt} would not load this config: {exc}") from None
    if fmt != "json":
        try:
            return parse_shaper(text, fmt), None
        except ValueError as exc:
            raise InputError(f"{path}: not a {fmt} shaper: {exc}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise json_error(path, exc) from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object with amplitudes and times")
    if data.get("kind") == "command":
        raise InputError(f"{path}: a kind: command result holds an input signal, not a shaper")
    body, where = data, ""
    if "shaper" in data:
        body, where = data["shaper"], "shaper."
        if not isinstance(body, dict):
            state = data.get("status", "unknown")
            raise InputError(f"{path}: field shaper: no shaper in this result (status {state})")
    for key in ("amplitudes", "times"):
        if key not in body:
            raise InputError(f"{path}: field {where}{key}: required field is missing")
        if not isinstance(body[key], list):
            raise InputError(f"{path}: field {where}{key}: expected a list of numbers")
    try:
        return Shaper.from_dict(body), data
    except ValueError as exc:
        raise InputError(f"{path}: field {where.rstrip('.') or 'shaper'}: {exc}") from None


def echoed_spec(data) -> dict | None:
    """The problem a ``solve --json`` result echoes (its ``problem.spec`` mapping), or ``None``.

    Parameters
    ----------
    data : dict or None
        The parsed result file (:func:`load_shaper_file`'s second value).
    """
    echoed = (data or {}).get("problem")
    echoed = echoed.get("spec") if isinstance(echoed, dict) else None
    return echoed if isinstance(echoed, dict) else None


def find_problems_dir() -> Path | None:
    """The problems folder to list: ``$SHAPEDESIGN_PROBLEMS``, ``./problems``, or the shipped
    one (installed with the package, :mod:`shapedesign.problems`)."""
    from ..problems import FOLDER

    for c in (os.environ.get("SHAPEDESIGN_PROBLEMS"), Path.cwd() / "problems", FOLDER):
        if c and Path(c).is_dir():
            return Path(c)
    return None


def problem_path(path: Path) -> Path:
    """``path`` itself when it exists, else the shipped problem of that name (``crane``).

    Parameters
    ----------
    path : Path
        A problem file, or the name of a shipped one.
    """
    if path.exists():
        return path
    from ..problems import find

    return find(str(path)) or path


def load_input_shapers(path: Path, data, spec):
    """The shapers of a multi-input result file (``"shapers"``: one per input of ``spec``)."""
    from ..shaper import Shaper

    body = (data or {}).get("shapers")
    if not isinstance(body, list) or len(body) != spec.inputs:
        raise InputError(
            f"{path}: field shapers: expected a list of {spec.inputs} shapers (one per input), "
            f"as written by solve --json for a multi-input problem"
        )
    try:
        return [Shaper.from_dict(s) for s in body]
    except (TypeError, ValueError, KeyError) as exc:
        raise InputError(f"{path}: field shapers: {exc}") from None
