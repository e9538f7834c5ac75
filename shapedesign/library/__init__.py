"""Closed-form input shapers: one pure function each, one registry.

Frequencies in Hz, damping as the ratio ``damping_ratio``; every function returns a
:class:`~shapedesign.shaper.Shaper`. Where an exact damped solution exists it is used; otherwise
the published curve fit, whose residual vibration is only approximately what the undamped
design promises (the docstrings say by how much). Reference values:
``shared/reference/closed_forms.md``.

The registry :data:`SHAPERS` maps a name to a :class:`ShaperInfo`, which is callable like the
function it wraps and carries the facts tests and the CLI need (citation, positivity, whether
``V = 0`` exactly at the design mode).

The shapers are grouped by kind: :mod:`.zero_vibration` (ZV ... ZVD^n, MZV),
:mod:`.extra_insensitive` (EI, two- and three-hump EI with their fit tables) and
:mod:`.negative` (unity-magnitude and specified-negative-amplitude); :mod:`.mode` holds what
they share, :mod:`.registry` the registry.
"""

from __future__ import annotations

# Public beside __all__: the fit tables (the firmware readers and writers use them) and limits.
from .extra_insensitive import (  # noqa: F401
    EI2_A,
    EI2_T,
    EI3_A,
    EI3_T,
    EI_A1,
    EI_A3,
    EI_T2,
    ei,
    ei2,
    ei3,
)
from .mode import FIT_MAX_DAMPING, FIT_TOLERANCE  # noqa: F401
from .negative import sna, um_zv, um_zvd
from .registry import ALIASES, SHAPERS, ShaperInfo, get_shaper
from .zero_vibration import MAX_ZVDN_DERIVATIVES, mzv, zv, zvd, zvdd, zvddd, zvdn  # noqa: F401

__all__ = [
    "zv",
    "zvd",
    "zvdd",
    "zvddd",
    "zvdn",
    "mzv",
    "ei",
    "ei2",
    "ei3",
    "um_zv",
    "um_zvd",
    "sna",
    "get_shaper",
    "ShaperInfo",
    "SHAPERS",
    "ALIASES",
]
