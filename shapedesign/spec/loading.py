"""Problems from plain data and YAML files: validation into a :class:`ShaperSpec`, the spectrum
CSV a file names, the files it reads, and the JSON Schema.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from .problem import ShaperSpec
from .reader import ProblemError, node_line, problem_error, read_yaml
from .sections import Spectrum

__all__ = [
    "load_problem",
    "read_problem_yaml",
    "parse_problem",
    "problem_schema",
    "referenced_files",
]


def parse_problem(data, path=None, node=None) -> ShaperSpec:
    """Validate plain data (a parsed YAML mapping) into a :class:`ShaperSpec`.

    Parameters
    ----------
    data : dict
        A parsed YAML mapping (or plain data).
    path : str or Path, optional
        The file, for messages.
    node : yaml.Node, optional
        The YAML node tree, for line numbers in messages.

    Raises
    ------
    ProblemError
        Naming ``path``, the first offending field (with its line when ``node`` is the YAML
        node tree) and what was expected.
    """
    if not isinstance(data, dict):
        raise ProblemError(
            f"expected a mapping of problem fields, got {type(data).__name__}", path=path
        )
    try:
        spec = ShaperSpec.model_validate(data)
    except ValidationError as exc:
        raise problem_error(exc, path, node, model=ShaperSpec) from None
    if spec.spectrum is not None and spec.spectrum.file is not None:
        spec = _resolve_spectrum(spec, path, node)
    return spec


def _resolve_spectrum(spec: ShaperSpec, path, node) -> ShaperSpec:
    """Read the spectrum CSV named by ``spectrum.file`` into inline frequencies and weights."""
    import csv

    spectrum = spec.spectrum
    base = Path(path).parent if path is not None else Path.cwd()
    csv_path = (base / spectrum.file).resolve()
    line = node_line(node, ("spectrum", "file"))

    def fail(message):
        return ProblemError(message, path=path, field="spectrum.file", line=line)

    try:
        # utf-8-sig: a spreadsheet's byte-order mark must not become part of the first header.
        with open(csv_path, newline="", encoding="utf-8-sig") as handle:
            rows = [r for r in csv.reader(handle) if r and not r[0].lstrip().startswith("#")]
    except OSError as exc:
        raise fail(f"cannot read spectrum file {csv_path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise fail(f"cannot read spectrum file {csv_path}: not UTF-8 text ({exc.reason})") from None
    if len(rows) < 2:
        raise fail(f"spectrum file {csv_path} has no data rows")
    header = [h.strip() for h in rows[0]]
    for key in ("frequency_column", "column"):
        col = getattr(spectrum, key)
        if col not in header:
            # Blame the key that names the column; a default column, the file that lacks it.
            given = key in spectrum.model_fields_set
            where = ("spectrum", key if given else "file")
            default = "" if given else f" ({key} defaults to {col!r})"
            raise ProblemError(
                f"spectrum file {csv_path} has no column {col!r}{default} (columns: {header})",
                path=path,
                field=".".join(where),
                line=node_line(node, where),
            )
    fi, wi = header.index(spectrum.frequency_column), header.index(spectrum.column)
    freqs, weights = [], []
    for n, row in enumerate(rows[1:], start=2):
        try:
            freq, weight = float(row[fi]), float(row[wi])
        except (ValueError, IndexError):
            raise fail(f"spectrum file {csv_path} row {n}: expected numbers, got {row}") from None
        if freq == 0.0 and not freqs:
            continue  # the 0 Hz (DC) bin of a measured PSD holds no vibration
        freqs.append(freq)
        weights.append(weight)
    try:
        inline = Spectrum(frequencies=freqs, weights=weights)
    except ValidationError as exc:
        error = exc.errors()[0]
        where = ".".join(map(str, error["loc"]))
        message = error["msg"].removeprefix("Value error, ")
        raise fail(f"spectrum file {csv_path}: {where + ': ' if where else ''}{message}") from None
    return spec.model_copy(update={"spectrum": inline})


#: Parse a YAML problem file: ``(data, node)`` (YAML 1.2, duplicate keys refused).
read_problem_yaml = read_yaml


def referenced_files(path) -> list[Path]:
    """Files a problem file reads besides itself (its spectrum CSV), as absolute paths.

    An output may replace none of them. A file that cannot be parsed names none (loading it
    reports the error).

    Parameters
    ----------
    path : str or Path
        The problem file.
    """
    try:
        data, _ = read_yaml(path)
    except ProblemError:
        return []
    spectrum = data.get("spectrum") if isinstance(data, dict) else None
    name = spectrum.get("file") if isinstance(spectrum, dict) else None
    if not isinstance(name, str):
        return []
    return [(Path(path).parent / name).resolve()]


def load_problem(path) -> ShaperSpec:
    """Load and validate a YAML problem file.

    Parameters
    ----------
    path : str or os.PathLike
        The file, or the name of a shipped problem (``"crane"``, as ``shapedesign solve crane``
        takes it) when no such file exists.

    Returns
    -------
    ShaperSpec
        With any spectrum file already read into inline frequencies and weights.

    Raises
    ------
    ProblemError
        For a missing or unreadable file, malformed YAML, an unknown key, a wrong type or an
        out-of-range value; the message names the file, the field and its line.
    """
    path = _shipped(path)
    data, node = read_problem_yaml(path)
    if data is None:
        raise ProblemError("problem file is empty", path=path)
    kind = data.get("kind", "shaper") if isinstance(data, dict) else "shaper"
    if kind != "shaper" and isinstance(kind, str):
        raise ProblemError(
            f"a kind: {kind} problem; load_problem reads shaper problems (kind: shaper), "
            f"shapedesign solve reads every kind",
            path=path,
            field="kind",
            line=node_line(node, ("kind",)),
        )
    return parse_problem(data, path=path, node=node)


def _shipped(path):
    """``path`` when it exists, else the shipped problem of that name (if there is one)."""
    if Path(path).exists():
        return path
    from ..problems import find  # the shipped files' folder: data, no solver

    return find(str(path)) or path


def problem_schema() -> dict:
    """JSON Schema of a problem file, from the pydantic models (for editor completion)."""
    return ShaperSpec.model_json_schema()
