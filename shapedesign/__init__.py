"""shapedesign: input shapers and motion commands for flexible machines.

Design by constrained optimisation, with every result checked by an independent verifier.
The core (:class:`Shaper`, :mod:`~shapedesign.sensitivity`, :mod:`~shapedesign.library`) loads
no solver and no plotting; the designer, verifier and the rest load on first use.
"""

from __future__ import annotations

import importlib
import sys
import types
import warnings

from . import library
from ._version import __version__ as __version__
from .design import DesignResult, DesignStatus, design
from .library import get_shaper
from .sensitivity import (
    insensitive_band,
    insensitivity,
    residual_vibration,
    sensitivity_curve,
    sensitivity_surface,
    vibration_derivative,
)
from .shaper import Shaper
from .spec import ShaperSpec, load_problem
from .verify.single import VerificationReport, verify

# Names whose modules load scipy's ODE machinery, CasADi or compilers: imported on first use.
# (Solvers themselves are imported inside the backends, so even `design` is light to import.)
_LAZY = {
    "time_optimal": "shapedesign.command",
    "simulate": "shapedesign.plants",
    "modes_from": "shapedesign.plants",
    "zpetc": "shapedesign.feedforward",
    "ShaperFilter": "shapedesign.realtime",
    "MultiAxisShaperFilter": "shapedesign.realtime",
    "ShaperSchedule": "shapedesign.realtime",
    "ScheduledShaperFilter": "shapedesign.realtime",
    "generate_c": "shapedesign.realtime",
    "tune": "shapedesign.tuning",
    "TuneResult": "shapedesign.tuning",
}
_LAZY_MODULES = (
    "plotting",
    "plants",
    "command",
    "feedforward",
    "realtime",
    "solvers",
    "export",
    "firmware",
    "batch",
    "measure",
    "tuning",
    "cli",
)

__all__ = [
    "Shaper",
    "ShaperSpec",
    "load_problem",
    "design",
    "DesignResult",
    "DesignStatus",
    "verify",
    "VerificationReport",
    "library",
    "get_shaper",
    "residual_vibration",
    "vibration_derivative",
    "insensitivity",
    "insensitive_band",
    "sensitivity_curve",
    "sensitivity_surface",
    *_LAZY,
]


# The top floor's modules of 0.2 moved into rooms in 0.3; their old import paths forward to the
# new ones (with a DeprecationWarning on first use) so that code written against 0.2 still runs.
_MOVED_MODULES = {
    "atomic": "shapedesign.core.atomic",
    "command_spec": "shapedesign.spec.command",
    "discretize": "shapedesign.core.discretize",
    "objective": "shapedesign.spec.objective",
    "problem_file": "shapedesign.spec.reader",
    "responses": "shapedesign.plotting.responses",
    "sample_grid": "shapedesign.core.sample_grid",
    "sweep": "shapedesign.batch.parameter_sweep",
    "validation": "shapedesign.core.validation",
    "verify_checks": "shapedesign.verify.checks",
    "verify_multi": "shapedesign.verify.multi",
    "verify_report": "shapedesign.verify.report",
}
# Names that moved on from their module's new room to another one.
_MOVED_NAMES = {
    ("command_spec", "build_plant"): "shapedesign.command.problem",
    ("command_spec", "solve_command"): "shapedesign.command.problem",
}


class _MovedModule(types.ModuleType):
    """``shapedesign.<old>``: forwards attribute access to the module's new room."""

    def __init__(self, old: str, new: str):
        super().__init__(f"shapedesign.{old}", f"Moved to :mod:`{new}`.")
        self.__old, self.__new_location = old, new

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        new = _MOVED_NAMES.get((self.__old, name), self.__new_location)
        warnings.warn(
            f"{self.__name__} moved to {new}; import from there", DeprecationWarning, stacklevel=2
        )
        return getattr(importlib.import_module(new), name)


for _old, _new in _MOVED_MODULES.items():
    sys.modules.setdefault(f"shapedesign.{_old}", _MovedModule(_old, _new))


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _MOVED_MODULES:  # the module itself, in its new room
        return importlib.import_module(_MOVED_MODULES[name])
    if name in _LAZY_MODULES:
        return importlib.import_module(f"shapedesign.{name}")
    raise AttributeError(f"module 'shapedesign' has no attribute {name!r}")
