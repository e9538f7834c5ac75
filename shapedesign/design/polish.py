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

from ..sensitivity import residual_vibration
from ..shaper import Shaper
from .formulation import MARGIN, Requirements

__all__ = ["Polisher", "PolishResult"]

# IPOPT settings tried in turn. The start is close to optimal with many constraints nearly
# active, so a small initial barrier parameter keeps the first steps from leaving it; the later
# attempts trade speed for robustness.
_ATTEMPTS = (
    {"mu_init": 1e-5},
    {"mu_init": 1e-4, "bound_push": 1e-6, "bound_frac": 1e-6},
    {"mu_init": 1e-3, "mu_strategy": "adaptive", "max_iter": 150},
)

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


class Polisher:
    """An IPOPT problem for a fixed impulse count, re-solvable with new exchange points.

    Parameters
    ----------
    req : Requirements
        Constraint points, zero-vibration modes and bounds.
    n_impulses : int
    objective : {"min-duration", "min-vibration"}
        Minimise the last impulse time, or the largest ratio ``V_k / scale_k`` over the points.
    max_duration : float, optional
        Upper limit of the last impulse time, s.
    reference_time : float
        A time scale (s) for the zero-vibration moments, so they are of order one.
    slots : int
        Extra constraint points available to the exchange loop.
    """

    def __init__(
        self,
        req: Requirements,
        n_impulses: int,
        objective: str = "min-duration",
        max_duration: float | None = None,
        reference_time: float = 1.0,
        slots: int = 24,
    ):
        import casadi as ca

        self.req = req
        self.m = m = int(n_impulses)
        self.objective = objective
        self.slots = int(slots)
        self.extra: list = []
        self.added: list = []  # the points as given to add_points
        self._dropped: set = set()  # rows of design-grid points replaced by exchange points
        a = ca.SX.sym("a", m)
        gaps = ca.SX.sym("d", m - 1)
        t = ca.vertcat(0, ca.cumsum(gaps))
        t_end = t[m - 1]
        minimax = objective == "min-vibration"
        w = ca.SX.sym("w") if minimax else None
        # The slots are parameters: frequency, damping ratio and limit of each extra point.
        p = ca.SX.sym("p", self.slots, 3)

        def vib2(f, z, scale):
            """``(V / scale)^2`` at column vectors of points, shape (K, 1)."""
            omega = 2 * math.pi * f
            decay = ca.exp(-ca.mtimes(z * omega, (t_end - t).T))
            phase = ca.mtimes(omega * ca.sqrt(1 - z * z), t.T)
            c = ca.mtimes(decay * ca.cos(phase), a)
            s = ca.mtimes(decay * ca.sin(phase), a)
            return (c * c + s * s) / (scale * scale)

        groups = []  # (expression, lower, upper) blocks of g
        limit = (1.0 - MARGIN) ** 2
        sel = np.ones(req.frequency.size, bool) if minimax else req.hard
        self._fixed_points = np.flatnonzero(sel)
        if sel.any():
            ratio = vib2(
                ca.DM(req.frequency[sel]), ca.DM(req.damping_ratio[sel]), ca.DM(req.scale[sel])
            )
            groups.append((ratio - w if minimax else ratio, -np.inf, 0.0 if minimax else limit))
        n_before = sum(int(g.numel()) for g, _, _ in groups)
        # Unused slots get an infinite upper bound at solve time (a constant constraint held at
        # its bound would break IPOPT's constraint qualification).
        self._slot_rows = np.arange(n_before, n_before + self.slots)
        slot_ratio = vib2(p[:, 0], p[:, 1], p[:, 2])
        groups.append((slot_ratio - (w if minimax else limit), -np.inf, 0.0))
        for f0, z0, nd in req.zero_modes:
            omega = 2 * math.pi * f0
            decay = ca.exp(-z0 * omega * (reference_time - t))
            phase = omega * math.sqrt(1 - z0 * z0) * t
            for order in range(nd + 1):
                weight = a * decay * (t / reference_time) ** order
                for trig in (ca.cos, ca.sin):
                    groups.append((ca.dot(weight, trig(phase)), 0.0, 0.0))
        groups.append((ca.sum1(a), 1.0, 1.0))
        if req.partial_sum_bounds is not None and m > 1:
            lo, hi = req.partial_sum_bounds
            groups.append((ca.cumsum(a)[: m - 1], lo, hi))
        if max_duration is not None:
            groups.append((t_end, 0.0, float(max_duration)))
        g = ca.vertcat(*[expr for expr, _, _ in groups])
        self._lbg = np.concatenate([np.full(int(e.numel()), lo) for e, lo, _ in groups])
        self._ubg = np.concatenate([np.full(int(e.numel()), hi) for e, _, hi in groups])
        x = ca.vertcat(a, gaps, w) if minimax else ca.vertcat(a, gaps)
        self._nlp = {"x": x, "f": w if minimax else t_end, "g": g, "p": ca.vec(p)}
        self._solvers = {}
        a_lo, a_hi = req.amplitude_bounds
        lbx = [a_lo] * m + [0.0] * (m - 1)
        ubx = [a_hi] * m + [np.inf] * (m - 1)
        if req.positive:
            lbx[m - 1] = max(a_lo, _LAST_FLOOR * a_hi)
        if minimax:
            lbx.append(0.0)
            ubx.append(np.inf)
        self._lbx = np.array(lbx, dtype=float)
        self._ubx = np.array(ubx, dtype=float)

    def _solver(self, attempt: int):
        import casadi as ca

        if attempt not in self._solvers:
            opts = {
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "print_time": 0,
                "ipopt.tol": 1e-11,
                "ipopt.constr_viol_tol": 1e-11,
                "ipopt.max_iter": 80,
            }
            opts.update({f"ipopt.{k}": v for k, v in _ATTEMPTS[attempt].items()})
            self._solvers[attempt] = ca.nlpsol("polish", "ipopt", self._nlp, opts)
        return self._solvers[attempt]

    def add_points(self, points) -> bool:
        """Add ``[(mode_index, frequency, damping_ratio), ...]``; False if the slots are full.

        As in Remez's exchange, a new point replaces the design-grid points of its mode closer
        than half a grid spacing: two nearly coincident active constraints would make the
        multipliers ill-determined and the solve stall.
        """
        req = self.req
        owners = {int(m): k for k, m in enumerate(req.mode_index)}
        for mode, f, z in points:
            if int(mode) not in owners:
                continue
            if len(self.extra) >= self.slots:
                return False
            self.added.append((mode, f, z))
            self.extra.append((float(f), float(z), float(req.scale[owners[int(mode)]])))
            same = np.flatnonzero(req.mode_index == int(mode))
            freqs = np.unique(req.frequency[same])
            zetas = np.unique(req.damping_ratio[same])
            half_f = 0.5 * np.min(np.diff(freqs)) if freqs.size > 1 else 0.0
            half_z = 0.5 * np.min(np.diff(zetas)) if zetas.size > 1 else 0.0
            near = same[
                (np.abs(req.frequency[same] - f) < half_f)
                & (np.abs(req.damping_ratio[same] - z) <= half_z + 1e-15)
            ]
            rows = np.searchsorted(self._fixed_points, near)
            ok = rows < self._fixed_points.size
            rows = rows[ok][self._fixed_points[rows[ok]] == near[ok]]
            self._dropped.update(int(r) for r in rows)
        return True

    def _params(self):
        p = np.tile([1.0, 0.0, 1.0], (self.slots, 1))
        ubg = self._ubg.copy()
        ubg[list(self._dropped)] = np.inf
        for j in range(self.slots):
            if j < len(self.extra):
                p[j] = self.extra[j]
            else:
                ubg[self._slot_rows[j]] = np.inf
        return p.ravel(order="F"), ubg

    def solve(self, start: Shaper) -> PolishResult:
        """Solve from ``start`` (``n_impulses`` impulses); the result has the same count."""
        if start.n_impulses != self.m:
            raise ValueError(f"start must have {self.m} impulses, got {start.n_impulses}")
        x0 = list(start.amplitudes) + list(np.diff(start.times))
        if self.objective == "min-vibration":
            v = residual_vibration(start, self.req.frequency, self.req.damping_ratio)
            x0.append(float(np.max((np.asarray(v) / self.req.scale) ** 2)))
        x0 = np.clip(np.array(x0), self._lbx, self._ubx)
        p, ubg = self._params()
        iterations = 0
        for attempt in range(len(_ATTEMPTS)):
            solver = self._solver(attempt)
            out = solver(x0=x0, lbx=self._lbx, ubx=self._ubx, lbg=self._lbg, ubg=ubg, p=p)
            stats = solver.stats()
            status = str(stats.get("return_status", ""))
            iterations += int(stats.get("iter_count", 0))
            ok = bool(stats.get("success", False)) or status == "Solved_To_Acceptable_Level"
            if ok or status == "Infeasible_Problem_Detected":
                break
        x = np.asarray(out["x"], dtype=float).ravel()
        m = self.m
        amps = x[:m]
        times = np.concatenate([[0.0], np.cumsum(x[m : 2 * m - 1])])
        try:
            shaper = Shaper.from_impulses(amps, times, tol=1e-9 * max(times[-1], 1e-9))
        except ValueError as exc:
            return PolishResult(None, False, iterations, math.nan, f"{status}: {exc}")
        return PolishResult(shaper, ok, iterations, float(out["f"]), status)
