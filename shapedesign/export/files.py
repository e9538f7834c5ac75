"""File exports of a shaper (JSON, CSV, C header), each with a parser back.

Every format is a pair ``to_<format>(shaper, ...) -> str`` / ``parse_<format>(text) -> Shaper``
registered in :data:`FORMATS`, so that round trips are tested rather than assumed. Unit
conventions, common to all formats unless a format says otherwise:

- amplitudes are dimensionless fractions of the command (a positive shaper sums to 1);
- times are seconds after the first impulse (the first impulse is at 0);
- a *sample index* is ``round(t / sample_time)``: the impulse's delay in controller samples.

Firmware config text (Klipper, Kalico, RepRapFirmware 3.5 / 3.6, Marlin) is written by
:mod:`shapedesign.firmware`, whose targets read back and verify what the firmware executes.
"""

from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal

import numpy as np

from ..core.discretize import DISCRETIZE_METHODS
from ..realtime import c_emitter as c
from ..shaper import Shaper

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
    "grid_literal",
]


def _numbers(text: str, sep: str, what: str) -> np.ndarray:
    parts = [p.strip() for p in text.replace("\n", sep).split(sep) if p.strip()]
    try:
        values = np.array([float(p) for p in parts], dtype=float)
    except ValueError:
        raise ValueError(f"{what} must be numbers separated by {sep!r}, got {text!r}") from None
    if values.size == 0:
        raise ValueError(f"{what} is empty")
    return values


# -- JSON -----------------------------------------------------------------------------------
def to_json(shaper: Shaper, indent: int | None = 2) -> str:
    """JSON ``{"amplitudes": [...], "times": [...], "name": ...}``; times in seconds.

    Floats are written with full (round-trip) precision.

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    indent : int, optional
        JSON indentation.
    """
    return json.dumps(shaper.to_dict(), indent=indent) + "\n"


def parse_json(text: str) -> Shaper:
    """Inverse of :func:`to_json`; also reads a ``shapedesign solve --json`` result file.

    Parameters
    ----------
    text : str
        The file's text.
    """
    return Shaper.from_json(text)


def grid_literal(value: float, sample_time: float | None) -> str:
    """``repr`` of ``value``, or of the nearest double to the decimal ``k * sample_time``.

    A time on the sample grid is ``k * sample_time`` in exact decimal arithmetic; the double a
    design holds is the binary product (``13 * 0.001 = 0.013000000000000001``), one unit in the
    last place away. Written as the decimal (``0.013``) it reads back as the double nearest to
    the intended time, and a file shows the numbers a person typed. Values off the grid, and
    all values without ``sample_time``, keep their round-trip ``repr``.

    Parameters
    ----------
    value : float
        A time, s.
    sample_time : float or None
        The grid's period, s.
    """
    x = float(value)
    if sample_time is None or not np.isfinite(x):
        return repr(x)
    k = round(x / sample_time)
    grid = float(Decimal(repr(float(sample_time))) * k)
    return repr(grid) if abs(grid - x) <= 4 * np.spacing(max(abs(x), abs(grid))) else repr(x)


# -- CSV ------------------------------------------------------------------------------------
def to_csv(shaper: Shaper, sample_time: float | None = None) -> str:
    """CSV with header ``index,time_s,amplitude`` (plus ``sample_index`` with ``sample_time``).

    ``time_s`` in seconds, ``amplitude`` dimensionless; lines starting with ``#`` are comments.
    With ``sample_time`` the shaper must already lie on the sample grid (see
    :meth:`Shaper.discretize`); ``sample_index = round(time_s / sample_time)``, and each time
    is written as the decimal ``sample_index * sample_time`` (:func:`grid_literal`).

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    sample_time : float, optional
        Add the sample index for this period, s (the shaper must lie on its grid).
    """
    indices = None if sample_time is None else shaper.sample_indices(sample_time)
    dt = None if sample_time is None else float(sample_time)
    out = io.StringIO()
    out.write(f"# shaper {shaper.name or '(unnamed)'}: {shaper.n_impulses} impulses, ")
    duration = grid_literal(shaper.duration, dt)
    out.write(f"duration {duration} s; time_s in seconds, amplitude dimensionless\n")
    header = ["index", "time_s", "amplitude"]
    if sample_time is not None:
        out.write(f"# sample_time {dt!r} s\n")
        header.append("sample_index")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for i, (a, t) in enumerate(zip(shaper.amplitudes, shaper.times, strict=True)):
        row = [i, grid_literal(t, dt), repr(float(a))]
        if indices is not None:
            row.append(int(indices[i]))
        writer.writerow(row)
    return out.getvalue()


def parse_csv(text: str) -> Shaper:
    """Inverse of :func:`to_csv`: reads the ``time_s`` and ``amplitude`` columns.

    Parameters
    ----------
    text : str
        The file's text.
    """
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 2:
        raise ValueError("shaper CSV has no data rows")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in ("time_s", "amplitude") if c not in header]
    if missing:
        raise ValueError(f"shaper CSV has no column {', '.join(missing)} (columns: {header})")
    ti, ai = header.index("time_s"), header.index("amplitude")
    times, amps = [], []
    for n, row in enumerate(rows[1:], start=2):
        try:
            times.append(float(row[ti]))
            amps.append(float(row[ai]))
        except (ValueError, IndexError):
            raise ValueError(f"shaper CSV row {n}: expected numbers, got {row}") from None
    return Shaper(amps, times)


# -- C header -------------------------------------------------------------------------------
def to_c_header(
    shaper: Shaper,
    sample_time: float | None = None,
    prefix: str = "SHAPER",
    method: str = "linear",
) -> str:
    """C header with the impulse arrays, and their sample-index form for ``sample_time``.

    Defines ``<P>_N_IMPULSES``, ``<P>_DURATION_S``, ``double <P>_AMPLITUDES[]`` (dimensionless)
    and ``double <P>_TIMES_S[]`` (seconds). With ``sample_time`` (seconds) it adds
    ``<P>_SAMPLE_TIME_S``, ``<P>_N_TAPS``, ``double <P>_TAP_AMPLITUDES[]`` and
    ``unsigned <P>_TAP_INDICES[]`` (delay in samples): the shaper itself when it lies on the
    grid, otherwise its :meth:`Shaper.discretize` image with ``method`` (the header says so).
    A real-time filter then computes ``y[k] = sum_i TAP_AMPLITUDES[i] * u[k - TAP_INDICES[i]]``.
    The times of a shaper on the grid are written as decimal multiples of ``sample_time``
    (:func:`grid_literal`).

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    sample_time : float
        Sample period in seconds.
    prefix : str
        Prefix of the C names (any text; made an upper-case identifier).
    method : str
        How off-grid impulses are moved onto the sample grid
        (:func:`shapedesign.core.discretize.discretize`).
    """
    p = c.macro_prefix(prefix)
    if method not in DISCRETIZE_METHODS:
        raise ValueError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
    lines = [
        f"/* Input shaper {shaper.name or '(unnamed)'} written by shapedesign.",
        " * Impulse i has amplitude " + p + "_AMPLITUDES[i] (fraction of the command) at time",
        " * " + p + "_TIMES_S[i] seconds after the first impulse.",
    ]
    taps, grid = None, None
    if sample_time is not None:
        dt = float(sample_time)
        aligned = shaper.is_aligned(dt)
        grid = dt if aligned else None
        taps = shaper if aligned else shaper.discretize(dt, method=method)
        how = "lies on the grid" if aligned else f"moved onto the grid by the {method!r} method"
        lines += [
            f" * Sample-index form for sample time {dt!r} s: the shaper {how};",
            " * y[k] = sum_i " + p + "_TAP_AMPLITUDES[i] * u[k - " + p + "_TAP_INDICES[i]].",
        ]
    lines.append(" */")
    body = f"#define {p}_N_IMPULSES {shaper.n_impulses}\n"
    body += f"#define {p}_DURATION_S {grid_literal(shaper.duration, grid)}\n"
    body += c.array(
        "double", f"{p}_AMPLITUDES", f"{p}_N_IMPULSES", [c.literal(a) for a in shaper.amplitudes]
    )
    times = [grid_literal(t, grid) for t in shaper.times]
    body += c.array("double", f"{p}_TIMES_S", f"{p}_N_IMPULSES", times)
    if taps is not None:
        body += f"\n#define {p}_SAMPLE_TIME_S {c.literal(sample_time)}\n"
        body += f"#define {p}_N_TAPS {taps.n_impulses}\n"
        amplitudes = [c.literal(a) for a in taps.amplitudes]
        body += c.array("double", f"{p}_TAP_AMPLITUDES", f"{p}_N_TAPS", amplitudes)
        indices = [str(int(k)) for k in taps.sample_indices(float(sample_time))]
        body += c.array("unsigned int", f"{p}_TAP_INDICES", f"{p}_N_TAPS", indices)
    return "\n".join(lines) + "\n" + c.guarded(f"{p}_H", body)


def _c_values(text: str, name: str) -> np.ndarray | None:
    match = re.search(rf"\b{name}\s*\[[^\]]*\]\s*=\s*\{{([^}}]*)\}}", text)
    return None if match is None else _numbers(match.group(1), ",", name)


def parse_c_header(text: str, taps: bool = False) -> Shaper:
    """Inverse of :func:`to_c_header`.

    Parameters
    ----------
    text : str
    taps : bool
        Read the sample-index form (``TAP_INDICES * SAMPLE_TIME_S``) instead of the continuous
        arrays.
    """
    match = re.search(r"\bdouble\s+([A-Za-z_]\w*?)_AMPLITUDES\s*\[", text)
    if match is None:
        raise ValueError("C header defines no <PREFIX>_AMPLITUDES array")
    p = match.group(1)
    if not taps:
        amps, times = _c_values(text, f"{p}_AMPLITUDES"), _c_values(text, f"{p}_TIMES_S")
        if times is None:
            raise ValueError(f"C header defines no {p}_TIMES_S array")
        return Shaper(amps, times)
    dt = re.search(rf"#define\s+{p}_SAMPLE_TIME_S\s+(\S+)", text)
    amps, idx = _c_values(text, f"{p}_TAP_AMPLITUDES"), _c_values(text, f"{p}_TAP_INDICES")
    if dt is None or amps is None or idx is None:
        raise ValueError("C header has no sample-index form (written without sample_time)")
    return Shaper(amps, idx * float(dt.group(1)))


# -- registry ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class ExportFormat:
    """One export format: writer, parser, usual file suffix and a one-line description."""

    name: str
    write: Callable[..., str]
    parse: Callable[[str], Shaper]
    suffix: str
    description: str
    sampled: bool = False  # the writer takes sample_time


FORMATS = {
    f.name: f
    for f in (
        ExportFormat("json", to_json, parse_json, ".json", "impulse lists, seconds"),
        ExportFormat(
            "csv", to_csv, parse_csv, ".csv", "index,time_s,amplitude[,sample_index]", True
        ),
        ExportFormat("c", to_c_header, parse_c_header, ".h", "C arrays + sample-index taps", True),
    )
}


def _format(name: str) -> ExportFormat:
    key = str(name).lower()
    if key not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {name!r}")
    return FORMATS[key]


def export_shaper(shaper: Shaper, fmt: str, sample_time: float | None = None, **options) -> str:
    """Text of ``shaper`` in format ``fmt`` (a key of :data:`FORMATS`).

    ``sample_time`` (seconds) is passed to the formats that have a sample-index form (csv, c);
    for csv the shaper is first moved onto the grid with :meth:`Shaper.discretize` when needed.

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    fmt : str
        Format name (a key of :data:`FORMATS`).
    sample_time : float, optional
        Sample period for the sampled forms (CSV, C), s.
    **options : keyword arguments
        Format-specific options (``prefix``, ``method``, ``axis``).

    Raises
    ------
    ValueError
        For an unknown format or option, a ``sample_time`` the format does not use, or one
        longer than an off-grid shaper: its impulses would all land on the first two samples,
        a table that no longer shapes the mode it was designed for.
    """
    spec = _format(fmt)
    if sample_time is not None:
        if not spec.sampled:
            raise ValueError(f"sample_time is not used by format {spec.name!r}")
        method = options.get("method", "linear")
        if method not in DISCRETIZE_METHODS:
            raise ValueError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
        if sample_time > shaper.duration and not shaper.is_aligned(sample_time):
            raise ValueError(
                f"sample_time = {sample_time:g} s is longer than the shaper "
                f"({shaper.duration:.6g} s): every impulse would land on the first two "
                "samples, which no longer shape the mode; use a shorter sample_time, or design "
                "the shaper on this grid (sample_time in the problem file)"
            )
        if spec.name == "csv":  # to_csv takes a shaper on the grid, and no method
            method = options.pop("method", "linear")
            if not shaper.is_aligned(sample_time):
                shaper = shaper.discretize(sample_time, method=method)
        return spec.write(shaper, sample_time=sample_time, **options)
    return spec.write(shaper, **options)


def parse_shaper(text: str, fmt: str) -> Shaper:
    """Shaper read back from the text of format ``fmt``.

    Parameters
    ----------
    text : str
        The file's text.
    fmt : str
        Format name (a key of :data:`FORMATS`).
    """
    return _format(fmt).parse(text)
