"""C99 source for a controller: the circular-buffer shaper of :mod:`shapedesign.realtime`.

:func:`generate_c` writes a self-contained header/source pair implementing the same algorithm
as :class:`~shapedesign.realtime.ShaperFilter` (Singhose Fig. 9.17) for one shaper at one
sample time: the impulse table is a ``static const`` array, the buffer a fixed-size array inside
a state struct the caller owns, so there is no allocation, no library call beyond ``<stddef.h>``,
and saving the filter's state is a struct copy. The generated step adds each impulse's share in
the same order as :meth:`ShaperFilter.step`, so with IEEE doubles (and no fused multiply-add
contraction) the outputs agree with Python to the last bit or very nearly.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..shaper import Shaper
from . import c_emitter as c
from .filter import DEFAULT_DISCRETIZE_METHOD, ShaperFilter

__all__ = ["CFilterSource", "generate_c", "generate_schedule_c", "C_REAL_TYPES"]

#: Floating-point types the generated code can use, with their literal suffix.
C_REAL_TYPES = {"double": "", "float": "f"}


@dataclass(frozen=True)
class CFilterSource:
    """A generated C99 header/source pair.

    Attributes
    ----------
    name : str
        C identifier prefix of every generated symbol (``<name>_step``, ``<name>_state``, ...).
    header, source : str
        Text of ``<name>.h`` and ``<name>.c``.
    """

    name: str
    header: str
    source: str

    @property
    def header_name(self) -> str:
        """File name of the header."""
        return f"{self.name}.h"

    @property
    def source_name(self) -> str:
        """File name of the source."""
        return f"{self.name}.c"

    def write(self, directory) -> tuple[Path, Path]:
        """Write both files into ``directory`` (created if missing); returns their paths.

        Parameters
        ----------
        directory : str or Path
            Folder to write into (created if missing).
        """
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        h, c = out / self.header_name, out / self.source_name
        h.write_text(self.header)
        c.write_text(self.source)
        return h, c


def generate_c(
    shaper: Shaper | ShaperFilter,
    sample_time: float | None = None,
    name: str = "input_shaper",
    real: str = "double",
    method: str = DEFAULT_DISCRETIZE_METHOD,
    frequency: float | None = None,
    damping_ratio: float = 0.0,
) -> CFilterSource:
    """Generate a C99 header/source pair implementing the streaming shaper.

    Parameters
    ----------
    shaper : Shaper or ShaperFilter
        The shaper (then ``sample_time`` is required) or a filter already built (then
        ``sample_time`` must be omitted). Off-grid impulses are discretised as by
        :class:`~shapedesign.realtime.ShaperFilter` (``method``, ``frequency``,
        ``damping_ratio``).
    sample_time : float, optional
        Controller sample period in seconds.
    name : str
        Prefix of the generated symbols and files; a C identifier.
    real : {"double", "float"}
        Floating-point type of the command and of the buffer.
    method : str
        How off-grid impulses are moved onto the sample grid
        (:func:`shapedesign.core.discretize.discretize`).
    frequency : float, optional
        Mode in Hz for ``method="phase"``.
    damping_ratio : float
        That mode's damping ratio.

    Returns
    -------
    CFilterSource
        The header declares ``<name>_state`` (buffer of ``<NAME>_BUFFER_LENGTH`` values and a
        head index), ``<name>_reset(state, value)``, ``<name>_step(state, u)`` and
        ``<name>_process(state, in, out, n)``, with the same meaning as
        :meth:`ShaperFilter.reset`, :meth:`~ShaperFilter.step` and
        :meth:`~ShaperFilter.process`.

    Raises
    ------
    ValueError
        Naming ``name``, ``real`` or ``sample_time`` when they are invalid.
    """
    filt = _as_filter(shaper, sample_time, method, frequency, damping_ratio)
    name = c.identifier(name)
    if real not in C_REAL_TYPES:
        raise ValueError(f"real must be one of {tuple(C_REAL_TYPES)}, got {real!r}")
    banner = _banner(name, filt)
    header = banner + _header(name, real, filt)
    source = banner + _source(name, real, filt)
    return CFilterSource(name=name, header=header, source=source)


def _as_filter(shaper, sample_time, method, frequency, damping_ratio) -> ShaperFilter:
    """The filter to generate code for: ``shaper`` itself, or one built from a shaper."""
    if isinstance(shaper, ShaperFilter):
        if sample_time is not None:
            raise ValueError("sample_time must be omitted when a ShaperFilter is given")
        return shaper
    if sample_time is None:
        raise ValueError("sample_time is required when a Shaper is given")
    return ShaperFilter(shaper, sample_time, method, frequency, damping_ratio)


def _banner(name: str, filt: ShaperFilter) -> str:
    """The comment heading both files: the impulse table."""
    impulses = "\n".join(
        f" *   {i:3d}  A = {a: .17g}  t = {t:.9g} s  ({int(k)} samples)"
        for i, (a, t, k) in enumerate(
            zip(filt.amplitudes, filt.shaper.times, filt.delays, strict=True)
        )
    )
    return (
        f"/* Input shaper '{name}': {filt.shaper.n_impulses} impulses at sample time "
        f"{filt.sample_time!r} s.\n"
        " * Generated by shapedesign (circular-buffer filter, Singhose Fig. 9.17); do not edit.\n"
        f"{impulses}\n */\n"
    )


def _header(name: str, real: str, filt: ShaperFilter) -> str:
    """The header below the banner: sizes, the state struct and the three functions."""
    macro = name.upper()
    return f"""#ifndef {macro}_H
#define {macro}_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {{
#endif

#define {macro}_N_IMPULSES {filt.shaper.n_impulses}u
#define {macro}_DELAY_SAMPLES {filt.delay_samples}u
#define {macro}_BUFFER_LENGTH {filt.buffer_length}u
#define {macro}_SAMPLE_TIME {c.literal(filt.sample_time)}

/* Whole filter state; copy the struct to save it, copy it back to resume. */
typedef struct {{
    {real} buffer[{macro}_BUFFER_LENGTH];
    size_t head;
}} {name}_state;

/* Bring the filter to rest at `value`, as if `value` had been its input forever. */
void {name}_reset({name}_state *state, {real} value);

/* Shape one command sample; returns the sample to send now. */
{real} {name}_step({name}_state *state, {real} u);

/* Shape n consecutive samples; `in` and `out` may be the same array. */
void {name}_process({name}_state *state, const {real} *in, {real} *out, size_t n);

#ifdef __cplusplus
}}
#endif

#endif /* {macro}_H */
"""


def _source(name: str, real: str, filt: ShaperFilter) -> str:
    """The source below the banner: the impulse tables and the filter's functions."""
    suffix = C_REAL_TYPES[real]
    zero = "0.0" + suffix
    macro = name.upper()
    amplitudes = c.array(
        real,
        f"{name}_amplitudes",
        f"{macro}_N_IMPULSES",
        [c.literal(a, suffix) for a in filt.amplitudes],
    )
    delays = c.array(
        "size_t", f"{name}_delays", f"{macro}_N_IMPULSES", [f"{int(k)}u" for k in filt.delays]
    )
    return f"""#include "{name}.h"

{amplitudes}
{delays}
void {name}_reset({name}_state *state, {real} value)
{{
    size_t i, j;
    for (j = 0; j < {macro}_BUFFER_LENGTH; ++j) {{
        state->buffer[j] = {zero};
    }}
    /* Slot j ahead holds the shares of every impulse delayed by more than j samples. */
    for (i = 0; i < {macro}_N_IMPULSES; ++i) {{
        for (j = 0; j < {name}_delays[i]; ++j) {{
            state->buffer[j] += {name}_amplitudes[i] * value;
        }}
    }}
    state->head = 0u;
}}

{real} {name}_step({name}_state *state, {real} u)
{{
    size_t i;
    const size_t head = state->head;
    {real} y;
    for (i = 0; i < {macro}_N_IMPULSES; ++i) {{
        size_t slot = head + {name}_delays[i];
        if (slot >= {macro}_BUFFER_LENGTH) {{
            slot -= {macro}_BUFFER_LENGTH;
        }}
        state->buffer[slot] += {name}_amplitudes[i] * u;
    }}
    y = state->buffer[head];
    state->buffer[head] = {zero};
    state->head = (head + 1u == {macro}_BUFFER_LENGTH) ? 0u : head + 1u;
    return y;
}}

void {name}_process({name}_state *state, const {real} *in, {real} *out, size_t n)
{{
    size_t k;
    for (k = 0; k < n; ++k) {{
        out[k] = {name}_step(state, in[k]);
    }}
}}
"""


def _c_rows(table, suffix: str) -> str:
    return ",\n    ".join(
        "{" + ", ".join(c.literal(x, suffix) for x in row) + "}" for row in np.atleast_2d(table)
    )


def _schedule_interpolation(interpolation: str, name: str, real: str, m: int) -> str:
    """C body of the lookup after bracketing: row ``j``, weight ``w`` of row ``j + 1``.

    The same operations, in the same order, as ``ShaperSchedule._interpolate``.
    """
    return {
        "impulse": f"""    for (i = 0; i < {m}u; ++i) {{
        amplitudes[i] = (one - w) * {name}_amplitudes[j][i] + w * {name}_amplitudes[j + 1][i];
        times[i] = (one - w) * {name}_times[j][i] + w * {name}_times[j + 1][i];
    }}""",
        "blend": f"""    for (i = 0; i < {m}u; ++i) {{
        amplitudes[i] = (one - w) * {name}_amplitudes[j][i];
        amplitudes[i + {m}u] = w * {name}_amplitudes[j + 1][i];
        times[i] = {name}_times[j][i];
        times[i + {m}u] = {name}_times[j + 1][i];
    }}""",
        "nearest": f"""    if (w >= (({real})0.5)) {{
        j += 1u;
    }}
    for (i = 0; i < {m}u; ++i) {{
        amplitudes[i] = {name}_amplitudes[j][i];
        times[i] = {name}_times[j][i];
    }}""",
    }[interpolation]


def _schedule_bracket(name: str, real: str, macro: str) -> str:
    """C function bracketing a parameter in the table (bisection), as ``ShaperSchedule``."""
    return f"""/* Lower entry j of the interval holding p (clipped), weight w of entry j + 1. */
static size_t {name}_bracket({real} p, {real} *w)
{{
    size_t lo = 0u, hi = {macro}_N_ENTRIES - 1u;
    if (!(p > {name}_parameters[0])) {{
        *w = ({real})0;
        return 0u;
    }}
    if (p >= {name}_parameters[hi]) {{
        *w = ({real})1;
        return hi - 1u;
    }}
    while (hi - lo > 1u) {{
        const size_t mid = lo + (hi - lo) / 2u;
        if ({name}_parameters[mid] <= p) {{
            lo = mid;
        }} else {{
            hi = mid;
        }}
    }}
    *w = (p - {name}_parameters[lo]) / ({name}_parameters[lo + 1u] - {name}_parameters[lo]);
    return lo;
}}
"""


def _schedule_frequency(schedule, name: str, real: str, suffix: str) -> tuple[str, str, str]:
    """Declaration, table and function of the mode frequency (empty without frequencies)."""
    if schedule.frequencies is None:
        return "", "", ""
    macro = name.upper()
    f_decl = (
        f"\n/* Mode frequency in Hz at `parameter` (linear between entries, clipped). */\n"
        f"{real} {name}_frequency({real} parameter);\n"
    )
    frequency_table = (
        f"\nstatic const {real} {name}_frequencies[{macro}_N_ENTRIES] = {{\n    "
        + ",\n    ".join(c.literal(f, suffix) for f in schedule.frequencies)
        + "\n};\n"
    )
    frequency_fn = f"""
{real} {name}_frequency({real} parameter)
{{
    {real} w;
    const size_t j = {name}_bracket(parameter, &w);
    return {name}_frequencies[j] + w * ({name}_frequencies[j + 1] - {name}_frequencies[j]);
}}
"""
    return f_decl, frequency_table, frequency_fn


def _schedule_header(banner: str, name: str, real: str, entries: int, width: int, f_decl: str):
    """Header text of :func:`generate_schedule_c`."""
    macro = name.upper()
    return f"""{banner}#ifndef {macro}_H
#define {macro}_H

#ifdef __cplusplus
extern "C" {{
#endif

#define {macro}_N_ENTRIES {entries}u
#define {macro}_N_IMPULSES {width}u

/* Impulses of the scheduled shaper at `parameter` (clipped to the table): amplitudes and
 * times in seconds, {macro}_N_IMPULSES each; padding impulses have amplitude 0. */
void {name}_lookup({real} parameter, {real} amplitudes[{macro}_N_IMPULSES],
    {real} times[{macro}_N_IMPULSES]);
{f_decl}
#ifdef __cplusplus
}}
#endif

#endif /* {macro}_H */
"""


def generate_schedule_c(schedule, name: str = "shaper_schedule", real: str = "double"):
    """C99 table and lookup of a :class:`~shapedesign.realtime.ShaperSchedule`.

    The controller measures the scheduling parameter, calls ``<name>_lookup`` and shapes with
    the impulses it returns; the lookup does what :meth:`ShaperSchedule.impulses` does (clip to
    the table, bracket by bisection, interpolate as the schedule's ``interpolation``), in the
    same operation order, so with IEEE doubles and no fused multiply-add contraction it
    returns the same numbers.

    Parameters
    ----------
    schedule : ShaperSchedule
        At least two entries (one entry is a plain shaper: use :func:`generate_c`).
    name : str
        Prefix of the generated symbols and files; a C identifier.
    real : {"double", "float"}

    Returns
    -------
    CFilterSource
        The header declares ``<NAME>_N_ENTRIES``, ``<NAME>_N_IMPULSES`` (the lookup's output
        length: twice the entries' impulse count for ``"blend"``),
        ``<name>_lookup(parameter, amplitudes, times)`` (times in seconds; padding impulses
        have amplitude 0) and, when the schedule has frequencies, ``<name>_frequency(p)`` in Hz,
        linear between the entries' frequencies (a frequency *function* is tabulated at the
        entries).

    Raises
    ------
    ValueError
        Naming ``schedule``, ``name`` or ``real``.
    """
    from .schedule import ShaperSchedule

    if not isinstance(schedule, ShaperSchedule) or schedule.parameters.size < 2:
        raise ValueError("schedule must be a ShaperSchedule of at least two entries")
    name = c.identifier(name)
    if real not in C_REAL_TYPES:
        raise ValueError(f"real must be one of {tuple(C_REAL_TYPES)}, got {real!r}")
    suffix, macro = C_REAL_TYPES[real], name.upper()
    p = schedule.parameters
    amps, times = schedule._amps, schedule._times
    m = amps.shape[1]
    width = 2 * m if schedule.interpolation == "blend" else m
    interp = _schedule_interpolation(schedule.interpolation, name, real, m)
    one = "" if schedule.interpolation == "nearest" else f"    const {real} one = ({real})1;\n"
    f_decl, frequency_table, frequency_fn = _schedule_frequency(schedule, name, real, suffix)
    banner = (
        f"/* Shaper schedule '{name}': {p.size} entries on [{float(p[0])!r}, {float(p[-1])!r}], "
        f"interpolation '{schedule.interpolation}'.\n"
        " * Generated by shapedesign from a sweep table; do not edit.\n */\n"
    )
    header = _schedule_header(banner, name, real, p.size, width, f_decl)
    source = f"""{banner}#include <stddef.h>
#include "{name}.h"

static const {real} {name}_parameters[{macro}_N_ENTRIES] = {{
    {", ".join(c.literal(v, suffix) for v in p)}
}};

static const {real} {name}_amplitudes[{macro}_N_ENTRIES][{m}] = {{
    {_c_rows(amps, suffix)}
}};

static const {real} {name}_times[{macro}_N_ENTRIES][{m}] = {{
    {_c_rows(times, suffix)}
}};
{frequency_table}
{_schedule_bracket(name, real, macro)}
void {name}_lookup({real} parameter, {real} amplitudes[{macro}_N_IMPULSES],
    {real} times[{macro}_N_IMPULSES])
{{
{one}    size_t i;
    {real} w;
    size_t j = {name}_bracket(parameter, &w);
{interp}
}}
{frequency_fn}"""
    return CFilterSource(name=name, header=header, source=source)
