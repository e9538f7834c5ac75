"""The printer design as a cone program: least vibrations at bounded smoothing, on a time grid.

With candidate impulse times ``t_j`` fixed and the amplitude-weighted mean time (the centroid)
pinned to a grid time ``t_c``, every part of the printer score is convex in the amplitudes
``A_j`` (see :mod:`.score`):

* each bin's excess ``max(V(f_k, z) p_k - thr, 0)`` is bounded by a variable ``u_kz`` with
  ``|| p_k (c_k @ A, s_k @ A) ||_2 <= u_kz + thr`` — a 3-d second-order cone, ``(c, s)`` the
  residual-vibration kernels of :func:`shapedesign.sensitivity.vibration_kernels`;
* the score at damping ``z`` is ``sum_k u_kz / sum_k excess_k``, bounded by the level ``w``,
  which is minimised;
* both corner offsets of the smoothing are linear rows (:func:`.score.smoothing_rows`).

Leading empty slots are harmless (score and smoothing do not change under a time shift), but a
trailing empty slot would make the kernel, measured from the grid's end, optimistic for damped
modes (design.md §2). So the last slot carries at least :data:`LAST_AMPLITUDE` and the grid's
right extent beyond the centroid is what :mod:`.optimize` scans.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import solvers
from ..sensitivity import vibration_kernels
from ..solvers import ConeProgram
from .score import SMOOTHING_ACCEL, PrinterSpectrum, smoothing_rows

__all__ = ["LAST_AMPLITUDE", "GridDesign", "solve_grid"]

#: Least amplitude of the last impulse. Klipper's score measures vibration after the last
#: impulse, so a negligible late impulse would postpone that moment at almost no smoothing cost
#: and flatter a shaper whose print still rings; the last impulse must be a real one.
LAST_AMPLITUDE = 0.05
_TIE_BREAK = 1e-4
#: At a score of zero every bin must stay this fraction of the threshold under it, so that a
#: firmware's clock rounding of the times (a relative change of V near 1e-3 at the peak bins,
#: which hold up to 20 thresholds) cannot lift a bin back over.
ZERO_MARGIN = 0.95


@dataclass(frozen=True)
class GridDesign:
    """A grid optimum: amplitudes on ``times`` and the score level the program reached."""

    times: np.ndarray
    amplitudes: np.ndarray
    level: float
    solve_time: float


def _kernel_rows(spectrum: PrinterSpectrum, times):
    """Kernels weighted by the bin power, shape (Z, K, 2, n), for the bins above the threshold."""
    keep = (spectrum.frequencies > 0) & (spectrum.excess > 0)
    f, p = spectrum.frequencies[keep], spectrum.weights[keep]
    z = np.asarray(spectrum.damping_ratios, dtype=float)[:, None]
    c, s = vibration_kernels(times, f[None, :], z)
    return p[None, :, None, None] * np.stack([c, s], axis=2), keep


def build(
    spectrum: PrinterSpectrum,
    times,
    centroid_index,
    max_smoothing,
    scv=5.0,
    last_amplitude=LAST_AMPLITUDE,
    objective="vibrations",
    max_score=0.0,
):
    """The :class:`ConeProgram` over grid ``times`` with the centroid at ``times[centroid_index]``.

    Variables ``x = [A (n), u (Z * K), w]``; bins below the threshold leave nothing whatever
    the shaper, so only the K bins above it get cones (a 0 Hz bin above it adds a constant).
    ``objective="vibrations"``: ``w`` is the score, minimised at smoothing <= ``max_smoothing``.
    ``objective="smoothing"``: ``w`` is the smoothing, minimised at a score <= ``max_score``;
    with ``max_score`` 0 every ``u`` is 0 and every bin keeps :data:`ZERO_MARGIN` (the sparse
    answer when zero is reachable, where the first has many optima). ``max_smoothing`` is then
    unused.
    """
    zero = objective == "smoothing" and max_score <= 0
    t = np.asarray(times, dtype=float)
    n = t.size
    body_w, keep = _kernel_rows(spectrum, t)
    n_z, n_k = body_w.shape[:2]
    n_u = n_z * n_k
    n_x = n + n_u + 1
    total = spectrum.excess.sum()
    # A 0 Hz bin passes a unit-sum shaper whole: V = 1, so its excess is a constant.
    constant = spectrum.excess[(spectrum.frequencies <= 0)].sum()
    head = np.zeros((n_u, n_x))
    head[np.arange(n_u), n + np.arange(n_u)] = 1.0
    body = np.zeros((n_u, 2, n_x))
    body[:, :, :n] = body_w.reshape(n_u, 2, n)
    offset = np.full(n_u, spectrum.threshold * (ZERO_MARGIN if zero else 1.0))
    # sum_k u_kz / total <= w for every damping ratio z.
    a_ub = np.zeros((n_z + 2, n_x))
    b_ub = np.zeros(n_z + 2)
    for i in range(n_z):
        a_ub[i, n + i * n_k : n + (i + 1) * n_k] = 1.0 / total
        a_ub[i, -1] = -1.0
        b_ub[i] = -constant / total
    r90, r180 = smoothing_rows(t, t[centroid_index], SMOOTHING_ACCEL, scv)
    a_ub[n_z, :n], a_ub[n_z + 1, :n] = r90, r180
    if objective == "smoothing":
        # sum_k u_kz / total <= max_score, and both corner offsets <= w.
        a_ub[:n_z, -1] = 0.0
        b_ub[:n_z] += max_score
        a_ub[n_z:, -1] = -1.0
        if zero:
            a_ub, b_ub = a_ub[n_z:], b_ub[n_z:]
    else:
        b_ub[n_z:] = max_smoothing
    a_eq = np.zeros((2, n_x))
    a_eq[0, :n] = 1.0
    a_eq[1, :n] = t - t[centroid_index]
    lower = np.r_[np.zeros(n + n_u), -np.inf]
    upper = np.r_[np.ones(n), np.full(n_u + 1, np.inf)]
    lower[n - 1] = last_amplitude
    q = np.zeros(n_x)
    q[-1] = 1.0
    if zero:
        upper[n : n + n_u] = 0.0
    elif objective == "vibrations":
        # A faint pull towards less smoothing: a unique, sparser optimum when shapers tie,
        # without moving the score measurably.
        q[:n] = _TIE_BREAK * r180 / max_smoothing
    return ConeProgram(
        q=q,
        A_eq=a_eq,
        b_eq=np.array([1.0, 0.0]),
        A_ub=a_ub,
        b_ub=b_ub,
        lower=lower,
        upper=upper,
        head=head,
        offset=offset,
        body=body,
        times=t,
        kind="minimax",
    )


def solve_grid(
    spectrum,
    times,
    centroid_index,
    max_smoothing,
    scv=5.0,
    last_amplitude=LAST_AMPLITUDE,
    backend="clarabel",
    objective="vibrations",
    max_score=0.0,
):
    """Solve :func:`build`'s program; ``None`` when infeasible (a bound too tight).

    Parameters
    ----------
    spectrum : PrinterSpectrum
        The measured spectrum the score weighs.
    times : array_like, shape (n,)
        Grid times in s, from 0, increasing; the last is the shaper's last impulse.
    centroid_index : int
        Grid slot of the amplitude-weighted mean time.
    max_smoothing : float
        Smoothing bound in mm (both corner offsets).
    scv : float
        Square-corner velocity, mm/s.
    last_amplitude : float
        Least amplitude of the last grid slot (see :data:`LAST_AMPLITUDE`).
    backend : str
        Cone backend name (:mod:`shapedesign.solvers`).
    objective : {"vibrations", "smoothing"}
        See :func:`build`; ``level`` is then the score or the smoothing (mm).
    max_score : float
        The score bound of ``objective="smoothing"`` (0: every bin under the threshold).

    Returns
    -------
    GridDesign or None
    """
    program = build(
        spectrum, times, centroid_index, max_smoothing, scv, last_amplitude, objective, max_score
    )
    sol = solvers.get(backend)(program)
    if not sol.ok:
        return None
    amplitudes = np.clip(sol.x[: program.n_amplitudes], 0.0, None)
    return GridDesign(program.times, amplitudes, float(sol.x[-1]), sol.solve_time)
