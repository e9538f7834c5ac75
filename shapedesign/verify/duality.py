"""Weak duality for the objective's lower bound (:mod:`shapedesign.verify.optimum`).

Given the multipliers of the bound's grid program, every constraint and the objective turn into
terms linear in the shaper (a probability measure per input on ``[0, T]``), whose least value
over the interval is the bound. Each term is a coefficient times a residual-vibration kernel of
:func:`~shapedesign.sensitivity.vibration_kernels` (times ``(t / T)^k`` for the ``k``-th
zero-vibration moment), so the function ``phi`` minimised is built from the one kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sensitivity import vibration_kernels

__all__ = ["KernelPoints", "dual_bound", "least_value"]

# The between-samples dip allowance is kept below this fraction of the grid objective, with at
# most _FINE_MAX fine-grid times (evaluated _CHUNK at a time).
_DIP_FRACTION = 1e-4
_FINE_MAX = 200_000
_CHUNK = 4096


@dataclass
class KernelPoints:
    """Mode points of the bound and their kernels on its grid.

    Attributes
    ----------
    frequency, damping_ratio, scale : ndarray, shape (P,)
        Hz, ratio, and the divisor of the kernels (a band's tolerance, or 1).
    weights : ndarray, shape (P,) or None
        The weighted objective's normalised weights; ``None`` for cone or zero points.
    times : ndarray, shape (n,)
        The bound's grid, s; kernels are measured from its end ``T``.
    inputs : ndarray, shape (P, n_inputs) or None
        Each point's input weights (Pao 1999); ``None`` means one input.
    power : int
        ``k`` of a zero-vibration moment: the kernels times ``(t / T)^k``.
    """

    frequency: np.ndarray
    damping_ratio: np.ndarray
    scale: np.ndarray
    weights: np.ndarray | None
    times: np.ndarray
    inputs: np.ndarray | None = None
    power: int = 0

    def __post_init__(self):
        if self.inputs is None:
            self.inputs = np.ones((self.frequency.size, 1))
        self.c, self.s = self.kernels(self.times)

    @property
    def size(self) -> int:
        return int(self.frequency.size)

    def subset(self, index) -> KernelPoints:
        """The points at ``index`` (with their input weights), on the same grid.

        Parameters
        ----------
        index : array_like of int
            Positions of the points to keep.
        """
        weights = None if self.weights is None else self.weights[index]
        return KernelPoints(
            self.frequency[index], self.damping_ratio[index], self.scale[index], weights,
            self.times, self.inputs[index], self.power,
        )  # fmt: skip

    def kernels(self, t) -> tuple[np.ndarray, np.ndarray]:
        """The scaled kernels ``(c, s)`` at times ``t`` (s), shape ``(P, t.size)`` each.

        Parameters
        ----------
        t : ndarray
            Times in ``[0, T]``.
        """
        t_end = float(self.times[-1])
        c, s = vibration_kernels(t, self.frequency, self.damping_ratio, t_end)
        factor = (np.asarray(t) / t_end) ** self.power / self.scale[:, None]
        return c * factor, s * factor

    def curvature(self, magnitude) -> float:
        """A bound on ``|d^2/dt^2 sum_p m_p kernel_p(t)|`` on ``[0, T]``, ``m`` = ``magnitude``.

        The kernel's size ``exp(-zeta omega (T - t))`` is at most 1 there and each derivative
        of ``exp(s t)`` multiplies it by ``|s| = omega``; ``u = (t / T)^k`` adds
        ``|u''| + 2 |u'| omega`` (product rule, ``|u| <= 1``).

        Parameters
        ----------
        magnitude : ndarray, shape (P,)
            ``|(coef_re, coef_im)|`` of each point.
        """
        omega = 2.0 * np.pi * self.frequency
        k, t_end = self.power, float(self.times[-1])
        bound = omega**2 + 2.0 * k * omega / t_end + k * (k - 1) / t_end**2
        return float(np.sum(magnitude * bound / self.scale))


def dual_bound(a, dual, groups, zeros, zero_offset, on_samples, reference) -> float:
    """The weak-duality bound: the worst ``V / s`` (minimax) or the weighted mean square.

    ``phi(t) = sum over terms of (coef_re . c(t) + coef_im . s(t))``: for each cone with
    multiplier ``(z0, z1, z2)`` (moved into the dual cone, ``z0 >= |(z1, z2)|``, so the bound
    holds whatever the solver's round-off) the term ``-(z1, z2)`` and the constant ``-z0`` times
    its right side; for each zero-vibration row its multiplier (any sign: an equality); for the
    weighted square its gradient at the probability vector ``a`` and the constant
    ``F(a) - <grad, a>`` (a convex function lies above its tangent). The minimax multipliers are
    normalised to ``sum z0 = 1``.

    Parameters
    ----------
    a : ndarray
        The grid solution's amplitudes (used for the weighted square).
    dual : ndarray or None
        The solver's multipliers: cones last (``groups`` order), the zero rows from
        ``zero_offset`` (real and imaginary row of each of ``zeros``).
    groups : list of KernelPoints
        The objective's points first, then the weighted problem's band limits.
    zeros : list of KernelPoints
        The zero-vibration moments, one point each.
    zero_offset : int
        Index of the first zero row in ``dual``.
    on_samples : bool
        The shapers sit on the grid's times (the minimum is over them).
    reference : float
        The grid optimum, the scale of the between-samples allowance.
    """
    objective = groups[0]
    minimax = objective.weights is None
    cones = groups if minimax else groups[1:]
    k = sum(g.size for g in cones)
    z = np.zeros((k, 3)) if dual is None or k == 0 else np.asarray(dual[-3 * k :]).reshape(k, 3)
    z[:, 0] = np.maximum(z[:, 0], np.hypot(z[:, 1], z[:, 2]))
    if minimax:
        total = z[:, 0].sum()
        z = z / total if total > 0 else z * 0.0
    terms, constant, offset = [], 0.0, 0
    if not minimax:
        a = np.clip(np.asarray(a, dtype=float), 0.0, None)
        a = a / a.sum()
        re, im = objective.c @ a, objective.s @ a
        square = float(objective.weights @ (re * re + im * im))
        terms.append((objective, 2.0 * objective.weights * re, 2.0 * objective.weights * im))
        constant = square - 2.0 * square  # F(a) - <grad F(a), a>, and <grad F(a), a> = 2 F(a)
        constant -= float(z[:, 0].sum())  # each band's right side is 1 (scaled kernels)
    for group in cones:
        block = z[offset : offset + group.size]
        offset += group.size
        terms.append((group, -block[:, 1], -block[:, 2]))
    eta = (
        np.zeros(2 * len(zeros))
        if dual is None
        else dual[zero_offset : zero_offset + 2 * len(zeros)]
    )
    eta = eta / total if minimax and total > 0 else eta
    terms += [(g, eta[2 * i : 2 * i + 1], eta[2 * i + 1 : 2 * i + 2]) for i, g in enumerate(zeros)]
    # Each input's shaper is a probability measure of its own: one least value per input, of
    # the terms weighted by that input's share of each point.
    return constant + sum(
        least_value(
            [(g, cr * g.inputs[:, j], ci * g.inputs[:, j]) for g, cr, ci in terms],
            on_samples,
            reference,
        )
        for j in range(objective.inputs.shape[1])
    )


def least_value(terms, on_samples: bool, reference: float) -> float:
    """A lower bound on ``min_t phi(t)`` over the grid's interval (or its sample times).

    Off the samples: the least value on a fine grid of step ``h`` less ``h^2 M / 8``, with
    ``M`` bounding ``|phi''|`` (:meth:`KernelPoints.curvature`; a function of curvature ``M``
    dips at most that far below the chord between two samples), the grid fine enough for the
    allowance to be at most :data:`_DIP_FRACTION` of ``reference``.

    Parameters
    ----------
    terms : list of (KernelPoints, ndarray, ndarray)
        Points and the coefficients of their ``c`` and ``s`` kernels.
    on_samples : bool
        Minimise over the grid's own times only.
    reference : float
        Scale of the objective.
    """
    times = terms[0][0].times
    if on_samples:
        return float(np.min(sum(cr @ g.c + ci @ g.s for g, cr, ci in terms)))
    t_end = float(times[-1])
    curvature = sum(g.curvature(np.hypot(cr, ci)) for g, cr, ci in terms)
    wanted = math.sqrt(8.0 * _DIP_FRACTION * max(reference, 1e-12) / max(curvature, 1e-300))
    count = int(min(_FINE_MAX, max(times.size, math.ceil(t_end / wanted) + 1)))
    fine = np.linspace(0.0, t_end, count)
    least = math.inf
    for lo in range(0, count, _CHUNK):
        phi = 0.0
        for g, cr, ci in terms:
            cf, sf = g.kernels(fine[lo : lo + _CHUNK])
            phi = phi + cr @ cf + ci @ sf
        least = min(least, float(np.min(phi)))
    h = t_end / (count - 1)
    return least - h * h * curvature / 8.0
