"""shapedesign: input shapers and motion commands for flexible machines.

Design by constrained optimisation, with every result checked by an independent verifier.
The core (:class:`Shaper`, :mod:`~shapedesign.sensitivity`, :mod:`~shapedesign.library`) loads
no solver and no plotting; the designer, verifier and the rest load on first use.
"""

from __future__ import annotations

import importlib

from . import library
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

__version__ = "0.1.0"

# Public names that live in modules importing solvers or heavy libraries: loaded lazily so that
# `import shapedesign` stays light (design.md §4).
_LAZY = {
    "verify": "shapedesign.verify",
    "VerificationReport": "shapedesign.verify",
    "ShaperSpec": "shapedesign.spec",
    "load_problem": "shapedesign.spec",
}
_LAZY_MODULES = (
    "design",
    "verify",
    "spec",
    "plotting",
    "plants",
    "command",
    "feedforward",
    "realtime",
    "export",
    "cli",
)

__all__ = [
    "Shaper",
    "design",
    "DesignResult",
    "DesignStatus",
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


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _LAZY_MODULES:
        return importlib.import_module(f"shapedesign.{name}")
    raise AttributeError(f"module 'shapedesign' has no attribute {name!r}")
