"""``shapedesign sweep``: many designs, from a problem file's ``sweep:`` section (the batch
engine, :mod:`shapedesign.batch`) or over one parameter of a problem
(:mod:`shapedesign.batch.parameter_sweep`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import Debug, JsonOut, PlotOut, app
from .errors import EXIT_FAILED, EXIT_OK, InputError, guard
from .inputs import problem_path
from .kinds import load_shaper_problem
from .output import err, out, output_plan, plot_formats, use_agg, write_outputs

__all__ = ["sweep"]


@app.command()
def sweep(
    problem: Annotated[
        Path,
        typer.Argument(
            help="YAML problem file: a sweep: section, or one flag below. Or the name of a "
            "shipped one (crane_schedule: see shapedesign list)."
        ),
    ],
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
    jobs: Annotated[
        int | None,
        typer.Option(
            "--jobs", "-j", help="Worker processes of a local Dask cluster (1: this process)."
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="Run on the Dask cluster at this address (e.g. tcp://host:8786)."),
    ] = None,
    out_table: Annotated[
        Path | None,
        typer.Option("--out", help="Write the table as Parquet (sweep: files; resumable)."),
    ] = None,
    resume: Annotated[
        bool, typer.Option(help="Keep the rows an interrupted run left in --out.")
    ] = True,
    schedule_c: Annotated[
        Path | None,
        typer.Option(help="Check the sweep's gain schedule and write its C table here (dir)."),
    ] = None,
    between: Annotated[int, typer.Option(help="Values checked inside each schedule interval.")] = 8,
    json_out: JsonOut = None,
    plot: PlotOut = None,
    debug: Debug = False,
):
    """Many designs: a sweep: section of the problem file, or one parameter of it."""
    with guard(debug):
        problem = problem_path(problem)
        given = {
            "insensitivity": insensitivity,
            "tolerance": tolerance,
            "damping_range": damping_range,
            "max_duration": max_duration,
        }
        chosen = [(k, v) for k, v in given.items() if v is not None]
        if jobs is not None and jobs < 1:
            raise InputError(f"--jobs {jobs}: expected a number of processes >= 1")
        if between < 0:
            raise InputError(f"--between {between}: expected a count >= 0")
        files = {"json": json_out, "out": out_table, "schedule_c": schedule_c, "plot": plot}
        if not chosen:
            if plot is not None:
                raise InputError("--plot: only for one-parameter sweeps")
            ok = _sweep_file(problem, files, jobs, scheduler, between, resume)
            raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)
        ok = _sweep_parameter(problem, chosen, files, jobs, scheduler)
        raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)


def _sweep_parameter(problem: Path, chosen: list, outputs: dict, jobs, scheduler) -> bool:
    """A one-parameter sweep of ``problem`` (``chosen``: its one ``(parameter, range)``);
    ``outputs`` are the ``--out``, ``--schedule-c``, ``--json`` and ``--plot`` paths. True when
    every design passed."""
    from ..batch.parameter_sweep import PARAMETERS, SweepError, parse_range, plot_sweep, run_sweep

    out_table, schedule_c = outputs["out"], outputs["schedule_c"]
    json_out, plot = outputs["json"], outputs["plot"]
    if len(chosen) != 1:
        names = ", ".join(f"--{k.replace('_', '-')}" for k in PARAMETERS)
        raise InputError(f"sweep: give exactly one of {names}")
    for option, value in (("--out", out_table), ("--schedule-c", schedule_c)):
        if value is not None:
            raise InputError(f"{option}: only for problem files with a sweep: section")
    parameter, text = chosen[0]
    option = f"--{parameter.replace('_', '-')}"
    try:
        values = parse_range(text)
    except ValueError as exc:
        raise InputError(f"{option} {text}: {exc}") from None
    plan, to = output_plan(
        [problem], json=("--json", json_out), plot=("--plot", plot, plot_formats())
    )
    spec = load_shaper_problem(problem, plan)
    try:
        result = run_sweep(
            spec,
            parameter,
            values,
            jobs=jobs or 1,
            console=err,
            source=problem,
            client=scheduler,
        )
    except SweepError as exc:
        raise InputError(f"{problem}: {option}: {exc}") from None
    except ConnectionError as exc:
        raise InputError(f"--scheduler: {exc}") from None
    out.print(result.table())
    if not result.monotone():
        out.print("note: durations are not monotone in the swept parameter", markup=False)
    figure = None
    if plot is not None:
        use_agg()
        figure = plot_sweep(result)
    data = result.to_dict() if json_out is not None else None
    write_outputs(plan, (to["json"], data), (to["plot"], figure))
    return result.all_success


def _sweep_file(problem: Path, files: dict, jobs, scheduler, between: int, resume: bool) -> bool:
    """A problem file's ``sweep:`` section on the batch engine; True when every design passed."""
    from ..batch.parameter_sweep import PARAMETERS
    from ..batch.sweeps import has_sweep_section
    from .sweep_file import sweep_file

    plan, to = output_plan(
        [problem], json=("--json", files["json"]), out=("--out", files["out"], ("parquet",))
    )
    if not has_sweep_section(problem):
        names = ", ".join(f"--{k.replace('_', '-')}" for k in PARAMETERS)
        raise InputError(f"{problem}: no sweep: section; add one, or give exactly one of {names}")
    return sweep_file(
        problem,
        plan=plan,
        targets=to,
        jobs=jobs,
        scheduler=scheduler,
        schedule_c=files["schedule_c"],
        between=between,
        resume=resume,
        out=out,
        err=err,
    )
