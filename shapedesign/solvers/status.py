"""How a solve, and a whole design or command search, ended: one vocabulary for both.

:class:`SolveStatus` is what one backend call reports; :class:`Status` is the outcome of a
shaper design (:class:`~shapedesign.DesignResult`, where it is also named ``DesignStatus``) and
of a time-optimal command (:class:`~shapedesign.command.TimeOptimalResult`). Both are ``str``
enums: a status compares equal to its text (``status == "optimal"``) and is written to JSON as
it.
"""

from __future__ import annotations

import enum

__all__ = ["SolveStatus", "Status"]


class SolveStatus(str, enum.Enum):
    """How one solve of a program ended (compares equal to its string value)."""

    #: Solved to the solver's tolerance.
    OPTIMAL = "optimal"
    #: The solver proved the program infeasible.
    INFEASIBLE = "infeasible"
    #: Anything else: iteration limit, numerical trouble, unbounded (the message says which).
    ERROR = "error"

    def __str__(self) -> str:
        return self.value


class Status(str, enum.Enum):
    """How a design or a command search ended."""

    #: Solved, and the result passed its independent check (verification or simulation).
    OPTIMAL = "optimal"
    #: Nothing meets the problem within its limits, and that is proven (a solver's certificate,
    #: an impulse count below what the constraints need); the message says what was achievable.
    INFEASIBLE = "infeasible"
    #: A search within the problem's limits (e.g. ``max_impulses``) found nothing that passes.
    #: Nothing is proven: a longer search or other starts may find one. The result carries the
    #: best shaper found within the limits (it fails verification) and, where the search has
    #: one, the shortest verified shaper just beyond them (``DesignResult.above_limit``).
    NOT_FOUND = "not-found"
    #: The solver failed (its message is kept).
    SOLVER_ERROR = "solver-error"
    #: A result was found but did not pass the dense independent check.
    VERIFICATION_FAILED = "verification-failed"

    def __str__(self) -> str:
        return self.value
