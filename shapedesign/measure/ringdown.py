"""Vibration modes of a ring-down: the matrix pencil method, refined by least squares.

A free response after a move is a sum of damped sinusoids over a constant offset,
``y(t) = c + sum_i A_i exp(-sigma_i t) cos(omega_di t + phi_i)``. The matrix pencil method
(Hua & Sarkar, IEEE Trans. ASSP 38(5), 1990) estimates the poles ``z_i = exp(s_i dt)`` from
the singular vectors of a Hankel matrix of the samples; the model order is the number of
singular values standing above the noise floor. A damped-sinusoid least-squares fit
(:func:`scipy.optimize.least_squares`) then refines all parameters jointly, and its covariance
gives each mode's frequency and damping ranges (three standard errors, with a floor of 0.1 % in
frequency and 0.002 in damping for noise-free records).

Natural frequency ``f = |s| / 2 pi`` and damping ratio ``zeta = sigma / |s|`` with
``s = -sigma + j omega_d``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..sensitivity.kernel import kernel_parts

__all__ = ["RingdownMode", "ringdown_modes", "matrix_pencil_poles"]

_SIGMAS = 3.0
_MAX_PENCIL = 400


@dataclass(frozen=True)
class RingdownMode:
    """One identified mode: natural frequency (Hz), damping ratio, amplitude and ranges."""

    frequency: float
    damping_ratio: float
    amplitude: float
    frequency_range: tuple
    damping_range: tuple


def matrix_pencil_poles(values, sample_time, order=None, max_order=20) -> np.ndarray:
    """Continuous-time poles ``s_i`` (rad/s) of a sampled signal, by the matrix pencil method.

    Parameters
    ----------
    values : array_like, shape (n,)
        Uniformly sampled signal (offset removed).
    sample_time : float
        Sample period, s.
    order : int, optional
        Model order (number of poles; two per oscillating mode). Default: the singular values
        above ``max(10 x median, 1e-8 x largest)``, at most ``max_order``.
    max_order : int
        Largest model order chosen when ``order`` is ``None``.

    Returns
    -------
    ndarray of complex, shape (order,)
        ``log(z_i) / sample_time`` for the eigenvalues ``z_i`` of the signal-subspace pencil
        (Hua & Sarkar 1990): a damped mode of natural frequency ``w`` (rad/s) and damping
        ratio ``zeta`` gives the pair ``-zeta w ± j w sqrt(1 - zeta^2)``.
    """
    y = np.asarray(values, dtype=float)
    n = y.size
    # Any pencil length between the model order and n - order works (Hua & Sarkar 1990); n / 3
    # is the least noise-sensitive, capped so the SVD of the Hankel matrix stays cheap.
    pencil = min(n // 3, _MAX_PENCIL)
    hankel = np.lib.stride_tricks.sliding_window_view(y, pencil + 1)
    _, sv, vt = np.linalg.svd(hankel, full_matrices=False)
    if order is None:
        floor = max(10.0 * np.median(sv), 1e-8 * sv[0])
        order = int(min(max(np.sum(sv > floor), 1), max_order))
    v = vt[:order].T  # (pencil + 1, order)
    v1, v2 = v[:-1], v[1:]
    z = np.linalg.eigvals(np.linalg.pinv(v1) @ v2)
    return np.log(z.astype(complex)) / sample_time


def _model(x, t, n):
    out = np.full(t.shape, x[0])
    for i in range(n):
        amp, sigma, omega_d, phase = x[1 + 4 * i : 5 + 4 * i]
        # A e^{-sigma t} cos(omega_d t + phase): the vibration kernel with decay rate -sigma
        # measured from t = 0 (the one formula, shapedesign.sensitivity.kernel).
        c, s = kernel_parts(t, np.array([-sigma]), np.array([omega_d]), 0.0)
        out = out + amp * (np.cos(phase) * c[0] - np.sin(phase) * s[0])
    return out


def _start(t, y, poles):
    """Linear least-squares amplitudes and phases for the oscillating poles."""
    cols = [np.ones_like(t)]
    for s in poles:
        c, s_part = kernel_parts(t, np.array([s.real]), np.array([s.imag]), 0.0)
        cols += [c[0], s_part[0]]
    coef = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)[0]
    x = [coef[0]]
    for i, s in enumerate(poles):
        a, b = coef[1 + 2 * i : 3 + 2 * i]
        x += [np.hypot(a, b), -s.real, s.imag, np.arctan2(-b, a)]
    return np.array(x)


def ringdown_modes(time, value, order=None, min_amplitude: float = 0.01) -> list[RingdownMode]:
    """Modes of a ring-down, strongest first.

    Parameters
    ----------
    time : array_like, shape (n,)
        Seconds, uniformly spaced (to 1 % of the step).
    value : array_like, shape (n,)
    order : int, optional
        Matrix-pencil model order (default: from the singular values).
    min_amplitude : float
        Modes below this fraction of the largest initial amplitude are dropped.

    Returns
    -------
    list of RingdownMode

    Raises
    ------
    ValueError
        Non-uniform sampling or too few samples.
    """
    t = np.asarray(time, dtype=float)
    y = np.asarray(value, dtype=float)
    if t.size < 20:
        raise ValueError(f"need at least 20 samples for a ring-down, got {t.size}")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(np.diff(t) - dt)) > 0.01 * dt:
        raise ValueError("time must be uniformly sampled (steps differ by more than 1 %)")
    t = t - t[0]
    offset = float(np.mean(y[-max(t.size // 10, 1) :]))
    poles = matrix_pencil_poles(y - offset, dt, order)
    nyquist = np.pi / dt
    keep = (poles.imag > 1e-6) & (poles.imag < 0.95 * nyquist) & (poles.real < 0)
    poles = poles[keep]
    if poles.size == 0:
        return []
    x0 = _start(t, y, poles)
    n = poles.size
    fit = least_squares(lambda x: _model(x, t, n) - y, x0, x_scale="jac")
    dof = max(t.size - fit.x.size, 1)
    cov = np.linalg.pinv(fit.jac.T @ fit.jac) * (2 * fit.cost / dof)
    modes = []
    for i in range(n):
        amp, sigma, omega_d, _ = fit.x[1 + 4 * i : 5 + 4 * i]
        omega = np.hypot(sigma, omega_d)
        f, zeta = omega / (2 * np.pi), sigma / omega
        # Delta method: gradients of (f, zeta) with respect to (sigma, omega_d).
        g_f = np.array([sigma, omega_d]) / (2 * np.pi * omega)
        g_z = np.array([omega_d**2, -sigma * omega_d]) / omega**3
        block = cov[2 + 4 * i : 4 + 4 * i, 2 + 4 * i : 4 + 4 * i]
        half_f = max(_SIGMAS * np.sqrt(max(g_f @ block @ g_f, 0.0)), 1e-3 * f)
        half_z = max(_SIGMAS * np.sqrt(max(g_z @ block @ g_z, 0.0)), 2e-3)
        modes.append(
            RingdownMode(
                float(f),
                float(zeta),
                float(abs(amp)),
                (float(f - half_f), float(f + half_f)),
                (float(max(zeta - half_z, 0.0)), float(min(zeta + half_z, 0.99))),
            )
        )
    modes = [m for m in modes if 0 < m.damping_ratio < 1]
    if not modes:
        return []
    top = max(m.amplitude for m in modes)
    return sorted(
        (m for m in modes if m.amplitude >= min_amplitude * top), key=lambda m: -m.amplitude
    )
