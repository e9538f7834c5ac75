"""The residual-vibration (sensitivity) function: the one implementation in the package.

Every other part — the optimiser's constraints, the verifier, plots and tests — evaluates
vibration through this module, so there is exactly one copy of the formula.

Residual vibration of an impulse sequence ``(A_i, t_i)`` applied to a mode of natural frequency
``omega`` and damping ratio ``zeta`` (Singhose, *Trajectory Planning for Flexible Robots*,
Eq. 9.1-9.3; Singer & Seering 1990)::

    V(omega, zeta) = | sum_i A_i exp(-zeta omega (t_n - t_i)) exp(j omega_d t_i) |

with ``t_n`` the time of the last impulse and ``omega_d = omega sqrt(1 - zeta^2)``. ``V`` is the
ratio of the vibration amplitude left after the sequence to that left by a single unit impulse.

Frequencies are in Hz at every public boundary; damping is the ratio ``damping_ratio``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from ._checks import check_damping_ratio, check_frequency

if TYPE_CHECKING:  # pragma: no cover
    from .shaper import Shaper

__all__ = [
    "check_frequency",
    "check_damping_ratio",
    "NUMPY",
    "casadi_maths",
    "mode_rates",
    "kernel_parts",
    "squared_vibration",
    "moment_parts",
    "vibration_kernels",
    "vibration_vector",
    "residual_vibration",
    "vibration_derivative",
    "weighted_vibration",
    "mode_moments",
    "insensitivity",
    "insensitive_band",
    "sensitivity_curve",
    "sensitivity_surface",
]

# Largest number of (grid point x impulse) kernel entries built at once; larger evaluations
# are chunked so memory stays bounded (about 40 MB of float64 per kernel array).
_CHUNK = 5_000_000
# At least this many grid points and at most this many impulses: vibration_vector sums over the
# impulses one kernel column at a time instead of building the kernel matrix (faster and
# smaller for dense verification grids).
_LOOP_POINTS = 2048
_LOOP_IMPULSES = 64


class _NumpyMaths:
    """numpy as a maths namespace of the kernel: points along the leading axes, impulses last."""

    exp, cos, sin, sqrt = np.exp, np.cos, np.sin, np.sqrt

    @staticmethod
    def outer(points, times):
        """``points[k] * times[j]``, shape ``points.shape + times.shape``."""
        return points[..., None] * times

    @staticmethod
    def matvec(kernel, amplitudes):
        """``sum_j kernel[k, j] amplitudes[j]``."""
        return kernel @ amplitudes

    @staticmethod
    def dot(weights, values):
        """``sum_k weights[k] values[k]``."""
        return weights @ values


class _CasadiMaths:
    """CasADi as a maths namespace of the kernel: column vectors of points and of impulses."""

    def __init__(self):
        import casadi as ca

        self.exp, self.cos, self.sin, self.sqrt = ca.exp, ca.cos, ca.sin, ca.sqrt
        self._ca = ca

    def outer(self, points, times):
        """``points[k] * times[j]``: a (points x impulses) matrix."""
        return self._ca.mtimes(points, self._ca.transpose(times))

    def matvec(self, kernel, amplitudes):
        """``sum_j kernel[k, j] amplitudes[j]``."""
        return self._ca.mtimes(kernel, amplitudes)

    def dot(self, weights, values):
        """``sum_k weights[k] values[k]``."""
        return self._ca.dot(weights, values)


#: The kernel evaluated with numpy (the default of every kernel function).
NUMPY = _NumpyMaths()


def casadi_maths():
    """The kernel's maths namespace over CasADi expressions (imports CasADi).

    With it, :func:`mode_rates`, :func:`kernel_parts`, :func:`squared_vibration` and
    :func:`moment_parts` build symbolic expressions (``casadi.SX``) from the same lines of code
    that evaluate them with numpy, which is how the CasADi polish gets its constraints.
    """
    return _CasadiMaths()


def mode_rates(frequency, damping_ratio, maths=NUMPY):
    """Decay rate ``zeta omega`` and damped frequency ``omega_d`` (rad/s) of modes.

    Parameters
    ----------
    frequency : array_like or CasADi expression
        Hz (not checked here: callers check public inputs).
    damping_ratio : array_like or CasADi expression
        Ratio, broadcast against ``frequency``.
    maths : namespace
        :data:`NUMPY` or :func:`casadi_maths`.
    """
    omega = 2.0 * np.pi * frequency
    return damping_ratio * omega, omega * maths.sqrt(1.0 - damping_ratio * damping_ratio)


def kernel_parts(times, rate, omega_d, t_end, maths=NUMPY):
    """The kernel's real and imaginary parts: one row per mode point, one column per impulse.

    ``c = exp(-rate (t_end - t_j)) cos(omega_d t_j)``, ``s = ... sin(omega_d t_j)``: the single
    definition of the residual-vibration kernel (seed Eq. 9.1-9.3), evaluated in real
    arithmetic (an exponential of the real decay, a cosine and a sine of the phase).

    Parameters
    ----------
    times : ndarray, shape (n,), or CasADi column
        Impulse times, seconds.
    rate, omega_d : ndarray or CasADi column
        From :func:`mode_rates`, rad/s.
    t_end : float or CasADi scalar
        Time the vibration is measured from (the last impulse for the true ``V``).
    maths : namespace
        :data:`NUMPY` or :func:`casadi_maths`.

    Returns
    -------
    c, s : shape ``rate.shape + (n,)`` (numpy) or (points x impulses) (CasADi)
    """
    decay = maths.exp(maths.outer(rate, times - t_end))
    phase = maths.outer(omega_d, times)
    return decay * maths.cos(phase), decay * maths.sin(phase)


def squared_vibration(amplitudes, times, rate, omega_d, t_end, maths=NUMPY):
    """``V^2`` at each mode point: ``(c A)^2 + (s A)^2`` with the kernel of :func:`kernel_parts`.

    Parameters
    ----------
    amplitudes : ndarray, shape (n,), or CasADi column
        Impulse amplitudes.
    times, rate, omega_d, t_end, maths
        As for :func:`kernel_parts`.
    """
    c, s = kernel_parts(times, rate, omega_d, t_end, maths)
    re, im = maths.matvec(c, amplitudes), maths.matvec(s, amplitudes)
    return re * re + im * im


def moment_parts(amplitudes, times, rate, omega_d, t_ref, derivatives, maths=NUMPY, scale=None):
    """Scaled moments ``sum_j A_j (t_j / scale)^k exp(-rate (t_ref - t_j) + j omega_d t_j)``.

    Real and imaginary parts for ``k = 0 .. derivatives`` at one mode: the zero-vibration
    conditions of :func:`mode_moments`, and the CasADi polish's equality constraints.

    Parameters
    ----------
    amplitudes, times : ndarray, shape (n,), or CasADi columns
        The impulses.
    rate, omega_d : float or CasADi scalar
        The mode, from :func:`mode_rates`.
    t_ref : float or CasADi scalar
        Reference time of the decay.
    derivatives : int
        Highest order ``k``.
    maths : namespace
        :data:`NUMPY` or :func:`casadi_maths`.
    scale : float, optional
        Time unit of the powers; default ``t_ref``.

    Returns
    -------
    list of (real, imaginary) pairs, length ``derivatives + 1``
    """
    c, s = kernel_parts(times, rate, omega_d, t_ref, maths)
    unit = t_ref if scale is None else scale
    out = []
    for k in range(derivatives + 1):
        weighted = amplitudes * (times / unit) ** k
        out.append((maths.matvec(c, weighted), maths.matvec(s, weighted)))
    return out


def _grid(frequency, damping_ratio):
    f = check_frequency(frequency)
    z = check_damping_ratio(damping_ratio)
    return np.broadcast_arrays(f, z)


def vibration_kernels(times, frequency, damping_ratio=0.0, end_time=None):
    """Cosine and sine kernels of the residual-vibration function.

    For grid points ``(omega_k, zeta_k)`` and impulse times ``t_j``::

        c_kj = exp(-zeta_k omega_k (t_end - t_j)) cos(omega_dk t_j)
        s_kj = exp(-zeta_k omega_k (t_end - t_j)) sin(omega_dk t_j)

    so that ``V_k = || (c_k @ A, s_k @ A) ||_2`` when ``t_end`` is the last impulse time.
    The optimiser builds its cone constraints from these numbers and the verifier evaluates
    shapers with them (design.md §2).

    Parameters
    ----------
    times : array_like, shape (n,)
        Impulse (or candidate grid) times in seconds.
    frequency : array_like
        Mode frequencies in Hz; broadcast against ``damping_ratio``.
    damping_ratio : array_like
        Damping ratios in ``[0, 1)``.
    end_time : float, optional
        Time the vibration is measured from; default ``max(times)``.

    Returns
    -------
    c, s : ndarray, shape broadcast(frequency, damping_ratio).shape + (n,)
    """
    t = np.asarray(times, dtype=float)
    f, z = _grid(frequency, damping_ratio)
    t_end = float(t.max()) if end_time is None else float(end_time)
    return kernel_parts(t, *mode_rates(f, z), t_end)


def _impulses(shaper):
    """``(amplitudes, times)`` of a :class:`Shaper` (anything with those attributes) or a pair."""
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
    amplitudes, times = _impulses(shaper)
    f, z_ = _grid(frequency, damping_ratio)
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
    nonzero = mag > 1e-13 * np.abs(_impulses(shaper)[0]).sum()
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
    f, z = _grid(float(frequency), float(damping_ratio))
    t_end = float(t.max()) if t.size else 1.0
    scale = t_end if t_end > 0 else 1.0
    parts = moment_parts(a, t, *mode_rates(f, z), t_end, derivatives, scale=scale)
    return np.array([re + 1j * im for re, im in parts])


def _band_edge(v, frequency, damping_ratio, limit, direction, max_ratio, steps):
    """Frequency (Hz) where ``v`` first exceeds ``limit`` moving away from ``frequency``."""
    if direction > 0:
        grid = frequency * np.linspace(1.0, max_ratio, steps)
    else:
        grid = frequency * np.linspace(1.0, 1.0 / max_ratio, steps)
    values = v(grid) - limit
    above = np.nonzero(values > 0)[0]
    if above.size == 0:
        return float(grid[-1])
    k = int(above[0])
    return float(brentq(lambda x: float(v(x)) - limit, grid[k - 1], grid[k], xtol=1e-12))


def insensitive_band(
    shaper: Shaper,
    frequency: float,
    damping_ratio: float = 0.0,
    tolerance: float = 0.05,
    slack: float = 1e-6,
    max_ratio: float = 4.0,
):
    """Contiguous band around ``frequency`` on which ``V <= tolerance``.

    Parameters
    ----------
    shaper : Shaper
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Damping ratio at which the band is measured.
    tolerance : float
        Vibration limit ``Vtol``.
    slack : float
        Relative slack on ``tolerance``: optimal shapers touch it exactly (design.md §1).
    max_ratio : float
        Search ``[frequency / max_ratio, frequency * max_ratio]``.

    Returns
    -------
    (low, high) : tuple of float
        Band edges in Hz, or ``(frequency, frequency)`` when ``V(frequency) > tolerance``.
    """
    f0 = float(check_frequency(frequency))
    check_damping_ratio(damping_ratio)
    if not np.isfinite(tolerance) or tolerance <= 0:
        raise ValueError(f"tolerance must be finite and > 0, got {tolerance!r}")
    limit = tolerance * (1.0 + slack)

    def v(f):
        return residual_vibration(shaper, f, damping_ratio)

    if v(f0) > limit:
        return f0, f0
    # Resolve features of the sensitivity curve: sample finer than a tenth of the period of
    # its fastest oscillation in frequency (1 / duration).
    span = f0 * (max_ratio - 1.0)
    duration = float(_impulses(shaper)[1].max())
    steps = int(np.clip(10 * span * max(duration, 1.0 / f0), 2000, 200_000))
    low = _band_edge(v, f0, damping_ratio, limit, -1, max_ratio, steps)
    high = _band_edge(v, f0, damping_ratio, limit, +1, max_ratio, steps)
    return low, high


def insensitivity(
    shaper: Shaper,
    frequency: float,
    damping_ratio: float = 0.0,
    tolerance: float = 0.05,
    slack: float = 1e-6,
) -> float:
    """Insensitivity ``I(Vtol)``: width of the band ``V <= tolerance`` over the design frequency.

    ZVD has about 0.287 and EI about 0.399 at 5 %, undamped (Singhose, Seering & Singer 1994).

    Parameters
    ----------
    shaper : Shaper
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
    tolerance : float
        ``Vtol``, e.g. 0.05.
    slack : float
        Relative slack on ``tolerance`` (default 1e-6).

    Returns
    -------
    float
        Dimensionless width; 0 when ``V`` already exceeds the tolerance at ``frequency``.
    """
    low, high = insensitive_band(shaper, frequency, damping_ratio, tolerance, slack)
    return (high - low) / float(frequency)


def sensitivity_curve(shaper: Shaper, frequencies, damping_ratio=0.0):
    """Sensitivity curve data (seed Fig. 9.13): ``(frequencies, V)``, both shape (n,)."""
    f = check_frequency(frequencies).ravel()
    return f, np.atleast_1d(residual_vibration(shaper, f, damping_ratio))


def sensitivity_surface(shaper: Shaper, frequencies, damping_ratios):
    """Sensitivity surface data (seed Fig. 9.14).

    Parameters
    ----------
    frequencies : array_like, shape (n_f,)
        Hz.
    damping_ratios : array_like, shape (n_z,)

    Returns
    -------
    frequencies : ndarray, shape (n_f,)
    damping_ratios : ndarray, shape (n_z,)
    vibration : ndarray, shape (n_z, n_f)
        ``V`` at each (damping ratio, frequency) pair.
    """
    f = check_frequency(frequencies).ravel()
    z = check_damping_ratio(damping_ratios).ravel()
    return f, z, residual_vibration(shaper, f[None, :], z[:, None])
