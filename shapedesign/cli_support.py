"""Support for the command line: input loading, error handling, reports, JSON and figures.

Kept apart from :mod:`shapedesign.cli` (which only declares the commands) so each stays small.
Bad input raises :class:`InputError` (or :class:`~shapedesign.spec.ProblemError`), whose message
already names the file, the field and what was expected; :func:`guard` turns it into exit code 2.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from . import __version__

__all__ = [
    "InputError",
    "guard",
    "load_shaper_file",
    "find_problems_dir",
    "result_to_dict",
    "out",
    "err",
]

# No markup and no emoji codes: problem names, file names and messages are user text, and
# "a:b:c" must print as typed, not as an emoji (nor "[bold]" as a style).
out = Console(highlight=False, soft_wrap=True, markup=False, emoji=False)
err = Console(stderr=True, highlight=False, soft_wrap=True, markup=False, emoji=False)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class InputError(ValueError):
    """Bad input to a command: the message already names the file or option and the field."""


# -- error handling --------------------------------------------------------------------------
@contextlib.contextmanager
def guard(debug: bool):
    """Turn bad input into exit 2 and crashes into exit 3, with a traceback only with --debug."""
    try:
        yield
    except typer.Exit:
        raise
    except Exception as exc:
        if debug:
            raise
        from .atomic import OutputError
        from .spec import ProblemError

        if isinstance(exc, (InputError, ProblemError, OutputError)):
            err.print(f"error: {exc}", markup=False)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        err.print(
            f"internal error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
            markup=False,
        )
        raise typer.Exit(EXIT_INTERNAL) from None


def plain_json(value):
    """``value`` with NaN and infinities replaced by ``None`` (JSON has no such numbers)."""
    if isinstance(value, dict):
        return {k: plain_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain_json(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def output_plan(inputs=(), **outputs):
    """Check every output file before any work: ``(plan, targets)``.

    Parameters
    ----------
    inputs : iterable of path-like
        The files the command reads; no output may be one of them.
    **outputs : (option, path) or (option, path, formats)
        One entry per output, e.g. ``json=("--json", json_out)``; ``path`` may be ``None``.

    Returns
    -------
    plan : shapedesign.atomic.OutputPlan
    targets : dict
        The same keys, each an :class:`~shapedesign.atomic.OutputTarget` or ``None``.

    Raises
    ------
    shapedesign.atomic.OutputError
        Naming the option, the path and why it cannot be written (exit 2).
    """
    from .atomic import OutputPlan

    plan = OutputPlan(inputs)
    return plan, {
        key: plan.claim(path, option, *rest) for key, (option, path, *rest) in outputs.items()
    }


def plot_formats() -> tuple[str, ...]:
    """Extensions ``--plot`` accepts (those matplotlib can write)."""
    from .atomic import figure_formats

    return figure_formats()


def write_outputs(plan, *items) -> None:
    """Write ``(target, payload)`` pairs all together or not at all, then say what was written.

    A payload is a ``dict`` (written as JSON, NaN as ``null``), a ``str`` (written as is) or a
    matplotlib figure (saved at 120 dpi, then closed); pairs whose target or payload is ``None``
    are skipped.
    """
    staged = [(t, p) for t, p in items if t is not None and p is not None]
    try:
        with plan.transaction() as tx:
            for target, payload in staged:
                if isinstance(payload, dict):
                    text = json.dumps(plain_json(payload), indent=2, allow_nan=False) + "\n"
                    tx.write_text(target, text)
                elif isinstance(payload, str):
                    tx.write_text(target, payload)
                else:
                    tx.write_with(
                        target, lambda tmp, f=payload: f.savefig(tmp, dpi=120, bbox_inches="tight")
                    )
    finally:
        figures = [p for _, p in staged if not isinstance(p, (dict, str))]
        if figures:
            import matplotlib.pyplot as plt

            for fig in figures:
                plt.close(fig)
    for target, _ in staged:
        err.print(f"wrote {target.path}")


def use_agg() -> None:
    import matplotlib

    if not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")


# -- inputs ----------------------------------------------------------------------------------
def load_spec(path: Path, allow_command: bool = False, plan=None):
    """A problem file: a shaper spec, or (``allow_command``) a ``kind: command`` spec.

    With an :class:`~shapedesign.atomic.OutputPlan`, the files the problem reads (its spectrum
    CSV) join the plan's inputs, so no output may replace them either.
    """
    from .spec import referenced_files

    spec = _load_spec(path, allow_command)
    if plan is not None:
        for extra in referenced_files(path):
            plan.add_input(extra)
    return spec


def _load_spec(path: Path, allow_command: bool):
    from .spec import ProblemError, load_problem

    path = problem_path(path)
    try:
        return load_problem(path)
    except ProblemError as exc:
        if exc.field != "kind" or not allow_command:
            raise
        from .command_spec import load_command_problem

        try:
            return load_command_problem(path)
        except ProblemError as again:
            if again.field == "kind":
                raise ProblemError(
                    "expected 'shaper' (the default) or 'command'",
                    path=path,
                    field="kind",
                    line=exc.line,
                ) from None
            raise


def json_error(path: Path, exc: json.JSONDecodeError) -> InputError:
    return InputError(f"{path}:{exc.lineno}: malformed JSON: {exc.msg} (column {exc.colno})")


def shaper_format(fmt: str, option: str = "--format") -> str:
    """``fmt`` checked against the file formats and firmware targets (InputError naming them)."""
    from .export import FORMATS
    from .firmware import TARGETS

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
    as a Kalico/Klipper ``[input_shaper]`` section; G-code needs ``fmt``: ``rrf-3.5``,
    ``rrf-3.6`` or ``marlin-ft`` read it differently). ``axis`` selects the config's axis.
    Returns ``(shaper, data)`` with ``data`` the parsed JSON mapping (or ``None``).

    Raises
    ------
    InputError
        Naming the file, the field and what was expected.
    """
    from .export import parse_shaper
    from .firmware import TARGETS, FirmwareConfigError
    from .firmware import parse as firmware_parse
    from .shaper import Shaper

    by_suffix = {".json": "json", ".csv": "csv", ".h": "c", ".cfg": "kalico"}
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


def find_problems_dir() -> Path | None:
    """The problems folder to list: ``$SHAPEDESIGN_PROBLEMS``, ``./problems``, or the shipped
    one (installed with the package, :mod:`shapedesign.problems`)."""
    from .problems import FOLDER

    for c in (os.environ.get("SHAPEDESIGN_PROBLEMS"), Path.cwd() / "problems", FOLDER):
        if c and Path(c).is_dir():
            return Path(c)
    return None


def problem_path(path: Path) -> Path:
    """``path`` itself when it exists, else the shipped problem of that name (``crane``)."""
    if path.exists():
        return path
    from .problems import find

    return find(str(path)) or path


# -- reports ---------------------------------------------------------------------------------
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


def load_input_shapers(path: Path, data, spec):
    """The shapers of a multi-input result file (``"shapers"``: one per input of ``spec``)."""
    from .shaper import Shaper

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


def verification_json(report) -> dict:
    data = report.to_dict()
    data.pop("shaper", None)  # the result's own "shaper" entry holds it
    data.pop("shapers", None)  # ... and its "shapers" entry (multi-input)
    return data


def result_to_dict(result, spec, problem_path: Path | None = None) -> dict:
    """JSON form of a design result (design.md §3) with the spec echoed back.

    Keys: ``status``, ``success``, ``message``, ``backend``, ``solve_time`` (s), ``duration``
    (s, or ``None``; the longest input's), ``shaper`` ({amplitudes, times} or ``None``),
    ``shapers`` (one per input; ``[shaper]`` for a single input), ``verification``
    ({passed, worst_vibration, checks, ...} or ``None``), ``problem`` ({path, spec}).
    """
    shaper = getattr(result, "shaper", None)
    report = getattr(result, "verification", None)
    return {
        "shapedesign_version": __version__,
        "status": status_text(result.status),
        "success": bool(result.success),
        "message": str(getattr(result, "message", "") or ""),
        "backend": str(getattr(result, "backend", "") or ""),
        "solve_time": float(result.solve_time),
        "duration": None if shaper is None else float(result.duration),
        "shaper": None if shaper is None else shaper.to_dict(),
        "shapers": [s.to_dict() for s in getattr(result, "shapers", ())],
        "verification": None if report is None else verification_json(report),
        "problem": {
            "path": None if problem_path is None else str(problem_path),
            "spec": spec.model_dump(mode="json"),
        },
    }


def solution_figure(shaper, spec):
    """Sensitivity over each mode's band (top) and the shaped step response (bottom).

    Each mode's curve is drawn at its highest damping ratio, its band shaded (a single
    frequency marked by a dotted line); a measured spectrum is drawn, scaled, behind the curves.
    The step response is that of the first mode's nominal plant (or the spectrum's peak).
    """
    use_agg()
    import matplotlib.pyplot as plt

    from .plotting import plot_sensitivity, plot_shaped_response

    fig = plt.figure(figsize=(8, 9))
    grid = fig.add_gridspec(3, 1, height_ratios=[1.2, 1, 1])
    ax_v = fig.add_subplot(grid[0])
    lo, hi = spec.lowest_frequency, spec.highest_frequency
    f = np.linspace(0.5 * lo, 1.5 * hi, 1500)
    f0, z0 = spec.modes[0].nominal if spec.modes else (lo, 0.0)
    if spec.spectrum is not None and spec.spectrum.frequencies:
        sf = np.asarray(spec.spectrum.frequencies)
        w = np.asarray(spec.spectrum.weights)
        ax_v.fill_between(sf, 100.0 * w / w.max(), color="0.85", label="spectrum (scaled)")
        if not spec.modes:
            f0 = float(sf[np.argmax(w)])
    for i, mode in enumerate(spec.modes):
        z = mode.damping_range[1]
        label = f"mode {i} (ζ = {z:g})"
        plot_sensitivity(
            shaper, f, damping_ratio=z, tolerance=mode.tolerance, labels=[label], ax=ax_v
        )
        f_lo, f_hi = mode.frequency_range
        if f_hi > f_lo:
            ax_v.axvspan(f_lo, f_hi, color=f"C{i}", alpha=0.12)
        else:
            ax_v.axvline(f_lo, color=f"C{i}", linestyle=":")
    if not spec.modes:
        plot_sensitivity(shaper, f, labels=["undamped"], ax=ax_v)
    shaded = " (shaded: each mode's band)" if spec.modes else " against the measured spectrum"
    ax_v.set_title(f"{spec.name or 'shaper'}: residual vibration{shaded}")
    axes = (fig.add_subplot(grid[1]), fig.add_subplot(grid[2]))
    plot_shaped_response(shaper, f0, z0, sample_time=spec.sample_time, labels=["shaped"], axes=axes)
    fig.tight_layout()
    return fig


def inputs_figure(shapers, spec):
    """A multi-input design: each mode's joint vibration (top), each input's impulses (bottom).

    The curves are the joint ``V`` of :func:`shapedesign.verify_multi.input_vibration` at each
    mode's highest damping ratio, its band shaded; the impulses of input ``j`` are drawn as
    stems, slightly offset so that shared times stay visible.
    """
    use_agg()
    import matplotlib.pyplot as plt

    from .verify_multi import input_vibration

    fig, (ax_v, ax_a) = plt.subplots(2, 1, figsize=(8, 7), height_ratios=[1.3, 1])
    f = np.linspace(0.5 * spec.lowest_frequency, 1.5 * spec.highest_frequency, 1500)
    for i, mode in enumerate(spec.modes):
        z = mode.damping_range[1]
        v = input_vibration(shapers, spec.input_weights(i), f, z)
        ax_v.plot(f, 100.0 * v, color=f"C{i}", label=f"mode {i} (ζ = {z:g})")
        f_lo, f_hi = mode.frequency_range
        if f_hi > f_lo:
            ax_v.axvspan(f_lo, f_hi, color=f"C{i}", alpha=0.12)
        else:
            ax_v.axvline(f_lo, color=f"C{i}", linestyle=":")
        if mode.tolerance is not None:
            ax_v.axhline(100.0 * mode.tolerance, color=f"C{i}", linestyle="--", linewidth=0.8)
    ax_v.set(xlabel="Frequency (Hz)", ylabel="Residual vibration (%)", ylim=(0, None))
    ax_v.set_title(f"{spec.name or 'shapers'}: joint residual vibration of {len(shapers)} inputs")
    ax_v.legend()
    span = max(max(s.duration for s in shapers), 1e-9)
    for j, s in enumerate(shapers):
        t = s.times + (j - (len(shapers) - 1) / 2) * 0.006 * span
        ax_a.stem(t, s.amplitudes, linefmt=f"C{j}-", markerfmt=f"C{j}o", label=f"input {j}")
    ax_a.axhline(0.0, color="0.5", linewidth=0.6)
    ax_a.set(xlabel="Time (s)", ylabel="Amplitude")
    ax_a.legend()
    fig.tight_layout()
    return fig


# -- kind: command ---------------------------------------------------------------------------
def command_result_to_dict(result, spec, problem_path: Path | None = None) -> dict:
    """JSON form of a time-optimal command result, with the spec echoed back."""
    return {
        "shapedesign_version": __version__,
        "kind": "command",
        **result.to_dict(),
        "problem": {
            "path": None if problem_path is None else str(problem_path),
            "spec": spec.model_dump(mode="json"),
        },
    }


def print_command(result, spec, problem: Path) -> None:
    """Readable report of a time-optimal command."""
    out.print(f"problem {problem} ({spec.name or 'unnamed'}): time-optimal command", markup=False)
    line = f"status {result.status}, backend {result.backend}, solve time {result.solve_time:.3f} s"
    out.print(line, markup=False)
    if result.message:
        out.print(f"  {result.message}", markup=False)
    if result.status != "optimal":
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


def command_figure(result, spec):
    """The command ``u(t)`` (top) and the simulated plant outputs (bottom)."""
    use_agg()
    import matplotlib.pyplot as plt

    from .command_spec import build_plant
    from .plants import simulate

    plant = build_plant(spec)
    t_end = 1.5 * result.final_time
    t = np.linspace(0.0, t_end, 1500)
    sim = simulate(plant, result.input, t, breakpoints=result.breakpoints)
    fig, (ax_u, ax_y) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax_u.plot(t, result.input(t), drawstyle="steps-post")
    ax_u.set_ylabel(f"input {plant.input_names[0]}")
    ax_u.set_title(f"{spec.name or 'command'}: time-optimal, t_f = {result.final_time:.4g} s")
    for k, name in enumerate(plant.output_names):
        ax_y.plot(sim.time, sim.outputs[:, k], label=name)
    ax_y.axhline(spec.distance, color="0.5", linestyle="--", label="target")
    ax_y.set_xlabel("Time (s)")
    ax_y.legend()
    for ax in (ax_u, ax_y):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
