"""Continuous polish of multi-input shapers: every input's amplitudes and times free.

Started from the merged grid optimum (which fixes each input's impulse count), IPOPT (Wächter &
Biegler 2006, through CasADi, Andersson et al. 2019) solves the problem of
:mod:`.multi_input` with the times as variables: each input's times are parametrised by their
non-negative gaps from ``t = 0``; the input that is longest on the grid sets the end
``T = t_{j*, last}`` from which every mode's vibration is measured, and every other input ends by
``T`` (so ``T`` is exactly the last impulse over all inputs, as the verifier measures it). The
kernel is that of :mod:`shapedesign.sensitivity` (:func:`~shapedesign.sensitivity.moment_parts`
over :func:`~shapedesign.sensitivity.casadi_maths`), built on CasADi MX expressions of the
times. Between solves the verifier's worst points join the constraint points (the exchange
loop), until the dense check passes.
"""

from __future__ import annotations

import numpy as np

from ..sensitivity import casadi_maths, mode_rates, moment_parts
from ..shaper import Shaper
from ..verify.multi import verify_inputs
from .formulation import MARGIN
from .polish import IPOPT_OPTIONS

__all__ = ["polish_inputs"]

# IPOPT settings tried in turn (as the single-input polish: a small initial barrier first, the
# start being close to optimal with many constraints nearly active), each with the weight of a
# proximal term ``w ||x - x0||^2``. An input that does not set the end ``T`` is free within its
# constraints: the objective has flat directions there, and IPOPT can wander along them; the
# proximal term makes them curved (and moves ``T`` by about ``w`` relative at most).
_ATTEMPTS = (
    ({"mu_init": 1e-5, "max_iter": 120}, 0.0),
    ({"mu_init": 1e-5, "max_iter": 300}, 1e-3),
    ({"mu_init": 1e-3, "mu_strategy": "adaptive", "max_iter": 300}, 1e-3),
)
_LAST_FLOOR = 1e-3


class _Problem:
    """The NLP of one polish: variables, constraints and their bounds.

    Built from CasADi MX symbols, one per input's amplitudes and gaps: each kernel line of
    :mod:`shapedesign.sensitivity` is then one matrix node, so the graph (and IPOPT's
    derivatives of it) stays of constant size in the points and impulses. Element-wise SX took
    longer to build than IPOPT took to solve (gantry, 3 + 3 impulses, 171 points: 0.2 s of
    expressions and 0.2 s of ``nlpsol`` for 0.02 s of iterations; MX: 0.01 s and 0.02 s, the
    iterations as fast).
    """

    def __init__(self, mreq, start, objective, max_duration, unit):
        import casadi as ca

        self.m = [s.n_impulses for s in start]
        self.unit = unit
        self.longest = int(np.argmax([s.duration for s in start]))
        self.minimax = minimax = objective == "min-vibration"
        self.amps = [ca.MX.sym(f"a{j}", mj) for j, mj in enumerate(self.m)]
        gaps = [ca.MX.sym(f"g{j}", mj - 1) for j, mj in enumerate(self.m)]
        self.times = [
            ca.vertcat(0, ca.cumsum(g)) if mj > 1 else ca.MX(ca.DM.zeros(1, 1))
            for g, mj in zip(gaps, self.m, strict=True)
        ]
        self.end = self.times[self.longest][self.m[self.longest] - 1]
        self.level = ca.MX.sym("v") if minimax else None
        rows = self._band_rows(mreq) + self._zero_rows(mreq) + self._input_rows(mreq, max_duration)
        x = ca.vertcat(*self.amps, *gaps, *([self.level] if minimax else []))
        g = ca.vertcat(*[expr for expr, _, _ in rows])
        self.nlp = {"x": x, "f": self.level if minimax else self.end, "g": g}
        self.lbg = np.concatenate([np.full(expr.shape[0], lo) for expr, lo, _ in rows])
        self.ubg = np.concatenate([np.full(expr.shape[0], hi) for expr, _, hi in rows])
        self._bounds(mreq.req, start)

    def _moments(self, frequency, damping_ratio, derivatives, weights):
        """``[(re, im)]``, k = 0..derivatives, of the inputs' weighted moments at mode points.

        ``sum_j w_j sum_i A_ji (t_ji / T)^k c_ji`` (and ``s``) with the kernel of
        :func:`shapedesign.sensitivity.moment_parts` measured from the end ``T``; ``k = 0`` is
        the complex amplitude whose modulus is the multi-input ``V``. ``weights`` has the
        inputs along its last axis (one row per point, or one row for a single mode).
        """
        import casadi as ca

        maths = casadi_maths()
        f = np.asarray(frequency, float) * self.unit
        rate, omega_d = (ca.DM(r) for r in mode_rates(f, np.asarray(damping_ratio, float)))
        totals = [(0, 0)] * (derivatives + 1)
        for j, (a, t) in enumerate(zip(self.amps, self.times, strict=True)):
            w = np.asarray(weights, float)[..., j]
            parts = moment_parts(a, t, rate, omega_d, self.end, derivatives, maths)
            totals = [
                (re + w * c, im + w * s) for (re, im), (c, s) in zip(totals, parts, strict=True)
            ]
        return totals

    def _band_rows(self, mreq):
        """``(V / scale)^2`` at the band points, each below the limit (or the level ``v``)."""
        req = mreq.req
        sel = np.ones(req.frequency.size, bool) if self.minimax else req.hard
        if not sel.any():
            return []
        w = mreq.point_weights[sel]
        [(re, im)] = self._moments(req.frequency[sel], req.damping_ratio[sel], 0, w)
        ratio = (re * re + im * im) / (req.scale[sel] ** 2)
        if self.minimax:
            return [(ratio - self.level, -np.inf, 0.0)]
        return [(ratio, -np.inf, (1.0 - MARGIN) ** 2)]

    def _zero_rows(self, mreq):
        """The zero-vibration moments (real, imaginary) of every order, each equal to 0."""
        rows = []
        for owner, (f0, z0, nd) in zip(mreq.zero_owner, mreq.req.zero_modes, strict=True):
            for re, im in self._moments([f0], [z0], nd, mreq.weights[owner]):
                rows += [(re, 0.0, 0.0), (im, 0.0, 0.0)]
        return rows

    def _input_rows(self, mreq, max_duration):
        """Each input's unity gain, partial sums and end (by ``T``; ``T`` by the maximum)."""
        import casadi as ca

        ps = mreq.req.partial_sum_bounds or (-np.inf, np.inf)
        t_max = np.inf if max_duration is None else float(max_duration) / self.unit
        rows = []
        for j, (a, t, mj) in enumerate(zip(self.amps, self.times, self.m, strict=True)):
            rows.append((ca.sum1(a), 1.0, 1.0))
            if mj > 1:
                rows.append((ca.cumsum(a)[: mj - 1], ps[0], ps[1]))
                if j == self.longest:
                    rows.append((self.end, 0.0, t_max))
                else:
                    rows.append((t[mj - 1] - self.end, -np.inf, 0.0))
        return rows

    def _bounds(self, req, start):
        a_lo, a_hi = req.amplitude_bounds
        lbx, ubx, x0 = [], [], []
        for j, s in enumerate(start):
            for i, a in enumerate(s.amplitudes):
                lo, hi = a_lo, a_hi
                if a > 0 or (a == 0 and req.positive):
                    lo = max(a_lo, 0.0)
                elif a < 0:
                    hi = min(a_hi, 0.0)
                if j == self.longest and i == s.n_impulses - 1 and req.positive:
                    lo = max(lo, _LAST_FLOOR * a_hi)
                if i == 0 and a == 0.0:
                    # A delayed start (:func:`.multi_input.input_shapers`): the empty impulse at
                    # 0 stays empty, so the first gap is the input's delay, not a free variable
                    # of a zero impulse (which leaves IPOPT a singular direction).
                    lo = hi = 0.0
                lbx.append(lo)
                ubx.append(hi)
                x0.append(a)
        for s in start:
            gaps = np.diff(s.times) / self.unit
            lbx += [0.0] * gaps.size
            ubx += [np.inf] * gaps.size
            x0 += list(gaps)
        if self.minimax:
            lbx.append(0.0)
            ubx.append(np.inf)
            x0.append(1.0)
        self.lbx, self.ubx = np.array(lbx), np.array(ubx)
        self.x0 = np.clip(np.array(x0, dtype=float), self.lbx, self.ubx)

    def solve(self):
        """Run IPOPT; ``(list of Shaper or None, iterations)``."""
        import casadi as ca

        iterations, ok, out = 0, False, None
        for attempt, weight in _ATTEMPTS:
            opts = dict(IPOPT_OPTIONS)
            opts.update({f"ipopt.{k}": v for k, v in attempt.items()})
            nlp = dict(self.nlp)
            if weight:
                nlp["f"] = nlp["f"] + weight * ca.sumsqr(nlp["x"] - ca.DM(self.x0))
            solver = ca.nlpsol("multi_polish", "ipopt", nlp, opts)
            out = solver(x0=self.x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
            stats = solver.stats()
            iterations += int(stats.get("iter_count", 0))
            status = str(stats.get("return_status", ""))
            ok = bool(stats.get("success", False)) or status == "Solved_To_Acceptable_Level"
            if ok or status == "Infeasible_Problem_Detected":
                break
        if not ok:
            return None, iterations
        return self._shapers(np.asarray(out["x"], dtype=float).ravel()), iterations

    def _shapers(self, x):
        out, pos, gap_pos = [], 0, sum(self.m)
        for mj in self.m:
            a = x[pos : pos + mj]
            t = np.r_[0.0, np.cumsum(x[gap_pos : gap_pos + mj - 1])] * self.unit
            out.append(_input_shaper(a, t))
            pos, gap_pos = pos + mj, gap_pos + mj - 1
        return out


def _input_shaper(amplitudes, times) -> Shaper:
    """A shaper from polished impulses: coincident times merged, round-off impulses dropped.

    The impulse at ``t = 0`` stays even when its amplitude is zero: it anchors a delayed start.
    """
    a, t = np.asarray(amplitudes, float), np.asarray(times, float)
    span = max(float(t[-1]), 1e-300)
    merged_a, merged_t = [a[0]], [t[0]]
    for ai, ti in zip(a[1:], t[1:], strict=True):
        if ti - merged_t[-1] <= 1e-9 * span:
            merged_a[-1] += ai
        else:
            merged_a.append(ai)
            merged_t.append(ti)
    a, t = np.array(merged_a), np.array(merged_t)
    keep = np.abs(a) > 1e-9 * np.abs(a).max()
    keep[0] = True
    total = a.sum()
    a = np.where(keep, a, 0.0)
    a[np.argmax(np.abs(a))] += total - a.sum()
    return Shaper(a[keep], t[keep])


def snap_times(shapers, tolerance: float = 1e-9):
    """Make impulse times that agree across inputs to ``tolerance x T`` exactly equal.

    Polished inputs that share an impulse time (e.g. identical shapers on two drives) come out
    of IPOPT a few 1e-12 s apart; one value (the first input's) keeps the commands in step.
    """
    span = max(s.duration for s in shapers)
    if span <= 0:
        return list(shapers)
    known: list[float] = []
    out = []
    for s in shapers:
        times = s.times.copy()
        for i, t in enumerate(times):
            near = [k for k in known if abs(k - t) <= tolerance * span]
            if near:
                times[i] = near[0]
            else:
                known.append(float(t))
        out.append(Shaper(s.amplitudes, times) if np.all(np.diff(times) > 0) else s)
    return out


def _violations(report):
    return [
        (p.mode_index, p.frequency, p.damping_ratio)
        for p in report.worst_points
        if p.tolerance is not None and p.vibration > p.tolerance * (1.0 - 1e-7)
    ]


def polish_inputs(ctx, mreq, start, rounds: int):
    """Polish ``start`` (one shaper per input) and exchange until the dense check passes.

    Parameters
    ----------
    ctx
        Has ``spec``, ``objective``, ``max_duration`` and the counters ``polish_rounds``,
        ``polish_iterations``, ``exchange_points``.
    mreq : MultiRequirements
    start : list of Shaper
        The merged grid shapers (their impulse counts are kept).
    rounds : int
        Polish solves allowed.

    Returns
    -------
    list of Shaper or None
        Verified shapers (the simulation is left to the final verification), or ``None`` when
        no polish verified within ``rounds``.
    """
    longest = max(s.duration for s in start)
    unit = longest if longest > 0 else 1.0 / max(mreq.req.frequency.max(initial=1.0), 1.0)
    current = start
    for _ in range(rounds):
        problem = _Problem(mreq, current, ctx.objective, ctx.max_duration, unit)
        shapers, iterations = problem.solve()
        ctx.polish_rounds += 1
        ctx.polish_iterations += iterations
        if shapers is None:
            return None
        snapped = snap_times(shapers)
        if verify_inputs(snapped, ctx.spec, simulate=False).passed:
            return snapped
        report = verify_inputs(shapers, ctx.spec, simulate=False)
        if report.passed:
            return shapers
        points = _violations(report)
        if not points or any(s.n_impulses != len(c) for s, c in zip(shapers, current, strict=True)):
            return None
        ctx.exchange_points += len(points)
        mreq = mreq.with_points(points)
        current = shapers
    return None
