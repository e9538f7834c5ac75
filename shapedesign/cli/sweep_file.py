"""``shapedesign sweep FILE.yaml`` for files with a ``sweep:`` section: the command's handler.

Load the sweep, design every point through :func:`shapedesign.batch.run` (here, on a local
cluster or at ``--scheduler``), print a summary, write the table (``--out``, Parquet,
resumable; ``--json``), and for a sweep with a ``schedule`` section export the gain schedule's C
table after checking it at and between the entries (``--schedule-c DIR``).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["sweep_file"]

# Rows printed in full; longer tables print their head, their tail and a count per status.
_SHOWN = 30


def _summary(table, swept: list[str], title: str):
    import pandas as pd
    from rich.table import Table

    def num(x, fmt):
        return "-" if pd.isna(x) else format(x, fmt)

    view = table if len(table) <= _SHOWN else table.iloc[list(range(10)) + list(range(-10, 0))]
    out = Table(title=title)
    for col in [*swept, "status", "impulses", "duration (s)", "worst V", "solve (s)"]:
        out.add_column(col, justify="left" if col == "status" else "right")
    for i, row in view.iterrows():
        if len(table) > _SHOWN and i == view.index[10]:
            out.add_row(*["..."] * (len(swept) + 5))
        out.add_row(
            *(f"{row[c]:.6g}" if isinstance(row[c], float) else str(row[c]) for c in swept),
            str(row["status"]),
            num(row["n_impulses"], "d"),
            num(row["duration"], ".6g"),
            num(row["worst_vibration"], ".4g"),
            num(row["solve_time"], ".3f"),
        )
    return out


def _claim_c_files(sweep, plan, directory: Path | None):
    """Check the C table's two output files before any design is run."""
    from .errors import InputError

    if directory is None:
        return None
    if not sweep.schedule:
        raise InputError(f"--schedule-c: {sweep.source} has no sweep.schedule section")
    directory.mkdir(parents=True, exist_ok=True)
    name = _c_name(sweep)
    return tuple(plan.claim(directory / f"{name}.{ext}", "--schedule-c") for ext in ("h", "c"))


def _export_schedule(sweep, table, between: int, out, err):
    """The checked schedule's C files ``(header, source)``, or None when the check fails."""
    from ..batch.schedule import check_schedule, schedule_from_table
    from ..realtime import generate_schedule_c

    parameter = sweep.schedule["parameter"]
    try:
        schedule = schedule_from_table(table, parameter, frequency=_frequencies(sweep, table))
    except ValueError as exc:
        err.print(f"schedule: {exc}", markup=False)
        return None
    report = check_schedule(schedule, sweep, parameter, between=between)
    entry, inner = report.worst("entry"), report.worst("between") if between else None
    out.print(
        f"schedule over {parameter}: {schedule.parameters.size} entries, "
        f"interpolation {schedule.interpolation}; "
        f"worst V at the entries {entry['worst_vibration']:.4g}"
        + (
            ""
            if inner is None
            else f", between them {inner['worst_vibration']:.4g} ({between} per interval)"
        ),
        markup=False,
    )
    if not report.passed:
        bad = ", ".join(
            f"[{schedule.parameters[j]:g}, {schedule.parameters[j + 1]:g}]"
            for j in report.failed_intervals
        )
        err.print(
            f"schedule check failed on {parameter} intervals {bad}: no C table written",
            markup=False,
        )
        return None
    code = generate_schedule_c(schedule, name=_c_name(sweep))
    return code.header, code.source


def _frequencies(sweep, table):
    """Column name of the schedule's mode frequency (Hz) per row, added to the table."""
    from ..batch.expressions import evaluate
    from ..batch.sweeps import numeric_value

    expr = sweep.schedule.get("frequency")
    if expr is None:
        return None
    scope = [{**sweep.constants, **numeric_value(v)} for v in sweep.variables]
    table["schedule_frequency"] = [evaluate(expr, names) for names in scope]
    return "schedule_frequency"


def _c_name(sweep) -> str:
    import re

    stem = re.sub(r"\W", "_", Path(sweep.source).stem) or "schedule"
    return ("s_" + stem) if stem[0].isdigit() else stem


def sweep_file(
    problem: Path,
    *,
    plan,
    targets: dict,
    jobs: int | None,
    scheduler: str | None,
    schedule_c: Path | None,
    between: int,
    resume: bool,
    out,
    err,
) -> bool:
    """Run a sweep file; True when every design (and the schedule check) succeeded.

    The JSON and the C table are written together at the end, the Parquet table by the row
    store as the run goes (it is what a resumed run reads).

    Parameters
    ----------
    problem : pathlib.Path
        The sweep file: a problem file with a ``sweep:`` section.
    plan : shapedesign.core.atomic.OutputPlan
        The command's checked output files (:func:`~shapedesign.cli.output.output_plan`); the
        C table's two files are claimed on it too, before any design runs.
    targets : dict
        ``"json"`` and ``"out"`` (the Parquet table), each an
        :class:`~shapedesign.core.atomic.OutputTarget` of ``plan`` or None when not asked for.
    jobs : int or None
        ``--jobs``: worker processes of a local cluster; 1 designs in this process, None lets
        the engine choose (:func:`shapedesign.batch.run`, ``workers``).
    scheduler : str or None
        ``--scheduler``: address of a Dask scheduler to run on (``"tcp://host:8786"``).
    schedule_c : pathlib.Path or None
        ``--schedule-c``: directory for the gain schedule's C table (``<stem>.h`` and
        ``<stem>.c``, created if missing); the sweep needs a ``schedule`` section.
    between : int
        Interpolated values checked inside every schedule interval before the C table is
        written (:func:`~shapedesign.batch.schedule.check_schedule`); 0 checks the entries only.
    resume : bool
        Keep the rows an earlier run left in the ``--out`` table and design only the rest.
    out, err : rich.console.Console
        Standard output (the summary table, the schedule line) and standard error (progress
        bar, failure counts, why no C table was written).

    Returns
    -------
    bool
        True when every point was designed and, with ``schedule_c``, the schedule passed.
    """
    from ..batch import run
    from ..batch.sweeps import load_sweep
    from .errors import InputError
    from .output import write_outputs

    sweep = load_sweep(problem)
    c_files = _claim_c_files(sweep, plan, schedule_c)
    out_path = None if targets["out"] is None else targets["out"].final
    labels = [sweep.label(i) for i in range(len(sweep.variables))]
    workers = None if jobs is None else (0 if jobs == 1 else jobs)
    try:
        table = run(
            sweep.specs(),
            client=scheduler,
            workers=workers,
            out=out_path,
            resume=resume,
            params=sweep.params(),
            labels=labels,
            progress=err,
        )
    except ConnectionError as exc:
        raise InputError(f"--scheduler: {exc}") from None
    designed, engine = table.attrs["designed"], table.attrs["engine"]
    title = f"{problem}: {len(table)} points ({designed} designed, on {engine})"
    out.print(_summary(table, sweep.swept, title))
    failed = table[~table["success"].astype(bool)]
    if len(failed):
        counts = failed["status"].value_counts().to_dict()
        err.print(f"{len(failed)} points failed: {counts}", markup=False)
    data = None
    if targets["json"] is not None:
        data = {"problem": str(problem), "rows": _records(table)}
    code = None if c_files is None else _export_schedule(sweep, table, between, out, err)
    pairs = [(targets["json"], data)]
    if code is not None:
        pairs += list(zip(c_files, code, strict=True))
    write_outputs(plan, *pairs)
    return not len(failed) and (c_files is None or code is not None)


def _records(table) -> list[dict]:
    """Rows as JSON-ready dicts (missing values as None)."""
    import pandas as pd

    return [
        {k: (None if not isinstance(v, (dict, list)) and pd.isna(v) else v) for k, v in r.items()}
        for r in table.to_dict(orient="records")
    ]
