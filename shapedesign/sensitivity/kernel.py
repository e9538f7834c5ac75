"""The residual-vibration kernel, written once over a pluggable maths namespace.

``c = exp(-zeta omega (t_end - t_j)) cos(omega_d t_j)``, ``s = ... sin(omega_d t_j)`` (seed
Eq. 9.1-9.3): with :data:`NUMPY` these functions evaluate numbers (the verifier, the cone rows,
:func:`~shapedesign.sensitivity.residual_vibration`); with :func:`casadi_maths` the same lines
build the CasADi expressions of the polish.
"""

from __future__ import annotations

import numpy as np

from ..core.validation import check_damping_ratio, check_frequency

__all__ = [
    "NUMPY",
    "casadi_maths",
    "mode_rates",
    "kernel_parts",
    "squared_vibration",
    "moment_parts",
    "mode_grid",
    "vibration_kernels",
]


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
    :func:`moment_parts` build symbolic expressions (CasADi ``MX`` or ``SX``) from the same
    lines of code that evaluate them with numpy, which is how the CasADi polish gets its
    constraints.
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


def mode_grid(frequency, damping_ratio):
    """Checked ``frequency`` (Hz) and ``damping_ratio`` broadcast together.

    Parameters
    ----------
    frequency : array_like
        Hz, > 0.
    damping_ratio : array_like
        In ``[0, 1)``.
    """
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
    f, z = mode_grid(frequency, damping_ratio)
    t_end = float(t.max()) if end_time is None else float(end_time)
    return kernel_parts(t, *mode_rates(f, z), t_end)
