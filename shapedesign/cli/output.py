"""Where the command line writes: the two consoles, and output files checked before any work
and written all together or not at all (:mod:`shapedesign.core.atomic`)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import typer
from rich.console import Console

__all__ = [
    "StreamConsole",
    "out",
    "err",
    "plain_json",
    "output_plan",
    "plot_formats",
    "write_outputs",
    "write_result",
    "use_agg",
    "emit",
]

#: Width given to tables written to a pipe or a file: wide enough that no row is ever cut.
UNCUT_WIDTH = 100_000


class StreamConsole(Console):
    """A console that fits a terminal, writes whole tables elsewhere and survives a closed pipe.

    On a terminal the tables fit its width, as ``rich`` lays them out. Written to a pipe or a
    file (``shapedesign list | grep``, ``> report.txt``) a table keeps its natural width when
    ``uncut`` is set, whatever ``COLUMNS`` says, so no number or file name is folded or cut
    with an ellipsis. When the reader of the pipe goes away (``| head -1``) the console goes
    quiet instead of ending the run, so the command still writes its output files and exits
    with its own code.

    Parameters
    ----------
    uncut : bool
        Give tables their natural width when not writing to a terminal.
    **kwargs
        Passed to :class:`rich.console.Console`.
    """

    def __init__(self, *, uncut: bool = False, **kwargs):
        super().__init__(**kwargs)
        # rich reads COLUMNS into the width at construction; only a width given here is kept.
        self.uncut = uncut and kwargs.get("width") is None

    @property
    def size(self):
        """The console's dimensions; the width is :data:`UNCUT_WIDTH` off a terminal."""
        size = Console.size.fget(self)
        if not self.uncut or self.is_terminal:
            return size
        return type(size)(UNCUT_WIDTH, size.height)

    @size.setter
    def size(self, new_size) -> None:
        Console.size.fset(self, new_size)

    def on_broken_pipe(self) -> None:
        """Stop writing to a closed pipe: the rest of the run carries on, silently here."""
        self.quiet = True
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, self.file.fileno())
            finally:
                os.close(devnull)
        except (OSError, ValueError, AttributeError):  # not a file descriptor (a test capture)
            pass


# Standard output (reports) and standard error (progress, notes, "wrote ..."). No markup and no
# emoji codes: problem names, file names and messages are user text, and "a:b:c" must print as
# typed, not as an emoji (nor "[bold]" as a style).
out = StreamConsole(uncut=True, highlight=False, soft_wrap=True, markup=False, emoji=False)
err = StreamConsole(stderr=True, highlight=False, soft_wrap=True, markup=False, emoji=False)


def plain_json(value):
    """``value`` with NaN and infinities replaced by ``None`` (JSON has no such numbers).

    Parameters
    ----------
    value : dict, list, tuple, float or any JSON value
        Nested plain data.
    """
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
    plan : shapedesign.core.atomic.OutputPlan
    targets : dict
        The same keys, each an :class:`~shapedesign.core.atomic.OutputTarget` or ``None``.

    Raises
    ------
    shapedesign.core.atomic.OutputError
        Naming the option, the path and why it cannot be written (exit 2).
    """
    from ..core.atomic import OutputPlan

    plan = OutputPlan(inputs)
    return plan, {
        key: plan.claim(path, option, *rest) for key, (option, path, *rest) in outputs.items()
    }


def plot_formats() -> tuple[str, ...]:
    """Extensions ``--plot`` accepts (those matplotlib can write)."""
    from ..core.atomic import figure_formats

    return figure_formats()


def write_outputs(plan, *items) -> None:
    """Write ``(target, payload)`` pairs all together or not at all, then say what was written.

    Parameters
    ----------
    plan : shapedesign.core.atomic.OutputPlan
        From :func:`output_plan`.
    *items : (OutputTarget or None, payload or None)
        A payload is a ``dict`` (written as JSON, NaN as ``null``), a ``str`` (written as is)
        or a matplotlib figure (saved at 120 dpi, then closed); pairs whose target or payload
        is ``None`` are skipped.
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
    """Draw off-screen (matplotlib's Agg) unless ``MPLBACKEND`` chooses otherwise."""
    import matplotlib

    if not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")


def emit(text: str, plan, target) -> None:
    """Print ``text`` to standard output, or write it atomically to ``target``.

    Parameters
    ----------
    text : str
        What to write.
    plan : shapedesign.core.atomic.OutputPlan
        From :func:`output_plan`.
    target : OutputTarget or None
        The file; ``None`` prints.
    """
    if target is None:
        try:
            typer.echo(text, nl=False)
        except BrokenPipeError:  # the reader went away (| head): nothing more to print
            out.on_broken_pipe()
        return
    write_outputs(plan, (target, text))


def write_result(kind, result, spec, source: Path | None, plan, targets) -> None:
    """Write the outputs a command was asked for: the result's JSON and its figure.

    Both are built first, then written together or not at all (a figure that fails leaves no
    JSON); a figure asked for with nothing to draw is reported as not written.

    Parameters
    ----------
    kind : shapedesign.cli.kinds.ProblemKind
        The problem's handler (its ``to_dict`` and ``figure``).
    result : object
        What the handler's ``solve`` returned.
    spec : pydantic model
        The problem.
    source : Path or None
        The problem file, echoed in the JSON (``None`` for a problem given by options).
    plan : shapedesign.core.atomic.OutputPlan
        The command's checked outputs.
    targets : dict
        ``{"json": target or None, "plot": target or None}`` from
        :func:`output_plan`.
    """
    data = None if targets["json"] is None else kind.to_dict(result, spec, source)
    figure = None
    if targets["plot"] is not None:
        use_agg()
        figure = kind.figure(result, spec)
    write_outputs(plan, (targets["json"], data), (targets["plot"], figure))
    if targets["plot"] is not None and figure is None:
        err.print(f"no {kind.name} to plot; {targets['plot'].path} not written")
