"""The shipped problem files, installed with the package (``shapedesign list`` shows them).

Shaper problems are ``*.yaml`` here, time-optimal command problems ``commands/*.yaml``, and the
data they read (spectra) ``data/``. A repository checkout links ``problems/`` at its top to this
folder, so ``shapedesign solve problems/crane.yaml`` and ``shapedesign solve crane`` name the
same file.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["FOLDER", "find", "names"]

#: The folder holding the shipped problem files.
FOLDER = Path(__file__).resolve().parent


def names() -> list[str]:
    """Names of the shipped problems (``crane``, ``commands/crane_move``, ...), sorted."""
    paths = sorted(FOLDER.glob("*.yaml")) + sorted(FOLDER.glob("commands/*.yaml"))
    return [p.relative_to(FOLDER).with_suffix("").as_posix() for p in paths]


def find(name: str) -> Path | None:
    """The shipped problem file called ``name`` (with or without ``.yaml``), or ``None``.

    ``crane`` finds ``crane.yaml``; a command problem is found by its own name
    (``crane_move``) or with its folder (``commands/crane_move``).
    """
    stem = name.removesuffix(".yaml")
    if not stem or Path(stem).is_absolute() or ".." in Path(stem).parts:
        return None
    for candidate in (FOLDER / f"{stem}.yaml", FOLDER / "commands" / f"{stem}.yaml"):
        if candidate.is_file():
            return candidate
    return None
