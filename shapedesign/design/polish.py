"""Continuous polish of a grid shaper: impulse times free, CasADi + IPOPT.

The grid optimum is within a grid step of the continuous one; with the impulse count fixed by
the merged grid solution, a nonlinear solve over amplitudes *and* times recovers the continuous
optimum (e.g. the exact ZVD times, ``T_d / 2`` apart, that no grid holds). The problem is the
same as on the grid, with the kernels now functions of the times::

    V_k^2 = (sum_i a_i e^{-zeta_k omega_k (t_m - t_i)} cos(omega_dk t_i))^2 + (... sin ...)^2

using the true last impulse time ``t_m`` (so the damped normalisation of design.md §2 is
exact here). Times are parametrised by their non-negative gaps. The constraint points are the
design grid plus ``slots`` extra points that the exchange loop fills with the verifier's worst
points between solves (IPOPT: Wächter & Biegler 2006; CasADi: Andersson et al. 2019).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sensitivity import (
    casadi_maths,
    mode_rates,
    moment_parts,
    residual_vibration,
    squared_vibration,
)
from ..shaper import Shaper
from ..spec.objective import Objective
from .formulation import MARGIN, Requirements

__all__ = ["Polisher", "PolishResult", "time_unit"]

# IPOPT settings tried in turn. The start is close to optimal with many constraints nearly
# active, so a small initial barrier parameter keeps the first steps from leaving it; the later
# attempts trade speed for robustness.
_ATTEMPTS = (
    {"mu_init": 1e-5},
    {"mu_init": 1e-4, "bound_push": 1e-6, "bound_frac": 1e-6},
    # Bounds pushed by IPOPT's default 1e-2 move the small impulses of a start (a -1e-3 impulse
    # of a signed start becomes -1e-2) far enough to lose the structure.
    {
        "mu_init": 1e-3,
        "mu_strategy": "adaptive",
        "max_iter": 200,
        "bound_push": 1e-9,
        "bound_frac": 1e-9,
    },
)
# An exchange round re-solves from the previous optimum with a few points added: its primal and
# dual solution start IPOPT next to the new optimum, which a cold start (multipliers from a
# least-squares estimate) reaches only after 40-100 iterations at 17 impulses.
_WARM = {
    "mu_init": 1e-7,
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "max_iter": 150,
}
#: Fewest impulses whose exchange rounds are warm-started: below, a cold start converges in a
#: few milliseconds, less than building the second IPOPT instance costs.
WARM_IMPULSES = 8

#: Largest impulse count of a start whose failed polish is retried from split starts
#: (:func:`~shapedesign.design.polish_loop.polish_grid`).
RETRY_IMPULSES = 12

#: IPOPT options of every polish: quiet, and tolerances far below the verifier's 1e-6 slack.
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": 0,
    "ipopt.tol": 1e-11,
    "ipopt.constr_viol_tol": 1e-11,
    "ipopt.max_iter": 80,
}

#: Periods of the highest frequency a polish's time unit may span (:func:`time_unit`).
SPAN_PERIODS = 4.0

# Smallest last amplitude of a positive polished shaper, relative to the amplitude bound: an
# impulse of zero amplitude at the end would make the normalisation optimistic.
_LAST_FLOOR = 1e-3


@dataclass
class PolishResult:
    """Outcome of one polish solve."""

    shaper: Shaper | None
    success: bool
    iterations: int
    objective: float
    message: str


# Built IPOPT problems, keyed by structure (impulse count, point capacity, objective, zero-mode
# orders): every number of a spec is a parameter, so a problem is built once per structure.
_CACHE: dict = {}
_CACHE_SIZE = 64


def _build(m: int, capacity: int, minimax: bool, orders: tuple, n_spectrum: int = 0):
    """The symbolic NLP for ``m`` impulses and ``capacity`` constraint points (all parameters).

    Parameters ``p``: ``capacity`` rows of (frequency, damping ratio, limit), then the
    zero-vibration modes' (frequency, damping ratio), then the reference time, then (with
    ``n_spectrum > 0``, the weighted objective ``sum_k w_k V(f_k)^2``, undamped) the spectrum's
    frequencies and weights.
    """
    import casadi as ca

    # MX: each kernel line is one matrix node, so the graph (and IPOPT's Hessian of it) stays
    # of constant size in m and capacity. Element-wise SX took O(capacity m^2) nodes to build
    # (1.5 s at 17 impulses and 80 points, 4.8 s at 25 and 112) for the same iteration cost.
    maths = casadi_maths()
    a = ca.MX.sym("a", m)
    gaps = ca.MX.sym("d", m - 1)
    t = ca.vertcat(0, ca.cumsum(gaps))
    t_end = t[m - 1]
    w = ca.MX.sym("w") if minimax else None
    pts = ca.MX.sym("pts", capacity, 3)
    modes = ca.MX.sym("modes", len(orders), 2)
    t_ref = ca.MX.sym("t_ref")
    # The kernel of shapedesign.sensitivity, built over CasADi: V^2 with the true last time.
    v2 = squared_vibration(a, t, *mode_rates(pts[:, 0], pts[:, 1], maths), t_end, maths)
    ratio = v2 / (pts[:, 2] * pts[:, 2])
    g = [ratio - w if minimax else ratio]
    for j, order in enumerate(orders):
        rates = mode_rates(modes[j, 0], modes[j, 1], maths)
        for re, im in moment_parts(a, t, *rates, t_ref, order, maths):
            g += [re, im]
    g += [ca.sum1(a), ca.cumsum(a)[: m - 1], t_end]
    x = ca.vertcat(a, gaps, w) if minimax else ca.vertcat(a, gaps)
    p = ca.vertcat(ca.vec(pts), ca.vec(modes), t_ref)
    f = w if minimax else t_end
    if n_spectrum:
        spectrum = ca.MX.sym("spectrum", n_spectrum, 2)
        undamped = mode_rates(spectrum[:, 0], 0.0 * spectrum[:, 0], maths)
        f = maths.dot(spectrum[:, 1], squared_vibration(a, t, *undamped, t_end, maths))
        p = ca.vertcat(p, ca.vec(spectrum))
    return {"x": x, "f": f, "g": ca.vertcat(*g), "p": p}


def time_unit(req: Requirements, reference_time: float) -> float:
    """The unit of the times inside IPOPT (s): ``reference_time``, or the shortest period.

    A start spanning many periods of its highest mode (five modes over 1-20 Hz: 23 periods in
    1.05 s) has constraint curvatures in the times ``(2 pi f T)^2`` larger than in the
    amplitudes; IPOPT's uniform Hessian regularisation then stalls (80-1000 iterations without
    converging), while in units of the shortest period it converges in about 50. Spans of up
    to :data:`SPAN_PERIODS` periods (single-mode designs) keep ``reference_time``.

    Parameters
    ----------
    req : Requirements
        The constraint points, zero-vibration modes and weighted spectrum (Hz).
    reference_time : float
        The problem's time scale, s.
    """
    spectrum = req.weights_frequency if req.weights_frequency is not None else []
    freqs = np.concatenate([req.frequency, [f0 for f0, _, _ in req.zero_modes], spectrum])
    highest = float(freqs.max()) if freqs.size else 0.0
    if highest * float(reference_time) <= SPAN_PERIODS:
        return float(reference_time)
    return 1.0 / highest


class Polisher:
    """An IPOPT problem for a fixed impulse count, re-solvable with new exchange points.

    Parameters
    ----------
    req : Requirements
        Constraint points, zero-vibration modes and bounds.
    n_impulses : int
    objective : Objective or str
        ``"min-duration"``, ``"min-vibration"`` or ``"min-weighted-vibration"``.
        Minimise the last impulse time, the largest ratio ``V_k / scale_k`` over the points, or
        the weighted mean square vibration over ``req.weights_frequency`` (the band points
        then being hard limits).
    max_duration : float, optional
        Upper limit of the last impulse time, s.
    reference_time : float
        Time scale of the problem (s), e.g. the start's duration: the unit of the
        zero-vibration moments, and of the times inside IPOPT unless the highest frequency's
        period is shorter (:func:`time_unit`).
    slots : int
        Extra constraint points available to the exchange loop.
    signs : array_like of shape (n_impulses,), optional
        Sign of each impulse, kept by its bounds (``[0, a_max]`` or ``[a_min, 0]``): the sign
        pattern of per-impulse amplitude bounds (:mod:`.runs`).
    attempts : int, optional
        IPOPT settings of :data:`_ATTEMPTS` tried in turn (default all): fewer fail faster
        where a failed start is only one candidate of many (:mod:`.reduction`).
    """

    def __init__(
        self,
        req: Requirements,
        n_impulses: int,
        objective: str = "min-duration",
        max_duration: float | None = None,
        reference_time: float = 1.0,
        slots: int = 24,
        signs=None,
        attempts: int | None = None,
    ):
        self.req = req
        self._attempts = len(_ATTEMPTS) if attempts is None else max(1, int(attempts))
        self.m = m = int(n_impulses)
        if m < 2:
            raise ValueError(f"n_impulses must be >= 2, got {n_impulses!r}")
        self.objective = objective = Objective(objective)
        self.slots = int(slots)
        self.extra: list = []
        self.added: list = []  # the points as given to add_points
        self._warm = None  # (x, lam_x, lam_g) of the last successful solve
        self._dropped: set = set()  # design-grid points replaced by exchange points
        minimax = objective.minimax
        sel = np.ones(req.frequency.size, bool) if minimax else req.hard
        self._fixed_points = np.flatnonzero(sel)
        n_fixed = self._fixed_points.size
        capacity = -(-(n_fixed + self.slots) // 16) * 16  # rounded up: fewer distinct builds
        self._capacity = capacity
        orders = tuple(int(nd) for _, _, nd in req.zero_modes)
        weighted = objective.weighted
        n_spectrum = int(req.weights.size) if weighted else 0
        self._key = (m, capacity, minimax, orders, n_spectrum)
        self._minimax = minimax
        # Numbers: fixed points, then (unused) slots; zero modes; reference time.
        # Times in units of time_unit (frequencies in cycles per unit): the same well-scaled
        # problem for a 100 Hz mode as for a 1 Hz one.
        self._time_unit = unit = time_unit(req, reference_time)
        pts = np.tile([1.0, 0.0, 1.0], (capacity, 1))
        pts[:n_fixed, 0] = req.frequency[sel] * unit
        pts[:n_fixed, 1] = req.damping_ratio[sel]
        pts[:n_fixed, 2] = req.scale[sel]
        self._pts = pts
        modes = np.array([[f0 * unit, z0] for f0, z0, _ in req.zero_modes], dtype=float)
        t_ref = float(reference_time) / unit
        self._tail = np.concatenate([modes.reshape(-1, 2).ravel(order="F"), [t_ref]])
        if weighted:
            spectrum = np.column_stack([req.weights_frequency * unit, req.weights])
            self._tail = np.concatenate([self._tail, spectrum.ravel(order="F")])
        limit = (1.0 - MARGIN) ** 2
        lbg = [np.full(capacity, -np.inf)]
        ubg = [np.full(capacity, np.inf)]
        ubg[0][:n_fixed] = 0.0 if minimax else limit
        self._limit = 0.0 if minimax else limit
        n_zero = sum(2 * (nd + 1) for nd in orders)
        lbg += [np.zeros(n_zero), [1.0]]
        ubg += [np.zeros(n_zero), [1.0]]
        ps = req.partial_sum_bounds or (-np.inf, np.inf)
        lbg += [np.full(m - 1, ps[0]), [0.0]]
        t_max = np.inf if max_duration is None else float(max_duration) / unit
        ubg += [np.full(m - 1, ps[1]), [t_max]]
        self._lbg = np.concatenate(lbg)
        self._ubg = np.concatenate(ubg)
        a_lo, a_hi = req.amplitude_bounds
        lbx = [a_lo] * m + [0.0] * (m - 1)
        ubx = [a_hi] * m + [np.inf] * (m - 1)
        if signs is not None:
            # A fixed sign pattern: impulse i keeps the sign signs[i] (or vanishes).
            for i, sign in enumerate(np.sign(np.asarray(signs, dtype=float))):
                if sign > 0:
                    lbx[i] = max(a_lo, 0.0)
                elif sign < 0:
                    ubx[i] = min(a_hi, 0.0)
        if req.positive:
            lbx[m - 1] = max(a_lo, _LAST_FLOOR * a_hi)
        if minimax:
            lbx.append(0.0)
            ubx.append(np.inf)
        self._lbx = np.array(lbx, dtype=float)
        self._ubx = np.array(ubx, dtype=float)

    def _solver(self, attempt):
        import casadi as ca

        entry = _CACHE.get(self._key)
        if entry is None:
            if len(_CACHE) >= _CACHE_SIZE:
                _CACHE.pop(next(iter(_CACHE)))
            entry = _CACHE[self._key] = {"nlp": _build(*self._key)}
        if attempt not in entry:
            opts = dict(IPOPT_OPTIONS)
            settings = _WARM if attempt == "warm" else _ATTEMPTS[attempt]
            opts.update({f"ipopt.{k}": v for k, v in settings.items()})
            entry[attempt] = ca.nlpsol("polish", "ipopt", entry["nlp"], opts)
        return entry[attempt]

    def adopt_warm_start(self, other: Polisher) -> None:
        """Start the next solve from ``other``'s last optimum and multipliers.

        For a problem rebuilt with more exchange slots: the variables are the same, and the
        constraint rows are the points (the fixed ones, then the exchange points, in order)
        followed by the same tail, so ``other``'s multipliers map row for row.

        Parameters
        ----------
        other : Polisher
            A problem of the same requirements, impulse count and objective, with fewer slots.
        """
        if other._warm is None or other.m != self.m or other._capacity > self._capacity:
            return
        x, lam_x, lam_g = other._warm
        n_points = other._fixed_points.size + len(other.extra)
        rows = np.zeros(self._lbg.size)
        rows[:n_points] = lam_g[:n_points]
        rows[self._capacity :] = lam_g[other._capacity :]
        self._warm = (x, lam_x, rows)

    def add_points(self, points) -> bool:
        """Add ``[(mode_index, frequency, damping_ratio), ...]``; False if the slots are full.

        As in Remez's exchange, a new point replaces the design-grid points of its mode closer
        than half a grid spacing: two nearly coincident active constraints would make the
        multipliers ill-determined and the solve stall.

        Parameters
        ----------
        points : list of (mode_index, frequency, damping_ratio)
            Constraint points (Hz, ratio).
        """
        req = self.req
        owners = {int(m): k for k, m in enumerate(req.mode_index)}
        for mode, f, z in points:
            if int(mode) not in owners:
                continue
            if len(self.extra) >= self.slots:
                return False
            self.added.append((mode, f, z))
            scale = float(req.scale[owners[int(mode)]])
            self.extra.append((float(f) * self._time_unit, float(z), scale))
            same = np.flatnonzero(req.mode_index == int(mode))
            freqs = np.unique(req.frequency[same])
            zetas = np.unique(req.damping_ratio[same])
            half_f = 0.5 * np.min(np.diff(freqs)) if freqs.size > 1 else 0.0
            half_z = 0.5 * np.min(np.diff(zetas)) if zetas.size > 1 else 0.0
            near = same[
                (np.abs(req.frequency[same] - f) < half_f)
                & (np.abs(req.damping_ratio[same] - z) <= half_z + 1e-15)
            ]
            rows = np.flatnonzero(np.isin(self._fixed_points, near))
            self._dropped.update(int(r) for r in rows)
        return True

    def _params(self):
        pts = self._pts.copy()
        ubg = self._ubg.copy()
        ubg[list(self._dropped)] = np.inf
        n_fixed = self._fixed_points.size
        for j, point in enumerate(self.extra):
            pts[n_fixed + j] = point
            ubg[n_fixed + j] = self._limit
        return np.concatenate([pts.ravel(order="F"), self._tail]), ubg

    def solve(self, start: Shaper) -> PolishResult:
        """Solve from ``start`` (``n_impulses`` impulses); the result has the same count.

        Parameters
        ----------
        start : Shaper
            The start, with ``n_impulses`` impulses.
        """
        if start.n_impulses != self.m:
            raise ValueError(f"start must have {self.m} impulses, got {start.n_impulses}")
        x0 = list(start.amplitudes) + list(np.diff(start.times) / self._time_unit)
        if self.objective.minimax:
            v = residual_vibration(start, self.req.frequency, self.req.damping_ratio)
            x0.append(float(np.max((np.asarray(v) / self.req.scale) ** 2)))
        x0 = np.clip(np.array(x0), self._lbx, self._ubx)
        p, ubg = self._params()
        iterations = 0
        # Every start gets the retries: with the times in units of the shortest period
        # (time_unit), the 20-24 impulse starts of five modes that the first attempt leaves
        # unsettled converge in a later one (nine multi-mode bands: all nine polished with
        # the retries, seven without).
        attempts = list(range(self._attempts))
        warm = self._warm
        n = 2 * self.m - 1
        close = warm is not None and np.allclose(warm[0][:n], x0[:n], rtol=1e-9, atol=1e-12)
        if close and self.m >= WARM_IMPULSES:
            attempts.insert(0, "warm")
            x0 = warm[0]
        for attempt in attempts:
            solver = self._solver(attempt)
            duals = {"lam_x0": warm[1], "lam_g0": warm[2]} if attempt == "warm" else {}
            out = solver(x0=x0, lbx=self._lbx, ubx=self._ubx, lbg=self._lbg, ubg=ubg, p=p, **duals)
            stats = solver.stats()
            status = str(stats.get("return_status", ""))
            iterations += int(stats.get("iter_count", 0))
            ok = bool(stats.get("success", False)) or status == "Solved_To_Acceptable_Level"
            if ok or status == "Infeasible_Problem_Detected":
                break
        x = np.asarray(out["x"], dtype=float).ravel()
        self._warm = None
        if ok:
            # Kept for the next exchange round, which starts from this optimum.
            lam_x = np.asarray(out["lam_x"], dtype=float).ravel()
            self._warm = (x, lam_x, np.asarray(out["lam_g"], dtype=float).ravel())
        m = self.m
        amps = x[:m]
        times = np.concatenate([[0.0], np.cumsum(x[m : 2 * m - 1])]) * self._time_unit
        try:
            shaper = Shaper.from_impulses(amps, times, tol=1e-9 * max(times[-1], 1e-300))
        except ValueError as exc:
            return PolishResult(None, False, iterations, math.nan, f"{status}: {exc}")
        unit = self._time_unit if self.objective.time_optimal else 1.0
        value = float(out["f"]) * unit
        return PolishResult(shaper, ok, iterations, value, status)
