"""The independent verifier: numeric checks of shapers against a problem, and their report.

:mod:`.single` checks one shaper (:func:`verify`), :mod:`.multi` one shaper per input (joint
vibration and a simulation of the modal model), :mod:`.checks` holds the check records, the
dense grid and the checks themselves, :mod:`.report` the :class:`VerificationReport`,
:mod:`.optimum` the lower bound that certifies the objective of a ``min-vibration`` or
``min-weighted-vibration`` problem and :mod:`.optimality` its check. Nothing here imports the
designer; the bound builds its own convex relaxation of the problem and loads the solver
layer only when it solves one.
"""

from __future__ import annotations

from .multi import MultiVerificationReport, verify_inputs
from .single import (
    MOMENT_LIMIT,
    RELATIVE_SLACK,
    Check,
    VerificationReport,
    WorstPoint,
    dense_grid,
    verify,
    verify_dict,
)

__all__ = [
    "RELATIVE_SLACK",
    "MOMENT_LIMIT",
    "Check",
    "WorstPoint",
    "VerificationReport",
    "verify",
    "verify_dict",
    "dense_grid",
    "verify_inputs",
    "MultiVerificationReport",
]
