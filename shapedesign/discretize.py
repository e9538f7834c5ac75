"""Shapers on a controller's sample grid: moving impulses onto it and shaping sampled commands.

A controller running at ``sample_time`` can only delay by whole samples, so a continuous-time
shaper's impulses must be moved onto the grid ``k * sample_time`` (:func:`discretize`) before it
shapes a sampled command (:func:`shape`). :meth:`Shaper.discretize <shapedesign.Shaper.discretize>`
and :meth:`Shaper.shape <shapedesign.Shaper.shape>` call these functions.
"""

from __future__ import annotations

import numpy as np

from . import _checks
from .sensitivity import vibration_kernels
from .shaper import Shaper

__all__ = ["DISCRETIZE_METHODS", "discretize", "shape"]

#: Ways of moving impulses onto a sample grid, see :func:`discretize`.
DISCRETIZE_METHODS = ("round", "linear", "phase")


def discretize(
    shaper: Shaper,
    sample_time: float,
    method: str = "linear",
    frequency: float | None = None,
    damping_ratio: float = 0.0,
) -> Shaper:
    """Move every impulse of ``shaper`` onto the sample grid ``k * sample_time``.

    Parameters
    ----------
    shaper : Shaper
        The continuous-time shaper.
    sample_time : float
        Controller sample period in seconds.
    method : {"round", "linear", "phase"}
        ``"round"``: each impulse to its nearest sample (what some firmware does; leaves
        vibration at the design mode). ``"linear"``: each impulse split between its two
        neighbouring samples in proportion to its distance from them (keeps ``sum A`` and the
        amplitude-weighted mean time). ``"phase"``: the phase-preserving split of Murphy &
        Watanabe (IEEE T-RA 8(2), 1992): each impulse is split between its two neighbouring
        samples so that its vibration vector at the mode ``(frequency, damping_ratio)`` is
        unchanged; then the smallest change of the grid amplitudes that keeps that vector
        restores ``sum A`` exactly. Zero vibration at the mode stays zero.
    frequency : float, optional
        Mode in Hz; required for ``"phase"``.
    damping_ratio : float
        Damping ratio of that mode.

    Returns
    -------
    Shaper
        Aligned to the grid; impulses on the same sample are merged.
    """
    dt = _checks.sample_time(sample_time)
    if method not in DISCRETIZE_METHODS:
        raise ValueError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
    pos = shaper.times / dt
    below = np.floor(pos + 1e-9)
    frac = np.clip(pos - below, 0.0, 1.0)
    frac[frac < 1e-9] = 0.0
    if method == "round":
        return Shaper.from_impulses(shaper.amplitudes, np.round(pos) * dt, name=shaper.name)
    if method == "linear":
        lo, hi = shaper.amplitudes * (1.0 - frac), shaper.amplitudes * frac
    else:
        if frequency is None:
            raise ValueError("frequency is required for method='phase'")
        lo, hi = _phase_split(shaper.amplitudes, frac, dt, frequency, damping_ratio)
    idx = np.concatenate([below, below + 1.0])
    amps = np.concatenate([lo, hi])
    if not idx.max() < 2.0**53:  # beyond it sample indices (and times) are no longer exact
        raise ValueError(
            f"sample_time = {dt!r} s is too short for a shaper of {shaper.duration:.6g} s: "
            "its sample indices would exceed 2^53"
        )
    # Accumulate per occupied sample index (never a whole-grid array: a shaper of 0.1 s on a
    # 1 ns grid would be 10^8 slots), then drop the slots that cancelled.
    slots, inverse = np.unique(idx.astype(np.int64), return_inverse=True)
    values = np.bincount(inverse.ravel(), weights=amps, minlength=slots.size)
    if method == "phase":
        values = _restore_dc_gain(values, slots, shaper.dc_gain, dt, frequency, damping_ratio)
    keep = np.abs(values) > 1e-14
    return Shaper.from_impulses(values[keep], slots[keep] * dt, name=shaper.name)


def shape(shaper: Shaper, command, sample_time: float, method: str = "linear") -> np.ndarray:
    """Convolve a sampled command with ``shaper``.

    Parameters
    ----------
    shaper : Shaper
        The shaper; moved onto the sample grid with :func:`discretize` when it is not on it.
    command : array_like, shape (n,) or (n, n_axes)
        Command samples at ``sample_time`` spacing, starting at ``t = 0``. After its last
        sample the command is held at its final value (a controller's setpoint stays put).
    sample_time : float
        Seconds.
    method : str
        How off-grid impulses are moved to the grid, see :func:`discretize`.

    Returns
    -------
    ndarray, shape (n + d,) or (n + d, n_axes)
        The shaped command, ``d`` the shaper's delay in samples, so the full transition
        (including the shaper's tail) is returned.
    """
    u = np.asarray(command, dtype=float)
    if u.ndim not in (1, 2) or u.shape[0] == 0:
        raise ValueError(f"command must be a non-empty 1-D or 2-D array, got shape {u.shape}")
    aligned = shaper if shaper.is_aligned(sample_time) else discretize(shaper, sample_time, method)
    delays = aligned.sample_indices(sample_time)
    d = int(delays[-1])
    held = np.concatenate([u, np.repeat(u[-1:], d, axis=0)], axis=0)
    out = np.zeros_like(held)
    for amp, k in zip(aligned.amplitudes, delays, strict=True):
        out[k:] += amp * held[: held.shape[0] - k]
    return out


def _phase_split(amplitudes, frac, dt, frequency, damping_ratio):
    """Split each impulse between its lower and upper sample keeping its mode vector.

    Solves ``a e^{s t_k} + b e^{s t_{k+1}} = A e^{s t}`` (``s = zeta omega + j omega_d``) for real
    ``a, b`` — two real equations, two unknowns (Murphy & Watanabe 1992).
    """
    f = float(_checks.check_frequency(frequency))
    zeta = float(_checks.check_damping_ratio(damping_ratio))
    omega = 2 * np.pi * f
    omega_d = omega * np.sqrt(1 - zeta**2)
    if omega_d * dt >= np.pi:
        raise ValueError(
            f"sample_time = {dt!r} s is too long for a phase-preserving split at {f} Hz "
            "(needs fewer than half a damped period per sample)"
        )
    # Relative to the lower sample: a + b e^{s dt} = A e^{s delta}, delta = frac * dt.
    sigma = zeta * omega
    delta = frac * dt
    rhs_mag = amplitudes * np.exp(sigma * delta)
    b = rhs_mag * np.sin(omega_d * delta) / (np.exp(sigma * dt) * np.sin(omega_d * dt))
    a = rhs_mag * np.cos(omega_d * delta) - b * np.exp(sigma * dt) * np.cos(omega_d * dt)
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
