"""The residual vibration ``V``, its frequency derivative, its weighted mean square and the
zero-vibration moments, all from :mod:`.kernel`."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .kernel import kernel_parts, mode_grid, mode_rates, moment_parts

if TYPE_CHECKING:  # pragma: no cover
    from ..shaper import Shaper

__all__ = [
    "impulses",
    "vibration_vector",
    "residual_vibration",
    "vibration_derivative",
    "weighted_vibration",
    "mode_moments",
]

# Largest number of (grid point x impulse) kernel entries built at once; larger evaluations
# are chunked so memory stays bounded (about 40 MB of float64 per kernel array).
_CHUNK = 5_000_000
# At least this many grid points and at most this many impulses: vibration_vector sums over the
# impulses one kernel column at a time instead of building the kernel matrix (faster and
# smaller for dense verification grids).
_LOOP_POINTS = 2048
_LOOP_IMPULSES = 64


def impulses(shaper):
    """``(amplitudes, times)`` of a :class:`Shaper` (anything with those attributes) or a pair.

    Parameters
    ----------
    shaper : Shaper or (amplitudes, times)
        The impulses.
    """
    if isinstance(shaper, tuple) and len(shaper) == 2:
        amplitudes, times = shaper
    elif hasattr(shaper, "amplitudes") and hasattr(shaper, "times"):
        amplitudes, times = shaper.amplitudes, shaper.times
    else:
        raise TypeError(
            "shaper must be a Shaper (or have amplitudes and times, or be an "
            f"(amplitudes, times) pair), got {type(shaper).__name__}"
        )
    return np.asarray(amplitudes, dtype=float), np.asarray(times, dtype=float)


def vibration_vector(shaper: Shaper, frequency, damping_ratio=0.0, derivative: bool = True):
    """Complex residual-vibration vector and its derivative with respect to frequency.

    ``z = sum_i A_i exp(-zeta omega (t_n - t_i)) exp(j omega_d t_i)``, so ``V = |z|``.

    Parameters
    ----------
    shaper : Shaper
    frequency, damping_ratio : array_like
        Hz and ratio, broadcast together.
    derivative : bool
        Also compute ``dz/df``; otherwise the second output is ``None``.

    Returns
    -------
    z : ndarray of complex, shape broadcast(frequency, damping_ratio).shape
    dz_df : ndarray of complex, same shape, or None
        Derivative of ``z`` with respect to the frequency in Hz (units 1/Hz).
    """
    amplitudes, times = impulses(shaper)
    f, z_ = mode_grid(frequency, damping_ratio)
    t_end = float(times.max())
    shape = f.shape
    f_flat, z_flat = f.ravel(), z_.ravel()
    rate, omega_d = mode_rates(f_flat, z_flat)
    if f_flat.size >= _LOOP_POINTS and times.size <= _LOOP_IMPULSES:
        vec, dvec = _accumulate(amplitudes, times, rate, omega_d, z_flat, t_end, derivative)
        return vec.reshape(shape), (dvec.reshape(shape) if derivative else None)
    vec = np.empty(f_flat.shape, dtype=complex)
    dvec = np.empty(f_flat.shape, dtype=complex) if derivative else None
    step = max(1, _CHUNK // max(1, times.size))
    for lo in range(0, f_flat.size, step):
        sl = slice(lo, lo + step)
        c, s = kernel_parts(times, rate[sl], omega_d[sl], t_end)
        vec[sl] = (c @ amplitudes) + 1j * (s @ amplitudes)
        if derivative:
            # d/domega of the exponent; the 2 pi turns d/domega into d/df.
            zeta = z_flat[sl, None]
            p, q = zeta * (times - t_end), np.sqrt(1.0 - zeta**2) * times
            dvec[sl] = (
                2.0 * np.pi * (((c * p - s * q) @ amplitudes) + 1j * ((c * q + s * p) @ amplitudes))
            )
    return vec.reshape(shape), (dvec.reshape(shape) if derivative else None)


def _accumulate(amplitudes, times, rate, omega_d, zeta, t_end, derivative):
    """``vibration_vector`` summed one impulse at a time (many grid points, few impulses).

    Each step evaluates one kernel column through :func:`kernel_parts`, so no
    ``points x impulses`` array is built and the work is a few real passes over the grid per
    impulse instead of a complex exponential of the whole kernel matrix.
    """
    re = np.zeros(rate.shape)
    im = np.zeros(rate.shape)
    d_re = d_im = None
    if derivative:
        d_re, d_im = np.zeros(rate.shape), np.zeros(rate.shape)
        root = np.sqrt(1.0 - zeta * zeta)
    for a, t in zip(amplitudes, times, strict=True):
        c, s = kernel_parts(np.array([t]), rate, omega_d, t_end)
        c, s = a * c[:, 0], a * s[:, 0]
        re += c
        im += s
        if derivative:
            p, q = zeta * (t - t_end), root * t
            d_re += c * p - s * q
            d_im += c * q + s * p
    vec = re + 1j * im
    dvec = 2.0 * np.pi * (d_re + 1j * d_im) if derivative else None
    return vec, dvec


def residual_vibration(shaper: Shaper, frequency, damping_ratio=0.0):
    """Residual vibration ``V`` of a shaper (seed Eq. 9.1-9.3).

    Parameters
    ----------
    shaper : Shaper
    frequency : array_like
        Mode frequency in Hz (> 0).
    damping_ratio : array_like, default 0
        Damping ratio in ``[0, 1)``; broadcast against ``frequency``.

    Returns
    -------
    float or ndarray
        ``V`` with the broadcast shape of the inputs (a Python float for scalar inputs);
        0.05 means 5 % of the vibration an unshaped step would leave.

    Examples
    --------
    >>> import shapedesign as sd
    >>> zvd = sd.library.zvd(1.0)
    >>> float(sd.residual_vibration(zvd, 1.0)) < 1e-12
    True
    """
    vec, _ = vibration_vector(shaper, frequency, damping_ratio, derivative=False)
    out = np.abs(vec)
    return float(out) if out.ndim == 0 else out


def vibration_derivative(shaper: Shaper, frequency, damping_ratio=0.0):
    """Analytic derivative ``dV/df`` of the residual vibration (units 1/Hz).

    ``dV/df = Re(conj(z) dz/df) / |z|``; where ``V = 0`` the modulus has no derivative and
    0 is returned (the one-sided slopes there are ``±|dz/df|``). ``V`` counts as 0 below
    ``1e-13 * sum |A_i|`` (the bound on ``|z|``): an exact zero computes as rounding noise whose
    direction, and so the sign of the quotient, is arbitrary.

    Parameters
    ----------
    shaper : Shaper
    frequency, damping_ratio : array_like
        Hz and ratio, broadcast together.

    Returns
    -------
    float or ndarray, shape broadcast(frequency, damping_ratio).shape
    """
    vec, dvec = vibration_vector(shaper, frequency, damping_ratio)
    mag = np.abs(vec)
    nonzero = mag > 1e-13 * np.abs(impulses(shaper)[0]).sum()
    safe = np.where(nonzero, mag, 1.0)
    out = np.where(nonzero, np.real(np.conj(vec) * dvec) / safe, 0.0)
    return float(out) if out.ndim == 0 else out


def weighted_vibration(shaper: Shaper, frequencies, weights, damping_ratio=0.0) -> float:
    """Weighted mean square vibration ``sum_k w_k V(f_k, zeta)^2`` over a spectrum.

    The objective of ``min-weighted-vibration`` designs: a measured spectrum's weights ``w_k``
    at frequencies ``f_k`` (a convex quadratic in the amplitudes, design.md §2).

    Parameters
    ----------
    shaper : Shaper or (amplitudes, times)
        The impulses.
    frequencies : array_like, shape (K,)
        Hz.
    weights : array_like, shape (K,)
        Non-negative weights (not normalised).
    damping_ratio : float
        Damping ratio of every point (0: the undamped spectrum).

    Returns
    -------
    float
    """
    v = np.atleast_1d(residual_vibration(shaper, frequencies, damping_ratio))
    return float(np.asarray(weights, dtype=float) @ v**2)


def mode_moments(amplitudes, times, frequency, damping_ratio=0.0, derivatives=0):
    """Moments ``M_k = sum_j A_j t_j^k exp(s t_j)``, ``s = zeta omega + j omega_d``, k = 0..n.

    ``M_0 = 0`` is the zero-vibration condition at the mode and ``M_k = 0`` for ``k <= n`` the
    conditions of a shaper with ``n`` zero derivatives (ZVD for n = 1, Singer & Seering 1990).
    They are returned scaled by ``exp(-zeta omega t_end) / t_end^k`` (``t_end = max(times)``),
    which makes them dimensionless and of order one, so residuals are comparable with ``V``
    (for ``k = 0`` the scaled modulus *is* ``V``).

    Parameters
    ----------
    amplitudes, times : array_like, shape (n_impulses,)
    frequency : float
        Hz.
    damping_ratio : float
    derivatives : int
        Highest derivative order ``n``.

    Returns
    -------
    ndarray of complex, shape (derivatives + 1,)
    """
    a = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    f, z = mode_grid(float(frequency), float(damping_ratio))
    t_end = float(t.max()) if t.size else 1.0
    scale = t_end if t_end > 0 else 1.0
    parts = moment_parts(a, t, *mode_rates(f, z), t_end, derivatives, scale=scale)
    return np.array([re + 1j * im for re, im in parts])
