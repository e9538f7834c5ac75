"""The numeric content of a problem spec: constraint points, zero-vibration modes, bounds.

:func:`requirements` reads a :class:`~shapedesign.spec.ShaperSpec` into a
:class:`Requirements`: the band points of every mode's frequency x damping box (with their
tolerances), the nominal modes held at exact zero vibration, the amplitude and partial-sum
bounds and a weighted-vibration spectrum. The cone program (:mod:`.formulation`), the polish
and the objective read these numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spec.objective import Objective

__all__ = ["Requirements", "requirements"]

# Relative slack on the amplitude bounds when judging a solution (the solvers' round-off).
_BOUND_SLACK = 1e-6


@dataclass(frozen=True)
class Requirements:
    """The numeric content of a spec: constraint points, zero-vibration modes, bounds.

    Attributes
    ----------
    frequency, damping_ratio : ndarray, shape (K,)
        Band constraint points (Hz, ratio).
    scale : ndarray, shape (K,)
        Vibration limit of each point (its mode's tolerance; 1 for a mode without one, whose
        points only enter a minimax objective).
    hard : ndarray of bool, shape (K,)
        True where the point carries a tolerance (a hard limit for every objective).
    mode_index : ndarray of int, shape (K,)
        Index into ``spec.modes`` of each point.
    zero_modes : tuple of (frequency, damping_ratio, derivatives)
        Nominal modes with exact zero vibration and ``derivatives`` zero derivatives.
    amplitude_bounds, partial_sum_bounds : (float, float) or None
    weights_frequency, weights : ndarray or None
        Spectrum for ``min-weighted-vibration`` (Hz, normalised to sum 1).
    """

    frequency: np.ndarray
    damping_ratio: np.ndarray
    scale: np.ndarray
    hard: np.ndarray
    mode_index: np.ndarray
    zero_modes: tuple = ()
    amplitude_bounds: tuple = (0.0, 1.0)
    partial_sum_bounds: tuple | None = None
    weights_frequency: np.ndarray | None = None
    weights: np.ndarray | None = None

    @property
    def has_band(self) -> bool:
        return self.frequency.size > 0

    @property
    def positive(self) -> bool:
        return self.amplitude_bounds[0] >= 0.0

    def outside_bounds(self, amplitudes) -> bool:
        """Whether an amplitude lies outside ``amplitude_bounds`` by more than round-off.

        The slack is ``1e-6`` of the largest bound magnitude (at least 1): the solvers'
        round-off, not a real excess.

        Parameters
        ----------
        amplitudes : array_like
            Impulse (or grid) amplitudes.
        """
        lo, hi = self.amplitude_bounds
        slack = _BOUND_SLACK * max(1.0, abs(lo), abs(hi))
        a = np.asarray(amplitudes, dtype=float)
        return bool(np.any(a > hi + slack) or np.any(a < lo - slack))

    def subset(self, mask) -> Requirements:
        """A copy with only the band points where ``mask`` is true.

        Parameters
        ----------
        mask : ndarray of bool, shape (K,)
            The points to keep.
        """
        mask = np.asarray(mask, dtype=bool)
        return Requirements(
            frequency=self.frequency[mask],
            damping_ratio=self.damping_ratio[mask],
            scale=self.scale[mask],
            hard=self.hard[mask],
            mode_index=self.mode_index[mask],
            zero_modes=self.zero_modes,
            amplitude_bounds=self.amplitude_bounds,
            partial_sum_bounds=self.partial_sum_bounds,
            weights_frequency=self.weights_frequency,
            weights=self.weights,
        )

    def with_points(self, points) -> Requirements:
        """A copy with extra constraint points ``[(mode_index, frequency, damping_ratio), ...]``.

        The extra points take the limit of their mode (the exchange loop's worst points).

        Parameters
        ----------
        points : list of (mode_index, frequency, damping_ratio)
            Constraint points (Hz, ratio).
        """
        if not points:
            return self
        idx = np.array([int(p[0]) for p in points])
        f = np.array([float(p[1]) for p in points])
        z = np.array([float(p[2]) for p in points])
        # Each extra point inherits the limit of an existing point of the same mode.
        first = {int(m): k for k, m in reversed(list(enumerate(self.mode_index)))}
        keep = np.array([int(m) in first for m in idx], dtype=bool)
        idx, f, z = idx[keep], f[keep], z[keep]
        src = np.array([first[int(m)] for m in idx], dtype=int)
        return Requirements(
            frequency=np.concatenate([self.frequency, f]),
            damping_ratio=np.concatenate([self.damping_ratio, z]),
            scale=np.concatenate([self.scale, self.scale[src]]),
            hard=np.concatenate([self.hard, self.hard[src]]),
            mode_index=np.concatenate([self.mode_index, idx]),
            zero_modes=self.zero_modes,
            amplitude_bounds=self.amplitude_bounds,
            partial_sum_bounds=self.partial_sum_bounds,
            weights_frequency=self.weights_frequency,
            weights=self.weights,
        )


def _mode_points(mode, resolution):
    n_f, n_z = mode.grid_counts(resolution)
    lo, hi = mode.frequency_range
    z_lo, z_hi = mode.damping_range
    f = np.linspace(lo, hi, n_f) if n_f > 1 else np.array([mode.nominal[0]])
    z = np.linspace(z_lo, z_hi, n_z) if n_z > 1 else np.array([mode.nominal[1]])
    ff, zz = np.meshgrid(f, z, indexing="ij")
    return ff.ravel(), zz.ravel()


def requirements(spec, mode_indices=None) -> Requirements:
    """Collect the numeric requirements of ``spec`` (optionally of some of its modes only).

    A mode enters the band constraints when it has a ``tolerance``, or, for the
    ``min-vibration`` objective, when it does not ask for exact zero vibration (its box is then
    what the minimax objective reduces).

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    mode_indices : sequence of int, optional
        Only these modes; default all.
    """
    indices = range(len(spec.modes)) if mode_indices is None else mode_indices
    fs, zs, scales, hards, owners, zero = [], [], [], [], [], []
    for i in indices:
        mode = spec.modes[i]
        if mode.zero_vibration:
            f0, z0 = mode.nominal
            zero.append((f0, z0, int(mode.derivatives)))
        minimax_only = Objective(spec.objective).minimax and not mode.zero_vibration
        if mode.has_band or minimax_only:
            f, z = _mode_points(mode, spec.resolution)
            fs.append(f)
            zs.append(z)
            limit = mode.tolerance if mode.has_band else 1.0
            scales.append(np.full(f.size, limit))
            hards.append(np.full(f.size, mode.has_band))
            owners.append(np.full(f.size, i))
    wf = w = None
    if Objective(spec.objective).weighted:
        # Undamped, as the verifier reports it: the spectrum carries no damping ratio.
        wf = np.asarray(spec.spectrum.frequencies, dtype=float)
        w = np.asarray(spec.spectrum.weights, dtype=float)
        w = w / w.sum()
        keep = w > 0
        wf, w = wf[keep], w[keep]

    def cat(parts, dtype=float):
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype=dtype)

    ps = spec.partial_sums
    return Requirements(
        frequency=cat(fs),
        damping_ratio=cat(zs),
        scale=cat(scales),
        hard=cat(hards, bool),
        mode_index=cat(owners, int),
        zero_modes=tuple(zero),
        amplitude_bounds=(float(spec.amplitudes.min), float(spec.amplitudes.max)),
        partial_sum_bounds=None if ps is None else (float(ps.min), float(ps.max)),
        weights_frequency=wf,
        weights=w,
    )
