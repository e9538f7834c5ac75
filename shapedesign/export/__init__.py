"""File exports of a shaper (JSON, CSV, C header), each with its parser back (:mod:`.files`).

Firmware config text is written and read by :mod:`shapedesign.firmware`.
"""

from __future__ import annotations

from .files import (
    FORMATS,
    ExportFormat,
    export_shaper,
    parse_c_header,
    parse_csv,
    parse_json,
    parse_shaper,
    to_c_header,
    to_csv,
    to_json,
)

__all__ = [
    "FORMATS",
    "ExportFormat",
    "export_shaper",
    "parse_shaper",
    "to_json",
    "parse_json",
    "to_csv",
    "parse_csv",
    "to_c_header",
    "parse_c_header",
]
