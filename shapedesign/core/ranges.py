"""Ground floor: the value lists a sweep reads from text (``START:STOP:COUNT``, ``a,b,c``).

Here, not in :mod:`shapedesign.batch.parameter_sweep`, so that the sweep files of
:mod:`shapedesign.batch` read their axes without importing the one-parameter sweep (which runs
its designs through the batch).
"""

from __future__ import annotations

import numpy as np

#: Most designs one sweep runs (each takes 0.1 s to seconds: 10,000 is already hours).
MAX_POINTS = 10_000


def parse_range(text: str) -> np.ndarray:
    """Values from ``START:STOP:COUNT`` (inclusive, evenly spaced), ``a,b,c`` or one number.

    Parameters
    ----------
    text : str
        ``START:STOP:COUNT``.

    Raises
    ------
    ValueError
        For text that is none of these, a non-finite value or ``COUNT < 1``.
    """
    text = str(text).strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1:
                raise ValueError
            if count > MAX_POINTS:
                raise OverflowError
            values = np.linspace(start, stop, count)
        else:
            values = np.array([float(p) for p in text.split(",") if p.strip()], dtype=float)
    except OverflowError:
        raise ValueError(
            f"COUNT {count:,} exceeds the {MAX_POINTS:,} designs a sweep runs"
        ) from None
    except ValueError:
        raise ValueError("expected START:STOP:COUNT (e.g. 0.05:1.0:20) or a,b,c") from None
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError("expected finite values")
    return values
