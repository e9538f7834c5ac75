"""Readable reports on the console: impulse tables, per-mode verification, command summaries.

Only what is printed; the JSON forms belong to the results themselves
(:meth:`shapedesign.DesignResult.to_dict`, :meth:`TimeOptimalResult.to_dict
<shapedesign.command.TimeOptimalResult.to_dict>`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rich.table import Table

from .output import out

__all__ = [
    "status_text",
    "percent",
    "impulse_table",
    "print_shapers",
    "mode_table",
    "print_verification",
    "print_command",
]


def status_text(status) -> str:
    return str(getattr(status, "value", status))


#: Significant digits of impulse times and amplitudes in the readable tables (the JSON output
#: keeps full precision): six show the design, not the solver's last-digit noise.
DIGITS = 6


def percent(value: float) -> str:
    """A residual vibration (fraction of the unshaped one) as a percentage: ``5.00 %``."""
    return f"{100.0 * value:.3g} %" if abs(value) < 0.01 else f"{100.0 * value:.2f} %"


def impulse_table(shaper, sample_time: float | None = None, max_rows: int = 24) -> Table:
    """Impulses as a table (times and amplitudes to :data:`DIGITS` significant digits); long
    grid solutions show their first and last rows only."""
    tiny = int(np.sum(np.abs(shaper.amplitudes) < 1e-9))
    title = f"{shaper.n_impulses} impulses, duration {shaper.duration:.6g} s"
    if tiny:
        title += f" ({tiny} of magnitude below 1e-9)"
    table = Table(title=title)
    table.add_column("#", justify="right")
    table.add_column("time (s)", justify="right")
    table.add_column("amplitude", justify="right")
    table.add_column("running sum", justify="right")
    aligned = sample_time is not None and shaper.is_aligned(sample_time)
    if aligned:
        table.add_column("sample", justify="right")
        indices = shaper.sample_indices(sample_time)
    n = shaper.n_impulses
    shown = range(n) if n <= max_rows else [*range(max_rows // 2), *range(n - max_rows // 4, n)]
    sums = shaper.partial_sums
    previous = -1
    for i in shown:
        if i != previous + 1:
            table.add_row("...", f"({i - previous - 1} more)", "", "", *([""] if aligned else []))
        row = [str(i), f"{shaper.times[i]:.{DIGITS}g}", f"{shaper.amplitudes[i]:.{DIGITS}g}"]
        row.append(f"{sums[i]:.{DIGITS}g}")
        if aligned:
            row.append(str(int(indices[i])))
        table.add_row(*row)
        previous = i
    return table


def print_shapers(shapers, sample_time: float | None = None) -> None:
    """One impulse table per shaper; with several (one per input) each headed by its input."""
    shapers = list(shapers)
    for j, shaper in enumerate(shapers):
        if len(shapers) > 1:
            out.print(f"input {j}:", markup=False)
        out.print(impulse_table(shaper, sample_time))


def mode_table(spec, report) -> Table:
    table = Table(title="Residual vibration per mode (dense verification grid)")
    # Short headers and no spaces inside a range: the table fits an 80-column terminal.
    for col in ("mode", "f (Hz)", "damping", "requirement", "worst V", "I(Vtol)"):
        table.add_column(col, justify="right" if col != "requirement" else "left")
    table.add_column("ok")
    for i, mode in enumerate(spec.modes):
        (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
        band = f"{f_lo:g}" if f_lo == f_hi else f"{f_lo:g}-{f_hi:g}"
        damp = f"{z_lo:g}" if z_lo == z_hi else f"{z_lo:g}-{z_hi:g}"
        names = [f"mode[{i}].vibration", f"mode[{i}].zero_vibration"]
        checks = [c for c in report.checks if c.name in names or c.name.startswith(f"mode[{i}].")]
        vib = next((c for c in checks if c.name == names[0]), None)
        zero = next((c for c in checks if c.name == names[1]), None)
        needs = []
        if mode.tolerance is not None:
            needs.append(f"V <= {100 * mode.tolerance:g} %")
        if mode.zero_vibration:
            needs.append(f"V = 0 + {mode.derivatives} deriv." if mode.derivatives else "V = 0")
        if not needs:
            needs.append("minimised")
        shown = vib if vib is not None else zero
        worst = "-" if shown is None else percent(shown.value)
        ins = report.insensitivity.get(i)
        ok = all(c.passed for c in checks)
        table.add_row(
            str(i),
            band,
            damp,
            ", ".join(needs),
            worst,
            "-" if ins is None else f"{ins:.4f}",
            "yes" if ok else "NO",
        )
    return table


def print_verification(spec, report) -> None:
    if spec.modes:
        out.print(mode_table(spec, report))
    for c in report.checks:
        if c.name == "weighted_vibration":
            out.print(f"weighted RMS vibration over the spectrum: {c.value:.4g}", markup=False)
        if c.name == "optimality":
            out.print(f"optimality: {c.detail}", markup=False)
    verdict = "PASSED" if report.passed else "FAILED"
    worst = ""
    if spec.modes:
        worst = f"worst vibration {percent(report.worst_vibration)}"
        tolerances = sorted({m.tolerance for m in spec.modes if m.tolerance is not None})
        if tolerances:
            shown = ", ".join(f"{100 * t:g} %" for t in tolerances)
            worst += f" (tolerance{'s' if len(tolerances) > 1 else ''} {shown})"
        worst += " over "
    out.print(f"verification {verdict}: {worst}{len(report.checks)} checks", markup=False)
    for c in report.failed:
        limit = "-" if c.limit is None else f"{c.limit:.6g}"
        out.print(f"  FAIL {c.name}: value {c.value:.6g}, limit {limit}; {c.detail}", markup=False)


def print_command(result, spec, problem: Path) -> None:
    """Readable report of a time-optimal command."""
    out.print(f"problem {problem} ({spec.name or 'unnamed'}): time-optimal command", markup=False)
    line = f"status {result.status}, backend {result.backend}, solve time {result.solve_time:.3f} s"
    out.print(line, markup=False)
    if result.message:
        out.print(f"  {result.message}", markup=False)
    if result.status not in ("optimal", "verification-failed"):
        return
    table = Table(title=f"final time {result.final_time:.6g} s, {result.n_switches} switches")
    for col in ("stretch", "from (s)", "to (s)", "input"):
        table.add_column(col, justify="right")
    edges = np.concatenate([[0.0], result.breakpoints])
    if result.refined:
        for i, level in enumerate(result.levels):
            table.add_row(str(i), f"{edges[i]:.6g}", f"{edges[i + 1]:.6g}", f"{level:.6g}")
        out.print(table)
    else:
        out.print(f"grid command: {result.grid_input.size} samples of {result.sample_time:.4g} s")
    v = result.verification
    if v is not None:
        verdict = "PASSED" if v.passed else "FAILED"
        out.print(
            f"simulation check {verdict} ({v.method}{', nonlinear' if v.nonlinear else ''}): "
            f"terminal error {v.terminal_error:.3g}, residual vibration "
            f"{v.residual_vibration:.3g}, peak deflection {v.peak_deflection:.4g}, "
            f"fuel {v.fuel:.4g}",
            markup=False,
        )
        for message in v.messages:
            out.print(f"  {message}", markup=False)
