"""Resonant peaks of a measured spectrum: frequency, damping ratio and their confidence ranges.

Peaks are found by prominence (:func:`scipy.signal.find_peaks`), started from the half-power
bandwidth (``zeta ~ (f_2 - f_1) / (2 f_0)``, f_1 and f_2 where the PSD falls to half the peak),
then fitted together as modal responses over a constant floor::

    P(f) = b + sum_i a_i / ((1 - r_i^2)^2 + (2 zeta_i r_i)^2),   r_i = f / f_i

(the power response of a single-degree-of-freedom mode), by least squares on log P, since
Welch estimates scatter multiplicatively. The ranges are the larger of two standard errors
from the fit's covariance and the spectrum's resolution (half a bin in frequency; a quarter
bin of bandwidth in damping), so they stay honest for peaks only a few bins wide.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import find_peaks

__all__ = ["Peak", "spectrum_peaks", "half_power_damping"]

_MIN_DAMPING, _MAX_DAMPING = 1e-3, 0.6
_SIGMAS = 2.0


@dataclass(frozen=True)
class Peak:
    """A resonance of a spectrum.

    Attributes
    ----------
    frequency : float
        Natural frequency, Hz.
    damping_ratio : float
    frequency_range, damping_range : (float, float)
        Confidence ranges (module notes).
    height : float
        Fitted peak power above the floor, PSD units.
    """

    frequency: float
    damping_ratio: float
    frequency_range: tuple
    damping_range: tuple
    height: float


def half_power_damping(frequencies, psd, index) -> float:
    """Damping ratio from the half-power bandwidth of the peak at bin ``index``.

    The crossings of half the peak power are linearly interpolated on either side;
    ``zeta = (f_2 - f_1) / (2 f_0)``. A side that never drops to half is mirrored.

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        Bin frequencies, Hz, increasing.
    psd : array_like, shape (n,)
        Power spectral density at those bins (any unit; only ratios are used).
    index : int
        The bin of the peak.

    Returns
    -------
    float
        The damping ratio, clipped to [0.001, 0.6] (0.6 when neither side reaches half).
    """
    f = np.asarray(frequencies, dtype=float)
    p = np.asarray(psd, dtype=float)
    half = p[index] / 2.0
    edges = []
    for step in (-1, 1):
        k = index
        while 0 <= k + step < p.size and p[k + step] > half:
            k += step
        if not 0 <= k + step < p.size:
            edges.append(None)
            continue
        j = k + step
        edges.append(f[k] + (half - p[k]) * (f[j] - f[k]) / (p[j] - p[k]))
    lo, hi = edges
    if lo is None and hi is None:
        return _MAX_DAMPING
    if lo is None:
        lo = 2 * f[index] - hi
    if hi is None:
        hi = 2 * f[index] - lo
    return float(np.clip((hi - lo) / (2.0 * f[index]), _MIN_DAMPING, _MAX_DAMPING))


def _model(params, f, n):
    floor = np.exp(params[0])
    out = np.full(f.shape, floor)
    for i in range(n):
        log_a, fi, zeta = params[1 + 3 * i : 4 + 3 * i]
        r = f / fi
        out = out + np.exp(log_a) / ((1 - r * r) ** 2 + (2 * zeta * r) ** 2)
    return out


def spectrum_peaks(frequencies, psd, max_peaks: int = 4, min_height: float = 0.05) -> list[Peak]:
    """The main resonances of a spectrum, strongest first.

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        Hz, increasing (uniform bins).
    psd : array_like, shape (n,)
        Power spectral density (any unit; only its shape matters).
    max_peaks : int
        Most peaks returned.
    min_height : float
        Peaks less prominent than this fraction of the largest bin are left out.

    Returns
    -------
    list of Peak
    """
    f = np.asarray(frequencies, dtype=float)
    p = np.asarray(psd, dtype=float)
    use = f > 0
    f, p = f[use], p[use]
    df = float(np.median(np.diff(f)))
    idx, props = find_peaks(p, prominence=min_height * p.max())
    order = np.argsort(props["prominences"])[::-1][:max_peaks]
    idx = np.sort(idx[order])
    if idx.size == 0:
        return []
    x0 = [np.log(max(np.percentile(p, 10), p.max() * 1e-6))]
    lo, hi = [-np.inf], [np.inf]
    for k in idx:
        zeta = half_power_damping(f, p, k)
        x0 += [np.log(p[k] * (2 * zeta) ** 2), f[k], zeta]
        lo += [-np.inf, f[k] - df, _MIN_DAMPING]
        hi += [np.inf, f[k] + df, _MAX_DAMPING]
    x0 = np.clip(x0, lo, hi)
    # Fit near the peaks only (within three half-power bandwidths, at least three bins): far
    # bins hold other physics (drift, belts, noise) that would pull the modal shapes.
    near = np.zeros(f.size, dtype=bool)
    for i, k in enumerate(idx):
        reach = max(3.0 * x0[3 + 3 * i] * f[k] * 2, 3 * df)
        near |= np.abs(f - f[k]) <= reach
    positive = (p > 0) & near

    def residual(x):
        return np.log(_model(x, f[positive], idx.size)) - np.log(p[positive])

    fit = least_squares(residual, x0, bounds=(lo, hi), x_scale="jac")
    dof = max(positive.sum() - fit.x.size, 1)
    cov = np.linalg.pinv(fit.jac.T @ fit.jac) * (2 * fit.cost / dof)
    err = np.sqrt(np.clip(np.diag(cov), 0, None))
    peaks = []
    for i in range(idx.size):
        log_a, fi, zeta = fit.x[1 + 3 * i : 4 + 3 * i]
        half_f = max(_SIGMAS * err[2 + 3 * i], df / 2)
        half_z = max(_SIGMAS * err[3 + 3 * i], df / (4 * fi))
        height = float(np.exp(log_a) / (2 * zeta) ** 2)
        peaks.append(
            Peak(
                float(fi),
                float(zeta),
                (float(fi - half_f), float(fi + half_f)),
                (float(max(zeta - half_z, 0.0)), float(min(zeta + half_z, 0.99))),
                height,
            )
        )
    return sorted(peaks, key=lambda pk: -pk.height)
