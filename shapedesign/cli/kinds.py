"""Problem kinds: one handler per ``kind`` a problem file can declare, and their registry.

Each handler (a :class:`~shapedesign.cli.problem_kind.ProblemKind`) knows how to ``parse`` its
kind's YAML, ``solve`` the problem, ``report`` the result on the console, give the result's JSON
(``to_dict``) and its ``figure`` (:func:`~shapedesign.cli.output.write_result` writes them).
The kinds: ``shaper`` (:class:`ShaperKind`, the default), ``command`` (:class:`CommandKind`)
and ``tune`` (:class:`TuneKind`, also behind ``shapedesign tune``). The kind is read once from
the file's ``kind`` field by :func:`load_problem_file`; :func:`register_kind` lets another kind
plug in.
"""

from __future__ import annotations

from pathlib import Path

from .errors import InputError
from .inputs import problem_path
from .output import err, out
from .problem_kind import ProblemKind
from .reports import print_command, print_shapers, print_verification, status_text

__all__ = [
    "ProblemKind",
    "ShaperKind",
    "CommandKind",
    "TuneKind",
    "KINDS",
    "register_kind",
    "load_problem_file",
    "describe_sweep",
]


class ShaperKind(ProblemKind):
    """``kind: shaper`` (the default): design the shortest (or least-vibration) shaper."""

    name = "shaper"
    summary = "input shaper"
    verb = "designing"
    spec_source = ("shapedesign.spec", "ShaperSpec", "parse_problem")

    def inputs(self, spec, path):  # noqa: D102 - documented on ProblemKind
        from ..spec import referenced_files

        return referenced_files(path)

    def solve(self, spec, progress=None):  # noqa: D102
        from ..design import design

        try:
            return design(spec, progress=progress)  # a max_impulses search reports its steps
        except (KeyError, ValueError) as exc:
            # The designer raises for a spec it cannot use (e.g. an unknown backend name).
            raise InputError(str(exc)) from exc

    def report(self, result, spec, source):  # noqa: D102
        out.print(
            f"problem {source} ({spec.name or 'unnamed'}): objective {spec.objective}",
            markup=False,
        )
        if spec.description:
            out.print(f"  {spec.description}", markup=False)
        line = f"status {status_text(result.status)}"
        if result.success and "limited_candidates" in (result.statistics or {}):
            # max_impulses or a firmware's limits below the optimum: the best a search found.
            line += " within the limits searched (verified, not proven the shortest)"
        line += f", backend {result.backend}, solve time {result.solve_time:.3f} s"
        out.print(line, markup=False)
        if result.message:
            out.print(f"  {result.message}", markup=False)
        if result.shaper is not None:
            print_shapers(result.shapers, spec.sample_time)  # titles: count, duration
        if result.verification is not None:
            print_verification(spec, result.verification)

    def succeeded(self, result):  # noqa: D102
        # design() attaches the verification whenever there is a shaper.
        report = result.verification
        return bool(result.success) and report is not None and report.passed

    def figure(self, result, spec):  # noqa: D102
        if result.shaper is None:
            return None
        verdict = None
        if not self.succeeded(result):
            verdict = f"{status_text(result.status)}: {result.message or 'no message'}"
        if spec.inputs > 1:
            from ..plotting.figures import plot_inputs
            from ..plotting.responses import input_curves

            curves = input_curves(result.shapers, spec)
            return plot_inputs(result.shapers, spec, *curves, verdict=verdict)
        from ..plotting.figures import plot_design
        from ..plotting.responses import design_response

        response = design_response(result.shaper, spec)
        return plot_design(result.shaper, spec, response, verdict=verdict)

    def describe(self, spec):  # noqa: D102
        bands = ", ".join(
            f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"
            for lo, hi in (m.frequency_range for m in spec.modes)
        )
        return spec.objective, bands or "spectrum"

    def with_memory_limit(self, spec, memory_limit):  # noqa: D102
        import math

        if not math.isfinite(memory_limit) or memory_limit <= 0:
            raise InputError(f"--memory-limit {memory_limit:g}: expected a positive number of MB")
        limited = spec.resources.model_copy(update={"memory_limit": float(memory_limit)})
        return spec.model_copy(update={"resources": limited})


class CommandKind(ProblemKind):
    """``kind: command``: a time-optimal rest-to-rest command for a plant."""

    name = "command"
    summary = "time-optimal command"
    folder = "commands"
    spec_source = ("shapedesign.spec.command", "CommandSpec", "parse_command_problem")

    def solve(self, spec, progress=None):  # noqa: D102
        from ..command.problem import solve_command

        try:
            return solve_command(spec)
        except ValueError as exc:
            # time_optimal raises for arguments it cannot use: an unknown solver.backend (a
            # --backend option was checked before).
            where = "field solver.backend: " if str(exc).startswith("backend") else ""
            raise InputError(f"{where}{exc}") from exc

    def report(self, result, spec, source):  # noqa: D102
        print_command(result, spec, source)

    def figure(self, result, spec):  # noqa: D102
        if not result.success:
            return None
        import numpy as np

        from ..command.problem import build_plant
        from ..plants import simulate
        from ..plotting.figures import plot_command

        plant = build_plant(spec)
        t = np.linspace(0.0, 1.5 * result.final_time, 1500)
        sim = simulate(plant, result.input, t, breakpoints=result.breakpoints)
        return plot_command(
            t,
            result.input(t),
            sim.outputs,
            plant.output_names,
            target=spec.distance,
            input_name=plant.input_names[0],
            title=f"{spec.name or 'command'}: time-optimal, t_f = {result.final_time:.4g} s",
        )

    def describe(self, spec):  # noqa: D102
        return self.summary, f"plant {spec.plant.type.replace('_', '-')}"


class TuneKind(ProblemKind):
    """``kind: tune``: the best shaper a printer firmware loads for a measured spectrum."""

    name = "tune"
    summary = "printer tune"
    verb = "tuning"
    folder = "tunes"
    spec_source = ("shapedesign.spec.tune", "TuneSpec", "parse_tune_problem")

    def from_options(self, data, firmware, max_smoothing=None, scv=5.0, axis="xyz"):
        """The spec of ``shapedesign tune``'s arguments; :class:`InputError` names the option.

        Parameters
        ----------
        data : str or Path
            The measurement file (the ``DATA`` argument).
        firmware, max_smoothing, scv, axis
            The options, as :class:`~shapedesign.spec.tune.TuneSpec` fields.
        """
        from pydantic import ValidationError

        from ..spec.reader import problem_error
        from ..spec.tune import TuneSpec

        options = {"firmware": firmware, "max_smoothing": max_smoothing, "scv": scv}
        options.update(axis=axis, measurement=str(data))
        try:
            return TuneSpec(kind="tune", **options)
        except ValidationError as exc:
            problem = problem_error(exc)
            field = problem.field or "measurement"
            option = "DATA" if field == "measurement" else f"--{field.replace('_', '-')}"
            raise InputError(f"{option} {options.get(field)}: {problem.message}") from None

    def inputs(self, spec, path):  # noqa: D102
        return [Path(spec.measurement)]

    def solve(self, spec, progress=None):  # noqa: D102
        from ..measure import MeasurementError
        from ..tuning import TuneError
        from ..tuning.problem import solve_tune

        try:
            return solve_tune(spec, progress)
        except (MeasurementError, TuneError) as exc:
            # The fields were validated on parsing: what is left is the measurement's content.
            raise InputError(str(exc), field="measurement") from None

    def report(self, result, spec, source):  # noqa: D102
        from ..tuning.display import print_tune

        if source is not None:
            title = f"problem {source} ({spec.name or 'unnamed'}): tune for {spec.firmware}"
            out.print(title, markup=False)
            if spec.description:
                out.print(f"  {spec.description}", markup=False)
        print_tune(result, out, err)

    def figure(self, result, spec):  # noqa: D102
        from ..tuning.display import tune_figure

        return tune_figure(result)

    def describe(self, spec):  # noqa: D102
        return f"{self.summary} ({spec.firmware})", f"measured: {Path(spec.measurement).name}"

    def with_backend(self, spec, backend):  # noqa: D102
        raise InputError(f"--backend {backend}: a tune problem has no solver choice")


#: The registered kinds by their ``kind`` value.
KINDS: dict[str, ProblemKind] = {}


def register_kind(kind: ProblemKind) -> None:
    """Make ``kind`` available to problem files that declare ``kind: <kind.name>``.

    Parameters
    ----------
    kind : ProblemKind
        The handler (replaces any previous one of the same name).
    """
    if not isinstance(kind, ProblemKind) or not kind.name:
        raise ValueError(f"kind must be a named ProblemKind, got {kind!r}")
    KINDS[kind.name] = kind


register_kind(ShaperKind())
register_kind(CommandKind())
register_kind(TuneKind())


def load_problem_file(path: Path, plan=None):
    """Read a problem file once and validate it with the handler its ``kind`` names.

    Parameters
    ----------
    path : Path
        The YAML file.
    plan : shapedesign.core.atomic.OutputPlan, optional
        The command's outputs: the files the problem reads (its spectrum CSV) join the plan's
        inputs, so no output may replace them either.

    Returns
    -------
    kind : ProblemKind
    spec : pydantic model
        The validated problem.

    Raises
    ------
    ProblemError
        For an unreadable file, malformed YAML, an unknown ``kind`` or an invalid field; the
        message names the file, the field and its line.
    """
    from ..spec.reader import ProblemError, node_line, read_yaml

    given, path = path, problem_path(path)
    data, node = read_yaml(path)
    if data is None:
        raise ProblemError("problem file is empty", path=path)
    name = data.get("kind", "shaper") if isinstance(data, dict) else "shaper"
    kind = KINDS.get(name) if isinstance(name, str) else None
    if kind is None:
        others = [f"'{n}'" for n in KINDS if n != "shaper"]
        expected = "'shaper' (the default)"
        if others:
            expected = ", ".join([expected, *others[:-1]]) + f" or {others[-1]}"
        line = node_line(node, ("kind",))
        raise ProblemError(f"expected {expected}", path=path, field="kind", line=line)
    if kind.name == "shaper" and "sweep" in data:
        raise ProblemError(
            f"a sweep file designs many problems: run it with shapedesign sweep {given}",
            path=path,
            field="sweep",
            line=node_line(node, ("sweep",)),
        )
    spec = kind.parse(data, path, node)
    _read_too(kind.inputs(spec, path), plan)
    return kind, spec


def solve_with_progress(kind: ProblemKind, spec, source: Path, backend: str | None = None):
    """:meth:`ProblemKind.solve` behind a progress line; bad input names the file.

    A backend the problem cannot use (e.g. a linear-only one for a problem with cones) is
    named by the option or the field that chose it.

    Parameters
    ----------
    kind : ProblemKind
        The problem's handler.
    spec : pydantic model
        The problem.
    source : Path
        The problem file.
    backend : str, optional
        The ``--backend`` option, when given.
    """
    with err.status(f"{kind.verb} {source.name} ...", spinner="dots") as status:
        try:
            return kind.solve(spec, progress=status.update)
        except InputError as exc:
            text = str(exc) if exc.field is None else f"field {exc.field}: {exc}"
            if kind.name == "shaper" and text.startswith("backend"):
                if backend is not None:
                    raise InputError(f"--backend {backend}: {source}: {text}") from exc
                raise InputError(f"{source}: field solver.backend: {text}") from exc
            raise InputError(f"{source}: {text}") from exc


def describe_sweep(path: Path) -> tuple[str, str, str]:
    """``(name, what, modes)`` of a sweep file, for ``shapedesign list``.

    Parameters
    ----------
    path : Path
        A problem file with a ``sweep:`` section (:mod:`shapedesign.batch.sweeps`).

    Raises
    ------
    ProblemError
        For an invalid base problem or sweep section.
    """
    from ..batch.sweeps import load_sweep
    from ..spec import parse_problem

    sweep = load_sweep(path)
    spec = parse_problem(sweep.base, path=path)
    objective, bands = KINDS["shaper"].describe(spec)
    what = f"sweep of {len(sweep.variables)} designs, {objective}"
    return spec.name or "-", what, f"{bands} (base problem)"


def load_shaper_problem(path: Path, plan=None):
    """A problem file that must be of kind ``shaper`` (what ``verify`` and ``sweep`` read).

    Parameters
    ----------
    path : Path
        The YAML file.
    plan : shapedesign.core.atomic.OutputPlan, optional
        As for :func:`load_problem_file`.
    """
    from ..spec import load_problem

    path = problem_path(path)
    spec = load_problem(path)
    _read_too(KINDS["shaper"].inputs(spec, path), plan)
    return spec


def _read_too(files, plan) -> None:
    """Make ``files`` (those a problem reads besides itself) inputs of ``plan``, if any."""
    if plan is None:
        return
    for extra in files:
        plan.add_input(extra)
