"""Impulses moved onto a controller's sample grid ``k * sample_time``, as plain arrays.

A ground-floor helper of the :class:`~shapedesign.shaper.Shaper` value type (its ``discretize``
method): it knows amplitudes and times, not the value type, and imports nothing of ours but
:mod:`.validation` and the vibration kernel (:mod:`shapedesign.sensitivity.kernel`).
"""

from __future__ import annotations

import numpy as np

from ..sensitivity.kernel import kernel_parts, vibration_kernels
from . import validation

__all__ = ["DISCRETIZE_METHODS", "grid_impulses", "sample_positions"]

#: Ways of moving impulses onto a sample grid, see :meth:`shapedesign.Shaper.discretize`.
DISCRETIZE_METHODS = ("round", "linear", "phase")


#: Largest sample index a float holds exactly (and int64 with room): past it, indices and
#: the times made of them are no longer exact.
MAX_INDEX = 2.0**53


def sample_positions(times, dt: float) -> np.ndarray:
    """``times / dt`` (samples), or a ``ValueError`` naming ``sample_time`` when an index
    would pass :data:`MAX_INDEX` (an overflow included, refused before any cast).

    Parameters
    ----------
    times : ndarray, shape (n,)
        Impulse times, s (non-negative).
    dt : float
        The (validated) sample period, s.
    """
    with np.errstate(over="ignore"):
        pos = np.asarray(times, dtype=float) / dt
    if pos.size and not pos.max() + 1.0 < MAX_INDEX:
        raise ValueError(
            f"sample_time = {dt!r} s is too short for a shaper of {float(np.max(times)):.6g} s: "
            "its sample indices would exceed 2^53"
        )
    return pos


def grid_impulses(amplitudes, times, sample_time, method, frequency, damping_ratio):
    """Impulses ``(amplitudes, times)`` on the grid, for :meth:`Shaper.from_impulses` to merge.

    Parameters
    ----------
    amplitudes, times : ndarray, shape (n,)
        The continuous-time impulses (times in seconds, first 0, increasing).
    sample_time : float
        Controller sample period in seconds.
    method : {"round", "linear", "phase"}
        How each impulse is moved, see :meth:`shapedesign.Shaper.discretize`.
    frequency : float or None
        Mode in Hz the ``"phase"`` split preserves (required for it).
    damping_ratio : float
        Damping ratio of that mode.

    Returns
    -------
    amplitudes, times : ndarray
        Times are multiples of ``sample_time``; with ``"round"`` two impulses may share one.
    """
    dt = validation.sample_time(sample_time)
    if method not in DISCRETIZE_METHODS:
        raise ValueError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
    pos = sample_positions(times, dt)
    below = np.floor(pos + 1e-9)
    frac = np.clip(pos - below, 0.0, 1.0)
    frac[frac < 1e-9] = 0.0
    if method == "round":
        return amplitudes, np.round(pos) * dt
    if method == "linear":
        lo, hi = amplitudes * (1.0 - frac), amplitudes * frac
    else:
        if frequency is None:
            raise ValueError("frequency is required for method='phase'")
        lo, hi = _phase_split(amplitudes, frac, dt, frequency, damping_ratio)
    idx = np.concatenate([below, below + 1.0])
    amps = np.concatenate([lo, hi])
    # Accumulate per occupied sample index (never a whole-grid array: a shaper of 0.1 s on a
    # 1 ns grid would be 10^8 slots), then drop the slots that cancelled.
    slots, inverse = np.unique(idx.astype(np.int64), return_inverse=True)
    values = np.bincount(inverse.ravel(), weights=amps, minlength=slots.size)
    if method == "phase":
        dc_gain = float(amplitudes.sum())
        values = _restore_dc_gain(values, slots, dc_gain, dt, frequency, damping_ratio)
    keep = np.abs(values) > 1e-14
    return values[keep], slots[keep] * dt


def _phase_split(amplitudes, frac, dt, frequency, damping_ratio):
    """Split each impulse between its lower and upper sample keeping its mode vector.

    Solves ``a e^{s t_k} + b e^{s t_{k+1}} = A e^{s t}`` (``s = zeta omega + j omega_d``) for real
    ``a, b`` — two real equations, two unknowns (Murphy & Watanabe 1992).
    """
    f = float(validation.check_frequency(frequency))
    zeta = float(validation.check_damping_ratio(damping_ratio))
    omega = 2 * np.pi * f
    omega_d = omega * np.sqrt(1 - zeta**2)
    if omega_d * dt >= np.pi:
        raise ValueError(
            f"sample_time = {dt!r} s is too long for a phase-preserving split at {f} Hz "
            "(needs fewer than half a damped period per sample)"
        )
    # Relative to the lower sample: a + b e^{s dt} = A e^{s delta}, delta = frac * dt; the mode
    # vector e^{s t} is the vibration kernel measured from t_end = 0 (one formula, sensitivity).
    rate, damped = np.array([zeta * omega]), np.array([omega_d])
    c_dt, s_dt = (part[0, 0] for part in kernel_parts(np.array([dt]), rate, damped, 0.0))
    c_delta, s_delta = (part[0] for part in kernel_parts(frac * dt, rate, damped, 0.0))
    b = amplitudes * s_delta / s_dt
    a = amplitudes * c_delta - b * c_dt
    return a, b


def _restore_dc_gain(grid, slots, dc_gain, dt, frequency, damping_ratio):
    """Smallest change of the amplitudes that restores ``sum A`` and keeps the mode vector.

    ``grid`` holds the amplitudes of the sample indices ``slots``. Only slots already occupied
    are changed, so no impulse is added.
    """
    occupied = np.nonzero(np.abs(grid) > 1e-14)[0]
    if occupied.size < 3:
        return grid
    t = slots[occupied] * dt
    c, s = vibration_kernels(t, frequency, damping_ratio)
    # Rows: DC gain, then the real and imaginary parts of the vibration vector at the mode.
    constraints = np.vstack([np.ones(occupied.size), c, s])
    residual = np.array([dc_gain - grid[occupied].sum(), 0.0, 0.0])
    change, *_ = np.linalg.lstsq(constraints, residual, rcond=None)
    out = grid.copy()
    out[occupied] += change
    return out
