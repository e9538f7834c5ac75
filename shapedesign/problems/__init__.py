"""The shipped problem files, installed with the package (``shapedesign list`` shows them).

Shaper problems are ``*.yaml`` here, time-optimal command problems ``commands/*.yaml``,
printer tunes ``tunes/*.yaml``, sweep files ``sweeps/*.yaml``, and the data they read (spectra
and resonance measurements) ``data/``. A repository checkout
links ``problems/`` at its top to this folder, so ``shapedesign solve problems/crane.yaml`` and
``shapedesign solve crane`` name the same file.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["FOLDER", "find", "names"]

#: The folder holding the shipped problem files.
FOLDER = Path(__file__).resolve().parent


def names() -> list[str]:
    """Names of the shipped problems (``crane``, ``commands/crane_move``, ...), sorted."""
    paths = sorted(FOLDER.glob("*.yaml")) + sorted(FOLDER.glob("*/*.yaml"))
    return [p.relative_to(FOLDER).with_suffix("").as_posix() for p in paths]


def find(name: str) -> Path | None:
    """The shipped problem file called ``name`` (with or without ``.yaml``), or ``None``.

    ``crane`` finds ``crane.yaml``; a problem in a subfolder is found by its own name
    (``crane_move``) or with its folder (``commands/crane_move``).

    Parameters
    ----------
    name : str
        A name from :func:`names`, with or without ``.yaml``; an absolute path or one with
        ``..`` finds nothing (only the shipped folder is searched).

    Returns
    -------
    pathlib.Path or None
        The file; the top folder is searched before the subfolders (in name order).
    """
    stem = name.removesuffix(".yaml")
    if not stem or Path(stem).is_absolute() or ".." in Path(stem).parts:
        return None
    folders = [FOLDER, *sorted(p for p in FOLDER.iterdir() if p.is_dir())]
    for candidate in (folder / f"{stem}.yaml" for folder in folders):
        if candidate.is_file():
            return candidate
    return None
