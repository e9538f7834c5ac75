"""Exit codes and the one place errors become them.

Bad input raises :class:`InputError` (or :class:`~shapedesign.spec.ProblemError`), whose message
already names the file, the field and what was expected; :func:`guard` turns it into exit code
2 and any other exception into exit code 3 (design.md §3).
"""

from __future__ import annotations

import contextlib

import typer

from .output import err

__all__ = [
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "InputError",
    "guard",
]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class InputError(ValueError):
    """Bad input to a command: the message already names the file or option and the field.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    field : str, optional
        The problem-file field to blame, when the message does not name it yet (the command
        names it with the file: ``problem.yaml: field measurement: ...``).
    """

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.field = field


@contextlib.contextmanager
def guard(debug: bool):
    """Turn bad input into exit 2 and crashes into exit 3, with a traceback only with --debug.

    Parameters
    ----------
    debug : bool
        Let every exception through with its traceback instead.
    """
    try:
        yield
    except typer.Exit:
        raise
    except Exception as exc:
        if debug:
            raise
        from ..core.atomic import OutputError
        from ..spec import ProblemError

        if isinstance(exc, (InputError, ProblemError, OutputError)):
            err.print(f"error: {exc}", markup=False)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        err.print(
            f"internal error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
            markup=False,
        )
        raise typer.Exit(EXIT_INTERNAL) from None
