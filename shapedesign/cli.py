"""The ``shapedesign`` command line: thin glue around load -> design -> verify -> report / write.

Exit codes (design.md §3): 0 success; 1 infeasible, solver failure or verification failed;
2 bad input, with one message naming the file, the field (and its line when known) and what was
expected; 3 an internal error (a bug: rerun with ``--debug`` for the traceback). Every output
file is written atomically (:mod:`shapedesign.atomic`), so a failed run leaves none half-written.

Heavy imports (pydantic, the solvers, matplotlib) happen inside the commands, so
``shapedesign --help`` and ``shapedesign list`` start quickly.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from . import __version__

__all__ = ["app", "main", "InputError", "find_problems_dir"]

app = typer.Typer(
    name="shapedesign",
    help="Design, verify, sweep and export input shapers for flexible machines.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
out = Console(highlight=False, soft_wrap=True)
err = Console(stderr=True, highlight=False, soft_wrap=True)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class InputError(ValueError):
    """Bad input to a command: the message already names the file or option and the field."""


# -- error handling --------------------------------------------------------------------------
@contextlib.contextmanager
def _guard(debug: bool):
    """Turn bad input into exit 2 and crashes into exit 3, with a traceback only with --debug."""
    try:
        yield
    except typer.Exit:
        raise
    except Exception as exc:
        if debug:
            raise
        from .spec import ProblemError

        if isinstance(exc, (InputError, ProblemError)):
            err.print(f"error: {exc}", markup=False)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        err.print(
            f"internal error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
            markup=False,
        )
        raise typer.Exit(EXIT_INTERNAL) from None


def _check_output(path: Path | None, option: str) -> None:
    """Fail before any work when an output file cannot be written."""
    if path is None:
        return
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{option} {path}: directory {parent} does not exist")
    if path.is_dir():
        raise InputError(f"{option} {path}: is a directory, expected a file name")
    if not os.access(parent, os.W_OK):
        raise InputError(f"{option} {path}: directory {parent} is not writable")


def _write_json(path: Path, data: dict) -> None:
    from .atomic import write_text

    write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")
    err.print(f"wrote {path}", markup=False)


def _save_figure(fig, path: Path) -> None:
    """Save a matplotlib figure atomically and close it."""
    import matplotlib.pyplot as plt

    from .atomic import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)
    err.print(f"wrote {path}", markup=False)


def _use_agg() -> None:
    import matplotlib

    if not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")


# -- inputs ----------------------------------------------------------------------------------
def _load_spec(path: Path):
    from .spec import load_problem

    return load_problem(path)


def _json_error(path: Path, exc: json.JSONDecodeError) -> InputError:
    return InputError(f"{path}:{exc.lineno}: malformed JSON: {exc.msg} (column {exc.colno})")


def load_shaper_file(path: Path, fmt: str | None = None):
    """A shaper from a file: JSON (a shaper or a ``solve --json`` result) or any export format.

    The format comes from ``fmt`` or the suffix (``.json``, ``.csv``, ``.h``, ``.g``/``.gcode``
    for RepRapFirmware, ``.cfg`` for Klipper). Returns ``(shaper, data)`` with ``data`` the
    parsed JSON mapping (or ``None``).

    Raises
    ------
    InputError
        Naming the file, the field and what was expected.
    """
    from .export import FORMATS, parse_shaper
    from .shaper import Shaper

    by_suffix = {".json": "json", ".csv": "csv", ".h": "c", ".g": "rrf", ".gcode": "rrf"}
    by_suffix[".cfg"] = "klipper"
    fmt = fmt or by_suffix.get(path.suffix.lower(), "json")
    if fmt not in FORMATS:
        raise InputError(f"--format {fmt}: expected one of {', '.join(FORMATS)}")
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"{path}: cannot read shaper file: {exc.strerror or exc}") from None
    if not text.strip():
        raise InputError(f"{path}: shaper file is empty")
    if fmt != "json":
        try:
            return parse_shaper(text, fmt), None
        except ValueError as exc:
            raise InputError(f"{path}: not a {fmt} shaper: {exc}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise _json_error(path, exc) from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object with amplitudes and times")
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
    """The shipped ``problems/`` folder: ``$SHAPEDESIGN_PROBLEMS``, ``./problems``, or the one
    beside the package in a repository checkout."""
    candidates = [os.environ.get("SHAPEDESIGN_PROBLEMS"), Path.cwd() / "problems"]
    candidates.append(Path(__file__).resolve().parent.parent / "problems")
    for c in candidates:
        if c and Path(c).is_dir():
            return Path(c)
    return None


# -- reports ---------------------------------------------------------------------------------
def _status_text(status) -> str:
    return str(getattr(status, "value", status))


def _impulse_table(shaper, sample_time: float | None = None, max_rows: int = 24) -> Table:
    """Impulses as a table; long grid solutions show their first and last rows only."""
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
        row = [str(i), f"{shaper.times[i]:.9g}", f"{shaper.amplitudes[i]:.9g}", f"{sums[i]:.6g}"]
        if aligned:
            row.append(str(int(indices[i])))
        table.add_row(*row)
        previous = i
    return table


def _mode_table(spec, report) -> Table:
    table = Table(title="Residual vibration per mode (dense verification grid)")
    for col in ("mode", "frequency (Hz)", "damping ratio", "requirement", "worst V", "I(Vtol)"):
        table.add_column(col, justify="right" if col != "requirement" else "left")
    table.add_column("ok")
    for i, mode in enumerate(spec.modes):
        (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
        band = f"{f_lo:g}" if f_lo == f_hi else f"{f_lo:g} - {f_hi:g}"
        damp = f"{z_lo:g}" if z_lo == z_hi else f"{z_lo:g} - {z_hi:g}"
        names = [f"mode[{i}].vibration", f"mode[{i}].zero_vibration"]
        checks = [c for c in report.checks if c.name in names or c.name.startswith(f"mode[{i}].")]
        vib = next((c for c in checks if c.name == names[0]), None)
        zero = next((c for c in checks if c.name == names[1]), None)
        needs = []
        if mode.tolerance is not None:
            needs.append(f"V <= {mode.tolerance:g}")
        if mode.zero_vibration:
            needs.append(f"V = 0 + {mode.derivatives} deriv." if mode.derivatives else "V = 0")
        if not needs:
            needs.append("minimised")
        shown = vib if vib is not None else zero
        worst = "-" if shown is None else f"{shown.value:.4g}"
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


def _print_verification(spec, report) -> None:
    if spec.modes:
        out.print(_mode_table(spec, report))
    for c in report.checks:
        if c.name == "weighted_vibration":
            out.print(f"weighted RMS vibration over the spectrum: {c.value:.4g}", markup=False)
    verdict = "PASSED" if report.passed else "FAILED"
    out.print(
        f"verification {verdict}: worst vibration {report.worst_vibration:.4g} "
        f"over {len(report.checks)} checks",
        markup=False,
    )
    for c in report.failed:
        limit = "-" if c.limit is None else f"{c.limit:.6g}"
        out.print(f"  FAIL {c.name}: value {c.value:.6g}, limit {limit}; {c.detail}", markup=False)


def _verification_json(report) -> dict:
    data = report.to_dict()
    data.pop("shaper", None)  # the result's own "shaper" entry holds it
    return data


def result_to_dict(result, spec, problem_path: Path | None = None) -> dict:
    """JSON form of a design result (design.md §3) with the spec echoed back.

    Keys: ``status``, ``success``, ``message``, ``backend``, ``solve_time`` (s), ``duration``
    (s, or ``None``), ``shaper`` ({amplitudes, times} or ``None``), ``verification``
    ({passed, worst_vibration, checks, ...} or ``None``), ``problem`` ({path, spec}).
    """
    shaper = getattr(result, "shaper", None)
    report = getattr(result, "verification", None)
    return {
        "shapedesign_version": __version__,
        "status": _status_text(result.status),
        "success": bool(result.success),
        "message": str(getattr(result, "message", "") or ""),
        "backend": str(getattr(result, "backend", "") or ""),
        "solve_time": float(result.solve_time),
        "duration": None if shaper is None else float(shaper.duration),
        "shaper": None if shaper is None else shaper.to_dict(),
        "verification": None if report is None else _verification_json(report),
        "problem": {
            "path": None if problem_path is None else str(problem_path),
            "spec": spec.model_dump(mode="json"),
        },
    }


# -- commands --------------------------------------------------------------------------------
Debug = Annotated[bool, typer.Option("--debug", help="Show tracebacks of errors.")]
JsonOut = Annotated[Path | None, typer.Option("--json", help="Write the result as JSON here.")]
PlotOut = Annotated[Path | None, typer.Option("--plot", help="Write a PNG figure here.")]


@app.command()
def solve(
    problem: Annotated[Path, typer.Argument(help="YAML problem file.")],
    json_out: JsonOut = None,
    plot: PlotOut = None,
    backend: Annotated[
        str | None, typer.Option(help="Solver backend (overrides solver.backend).")
    ] = None,
    debug: Debug = False,
):
    """Design the shaper a problem file asks for, verify it and report."""
    with _guard(debug):
        _check_output(json_out, "--json")
        _check_output(plot, "--plot")
        spec = _load_spec(problem)
        if getattr(spec, "kind", "shaper") == "command":
            from ._cli_command import solve_command

            raise typer.Exit(solve_command(spec, problem, json_out, plot, out, err))
        if backend is not None:
            from .design import backends

            if backend not in backends.available():
                names = ", ".join(backends.available())
                raise InputError(f"--backend {backend}: expected one of {names}")
            spec = spec.model_copy(
                update={"solver": spec.solver.model_copy(update={"backend": backend})}
            )
        result = _design(spec, problem)
        report = result.verification
        if report is None and result.shaper is not None:
            from .verify import verify

            report = verify(result.shaper, spec)
        out.print(
            f"problem {problem} ({spec.name or 'unnamed'}): objective {spec.objective}",
            markup=False,
        )
        line = f"status {_status_text(result.status)}"
        line += f", backend {getattr(result, 'backend', '?')}, solve time {result.solve_time:.3f} s"
        out.print(line, markup=False)
        if getattr(result, "message", ""):
            out.print(f"  {result.message}", markup=False)
        if result.shaper is not None:
            out.print(_impulse_table(result.shaper, spec.sample_time))
            out.print(f"duration {result.shaper.duration:.6g} s", markup=False)
        if report is not None:
            _print_verification(spec, report)
        # Build everything first, then write: a plot that fails leaves no JSON behind either.
        data = figure = None
        if json_out is not None:
            data = result_to_dict(result, spec, problem)
            if report is not None and result.verification is None:
                data["verification"] = _verification_json(report)
        if plot is not None and result.shaper is not None:
            figure = _solution_figure(result.shaper, spec)
        if data is not None:
            _write_json(json_out, data)
        if figure is not None:
            _save_figure(figure, plot)
        elif plot is not None:
            err.print(f"no shaper to plot; {plot} not written", markup=False)
        ok = bool(result.success) and report is not None and report.passed
        raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)


def _design(spec, problem: Path):
    from .design import design

    with err.status(f"designing {problem.name} ...", spinner="dots"):
        try:
            return design(spec)
        except (KeyError, ValueError) as exc:
            # The designer raises for a spec it cannot use (e.g. an unknown backend name).
            raise InputError(f"{problem}: {exc}") from exc


def _solution_figure(shaper, spec):
    """Sensitivity over each mode's band (top) and the shaped step response (bottom)."""
    _use_agg()
    import matplotlib.pyplot as plt

    from .plotting import plot_sensitivity, plot_shaped_response

    fig = plt.figure(figsize=(8, 9))
    grid = fig.add_gridspec(3, 1, height_ratios=[1.2, 1, 1])
    ax_v = fig.add_subplot(grid[0])
    lo, hi = spec.lowest_frequency, spec.highest_frequency
    f = np.linspace(0.5 * lo, 1.5 * hi, 1200)
    for i, mode in enumerate(spec.modes or [None]):
        z = 0.0 if mode is None else mode.damping_range[1]
        tol = None if mode is None else mode.tolerance
        plot_sensitivity(shaper, f, damping_ratio=z, tolerance=tol, labels=[f"mode {i}"], ax=ax_v)
        if mode is not None:
            f_lo, f_hi = mode.frequency_range
            if f_hi > f_lo:
                ax_v.axvspan(f_lo, f_hi, color=f"C{i}", alpha=0.12)
    ax_v.set_title(f"{spec.name or 'shaper'}: sensitivity (shaded: each mode's band)")
    f0, z0 = spec.modes[0].nominal if spec.modes else (lo, 0.0)
    axes = (fig.add_subplot(grid[1]), fig.add_subplot(grid[2]))
    plot_shaped_response(shaper, f0, z0, sample_time=spec.sample_time, labels=["shaped"], axes=axes)
    fig.tight_layout()
    return fig


@app.command()
def verify(
    shaper_file: Annotated[Path, typer.Argument(help="Shaper: JSON, or an export format.")],
    problem: Annotated[
        Path | None,
        typer.Argument(help="YAML problem file (default: the spec inside a solve --json result)."),
    ] = None,
    fmt: Annotated[str | None, typer.Option("--format", help="Shaper file format.")] = None,
    json_out: JsonOut = None,
    debug: Debug = False,
):
    """Check any shaper against a problem: the same report and exit codes as solve."""
    with _guard(debug):
        _check_output(json_out, "--json")
        shaper, data = load_shaper_file(shaper_file, fmt)
        if problem is not None:
            spec = _load_spec(problem)
        else:
            echoed = (data or {}).get("problem", {}).get("spec") if data else None
            if not isinstance(echoed, dict):
                raise InputError(f"{shaper_file}: no problem given and none echoed in the file")
            from .spec import parse_problem

            spec = parse_problem(echoed, path=f"{shaper_file} (field problem.spec)")
        from .verify import verify as run_verify

        report = run_verify(shaper, spec)
        out.print(f"shaper {shaper_file} against {problem or 'its echoed problem'}", markup=False)
        out.print(_impulse_table(shaper, spec.sample_time))
        _print_verification(spec, report)
        if json_out is not None:
            data = {"verification": _verification_json(report), "shaper": shaper.to_dict()}
            data["duration"] = shaper.duration
            _write_json(json_out, data)
        raise typer.Exit(EXIT_OK if report.passed else EXIT_FAILED)


@app.command("shaper")
def library_shaper(
    name: Annotated[str, typer.Argument(help="Library shaper, e.g. zvd, ei, ei2, um_zv.")],
    frequency: Annotated[float, typer.Option("--frequency", "-f", help="Mode frequency, Hz.")],
    damping_ratio: Annotated[float, typer.Option(help="Mode damping ratio.")] = 0.0,
    tolerance: Annotated[
        float | None, typer.Option(help="Vibration tolerance (EI family; also I(Vtol)).")
    ] = None,
    negative: Annotated[float | None, typer.Option(help="Negative amplitude P (sna).")] = None,
    n: Annotated[int | None, typer.Option("--n", help="Zero derivatives (zvdn).")] = None,
    json_out: JsonOut = None,
    debug: Debug = False,
):
    """Print a closed-form library shaper (and write it with --json)."""
    with _guard(debug):
        _check_output(json_out, "--json")
        from .library import get_shaper
        from .sensitivity import insensitivity, residual_vibration

        params = {"frequency": frequency, "damping_ratio": damping_ratio}
        extra = {"tolerance": tolerance, "negative": negative, "n": n}
        params.update({k: v for k, v in extra.items() if v is not None})
        try:
            s = get_shaper(name, **params)
        except (TypeError, ValueError) as exc:
            raise InputError(f"shaper {name}: {exc}") from None
        vtol = 0.05 if tolerance is None else tolerance
        ins = insensitivity(s, frequency, damping_ratio, vtol)
        v0 = float(residual_vibration(s, frequency, damping_ratio))
        out.print(_impulse_table(s))
        out.print(
            f"{s.name or name} at {frequency:g} Hz, damping ratio {damping_ratio:g}: duration "
            f"{s.duration:.6g} s, V(f) = {v0:.3g}, I({vtol:g}) = {ins:.4f}",
            markup=False,
        )
        if ins == 0.0:
            out.print(
                f"note: V at the design frequency exceeds {vtol:g}, so the band is empty "
                "(a published curve fit can miss its own tolerance; solve a problem file instead)",
                markup=False,
            )
        if json_out is not None:
            _write_json(json_out, s.to_dict())


@app.command("list")
def list_all(debug: Debug = False):
    """List the shipped problem files and the library shapers (at 1 Hz, undamped)."""
    with _guard(debug):
        folder = find_problems_dir()
        if folder is None:
            out.print("no problems/ folder found (looked in $SHAPEDESIGN_PROBLEMS, ./problems)")
        else:
            from .spec import ProblemError, load_problem

            table = Table(title=f"Problems in {folder}")
            for col in ("file", "name", "objective", "modes (Hz)"):
                table.add_column(col, overflow="fold")
            for path in sorted(folder.glob("*.yaml")):
                try:
                    spec = load_problem(path)
                except ProblemError as exc:
                    table.add_row(path.name, "-", "INVALID", str(exc))
                    continue
                bands = ", ".join(
                    f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"
                    for lo, hi in (m.frequency_range for m in spec.modes)
                )
                table.add_row(path.name, spec.name, spec.objective, bands or "spectrum")
            out.print(table)
        from .library import SHAPERS
        from .sensitivity import insensitivity

        table = Table(title="Library shapers at 1 Hz, damping ratio 0")
        for col in ("name", "impulses", "duration (s)", "I(5%)", "positive", "source"):
            table.add_column(
                col, justify="right" if col in ("impulses", "duration (s)", "I(5%)") else "left"
            )
        for key, info in SHAPERS.items():
            s = info.example(1.0)
            ins = insensitivity(s, 1.0, 0.0, 0.05)
            table.add_row(
                key,
                str(s.n_impulses),
                f"{s.duration:.4f}",
                f"{ins:.4f}",
                "yes" if info.positive else "no",
                info.citation,
            )
        out.print(table)


@app.command()
def schema(
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write here.")] = None,
    debug: Debug = False,
):
    """Print the JSON Schema of a problem file (for editor completion)."""
    with _guard(debug):
        _check_output(output, "--output")
        from .spec import problem_schema

        text = json.dumps(problem_schema(), indent=2) + "\n"
        if output is None:
            typer.echo(text, nl=False)
        else:
            from .atomic import write_text

            write_text(output, text)
            err.print(f"wrote {output}", markup=False)


@app.command()
def export(
    shaper_file: Annotated[Path, typer.Argument(help="Shaper: JSON, or an export format.")],
    fmt: Annotated[str, typer.Option("--format", help="json, csv, c, rrf or klipper.")] = "json",
    sample_time: Annotated[
        float | None, typer.Option(help="Controller sample time, s (csv, c).")
    ] = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write here.")] = None,
    prefix: Annotated[str, typer.Option(help="C identifier prefix.")] = "SHAPER",
    axis: Annotated[str, typer.Option(help="Klipper axis (x, y or z).")] = "x",
    method: Annotated[
        str, typer.Option(help="How the C/CSV sample form moves impulses onto the grid.")
    ] = "linear",
    debug: Debug = False,
):
    """Write a shaper as JSON, CSV, a C header, RepRapFirmware M593 or Klipper config."""
    with _guard(debug):
        from .export import FORMATS, export_shaper, firmware_warnings

        key = fmt.lower()
        if key not in FORMATS:
            raise InputError(f"--format {fmt}: expected one of {', '.join(FORMATS)}")
        if sample_time is not None and not FORMATS[key].sampled:
            raise InputError(f"--sample-time: not used by --format {key} (only csv and c)")
        if sample_time is not None and not (sample_time > 0 and np.isfinite(sample_time)):
            raise InputError(f"--sample-time {sample_time}: expected a number of seconds > 0")
        _check_output(output, "--output")
        shaper, _ = load_shaper_file(shaper_file)
        options = {"prefix": prefix, "method": method} if key == "c" else {}
        if key == "klipper":
            options["axis"] = axis
        if key == "csv" and sample_time is not None:
            options["method"] = method
        try:
            text = export_shaper(shaper, key, sample_time=sample_time, **options)
        except ValueError as exc:
            raise InputError(f"{shaper_file}: cannot export as {key}: {exc}") from None
        for warning in firmware_warnings(shaper, key):
            err.print(f"warning: {warning}", markup=False)
        if output is None:
            typer.echo(text, nl=False)
        else:
            from .atomic import write_text

            write_text(output, text)
            err.print(f"wrote {output}", markup=False)


@app.command()
def sweep(
    problem: Annotated[Path, typer.Argument(help="YAML problem file (its first band mode).")],
    insensitivity: Annotated[
        str | None, typer.Option(help="START:STOP:COUNT of the band width I = (f_hi - f_lo)/f0.")
    ] = None,
    tolerance: Annotated[str | None, typer.Option(help="START:STOP:COUNT of Vtol.")] = None,
    damping_range: Annotated[
        str | None, typer.Option(help="START:STOP:COUNT of the damping range width.")
    ] = None,
    max_duration: Annotated[
        str | None, typer.Option(help="START:STOP:COUNT of max_duration, s (min-vibration).")
    ] = None,
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="Parallel processes.")] = 1,
    json_out: JsonOut = None,
    plot: PlotOut = None,
    debug: Debug = False,
):
    """The robustness-duration tradeoff: one design per value of one parameter."""
    with _guard(debug):
        from .sweep import PARAMETERS, SweepError, parse_range, plot_sweep, run_sweep

        given = {
            "insensitivity": insensitivity,
            "tolerance": tolerance,
            "damping_range": damping_range,
            "max_duration": max_duration,
        }
        chosen = [(k, v) for k, v in given.items() if v is not None]
        if len(chosen) != 1:
            names = ", ".join(f"--{k.replace('_', '-')}" for k in PARAMETERS)
            raise InputError(f"sweep: give exactly one of {names}")
        parameter, text = chosen[0]
        if jobs < 1:
            raise InputError(f"--jobs {jobs}: expected a number of processes >= 1")
        option = f"--{parameter.replace('_', '-')}"
        try:
            values = parse_range(text)
        except ValueError as exc:
            raise InputError(f"{option} {text}: {exc}") from None
        _check_output(json_out, "--json")
        _check_output(plot, "--plot")
        spec = _load_spec(problem)
        try:
            result = run_sweep(spec, parameter, values, jobs=jobs, console=err, source=problem)
        except SweepError as exc:
            raise InputError(f"{problem}: {option}: {exc}") from None
        out.print(result.table())
        if not result.monotone():
            out.print("note: durations are not monotone in the swept parameter", markup=False)
        if json_out is not None:
            _write_json(json_out, result.to_dict())
        if plot is not None:
            _use_agg()
            _save_figure(plot_sweep(result), plot)
        raise typer.Exit(EXIT_OK if result.all_success else EXIT_FAILED)


@app.callback(invoke_without_command=True)
def _root(
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.")] = False,
):
    if version:
        typer.echo(f"shapedesign {__version__}")
        raise typer.Exit(0)


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point (``shapedesign``); returns the exit code."""
    try:
        app(args=argv, prog_name="shapedesign", standalone_mode=True)
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
