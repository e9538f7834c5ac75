"""Atomic file output: write to a temporary file beside the target, then rename over it.

A failed or interrupted run never leaves a partial JSON, CSV or PNG behind: the target either
keeps its old content (or stays absent) or holds the complete new file. ``os.replace`` is atomic
on POSIX and Windows when source and target are on the same file system, which is why the
temporary file is created in the target's own directory.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_path", "write_text", "write_bytes"]


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path to write to; on success it replaces ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        Final file name. Its directory must exist.
    suffix : str, optional
        Suffix of the temporary file (default: that of ``path``) so that writers that choose a
        format from the extension, such as ``matplotlib.pyplot.savefig``, pick the right one.

    Yields
    ------
    pathlib.Path
        The temporary file. If the body raises, it is removed and ``path`` is left untouched.

    Raises
    ------
    OSError
        When the directory does not exist or is not writable.
    """
    target = Path(path)
    suffix = target.suffix if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent or ".")
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        # mkstemp creates the file 0600; give the result the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
