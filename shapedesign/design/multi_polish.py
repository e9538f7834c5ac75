"""Continuous polish of multi-input shapers: every input's amplitudes and times free.

Started from the merged grid optimum (which fixes each input's impulse count), IPOPT (Wächter &
Biegler 2006, through CasADi, Andersson et al. 2019) solves the problem of
:mod:`.multi_input` with the times as variables: each input's times are parametrised by their
non-negative gaps from ``t = 0``; the input that is longest on the grid sets the end
``T = t_{j*, last}`` from which every mode's vibration is measured, and every other input ends by
``T`` (so ``T`` is exactly the last impulse over all inputs, as the verifier measures it). The
kernel entries are those of :func:`shapedesign.sensitivity.vibration_kernels`, evaluated on
CasADi expressions of the times. Between solves the verifier's worst points join the constraint
points (the exchange loop), until the dense check passes.
"""

from __future__ import annotations

import numpy as np

from ..sensitivity import kernel_parts, mode_rates
from ..shaper import Shaper
from ..verify_multi import verify_inputs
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


def _objects(column):
    """A CasADi column as a numpy object array of its scalar entries (for the numpy kernel)."""
    return np.array([column[i] for i in range(column.shape[0])], dtype=object)


def _matrix(entries):
    """A numpy object array (rows x columns) of CasADi scalars as one SX matrix."""
    import casadi as ca

    return ca.blockcat([[ca.SX(e) for e in row] for row in entries])


class _Problem:
    """The NLP of one polish: variables, constraints and their bounds."""

    def __init__(self, mreq, start, objective, max_duration, unit):
        import casadi as ca

        req = mreq.req
        self.m = [s.n_impulses for s in start]
        self.unit = unit
        self.longest = int(np.argmax([s.duration for s in start]))
        minimax = objective == "min-vibration"
        amps = [ca.SX.sym(f"a{j}", mj) for j, mj in enumerate(self.m)]
        gaps = [ca.SX.sym(f"g{j}", mj - 1) for j, mj in enumerate(self.m)]
        zero = ca.SX.zeros(1, 1)
        times = [ca.vertcat(zero, ca.cumsum(g)) if g.shape[0] else zero for g in gaps]
        end = times[self.longest][-1]
        level = ca.SX.sym("v") if minimax else None
        end_obj = np.empty((), dtype=object)
        end_obj[()] = end
        g, lbg, ubg = [], [], []

        def kernel(j, f, z):
            rate, omega_d = mode_rates(np.asarray(f, float) * unit, np.asarray(z, float))
            c, s = kernel_parts(_objects(times[j]), rate, omega_d, end_obj)
            return _matrix(c), _matrix(s)

        sel = np.ones(req.frequency.size, bool) if minimax else req.hard
        if sel.any():
            f, z, w = req.frequency[sel], req.damping_ratio[sel], mreq.point_weights[sel]
            re = im = 0
            for j in range(len(self.m)):
                c, s = kernel(j, f, z)
                re = re + w[:, j] * ca.mtimes(c, amps[j])
                im = im + w[:, j] * ca.mtimes(s, amps[j])
            ratio = (re * re + im * im) / (req.scale[sel] ** 2)
            g.append(ratio - level if minimax else ratio)
            lbg.append(np.full(int(sel.sum()), -np.inf))
            ubg.append(np.full(int(sel.sum()), 0.0 if minimax else (1.0 - MARGIN) ** 2))
        for owner, (f0, z0, nd) in zip(mreq.zero_owner, req.zero_modes, strict=True):
            w = mreq.weights[owner]
            for k in range(nd + 1):
                re = im = 0
                for j in range(len(self.m)):
                    c, s = kernel(j, [f0], [z0])
                    scaled = amps[j] * (times[j] / end) ** k if k else amps[j]
                    re = re + w[j] * ca.mtimes(c, scaled)
                    im = im + w[j] * ca.mtimes(s, scaled)
                g += [re, im]
                lbg += [np.zeros(1), np.zeros(1)]
                ubg += [np.zeros(1), np.zeros(1)]
        ps = req.partial_sum_bounds or (-np.inf, np.inf)
        t_max = np.inf if max_duration is None else float(max_duration) / unit
        for j, mj in enumerate(self.m):
            g.append(ca.sum1(amps[j]))
            lbg.append(np.ones(1))
            ubg.append(np.ones(1))
            if mj > 1:
                g.append(ca.cumsum(amps[j])[: mj - 1])
                lbg.append(np.full(mj - 1, ps[0]))
                ubg.append(np.full(mj - 1, ps[1]))
                # Every input ends by T (the longest's end); the longest by max_duration.
                g.append(times[j][-1] - end if j != self.longest else end)
                lbg.append(np.array([-np.inf if j != self.longest else 0.0]))
                ubg.append(np.array([0.0 if j != self.longest else t_max]))
        x = ca.vertcat(*amps, *gaps, *([level] if minimax else []))
        self.nlp = {"x": x, "f": level if minimax else end, "g": ca.vertcat(*g)}
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.minimax = minimax
        self._bounds(req, start)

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
