"""Exports of a shaper to the forms controllers and motion firmware read, each with a parser back.

Every format is a pair ``to_<format>(shaper, ...) -> str`` / ``parse_<format>(text) -> Shaper``
registered in :data:`FORMATS`, so that round trips are tested rather than assumed. Unit
conventions, common to all formats unless a format says otherwise:

- amplitudes are dimensionless fractions of the command (a positive shaper sums to 1);
- times are seconds after the first impulse (the first impulse is at 0);
- a *sample index* is ``round(t / sample_time)``: the impulse's delay in controller samples.

Firmware forms:

- **RepRapFirmware** ``M593 P"custom" H... T...`` (RRF 3.4 and later, ``AxisShaper.cpp``): ``H``
  lists the *running sums* of the amplitudes for every impulse except the last (the last is 1,
  implied), ``T`` lists the *durations* in seconds between consecutive impulses, both separated
  by ``:``. RRF accepts at most four ``H`` values (five impulses).
- **Klipper** ``[input_shaper]`` with ``shaper_type_x: custom``: ``shaper_a_x`` lists the
  amplitudes and ``shaper_t_x`` the impulse times in seconds, comma-separated. Klipper divides
  the amplitudes by their sum and rejects shapers longer than 0.2 s, with more than five
  impulses or with an amplitude below 0.001 in magnitude.

:func:`firmware_warnings` says when a shaper is outside what a firmware accepts; the export still
writes it (a user may run patched firmware), the CLI prints the warnings.
"""

from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .discretize import DISCRETIZE_METHODS
from .shaper import Shaper

__all__ = [
    "FORMATS",
    "ExportFormat",
    "export_shaper",
    "parse_shaper",
    "firmware_warnings",
    "to_json",
    "parse_json",
    "to_csv",
    "parse_csv",
    "to_c_header",
    "parse_c_header",
    "to_rrf",
    "parse_rrf",
    "to_klipper",
    "parse_klipper",
]

#: Most impulses RepRapFirmware's custom shaper takes (``MaxExtraImpulses = 4`` plus the first).
RRF_MAX_IMPULSES = 5
#: Most impulses Klipper's step generator holds (``pulses[5]`` in ``kin_shaper.c``).
KLIPPER_MAX_IMPULSES = 5
#: Longest shaper Klipper's custom shaper accepts, seconds.
KLIPPER_MAX_DURATION = 0.2
#: Smallest amplitude magnitude Klipper's custom shaper accepts.
KLIPPER_MIN_AMPLITUDE = 0.001


def _fixed(x: float, digits: int = 12) -> str:
    """Fixed-point text without exponent (G-code parsers do not all read ``1e-5``)."""
    text = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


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
    """
    return json.dumps(shaper.to_dict(), indent=indent) + "\n"


def parse_json(text: str) -> Shaper:
    """Inverse of :func:`to_json`; also reads a ``shapedesign solve --json`` result file."""
    return Shaper.from_json(text)


# -- CSV ------------------------------------------------------------------------------------
def to_csv(shaper: Shaper, sample_time: float | None = None) -> str:
    """CSV with header ``index,time_s,amplitude`` (plus ``sample_index`` with ``sample_time``).

    ``time_s`` in seconds, ``amplitude`` dimensionless; lines starting with ``#`` are comments.
    With ``sample_time`` the shaper must already lie on the sample grid (see
    :meth:`Shaper.discretize`); ``sample_index = round(time_s / sample_time)``.
    """
    out = io.StringIO()
    out.write(f"# shaper {shaper.name or '(unnamed)'}: {shaper.n_impulses} impulses, ")
    out.write(f"duration {shaper.duration!r} s; time_s in seconds, amplitude dimensionless\n")
    header = ["index", "time_s", "amplitude"]
    indices = None
    if sample_time is not None:
        indices = shaper.sample_indices(sample_time)
        out.write(f"# sample_time {float(sample_time)!r} s\n")
        header.append("sample_index")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for i, (a, t) in enumerate(zip(shaper.amplitudes, shaper.times, strict=True)):
        row = [i, repr(float(t)), repr(float(a))]
        if indices is not None:
            row.append(int(indices[i]))
        writer.writerow(row)
    return out.getvalue()


def parse_csv(text: str) -> Shaper:
    """Inverse of :func:`to_csv`: reads the ``time_s`` and ``amplitude`` columns."""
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
def _c_identifier(prefix: str) -> str:
    ident = re.sub(r"[^0-9A-Za-z_]", "_", prefix).upper() or "SHAPER"
    return "_" + ident if ident[0].isdigit() else ident


def _c_array(ctype: str, name: str, count: str, values) -> str:
    body = ",\n    ".join(values)
    return f"static const {ctype} {name}[{count}] = {{\n    {body}\n}};\n"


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
    """
    p = _c_identifier(prefix)
    if method not in DISCRETIZE_METHODS:
        raise ValueError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
    lines = [
        f"/* Input shaper {shaper.name or '(unnamed)'} written by shapedesign.",
        " * Impulse i has amplitude " + p + "_AMPLITUDES[i] (fraction of the command) at time",
        " * " + p + "_TIMES_S[i] seconds after the first impulse.",
    ]
    taps = None
    if sample_time is not None:
        dt = float(sample_time)
        aligned = shaper.is_aligned(dt)
        taps = shaper if aligned else shaper.discretize(dt, method=method)
        how = "lies on the grid" if aligned else f"moved onto the grid by the {method!r} method"
        lines += [
            f" * Sample-index form for sample time {dt!r} s: the shaper {how};",
            " * y[k] = sum_i " + p + "_TAP_AMPLITUDES[i] * u[k - " + p + "_TAP_INDICES[i]].",
        ]
    lines.append(" */")
    guard = f"{p}_H"
    out = "\n".join(lines) + f"\n#ifndef {guard}\n#define {guard}\n\n"
    out += f"#define {p}_N_IMPULSES {shaper.n_impulses}\n"
    out += f"#define {p}_DURATION_S {shaper.duration!r}\n"
    out += _c_array(
        "double", f"{p}_AMPLITUDES", f"{p}_N_IMPULSES", [repr(float(a)) for a in shaper.amplitudes]
    )
    out += _c_array(
        "double", f"{p}_TIMES_S", f"{p}_N_IMPULSES", [repr(float(t)) for t in shaper.times]
    )
    if taps is not None:
        out += f"\n#define {p}_SAMPLE_TIME_S {float(sample_time)!r}\n"
        out += f"#define {p}_N_TAPS {taps.n_impulses}\n"
        out += _c_array(
            "double",
            f"{p}_TAP_AMPLITUDES",
            f"{p}_N_TAPS",
            [repr(float(a)) for a in taps.amplitudes],
        )
        out += _c_array(
            "unsigned int",
            f"{p}_TAP_INDICES",
            f"{p}_N_TAPS",
            [str(int(k)) for k in taps.sample_indices(float(sample_time))],
        )
    return out + f"\n#endif /* {guard} */\n"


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


# -- RepRapFirmware ---------------------------------------------------------------------------
def to_rrf(shaper: Shaper) -> str:
    """RepRapFirmware ``M593 P"custom" H<running sums> T<durations>`` line.

    ``H`` holds ``A_0, A_0 + A_1, ...`` for every impulse but the last, ``T`` the durations
    ``t_{i+1} - t_i`` in seconds (RRF converts them to step clocks). RRF implies the final
    running sum 1, so the shaper must have unity DC gain.

    Raises
    ------
    ValueError
        When ``sum(A) != 1`` (the format cannot express it).

    A single unit impulse is no shaping at all and is written ``M593 P"none"``.
    """
    if abs(shaper.dc_gain - 1.0) > 1e-9:
        raise ValueError(
            f"shaper amplitudes must sum to 1 for RepRapFirmware (they sum to {shaper.dc_gain!r}); "
            "use normalized()"
        )
    if shaper.n_impulses == 1:
        return 'M593 P"none" ; shapedesign: a single impulse, no shaping\n'
    h = ":".join(_fixed(x) for x in shaper.partial_sums[:-1])
    t = ":".join(_fixed(x) for x in np.diff(shaper.times))
    label = f" ; shapedesign {shaper.name}" if shaper.name else " ; shapedesign custom shaper"
    return f'M593 P"custom" H{h} T{t}{label}\n'


def parse_rrf(text: str) -> Shaper:
    """Inverse of :func:`to_rrf`: reads the ``H`` and ``T`` lists of an ``M593`` line."""
    line = next((ln for ln in text.splitlines() if re.match(r"\s*M593\b", ln, re.I)), None)
    if line is None:
        raise ValueError("no M593 line found")
    line = line.split(";", 1)[0]
    if re.search(r'\bP"none"', line, re.I):
        return Shaper([1.0], [0.0])
    h = re.search(r"\bH([-0-9.:eE+]+)", line)
    t = re.search(r"\bT([-0-9.:eE+]+)", line)
    if h is None or t is None:
        raise ValueError(f"M593 line needs both H and T lists, got {line.strip()!r}")
    sums, durations = _numbers(h.group(1), ":", "H"), _numbers(t.group(1), ":", "T")
    if sums.size != durations.size:
        raise ValueError(f"H has {sums.size} values but T has {durations.size}")
    amps = np.diff(np.concatenate([[0.0], sums, [1.0]]))
    return Shaper(amps, np.concatenate([[0.0], np.cumsum(durations)]))


# -- Klipper ----------------------------------------------------------------------------------
def to_klipper(shaper: Shaper, axis: str = "x") -> str:
    """Klipper ``[input_shaper]`` section for a custom shaper on ``axis``.

    ``shaper_a_<axis>`` lists the amplitudes (Klipper divides them by their sum),
    ``shaper_t_<axis>`` the impulse times in seconds; a commented ``SET_INPUT_SHAPER`` line
    gives the same at run time.
    """
    axis = str(axis).lower()
    if axis not in ("x", "y", "z"):
        raise ValueError(f"axis must be 'x', 'y' or 'z', got {axis!r}")
    a = [repr(float(x)) for x in shaper.amplitudes]
    t = [repr(float(x)) for x in shaper.times]
    up = axis.upper()
    return (
        f"# Input shaper {shaper.name or '(unnamed)'} written by shapedesign: "
        "amplitudes dimensionless, times in seconds.\n"
        f"# SET_INPUT_SHAPER SHAPER_TYPE_{up}=custom SHAPER_A_{up}={','.join(a)} "
        f"SHAPER_T_{up}={','.join(t)}\n"
        "[input_shaper]\n"
        f"shaper_type_{axis}: custom\n"
        f"shaper_a_{axis}: {', '.join(a)}\n"
        f"shaper_t_{axis}: {', '.join(t)}\n"
    )


def parse_klipper(text: str, axis: str | None = None) -> Shaper:
    """Inverse of :func:`to_klipper`, normalised as Klipper uses it (amplitudes / their sum).

    Reads ``shaper_a_<axis>`` / ``shaper_t_<axis>`` from config lines or a
    ``SET_INPUT_SHAPER`` command; ``axis`` defaults to the first one found.
    """
    body = "\n".join(ln for ln in text.splitlines() if not ln.lstrip().startswith("#"))
    which = "[xyz]" if axis is None else re.escape(str(axis).lower())

    def entry(key):
        # Config lines: 'key: v1, v2' (or 'key = ...'); G-code: 'KEY=v1,v2' up to the next space.
        m = re.search(rf"^\s*({key})\s*[:=]\s*([^\n]+)$", body, re.I | re.M)
        if m is None:
            m = re.search(rf"\b({key})=(\S+)", body, re.I)
        return m

    a = entry(f"shaper_a_{which}")
    if a is None:
        raise ValueError(f"no shaper_a_{axis or '<axis>'} entry found")
    found = a.group(1)[-1].lower()
    t = entry(f"shaper_t_{found}")
    if t is None:
        raise ValueError(f"no shaper_t_{found} entry found")
    amps = _numbers(a.group(2), ",", "shaper_a")
    times = _numbers(t.group(2), ",", "shaper_t")
    if amps.size != times.size:
        raise ValueError(f"shaper_a has {amps.size} values but shaper_t has {times.size}")
    if amps.sum() <= 0:
        raise ValueError("shaper_a must sum to a positive number")
    return Shaper.from_impulses(amps / amps.sum(), times)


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
        ExportFormat("rrf", to_rrf, parse_rrf, ".g", 'RepRapFirmware M593 P"custom" H.. T..'),
        ExportFormat("klipper", to_klipper, parse_klipper, ".cfg", "Klipper shaper_a/shaper_t"),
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
    """
    spec = _format(fmt)
    if sample_time is not None:
        if not spec.sampled:
            raise ValueError(f"sample_time is not used by format {spec.name!r}")
        if spec.name == "csv" and not shaper.is_aligned(sample_time):
            shaper = shaper.discretize(sample_time, method=options.pop("method", "linear"))
        return spec.write(shaper, sample_time=sample_time, **options)
    return spec.write(shaper, **options)


def parse_shaper(text: str, fmt: str) -> Shaper:
    """Shaper read back from the text of format ``fmt``."""
    return _format(fmt).parse(text)


def firmware_warnings(shaper: Shaper, fmt: str) -> list[str]:
    """What a firmware would reject or misread about ``shaper`` in format ``fmt`` (may be [])."""
    key = _format(fmt).name
    out = []
    if key == "rrf":
        if shaper.n_impulses > RRF_MAX_IMPULSES:
            out.append(
                f"RepRapFirmware takes at most {RRF_MAX_IMPULSES} impulses; "
                f"this shaper has {shaper.n_impulses}"
            )
        sums = shaper.partial_sums
        if np.any(sums < -1e-12) or np.any(sums > 1 + 1e-12):
            out.append("running sums leave [0, 1]; RepRapFirmware expects coefficients in [0, 1]")
    elif key == "klipper":
        if shaper.n_impulses > KLIPPER_MAX_IMPULSES:
            out.append(
                f"Klipper takes at most {KLIPPER_MAX_IMPULSES} impulses; "
                f"this shaper has {shaper.n_impulses}"
            )
        if shaper.duration > KLIPPER_MAX_DURATION:
            out.append(
                f"Klipper rejects custom shapers longer than {KLIPPER_MAX_DURATION} s "
                f"(this one lasts {shaper.duration:.6g} s)"
            )
        if np.min(np.abs(shaper.amplitudes)) < KLIPPER_MIN_AMPLITUDE:
            out.append(f"Klipper rejects amplitudes smaller than {KLIPPER_MIN_AMPLITUDE}")
    return out
