"""From grid amplitudes to an impulse list.

A grid solution represents an impulse that falls between two grid times by splitting it over
the neighbouring samples; merging each run of adjacent non-zero amplitudes of one sign into a
single impulse (summed amplitude at the amplitude-weighted mean time) recovers it and gives the
impulse count that the continuous polish starts from (design.md §2).
"""

from __future__ import annotations

import numpy as np

from ..shaper import Shaper

__all__ = ["support", "grid_shaper", "merge_runs"]

# Amplitudes below this fraction of the largest are interior-point round-off, not impulses
# (the backends solve to 1e-10; a genuine but tiny impulse merged away costs the polish nothing).
ZERO = 1e-4


def support(amplitudes, zero: float = ZERO) -> np.ndarray:
    """Boolean mask of the grid amplitudes that are impulses.

    Parameters
    ----------
    amplitudes : ndarray, shape (N + 1,)
        Grid amplitudes.
    zero : float
        Amplitudes of smaller magnitude count as zero.
    """
    a = np.asarray(amplitudes, dtype=float)
    return np.abs(a) > zero * max(float(np.abs(a).max()), 1e-300)


def grid_shaper(amplitudes, times, name: str = "", zero: float = 1e-12) -> Shaper:
    """The shaper of the non-zero grid amplitudes, at their grid times (nothing merged).

    The dropped round-off (below ``zero`` times the largest amplitude) is put back on the
    largest impulse so ``sum A`` is unchanged.

    Parameters
    ----------
    amplitudes, times : array_like, shape (N + 1,)
        Grid amplitudes and their times in seconds (``times[0] = 0``).
    name : str
        Label of the result.
    zero : float
        Amplitudes of smaller magnitude count as zero.
    """
    a = np.asarray(amplitudes, dtype=float).copy()
    t = np.asarray(times, dtype=float)
    keep = support(a, zero)
    total = a.sum()
    a[~keep] = 0.0
    a[np.argmax(np.abs(a))] += total - a.sum()
    idx = np.flatnonzero(keep)
    # The first kept impulse defines t = 0 (a shaper starts with its first impulse).
    return Shaper(a[idx], t[idx] - t[idx[0]], name=name)


def merge_runs(amplitudes, times, name: str = "", zero: float = ZERO) -> Shaper:
    """Merge runs of adjacent non-zero grid amplitudes of one sign into single impulses.

    Each run becomes one impulse with the run's summed amplitude at its amplitude-weighted mean
    time, which keeps ``sum A`` and the first moment ``sum A t`` of the run.

    Parameters
    ----------
    amplitudes, times : array_like, shape (N + 1,)
        Grid amplitudes and their (uniformly spaced) times in seconds.
    name : str
        Label of the result.
    zero : float
        Amplitudes of smaller magnitude count as zero.

    Returns
    -------
    Shaper
    """
    a = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    keep = support(a, zero)
    sign = np.sign(a) * keep
    # A run breaks at a zero slot or a change of sign.
    breaks = np.flatnonzero(np.diff(sign) != 0) + 1
    merged_a, merged_t = [], []
    for lo, hi in zip(np.r_[0, breaks], np.r_[breaks, a.size], strict=True):
        if sign[lo] == 0:
            continue
        amp = float(a[lo:hi].sum())
        merged_a.append(amp)
        merged_t.append(float(a[lo:hi] @ t[lo:hi]) / amp)
    merged_a = np.array(merged_a)
    merged_t = np.array(merged_t)
    return Shaper.from_impulses(merged_a, merged_t, name=name)
