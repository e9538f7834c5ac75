"""shapedesign: input shapers and motion commands for flexible machines.

Design by constrained optimisation, with every result checked by an independent verifier.
The core (:class:`Shaper`, :mod:`~shapedesign.sensitivity`, :mod:`~shapedesign.library`) loads
no solver and no plotting; the designer, verifier and the rest load on first use.
"""

from __future__ import annotations

import importlib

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


# Modules that moved into a room keep their old attribute on the package.
_MOVED_MODULES = {
    "discretize": "shapedesign.core.discretize",
    "sweep": "shapedesign.batch.parameter_sweep",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _MOVED_MODULES:
        return importlib.import_module(_MOVED_MODULES[name])
    if name in _LAZY_MODULES:
        return importlib.import_module(f"shapedesign.{name}")
    raise AttributeError(f"module 'shapedesign' has no attribute {name!r}")
