"""The interface of a problem kind: what the command line does with one kind of problem file.

The handlers and their registry are in :mod:`.kinds`.
"""

from __future__ import annotations

import importlib
from pathlib import Path

__all__ = ["ProblemKind"]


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
    folder : str
        Where the shipped problems of this kind live, under ``problems/`` (``shapedesign list``).
    spec_source : (str, str, str)
        ``(module, model, parser)``: the module of the kind's pydantic model and YAML parser,
        imported on first use (so ``shapedesign --help`` starts quickly).
    """

    name = ""
    summary = ""
    verb = "solving"
    folder = ""
    spec_source = ("", "", "")

    def _spec_part(self, index: int):
        module, *names = self.spec_source
        return getattr(importlib.import_module(module), names[index])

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
        return self._spec_part(1)(data, path=path, node=node)

    def schema(self) -> dict:
        """JSON Schema of this kind's problem files."""
        return self._spec_part(0).model_json_schema()

    def inputs(self, spec, path: Path) -> list[Path]:
        """Files the problem reads besides ``path`` itself: no output may replace them.

        Parameters
        ----------
        spec : pydantic model
            What :meth:`parse` returned.
        path : Path
            The problem file.
        """
        return []

    def solve(self, spec, progress=None):
        """Solve the problem.

        A spec the solver cannot use raises :class:`~shapedesign.cli.errors.InputError`; its
        ``field``, when set, names the problem-file field to blame.

        Parameters
        ----------
        spec : pydantic model
            What :meth:`parse` returned.
        progress : callable, optional
            Called with a short text at each stage, when the solver reports stages.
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

    def with_memory_limit(self, spec, memory_limit: float):
        """``spec`` under a memory budget (``--memory-limit``); unchanged for a kind without one.

        Parameters
        ----------
        spec : pydantic model
            The problem.
        memory_limit : float
            MB.
        """
        return spec
