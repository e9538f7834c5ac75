"""The spec's mode class, for the rooms that build spec modes without importing the spec.

:func:`shapedesign.plants.interop.modes_from` returns a model's modes as
:class:`shapedesign.spec.Mode` entries, and the spec calls it to derive a problem file's modes
from its ``plant``; so the plants rooms do not import the spec (that would be a cycle). They
hand the plain fields of each mode to :func:`spec_mode`, which builds the class the package
binds here when it is imported (``shapedesign/__init__.py`` imports the spec first of all, so it
is bound before any plants room runs).
"""

from __future__ import annotations

from typing import Any

__all__ = ["bind", "spec_mode"]

_mode_class: type | None = None


def bind(mode_class: type) -> None:
    """Build spec modes as ``mode_class`` (:class:`shapedesign.spec.Mode`).

    Parameters
    ----------
    mode_class : type
        Called with a mode's fields as keyword arguments.
    """
    global _mode_class
    _mode_class = mode_class


def spec_mode(**fields: Any):
    """A :class:`shapedesign.spec.Mode` of ``fields`` (validated by it).

    Parameters
    ----------
    **fields
        The mode's fields: ``frequency`` (Hz, a number or ``{"min", "max"}``),
        ``damping_ratio``, ``tolerance``, ``nominal_frequency``, ``zero_vibration``, ...
    """
    if _mode_class is None:  # the package binds it on import, before any room can call this
        raise RuntimeError("shapedesign.spec.Mode is not bound; import shapedesign first")
    return _mode_class(**fields)
