"""The ``shapedesign`` commands: thin glue around load -> solve -> report / write.

Each problem kind's handler (:mod:`.kinds`) does the work; this module declares the commands and
their options.

Exit codes (design.md §3): 0 success; 1 infeasible, solver failure or verification failed;
2 bad input, with one message naming the file, the field (and its line when known) and what was
expected; 3 an internal error (a bug: rerun with ``--debug`` for the traceback). Every output
file is written atomically (:mod:`shapedesign.core.atomic`), so a failed run leaves none
half-written.

Heavy imports (pydantic, the solvers, matplotlib) happen inside the commands, so
``shapedesign --help`` and ``shapedesign list`` start quickly.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.table import Table

from .._version import __version__
from ..export.files import FORMATS
from ..firmware import TARGETS
from .errors import EXIT_FAILED, EXIT_OK, InputError, guard
from .inputs import (
    echoed_spec,
    find_problems_dir,
    load_input_shapers,
    load_shaper_file,
    shaper_format,
)
from .kinds import (
    KINDS,
    describe_sweep,
    load_problem_file,
    load_shaper_problem,
    solve_with_progress,
)
from .output import emit, err, out, output_plan, plot_formats, write_outputs, write_result
from .reports import impulse_table, print_shapers, print_verification

__all__ = ["app", "main", "InputError", "find_problems_dir"]

app = typer.Typer(
    name="shapedesign",
    help="Design, verify, sweep and export input shapers for flexible machines.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="markdown",
)


# -- commands --------------------------------------------------------------------------------
def _listed(names) -> str:
    *others, last = names
    return f"{', '.join(others)} or {last}" if others else last


#: The shaper file formats and firmware targets, for the help (their registries' keys).
SHAPER_FORMATS = _listed([*FORMATS, *TARGETS])
#: Each firmware target with the release it models, for the help.
FIRMWARE_RELEASES = "; ".join(f"{name}: {t.release}" for name, t in TARGETS.items())
Debug = Annotated[bool, typer.Option("--debug", help="Show tracebacks of errors.")]
JsonOut = Annotated[Path | None, typer.Option("--json", help="Write the result as JSON here.")]
PlotOut = Annotated[
    Path | None,
    typer.Option("--plot", help="Write a figure here (.png, .pdf, .svg, ...: by extension)."),
]


@app.command()
def solve(
    problem: Annotated[
        Path,
        typer.Argument(
            help="YAML problem file, or the name of a shipped one (crane, crane_move, ...: "
            "see shapedesign list)."
        ),
    ],
    json_out: JsonOut = None,
    plot: PlotOut = None,
    backend: Annotated[
        str | None, typer.Option(help="Solver backend (overrides solver.backend).")
    ] = None,
    memory_limit: Annotated[
        float | None,
        typer.Option(
            "--memory-limit",
            help="Memory budget of the design in MB (overrides resources.memory_limit; "
            "default 3072).",
        ),
    ] = None,
    debug: Debug = False,
):
    """Solve the problem a file describes (a shaper, a command or a printer tune) and report."""
    with guard(debug):
        plan, to = output_plan(
            [problem], json=("--json", json_out), plot=("--plot", plot, plot_formats())
        )
        kind, spec = load_problem_file(problem, plan)
        if backend is not None:
            spec = kind.with_backend(spec, _known_backend(backend))
        if memory_limit is not None:
            spec = kind.with_memory_limit(spec, memory_limit)
        result = solve_with_progress(kind, spec, problem, backend)
        kind.report(result, spec, problem)
        write_result(kind, result, spec, problem, plan, to)
        raise typer.Exit(EXIT_OK if kind.succeeded(result) else EXIT_FAILED)


def _known_backend(name: str) -> str:
    from .. import solvers

    if name not in solvers.available():
        raise InputError(f"--backend {name}: expected one of {', '.join(solvers.available())}")
    return name


@app.command()
def verify(
    shaper_file: Annotated[Path, typer.Argument(help="Shaper: JSON, or an export format.")],
    problem: Annotated[
        Path | None,
        typer.Argument(help="YAML problem file (default: the spec inside a solve --json result)."),
    ] = None,
    fmt: Annotated[
        str | None,
        typer.Option(
            "--format",
            help=f"Shaper file format: {SHAPER_FORMATS} (default: by suffix, .json .csv .h .cfg).",
        ),
    ] = None,
    firmware: Annotated[
        str | None,
        typer.Option(
            "--firmware",
            help="Read SHAPER_FILE as this firmware release's config and verify the shaper it "
            f"executes ({FIRMWARE_RELEASES}).",
        ),
    ] = None,
    axis: Annotated[str | None, typer.Option(help="Axis of the firmware config.")] = None,
    json_out: JsonOut = None,
    debug: Debug = False,
):
    """Check any shaper against a problem: the same report and exit codes as solve."""
    with guard(debug):
        inputs = [shaper_file] if problem is None else [shaper_file, problem]
        plan, to = output_plan(inputs, json=("--json", json_out))
        if firmware is not None and fmt is not None:
            raise InputError("--firmware and --format: give one of them")
        if firmware is not None:
            fmt = str(firmware).strip().lower()
            if fmt not in TARGETS:
                hint = " (RepRapFirmware: rrf-3.5 or rrf-3.6, which read M593 differently)"
                raise InputError(
                    f"--firmware {firmware}: expected a firmware target"
                    f"{hint if fmt == 'rrf' else ''}: {_listed(TARGETS)}"
                )
        shaper, data = load_shaper_file(shaper_file, fmt, axis)
        if problem is not None:
            spec = load_shaper_problem(problem, plan)
        else:
            echoed = echoed_spec(data)
            if echoed is None:
                raise InputError(f"{shaper_file}: no problem given and none echoed in the file")
            from ..spec import parse_problem

            spec = parse_problem(echoed, path=f"{shaper_file} (field problem.spec)")
        from ..verify.single import verify as run_verify

        shapers = [shaper]
        if spec.inputs > 1:
            shapers = load_input_shapers(shaper_file, data, spec)
        report = run_verify(shapers if spec.inputs > 1 else shaper, spec)
        out.print(f"shaper {shaper_file} against {problem or 'its echoed problem'}", markup=False)
        print_shapers(shapers, spec.sample_time)
        print_verification(spec, report)
        data = None
        if json_out is not None:
            data = {"verification": report.to_dict(), "shaper": shaper.to_dict()}
            data["verification"].pop("shaper", None)  # the file's own entries hold them
            data["verification"].pop("shapers", None)
            data["shapers"] = [s.to_dict() for s in shapers]
            data["duration"] = max(s.duration for s in shapers)
        write_outputs(plan, (to["json"], data))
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
    with guard(debug):
        plan, to = output_plan(json=("--json", json_out))
        from ..library import get_shaper
        from ..sensitivity import insensitivity, residual_vibration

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
        out.print(impulse_table(s))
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
        write_outputs(plan, (to["json"], s.to_dict()))


@app.command("list")
def list_all(debug: Debug = False):
    """List the shipped problem files and the library shapers (at 1 Hz, undamped)."""
    with guard(debug):
        folder = find_problems_dir()
        if folder is None:
            out.print("no problems/ folder found (looked in $SHAPEDESIGN_PROBLEMS, ./problems)")
        else:
            from ..spec import ProblemError

            table = Table(title=f"Problems in {folder}")
            for col in ("file", "name", "objective", "modes (Hz)"):
                table.add_column(col, overflow="fold")
            paths = [p for k in KINDS.values() for p in sorted((folder / k.folder).glob("*.yaml"))]
            for path in paths:
                shown = str(path.relative_to(folder))
                try:
                    kind, spec = load_problem_file(path)
                except ProblemError as exc:
                    table.add_row(shown, "-", "INVALID", str(exc))
                    continue
                table.add_row(shown, spec.name, *kind.describe(spec))
            for path in sorted((folder / "sweeps").glob("*.yaml")):  # run by shapedesign sweep
                shown = str(path.relative_to(folder))
                try:
                    table.add_row(shown, *describe_sweep(path))
                except ProblemError as exc:
                    table.add_row(shown, "-", "INVALID", str(exc))
            out.print(table)
        from ..library import SHAPERS
        from ..sensitivity import insensitivity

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
    kind: Annotated[str, typer.Option(help="Problem kind: shaper, command or tune.")] = "shaper",
    debug: Debug = False,
):
    """Print the JSON Schema of a problem file (for editor completion)."""
    with guard(debug):
        plan, to = output_plan(output=("--output", output))
        if kind not in KINDS:
            *others, last = KINDS
            raise InputError(f"--kind {kind}: expected {', '.join(others)} or {last}")
        data = KINDS[kind].schema()
        text = json.dumps(data, indent=2) + "\n"
        emit(text, plan, to["output"])


@app.command()
def export(
    shaper_file: Annotated[Path, typer.Argument(help="Shaper: JSON, or an export format.")],
    fmt: Annotated[
        str,
        typer.Option(
            "--format",
            help=f"{_listed(FORMATS)}, or a firmware release's config text, read back and "
            f"verified as that release executes it ({FIRMWARE_RELEASES}).",
        ),
    ] = "json",
    sample_time: Annotated[
        float | None, typer.Option(help="Controller sample time, s (csv, c).")
    ] = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write here.")] = None,
    prefix: Annotated[str, typer.Option(help="C identifier prefix.")] = "SHAPER",
    axis: Annotated[str, typer.Option(help="Firmware axis (x or y).")] = "x",
    method: Annotated[
        str,
        typer.Option(
            help="How the C/CSV sample form moves off-grid impulses onto the grid: linear "
            "(each split between its two nearest samples) or round (each to the nearest one)."
        ),
    ] = "linear",
    debug: Debug = False,
):
    """Write a shaper as JSON, CSV, a C header, or a firmware config line it will load.

    Firmware text is read back by a model of that firmware and written only when the firmware
    executes the shaper as designed; otherwise exit 1 with the reason and nothing written.
    """
    with guard(debug):
        from ..export.files import export_shaper

        key = shaper_format(fmt)
        if method not in ("linear", "round"):
            raise InputError(f"--method {method}: expected linear or round")
        if sample_time is not None and (key not in FORMATS or not FORMATS[key].sampled):
            raise InputError(f"--sample-time: not used by --format {key} (only csv and c)")
        if sample_time is not None and not (sample_time > 0 and np.isfinite(sample_time)):
            raise InputError(f"--sample-time {sample_time}: expected a number of seconds > 0")
        plan, to = output_plan([shaper_file], output=("--output", output))
        shaper, data = load_shaper_file(shaper_file)
        shaper, sample_time = _as_designed(shaper, echoed_spec(data), key, sample_time)
        if key not in FORMATS:
            text = _firmware_text(shaper, key, axis, shaper_file)
            if text is None:
                raise typer.Exit(EXIT_FAILED)
            emit(text, plan, to["output"])
            return
        options = {"prefix": prefix, "method": method} if key == "c" else {}
        if key == "csv" and sample_time is not None:
            options["method"] = method
        try:
            text = export_shaper(shaper, key, sample_time=sample_time, **options)
        except ValueError as exc:
            raise InputError(f"{shaper_file}: cannot export as {key}: {exc}") from None
        if sample_time is not None and not shaper.is_aligned(sample_time):
            err.print(
                f"note: impulses moved onto the {sample_time:g} s grid by the {method!r} method; "
                "check the result with shapedesign verify",
                markup=False,
            )
        emit(text, plan, to["output"])


def _as_designed(shaper, spec: dict | None, key: str, sample_time: float | None):
    """The shaper named after the problem it was designed for, and the sample time to export.

    A ``solve --json`` result echoes its problem: its ``name`` names an unnamed shaper in the
    file formats (firmware text reads a shaper's name as a type name, so it is left alone), and
    a sampled format (csv, c) without ``--sample-time`` uses the design's ``sample_time``,
    saying so on standard error, as it does when a C header gets no sample-index form at all.
    """
    spec = spec or {}
    if key not in FORMATS:
        return shaper, sample_time
    if not shaper.name and isinstance(spec.get("name"), str) and spec["name"]:
        shaper = type(shaper)(shaper.amplitudes, shaper.times, name=spec["name"])
    if not FORMATS[key].sampled or sample_time is not None:
        return shaper, sample_time
    designed = spec.get("sample_time")
    if isinstance(designed, (int, float)) and not isinstance(designed, bool) and designed > 0:
        err.print(
            f"note: sample-index form on the design's own grid, sample_time {designed:g} s "
            "(--sample-time chooses another)"
        )
        return shaper, float(designed)
    if key == "c":
        err.print(
            "note: no --sample-time: the header holds the impulse times in seconds only, no "
            "sample-index taps for a controller"
        )
    return shaper, sample_time


def _firmware_text(shaper, target: str, axis: str, source: Path) -> str | None:
    """The verified config text, or ``None`` after printing why the firmware cannot carry it."""
    from ..firmware import FirmwareLimitError
    from ..firmware import emit as firmware_emit

    try:
        return firmware_emit(shaper, target, axis=axis)
    except FirmwareLimitError as exc:
        err.print(f"{source}: not exported: {exc}", markup=False)
        return None
    except ValueError as exc:  # the axis
        raise InputError(f"--axis {axis}: {exc}") from None


@app.callback(invoke_without_command=True)
def _root(
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.")] = False,
):
    """Design, verify, sweep and export input shapers for flexible machines."""
    if version:
        typer.echo(f"shapedesign {__version__}")
        raise typer.Exit(0)
    # One BLAS thread: these dense problems are small, and extra threads only fight the solver
    # (measured 2-3x slower designs on a busy 2-core machine). OPENBLAS_NUM_THREADS overrides.
    from ..core.blas import limit_blas_threads

    limit_blas_threads(1)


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
