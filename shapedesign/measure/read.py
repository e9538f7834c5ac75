"""Reading measurements: printer resonance spectra, raw accelerometer dumps and ring-downs.

Formats (``shared/data/resonances/README.md``; Klipper3d/klipper ``TEST_RESONANCES`` and
``SHAPER_CALIBRATE`` output, v0.9 to v0.12):

* Klipper's PSD CSV — header ``freq,psd_x,psd_y,psd_z,psd_xyz`` (optionally behind ``#``),
  one row per bin, PSD in (mm/s²)²/Hz. Extra columns are allowed and ignored: newer files add
  ``accel_per_hz``; ``calibration_data_*.csv`` files add one column per shaper tried, named like
  ``mzv(37.2)``, after a ``shapers:`` marker column in newer releases. Files with shaper columns
  store the PSD already divided by ``f + 0.1`` and rolled off below 10 Hz (``divided``).
* Raw accelerometer dumps — header ``#time,accel_x,accel_y,accel_z`` (s, mm/s²): turned into a
  PSD with :func:`scipy.signal.welch` the way the printer's calibration does (Hann windows of
  the power of two of samples nearest above 0.5 s, half overlap), the three axes summed.
* A plain two-column spectrum — ``frequency,value`` (a header row is optional).
* A time response (a ring-down after a move) — header ``time,value`` (``t`` also accepted).

Every malformed file raises :class:`MeasurementError` naming the file, the line and the column.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "MeasurementError",
    "PowerSpectrum",
    "TimeResponse",
    "read_measurement",
    "spectrum_from_acceleration",
]

_KLIPPER = ("freq", "psd_x", "psd_y", "psd_z", "psd_xyz")
_RAW = ("time", "accel_x", "accel_y", "accel_z")
_SHAPER_COLUMN = re.compile(r"^[A-Za-z0-9_]+\([0-9.]+\)$")
_FREQUENCY_NAMES = {"freq", "frequency", "f", "hz", "frequency_hz", "freq_hz"}
_TIME_NAMES = {"time", "t", "time_s", "seconds"}
#: Welch window length of the printer's calibration, s.
WINDOW_SECONDS = 0.5


class MeasurementError(ValueError):
    """A measurement file that cannot be used: the message names file, line and column.

    Attributes
    ----------
    path : str
    line, column : int or None
        1-based, when the problem sits in one place.
    """

    def __init__(self, message: str, path, line: int | None = None, column: int | None = None):
        self.path, self.line, self.column = str(path), line, column
        where = self.path
        if line is not None:
            where += f":{line}"
        if column is not None:
            where += f": column {column}"
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class PowerSpectrum:
    """A measured power spectral density.

    Attributes
    ----------
    frequencies : ndarray, shape (n,)
        Bin frequencies in Hz, increasing, >= 0.
    psd : dict of str to ndarray, shape (n,)
        Series by axis: ``x``, ``y``, ``z``, ``xyz`` for printer files, ``value`` for a plain
        spectrum. (mm/s²)²/Hz for printer files.
    divided : bool
        Already divided by ``f + 0.1`` and rolled off (Klipper's calibration files).
    source : str
        Where it came from.
    """

    frequencies: np.ndarray
    psd: dict
    divided: bool = False
    source: str = ""
    kind: str = field(default="spectrum", init=False)

    def series(self, axis: str = "xyz") -> np.ndarray:
        """The PSD of ``axis`` (``x``, ``y``, ``z`` or ``xyz``; a plain spectrum has one series).

        Parameters
        ----------
        axis : str
            A key of :attr:`psd`; ``xyz`` also names the only series of a plain spectrum.

        Returns
        -------
        ndarray, shape (n,)
            Aligned with :attr:`frequencies`.

        Raises
        ------
        ValueError
            Naming ``axis`` and the axes the file has.
        """
        if axis in self.psd:
            return self.psd[axis]
        if len(self.psd) == 1 and axis == "xyz":
            return next(iter(self.psd.values()))
        raise ValueError(f"axis {axis!r}: {self.source} has {', '.join(self.psd)}")


@dataclass(frozen=True)
class TimeResponse:
    """A sampled time response (e.g. a ring-down after a move).

    Attributes
    ----------
    time : ndarray, shape (n,)
        Seconds, strictly increasing.
    value : ndarray, shape (n,)
        Any unit (position, acceleration, ...).
    source : str
    """

    time: np.ndarray
    value: np.ndarray
    source: str = ""
    kind: str = field(default="time", init=False)

    @property
    def sample_time(self) -> float:
        """Mean sample period, s."""
        return float((self.time[-1] - self.time[0]) / (self.time.size - 1))


def _rows(path: Path):
    """``(header, rows)``: the header cells (or None) and ``(line, cells)`` of the data rows."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise MeasurementError(f"cannot read: {exc.strerror or exc}", path) from None
    except UnicodeDecodeError as exc:
        raise MeasurementError(f"not UTF-8 text ({exc.reason})", path) from None
    header, rows = None, []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        cells = [c.strip() for c in line.lstrip("#").split(",")]
        if header is None and not rows and not _numeric(cells[0]):
            header = (number, [c.lower() for c in cells])
            continue
        if line.startswith("#"):
            continue  # comments after the header
        rows.append((number, cells))
    if not rows:
        raise MeasurementError("no data rows", path)
    return header, rows


def _numeric(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _table(path, rows, names, columns):
    """Float columns ``columns`` (indices) of ``rows``; errors name line and column."""
    width = len(names)
    out = np.empty((len(rows), len(columns)))
    for i, (line, cells) in enumerate(rows):
        if len(cells) < max(columns) + 1 or (width and len(cells) > width):
            raise MeasurementError(f"expected {width} columns, got {len(cells)}", path, line)
        for j, col in enumerate(columns):
            try:
                value = float(cells[col])
            except ValueError:
                value = np.nan
            if not np.isfinite(value):
                raise MeasurementError(
                    f"{names[col]}: expected a finite number, got {cells[col]!r}",
                    path,
                    line,
                    col + 1,
                )
            out[i, j] = value
    return out


def _check_increasing(path, rows, values, name, column):
    bad = np.flatnonzero(np.diff(values) <= 0)
    if bad.size:
        line = rows[bad[0] + 1][0]
        raise MeasurementError(f"{name} must increase strictly", path, line, column + 1)


def _check_nonnegative(path, rows, table, names, columns):
    for j, col in enumerate(columns):
        bad = np.flatnonzero(table[:, j] < 0)
        if bad.size:
            raise MeasurementError(
                f"{names[col]}: a power spectral density cannot be negative, got "
                f"{table[bad[0], j]!r}",
                path,
                rows[bad[0]][0],
                col + 1,
            )


def _klipper(path, header, rows):
    line, names = header
    missing = [c for c in _KLIPPER if c not in names]
    if missing:
        raise MeasurementError(f"missing column {missing[0]!r} (columns: {names})", path, line)
    idx = [names.index(c) for c in _KLIPPER]
    # Klipper writes the shaper columns (and an empty "shapers:" marker) after the PSD ones.
    divided = "shapers:" in names or any(_SHAPER_COLUMN.match(n) for n in names)
    table = _table(path, rows, names, idx)
    if table.shape[0] < 3:
        raise MeasurementError(f"need at least 3 frequency bins, got {table.shape[0]}", path)
    _check_increasing(path, rows, table[:, 0], "freq", idx[0])
    if table[0, 0] < 0:
        raise MeasurementError("freq must be >= 0 Hz", path, rows[0][0], idx[0] + 1)
    _check_nonnegative(path, rows, table[:, 1:], names, idx[1:])
    psd = {axis: table[:, k + 1] for k, axis in enumerate(("x", "y", "z", "xyz"))}
    return PowerSpectrum(table[:, 0], psd, divided, str(path))


def _raw(path, header, rows):
    line, names = header
    idx = [names.index(c) for c in _RAW]
    table = _table(path, rows, names, idx)
    _check_increasing(path, rows, table[:, 0], "time", idx[0])
    try:
        return spectrum_from_acceleration(table[:, 0], table[:, 1:], source=str(path))
    except ValueError as exc:
        raise MeasurementError(str(exc), path) from None


def _two_columns(path, header, rows):
    names = header[1] if header else ["frequency", "value"]
    if len(names) != 2:
        raise MeasurementError(
            f"expected Klipper's columns {','.join(_KLIPPER)}, a raw dump "
            f"#{','.join(_RAW)}, or two columns (frequency,value or time,value); got {names}",
            path,
            header[0] if header else None,
        )
    table = _table(path, rows, names, [0, 1])
    is_time = header is not None and names[0] in _TIME_NAMES
    if header is not None and not is_time and names[0] not in _FREQUENCY_NAMES:
        raise MeasurementError(
            f"first column {names[0]!r}: expected a frequency (freq, frequency) or a time "
            "(time, t)",
            path,
            header[0],
            1,
        )
    _check_increasing(path, rows, table[:, 0], names[0], 0)
    if table.shape[0] < 3:
        raise MeasurementError(f"need at least 3 rows, got {table.shape[0]}", path)
    if is_time:
        return TimeResponse(table[:, 0], table[:, 1], str(path))
    if table[0, 0] < 0:
        raise MeasurementError(f"{names[0]} must be >= 0 Hz", path, rows[0][0], 1)
    _check_nonnegative(path, rows, table[:, 1:], names, [1])
    return PowerSpectrum(table[:, 0], {"value": table[:, 1]}, False, str(path))


def read_measurement(path) -> PowerSpectrum | TimeResponse:
    """Read a measurement file, recognising its format from the header.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    PowerSpectrum or TimeResponse

    Raises
    ------
    MeasurementError
        For an unreadable, empty or malformed file, naming the file, line and column.
    """
    path = Path(path)
    header, rows = _rows(path)
    names = header[1] if header else []
    if all(c in names for c in _RAW):
        return _raw(path, header, rows)
    if "freq" in names and any(c.startswith("psd_") for c in names):
        return _klipper(path, header, rows)
    return _two_columns(path, header, rows)


def spectrum_from_acceleration(time, acceleration, source: str = "") -> PowerSpectrum:
    """PSD of accelerometer samples, as the printer's calibration computes it.

    Welch's method (:func:`scipy.signal.welch`, Hann window, half overlap, mean removed per
    segment) over segments of ``M`` samples, ``M`` the smallest power of two covering
    :data:`WINDOW_SECONDS` at the mean sample rate (Klipper's ``calc_freq_response``).

    Parameters
    ----------
    time : array_like, shape (n,)
        Sample times, s, increasing.
    acceleration : array_like, shape (n, 3)
        ``accel_x, accel_y, accel_z``, mm/s².
    source : str

    Returns
    -------
    PowerSpectrum
        Series ``x``, ``y``, ``z`` and their sum ``xyz``, (mm/s²)²/Hz.

    Raises
    ------
    ValueError
        When the record is shorter than one window.
    """
    from scipy.signal import welch

    t = np.asarray(time, dtype=float)
    acc = np.asarray(acceleration, dtype=float)
    rate = (t.size - 1) / (t[-1] - t[0])
    window = 1 << int(np.ceil(rate * WINDOW_SECONDS - 1)).bit_length()
    if t.size <= window:
        raise ValueError(
            f"{t.size} samples at {rate:.0f} Hz: need more than {window} "
            f"(a {WINDOW_SECONDS} s window) for a spectrum"
        )
    psd = {}
    for k, axis in enumerate("xyz"):
        freqs, psd[axis] = welch(acc[:, k], fs=rate, window="hann", nperseg=window)
    psd["xyz"] = psd["x"] + psd["y"] + psd["z"]
    return PowerSpectrum(freqs, psd, False, source)
