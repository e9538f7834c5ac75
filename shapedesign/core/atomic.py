"""Safe file output: every target checked before any work, all outputs written or none.

A command that writes several files (``solve --json R.json --plot R.png``) claims each target
in an :class:`OutputPlan` before it loads or computes anything. A claim is refused, with an
:class:`OutputError` naming the option, the path and why, when the target

- is one of the command's input files (``--json problem.yaml``), or the same file as another
  output (``--json x.png --plot x.png``),
- is a directory, or exists and is not a regular file (``/dev/null``, a FIFO, a socket): a
  shaper result never replaces a device,
- lies in a directory where no file can be created (missing, read-only, ``/proc``),
- has a name whose extension the writer cannot produce (``--plot out.xyz``).

Then :meth:`OutputPlan.transaction` stages every output in a temporary file beside its target
and, only when all of them were written, renames them over their targets; if any write or
rename fails, the targets already replaced get their old content back and no temporary file is
left. ``os.replace`` is atomic on POSIX and Windows within one file system, which is why each
temporary file lives in its target's own directory.

Two rules a user of the shell would expect:

- **Symbolic links are written through**: ``--json link.json`` replaces the file the link
  points to (as ``> link.json`` would) and the link stays a link. A dangling link creates its
  target.
- **Permissions are preserved**: an existing file keeps its mode (a ``0600`` result stays
  ``0600``) and, where the process may set it, its owner; a new file gets the mode a plain
  ``open()`` would give it (``0666`` less the umask).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "OutputError",
    "OutputTarget",
    "OutputPlan",
    "figure_formats",
    "atomic_path",
    "write_text",
    "write_bytes",
]


class OutputError(ValueError):
    """An output file that must not or cannot be written; the message names option and path."""


def figure_formats() -> tuple[str, ...]:
    """File extensions (without the dot) that matplotlib can save a figure as."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


_KINDS = (
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a named pipe"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


@dataclass(frozen=True)
class OutputTarget:
    """A checked output file.

    Attributes
    ----------
    path : pathlib.Path
        The name as given.
    option : str
        The option or argument that named it (``--json``), for messages.
    final : pathlib.Path
        The file actually replaced: ``path`` with symbolic links resolved.
    existing : os.stat_result or None
        The target's status when it already exists (its mode and owner are kept).
    """

    path: Path
    option: str
    final: Path
    existing: os.stat_result | None

    def __str__(self) -> str:
        return f"{self.option} {self.path}"


def _same_file(a: os.stat_result | None, b: os.stat_result | None) -> bool:
    return a is not None and b is not None and (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _stat(path: Path) -> os.stat_result | None:
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None


def _probe(directory: Path, label: str) -> None:
    """Create and remove a file in ``directory``: the only reliable test that writing works."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".shapedesign-probe.", dir=directory)
    except OSError as exc:
        raise OutputError(
            f"{label}: cannot create files in {directory}: {exc.strerror or exc}"
        ) from None
    os.close(fd)
    os.unlink(probe)


def check_target(path, option: str, formats: Iterable[str] | None = None) -> OutputTarget:
    """Check one output file name (see the module docstring for the rules).

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    option : str
        What named it, e.g. ``"--json"``; every message starts with ``"{option} {path}"``.
    formats : iterable of str, optional
        Allowed extensions without the dot (case-insensitive), e.g. :func:`figure_formats`.

    Returns
    -------
    OutputTarget

    Raises
    ------
    OutputError
        When the file must not or cannot be written.
    """
    path = Path(path)
    label = f"{option} {path}"
    if formats is not None:
        allowed = tuple(formats)
        suffix = path.suffix.lower().lstrip(".")
        shown = ", ".join(f".{f}" for f in allowed)
        if not suffix:
            raise OutputError(f"{label}: no file extension; expected one of {shown}")
        if suffix not in allowed:
            raise OutputError(f"{label}: unknown format .{suffix}; expected one of {shown}")
    if str(path) == "" or path.name in ("", ".", ".."):
        raise OutputError(f"{label}: expected a file name")
    try:
        final = Path(os.path.realpath(path, strict=False))
        existing = _stat(final)
    except OSError as exc:  # a loop of symbolic links, a path through a non-directory, ...
        raise OutputError(f"{label}: cannot be written: {exc.strerror or exc}") from None
    if existing is not None and stat.S_ISDIR(existing.st_mode):
        raise OutputError(f"{label}: is a directory, expected a file name")
    if existing is not None and not stat.S_ISREG(existing.st_mode):
        raise OutputError(
            f"{label}: is {_kind(existing.st_mode)}, not a regular file; refusing to replace it"
        )
    parent = final.parent
    if not parent.is_dir():
        raise OutputError(f"{label}: directory {parent} does not exist")
    _probe(parent, label)
    return OutputTarget(path, option, final, existing)


class OutputPlan:
    """The output files of one command, checked against its inputs and against each other.

    Parameters
    ----------
    inputs : iterable of path-like, optional
        Files the command reads; no output may be one of them. More can be added with
        :meth:`add_input` (e.g. a spectrum CSV named inside the problem file).

    Examples
    --------
    >>> plan = OutputPlan(inputs=["problem.yaml"])          # doctest: +SKIP
    >>> out = plan.claim("result.json", "--json")            # doctest: +SKIP
    >>> with plan.transaction() as tx:                       # doctest: +SKIP
    ...     tx.write_text(out, "{}\\n")
    """

    def __init__(self, inputs: Iterable = ()):
        self._inputs: list[tuple[Path, Path, os.stat_result | None]] = []
        self.targets: list[OutputTarget] = []
        for path in inputs:
            self.add_input(path)

    def add_input(self, path) -> None:
        """Declare that the command reads ``path``; raises if an output already claimed it.

        Parameters
        ----------
        path : str or os.PathLike
            An input file. It is compared with every output by its resolved name and, when it
            exists, by device and inode (so a hard link or another spelling is caught too).

        Raises
        ------
        OutputError
            When an already claimed output is this file.
        """
        path = Path(path)
        entry = (path, Path(os.path.realpath(path)), _stat(path))
        self._inputs.append(entry)
        for target in self.targets:
            self._check_input(target, *entry)

    @staticmethod
    def _check_input(target: OutputTarget, path: Path, final: Path, status) -> None:
        if target.final == final or _same_file(target.existing, status):
            raise OutputError(f"{target}: is the input file {path}; refusing to overwrite it")

    def claim(self, path, option: str, formats: Iterable[str] | None = None):
        """Check ``path`` (see :func:`check_target`) and reserve it for this command.

        Parameters
        ----------
        path : str or os.PathLike or None
            The output file; ``None`` when the option was not given.
        option : str
            The option or argument that named it (``"--json"``), for messages.
        formats : iterable of str, optional
            Allowed extensions without the dot (case-insensitive), e.g.
            :func:`figure_formats` for ``--plot``.

        Returns
        -------
        OutputTarget or None
            The target to pass to the transaction; ``None`` for ``path=None``.

        Raises
        ------
        OutputError
            When the file must not or cannot be written, is one of the inputs, or is the same
            file as an output already claimed.
        """
        if path is None:
            return None
        target = check_target(path, option, formats)
        for entry in self._inputs:
            self._check_input(target, *entry)
        for other in self.targets:
            if other.final == target.final or _same_file(other.existing, target.existing):
                raise OutputError(f"{target}: is the same file as {other}")
        self.targets.append(target)
        return target

    @contextlib.contextmanager
    def transaction(self):
        """Stage outputs in the body; on leaving it, replace every target or none.

        Yields
        ------
        Transaction
            Call its ``write_text``, ``write_bytes`` or ``write_with`` for each target.

        Raises
        ------
        OutputError
            When a file cannot be written or renamed; nothing is left changed.
        """
        tx = Transaction()
        try:
            yield tx
            tx.commit()
        finally:
            tx.discard()


class Transaction:
    """Temporary files staged for their targets; see :meth:`OutputPlan.transaction`."""

    def __init__(self):
        self._staged: list[tuple[OutputTarget, Path]] = []

    def write_with(
        self,
        target: OutputTarget | None,
        writer: Callable[[Path], object],
        suffix: str | None = None,
    ) -> None:
        """Stage ``target`` by calling ``writer(temporary_path)``; ``None`` is skipped.

        The temporary file has the target's extension (or ``suffix``), so writers that choose
        a format from the name (``matplotlib.figure.Figure.savefig``) pick the right one.
        """
        if target is None:
            return
        final = target.final
        suffix = final.suffix if suffix is None else suffix
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=suffix, dir=final.parent)
        except OSError as exc:
            raise OutputError(f"{target}: cannot be written: {exc.strerror or exc}") from None
        os.close(fd)
        self._staged.append((target, Path(tmp)))
        writer(Path(tmp))

    def write_text(self, target: OutputTarget | None, text: str, encoding: str = "utf-8"):
        """Stage ``text`` for ``target``."""
        self.write_with(target, lambda tmp: tmp.write_text(text, encoding=encoding))

    def write_bytes(self, target: OutputTarget | None, data: bytes):
        """Stage ``data`` for ``target``."""
        self.write_with(target, lambda tmp: tmp.write_bytes(data))

    def commit(self) -> None:
        """Give each temporary file its target's permissions, then rename all or none."""
        for target, tmp in self._staged:
            _copy_permissions(target, tmp)
        done: list[tuple[OutputTarget, Path | None]] = []
        try:
            for target, tmp in self._staged:
                backup = _backup(target)
                try:
                    os.replace(tmp, target.final)
                except OSError as exc:
                    if backup is not None:
                        backup.unlink()
                    raise OutputError(
                        f"{target}: cannot be written: {exc.strerror or exc}"
                    ) from None
                done.append((target, backup))
        except BaseException:
            for target, backup in reversed(done):
                with contextlib.suppress(OSError):
                    if backup is None:
                        target.final.unlink()
                    else:
                        os.replace(backup, target.final)
            raise
        for _, backup in done:
            if backup is not None:
                with contextlib.suppress(OSError):
                    backup.unlink()
        self._staged = []

    def discard(self) -> None:
        """Remove every temporary file not yet renamed."""
        for _, tmp in self._staged:
            with contextlib.suppress(OSError):
                tmp.unlink()
        self._staged = []


def _copy_permissions(target: OutputTarget, tmp: Path) -> None:
    """The existing file's mode and owner, or the mode a plain ``open()`` would give."""
    if target.existing is None:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        return
    with contextlib.suppress(OSError):  # only root (or the owner, for the group) may do this
        os.chown(tmp, target.existing.st_uid, target.existing.st_gid)
    os.chmod(tmp, stat.S_IMODE(target.existing.st_mode))


def _backup(target: OutputTarget) -> Path | None:
    """A hard link to the current content, so a later failed rename can restore it."""
    if not target.final.exists():
        return None
    name = target.final.with_name(f".{target.final.name}.old.{secrets.token_hex(6)}")
    try:
        os.link(target.final, name)  # never replaces an existing name
    except OSError:  # a file system without hard links: the rename itself is still atomic
        return None
    return Path(name)


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path to write to; on success it replaces ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        Final file name, checked as by :func:`check_target` (symbolic links written through,
        permissions kept). Its directory must exist.
    suffix : str, optional
        Suffix of the temporary file (default: that of ``path``).

    Yields
    ------
    pathlib.Path
        The temporary file. If the body raises, it is removed and ``path`` is left untouched.

    Raises
    ------
    OutputError
        When ``path`` must not or cannot be written.
    """
    target = check_target(path, "output")
    with OutputPlan().transaction() as tx:
        staged: list[Path] = []
        tx.write_with(target, staged.append, suffix=suffix)
        yield staged[0]


def write_text(path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path.

    Parameters
    ----------
    path : str or os.PathLike
        The file, checked as by :func:`check_target`; a symbolic link is written through and
        an existing file keeps its mode. Nothing changes if the write fails.
    text : str
        The whole new content.
    encoding : str
        Text encoding of the file.

    Returns
    -------
    pathlib.Path
        ``path`` as given.
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path.

    Parameters
    ----------
    path : str or os.PathLike
        The file, as for :func:`write_text`.
    data : bytes
        The whole new content.

    Returns
    -------
    pathlib.Path
        ``path`` as given.
    """
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
