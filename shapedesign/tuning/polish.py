"""Continuous-time polish of a printer shaper: impulse times free, a fixed impulse count.

The grid program (:mod:`.cone`) is globally optimal for its grid; this nonlinear program, solved
by IPOPT through CasADi, frees the times of ``N`` impulses, which is how a shaper of at most a
firmware's impulse count (5 for RepRapFirmware's ``custom``) gets its best times. Variables:
amplitudes ``A`` (unit sum), times ``t`` (``t_0 = 0``), bin excesses ``u_kz >= 0`` and the score
level ``w``. The same epigraph as the cone program, with the true last impulse ``t_{N-1}`` in
every kernel, so the damped residual vibration is exact (seed Eq. 9.1-9.3)::

    p_k^2 (C_kz^2 + S_kz^2) <= (u_kz + thr)^2,     sum_k u_kz / total <= w

``C^2 + S^2`` is :func:`shapedesign.sensitivity.squared_vibration` over CasADi (the one copy of
the formula). Least ``w`` at a smoothing bound, or least smoothing at ``w <= max_score`` (the
``max_vibrations`` question). The solver of each structure (impulse count, centroid split,
objective) is built once per spectrum and reused, the bound a parameter.

The smoothing keeps a fixed split of the impulses at the centroid (the first ``m`` before it,
the rest after), under which Klipper's corner offsets are smooth functions of ``(A, t)``.
"""

from __future__ import annotations

import numpy as np

from ..sensitivity import casadi_maths, mode_rates, squared_vibration
from ..shaper import Shaper
from .cone import LAST_AMPLITUDE, ZERO_MARGIN
from .limits import DEFAULT_LIMITS, Limits
from .score import SMOOTHING_ACCEL, PrinterSpectrum, vibration_curve, vibrations

__all__ = ["polish"]

# Smallest gap between impulses (s): keeps the times strictly increasing for the Shaper type.
_MIN_GAP = 2e-5


def _bins(spectrum: PrinterSpectrum):
    keep = (spectrum.frequencies > 0) & (spectrum.excess > 0)
    return spectrum.frequencies[keep], spectrum.weights[keep]


def _score_terms(ca, a, t, spectrum):
    """``(p / thr)^2 V^2`` per damping ratio (scaled to order one), ``V`` from the one kernel.

    :func:`shapedesign.sensitivity.squared_vibration` over CasADi, with the true last impulse
    ``t[-1]`` as the time the vibration is measured from (seed Eq. 9.1-9.3).
    """
    f, p = _bins(spectrum)
    maths = casadi_maths()
    terms = []
    for z in spectrum.damping_ratios:
        rate, omega_d = mode_rates(f, z)
        v2 = squared_vibration(a, t, ca.DM(rate), ca.DM(omega_d), t[-1], maths)
        terms.append(ca.DM((p / spectrum.threshold) ** 2) * v2)
    return terms, f.size


def _start_excess(shaper, spectrum):
    """Scaled bin excesses ``max(p V / thr - 1, 0)`` of ``shaper`` and its score: a start point."""
    f, p = _bins(spectrum)
    u = [
        np.maximum(p * vibration_curve(shaper, f, (z,)) / spectrum.threshold - 1.0, 0.0)
        for z in spectrum.damping_ratios
    ]
    return np.concatenate(u), vibrations(shaper, spectrum)


#: IPOPT options of the printer polish: quiet, adaptive barrier, tight feasibility.
_IPOPT = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": 0,
    "ipopt.max_iter": 150,
    "ipopt.tol": 1e-8,
    "ipopt.constr_viol_tol": 1e-10,
    "ipopt.mu_strategy": "adaptive",
}


# Built solvers, by spectrum and structure (an IPOPT build costs about 0.25 s; a tune polishes
# the same few structures many times).
_SOLVERS: dict = {}
_CACHE_SIZE = 24


def _spectrum_key(spectrum: PrinterSpectrum):
    arrays = (spectrum.frequencies, spectrum.weights, np.asarray(spectrum.damping_ratios))
    return hash(tuple(np.ascontiguousarray(x, dtype=float).tobytes() for x in arrays))


def _solver(spectrum, n, m, objective, zero, scv):
    """The IPOPT solver of one structure, parameter ``p`` the bound (smoothing or score)."""
    key = (_spectrum_key(spectrum), n, m, objective, zero, float(scv))
    if key in _SOLVERS:
        return _SOLVERS[key]
    import casadi as ca

    a = ca.SX.sym("a", n)
    tail = ca.SX.sym("t", n - 1)
    t = ca.vertcat(0.0, tail)
    terms, n_k = _score_terms(ca, a, t, spectrum)
    u = ca.SX.sym("u", n_k * len(terms))
    w, level, bound = ca.SX.sym("w"), ca.SX.sym("s"), ca.SX.sym("p")
    thr, total = spectrum.threshold, spectrum.excess.sum()
    constant = spectrum.excess[spectrum.frequencies <= 0].sum() / total
    g, lbg, ubg = [], [], []

    def add(expr, lo, hi):
        g.append(expr)
        lbg.extend(np.broadcast_to(lo, expr.shape[0]).tolist())
        ubg.extend(np.broadcast_to(hi, expr.shape[0]).tolist())

    # At zero score, every bin keeps the cone program's margin under the threshold.
    level_one = ZERO_MARGIN if zero else 1.0
    for i, term in enumerate(terms):
        ui = u[i * n_k : (i + 1) * n_k]
        add(term - (ui + level_one) ** 2, -np.inf, 0.0)
        add(ca.sum1(ui) * (thr / total) + constant - w, -np.inf, 0.0)
    add(ca.sum1(a), 1.0, 1.0)
    d = t - ca.dot(a, t)
    half = 0.5 * SMOOTHING_ACCEL
    add(d[:m], -np.inf, 0.0)
    add(d[m:], 0.0, np.inf)
    add(ca.diff(t), _MIN_GAP, np.inf)
    offsets = ca.vertcat(
        np.sqrt(2.0) * ca.dot(a[m:], (scv + half * d[m:]) * d[m:]), half * ca.dot(a, d**2)
    )
    if objective == "smoothing":
        add(offsets - level, -np.inf, 0.0)
        add(w - bound, -np.inf, 0.0)
        cost = level
    else:
        add(offsets - bound, -np.inf, 0.0)
        cost = w
    problem = {"x": ca.vertcat(a, tail, u, w, level), "f": cost, "g": ca.vertcat(*g), "p": bound}
    solver = (ca.nlpsol("printer_polish", "ipopt", problem, _IPOPT), lbg, ubg, n_k * len(terms))
    if len(_SOLVERS) >= _CACHE_SIZE:
        _SOLVERS.clear()
    _SOLVERS[key] = solver
    return solver


def polish(
    spectrum: PrinterSpectrum,
    start: Shaper,
    max_smoothing: float | None,
    scv: float = 5.0,
    limits: Limits = DEFAULT_LIMITS,
    last_amplitude: float = LAST_AMPLITUDE,
    objective: str = "vibrations",
    max_score: float = 0.0,
):
    """Polish ``start`` (its impulse count kept) for the printer score.

    Parameters
    ----------
    spectrum : PrinterSpectrum
    start : Shaper
        Starting impulses (positive, any sum; normalised here; at least two).
    max_smoothing : float or None
        Bound on both corner offsets, mm (for ``objective="vibrations"``).
    scv : float
        Square-corner velocity, mm/s.
    limits : Limits
        The firmware's limits: the longest shaper (s) and the smallest amplitude it takes (the
        impulse count is ``start``'s).
    last_amplitude : float
        Smallest amplitude of the last impulse (see :data:`.cone.LAST_AMPLITUDE`).
    objective : {"vibrations", "smoothing"}
        Least score at bounded smoothing, or least smoothing at a score <= ``max_score`` (0:
        every bin at or below the threshold, with :data:`.cone.ZERO_MARGIN`).
    max_score : float
        The score bound of ``objective="smoothing"`` (a fraction).

    Returns
    -------
    Shaper or None
        The polished shaper, or ``None`` when IPOPT did not converge to a feasible point.
    """
    unit = start.normalized()
    n = unit.n_impulses
    m = int(np.searchsorted(unit.times, float(unit.amplitudes @ unit.times)))
    m = min(max(m, 1), n - 1)
    zero = objective == "smoothing" and max_score <= 0
    solver, lbg, ubg, n_u = _solver(spectrum, n, m, objective, zero, scv)
    bound = max_smoothing if objective == "vibrations" else max_score
    u0, w0 = _start_excess(unit, spectrum)
    x0 = np.r_[unit.amplitudes, unit.times[1:], u0, w0, max_smoothing or 0.1]
    low = limits.min_amplitude
    lbx = np.r_[np.full(n, low), np.zeros(n - 1), np.zeros(n_u), 0.0, 0.0]
    lbx[n - 1] = max(low, min(last_amplitude, unit.amplitudes[-1]))
    ubx = np.r_[np.ones(n), np.full(n - 1, limits.max_duration), np.full(n_u + 2, np.inf)]
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=bound)
    # IPOPT's last iterate is judged by the score itself (an iteration limit on a degenerate
    # optimum still leaves a good point); the caller keeps it only if it beats the start.
    xs = np.asarray(sol["x"]).ravel()
    amplitudes, times = np.clip(xs[:n], 0.0, None), np.r_[0.0, xs[n : 2 * n - 1]]
    if not np.all(np.isfinite(xs)) or np.any(np.diff(times) <= 0) or amplitudes.sum() <= 0:
        return None
    return Shaper(amplitudes / amplitudes.sum(), times)
