"""Problem kinds: one handler per ``kind`` a problem file can declare.

A handler knows how to ``parse`` its kind's YAML, ``solve`` the problem, ``report`` the result
on the console, give the result's JSON (``to_dict``) and its ``figure``. The kind is read once
from the file's ``kind`` field (``shaper`` when absent) by :func:`load_problem_file`, and
:func:`register_kind` lets another kind plug in.
"""

from __future__ import annotations

from pathlib import Path

from .errors import InputError
from .inputs import problem_path
from .output import err, out
from .reports import print_command, print_shapers, print_verification, status_text

__all__ = [
    "ProblemKind",
    "ShaperKind",
    "CommandKind",
    "KINDS",
    "register_kind",
    "load_problem_file",
]


class ProblemKind:
    """What the command line does with one kind of problem file (subclass and register it).

    Attributes
    ----------
    name : str
        The ``kind`` value in the YAML file.
    summary : str
        What a problem of this kind asks for (``shapedesign list``).
    verb : str
        Progress line while solving (``"designing"``).
    """

    name = ""
    summary = ""
    verb = "solving"

    def parse(self, data: dict, path: Path, node):
        """The validated spec of a parsed YAML mapping (``ProblemError`` naming the field).

        Parameters
        ----------
        data : dict
            The parsed YAML.
        path : Path
            The file, for messages.
        node : yaml.Node
            The YAML node tree, for line numbers.
        """
        raise NotImplementedError

    def schema(self) -> dict:
        """JSON Schema of this kind's problem files."""
        raise NotImplementedError

    def solve(self, spec):
        """Solve the problem; raise :class:`InputError` for a spec the solver cannot use.

        Parameters
        ----------
        spec : pydantic model
            What :meth:`parse` returned.
        """
        raise NotImplementedError

    def report(self, result, spec, source: Path) -> None:
        """Print the readable report of ``result``.

        Parameters
        ----------
        result : object
            What :meth:`solve` returned.
        spec : pydantic model
            The problem.
        source : Path
            The problem file.
        """
        raise NotImplementedError

    def succeeded(self, result) -> bool:
        """Whether ``result`` is a success (exit 0) rather than a failure status (exit 1).

        Parameters
        ----------
        result : object
            What :meth:`solve` returned.
        """
        return bool(result.success)

    def figure(self, result, spec):
        """The result's figure, or ``None`` when there is nothing to draw.

        Parameters
        ----------
        result : object
            The solved problem, whose data the figure draws.
        spec : pydantic model
            The problem (bands, targets, names for the figure).
        """
        return None

    def describe(self, spec) -> tuple[str, str]:
        """``(objective, modes)`` columns of ``shapedesign list``.

        Parameters
        ----------
        spec : pydantic model
            The problem.
        """
        return self.summary, "-"

    def to_dict(self, result, spec, source: Path | None = None) -> dict:
        """The JSON written by ``solve --json``: the result's own JSON with the spec echoed.

        Parameters
        ----------
        result : object
            What :meth:`solve` returned; its ``to_dict()`` is the body.
        spec : pydantic model
            The problem, echoed under ``problem.spec``.
        source : Path, optional
            The problem file, echoed under ``problem.path``.
        """
        from .._version import __version__

        return {
            "shapedesign_version": __version__,
            "kind": self.name,
            **result.to_dict(),
            "problem": {
                "path": None if source is None else str(source),
                "spec": spec.model_dump(mode="json"),
            },
        }

    def with_backend(self, spec, backend: str):
        """``spec`` with its ``solver.backend`` replaced.

        Parameters
        ----------
        spec : pydantic model
            The problem.
        backend : str
            A registered backend name (:func:`shapedesign.solvers.available`).
        """
        return spec.model_copy(
            update={"solver": spec.solver.model_copy(update={"backend": backend})}
        )


class ShaperKind(ProblemKind):
    """``kind: shaper`` (the default): design the shortest (or least-vibration) shaper."""

    name = "shaper"
    summary = "input shaper"
    verb = "designing"

    def parse(self, data, path, node):  # noqa: D102 - documented on ProblemKind
        from ..spec import parse_problem

        return parse_problem(data, path=path, node=node)

    def schema(self):  # noqa: D102
        from ..spec import problem_schema

        return problem_schema()

    def solve(self, spec):  # noqa: D102
        from ..design import design

        try:
            return design(spec)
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
        if spec.inputs > 1:
            from ..plotting import plot_inputs
            from ..responses import input_curves

            return plot_inputs(result.shapers, spec, *input_curves(result.shapers, spec))
        from ..plotting import plot_design
        from ..responses import design_response

        return plot_design(result.shaper, spec, design_response(result.shaper, spec))

    def describe(self, spec):  # noqa: D102
        bands = ", ".join(
            f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"
            for lo, hi in (m.frequency_range for m in spec.modes)
        )
        return spec.objective, bands or "spectrum"


class CommandKind(ProblemKind):
    """``kind: command``: a time-optimal rest-to-rest command for a plant."""

    name = "command"
    summary = "time-optimal command"

    def parse(self, data, path, node):  # noqa: D102
        from ..command_spec import parse_command_problem

        return parse_command_problem(data, path=path, node=node)

    def schema(self):  # noqa: D102
        from ..command_spec import CommandSpec

        return CommandSpec.model_json_schema()

    def solve(self, spec):  # noqa: D102
        from ..command_spec import solve_command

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

        from ..command_spec import build_plant
        from ..plants import simulate
        from ..plotting import plot_command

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


def load_problem_file(path: Path, plan=None):
    """Read a problem file once and validate it with the handler its ``kind`` names.

    Parameters
    ----------
    path : Path
        The YAML file.
    plan : shapedesign.atomic.OutputPlan, optional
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
    from ..problem_file import ProblemError, node_line, read_yaml

    path = problem_path(path)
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
    spec = kind.parse(data, path, node)
    _read_too(path, plan)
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
    with err.status(f"{kind.verb} {source.name} ...", spinner="dots"):
        try:
            return kind.solve(spec)
        except InputError as exc:
            text = str(exc)
            if kind.name == "shaper" and text.startswith("backend"):
                if backend is not None:
                    raise InputError(f"--backend {backend}: {source}: {text}") from exc
                raise InputError(f"{source}: field solver.backend: {text}") from exc
            raise InputError(f"{source}: {text}") from exc


def load_shaper_problem(path: Path, plan=None):
    """A problem file that must be of kind ``shaper`` (what ``verify`` and ``sweep`` read).

    Parameters
    ----------
    path : Path
        The YAML file.
    plan : shapedesign.atomic.OutputPlan, optional
        As for :func:`load_problem_file`.
    """
    from ..spec import load_problem

    path = problem_path(path)
    spec = load_problem(path)
    _read_too(path, plan)
    return spec


def _read_too(path: Path, plan) -> None:
    """Make the files a problem reads besides itself inputs of ``plan`` (when there is one)."""
    if plan is None:
        return
    from ..spec import referenced_files

    for extra in referenced_files(path):
        plan.add_input(extra)
