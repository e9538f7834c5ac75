"""Column generation on a long grid: solve over a few slots, price the rest, add what pays.

A time-optimal grid optimum is sparse: a handful of impulses among thousands of slots (a
0.2 Hz crane mode on a 1 ms controller grid: 6 of 5000). So the grid program is solved over a
subset of slots (a *restricted master*: a coarse uniform subset plus windows around the
impulses of the previous solve), and the slots left out are *priced* with the master's duals
(Dantzig-Wolfe / Gilmore-Gomory column generation; for cone programs e.g. Ben Amor, Desrosiers
& Frangioni 2009). With non-negative amplitudes a slot held at zero is optimal for the whole
grid when its reduced cost

    r_j = q_j + sum_i A_ij z_i          (Clarabel's KKT: P x + q + A' z = 0, z in K*)

is non-negative; the slots with negative ``r_j`` (the bottoms of its dips, with their
neighbours) join the master, which is solved again until none is left. The last master's
optimum is then the full grid's, at a fraction of its size: the kernel block of a solve grows
with the slots it holds, not with the grid.

Applies to non-negative amplitudes without binding partial sums (``minimax`` and ``sparse``
programs, backends that return duals); other programs are solved whole.
"""

from __future__ import annotations

import math

import numpy as np

from ..sensitivity import vibration_kernels
from .formulation import MARGIN, build_program, partial_sum_sides, zero_vibration_rows

__all__ = ["columns_apply", "generate_columns", "COLUMN_THRESHOLD", "BLOCK"]

#: Grids with more slots than this are solved by column generation.
COLUMN_THRESHOLD = 400
#: Slots priced at a time (the kernels of a block: ``K x BLOCK`` numbers).
BLOCK = 8192
# Slots of the initial uniform subset, and most dips joined per round.
_UNIFORM = 120
_DIPS_PER_ROUND = 40
_ROUNDS = 40
# Half-width (slots) of the window around each hinted impulse; pricing adds what it misses.
_WINDOW = 8


def columns_apply(req, n_steps, kind) -> bool:
    """Whether a solve of this program is done by column generation."""
    return (
        n_steps + 1 > COLUMN_THRESHOLD
        and kind in ("minimax", "sparse")
        and req.positive
        and partial_sum_sides(req) == (False, False)
    )


def _initial(n_a, hint, dt, allowed):
    """Uniform slots, the grid's ends, and windows around the hinted impulse times."""
    cols = np.zeros(n_a, dtype=bool)
    cols[:: max(1, n_a // _UNIFORM)] = True
    cols[[0, n_a - 1]] = True
    if hint is not None:
        relative, hint_dt = hint
        half = min(max(2, int(math.ceil(hint_dt / dt))), _WINDOW)
        centres = np.round(np.asarray(relative) * (n_a - 1)).astype(int)
        for c in centres:
            cols[max(0, c - half) : c + half + 1] = True
    return cols & allowed


def _reduced_costs(req, n_steps, dt, kind, z, with_q):
    """``r = [q] + A' z`` over every slot of the grid, computed in blocks of slots.

    The full kernels would be ``K x (N + 1)`` numbers each for ``c`` and ``s`` (gigabytes on a
    long fine grid); a block of :data:`BLOCK` slots at a time keeps the memory at ``O(N)``.
    """
    n_a = int(n_steps) + 1
    t_end = n_steps * dt
    sel = np.ones(req.frequency.size, dtype=bool) if kind == "minimax" else req.hard
    f, zeta = req.frequency[sel], req.damping_ratio[sel]
    n_eq = 1 + sum(2 * (nd + 1) for _, _, nd in req.zero_modes)
    y = z[:n_eq]
    soc = z[z.size - 3 * f.size :].reshape(-1, 3)
    r = np.empty(n_a)
    for lo in range(0, n_a, BLOCK):
        times = np.arange(lo, min(n_a, lo + BLOCK)) * dt
        part = np.full(times.size, y[0])  # the DC-gain row
        row = 1
        for f0, z0, nd in req.zero_modes:
            rows = zero_vibration_rows(times, f0, z0, nd, t_end)
            part += y[row : row + rows.shape[0]] @ rows
            row += rows.shape[0]
        if f.size:
            c, s = vibration_kernels(times, f, zeta, t_end)
            part -= soc[:, 1] @ c + soc[:, 2] @ s
        if with_q and kind == "sparse" and t_end > 0:
            part += times / t_end
        r[lo : lo + times.size] = part
    return r


def _dips(r, violated, limit):
    """Slots at the bottoms of the negative reduced-cost dips, with their neighbours."""
    n = r.size
    left = np.r_[np.inf, r[:-1]]
    right = np.r_[r[1:], np.inf]
    bottoms = np.flatnonzero(violated & (r <= left) & (r <= right))
    if bottoms.size == 0:
        bottoms = np.flatnonzero(violated)
    bottoms = bottoms[np.argsort(r[bottoms])[:limit]]
    add = np.zeros(n, dtype=bool)
    for offset in (-1, 0, 1):
        add[np.clip(bottoms + offset, 0, n - 1)] = True
    return add & violated | np.isin(np.arange(n), bottoms)


def generate_columns(solver, req, n_steps, dt, kind, last_sign, zero_mask, exact=True):
    """Solve the grid program by column generation; a ``GridSolution``, or ``None`` to fall back.

    ``solver`` is the :class:`~shapedesign.design.search.GridSolver` (it runs the backend,
    counts the work and keeps the hint: the relative impulse times of its last solve). With
    ``exact=False`` a master that is already feasible (``v* <= 1``) is returned at once: a
    bisection only needs to know that the length is feasible, and the master's shaper proves
    it. ``None`` when the backend gives no duals or the rounds run out (the caller then solves
    the whole grid).
    """
    n_a = int(n_steps) + 1
    allowed = np.ones(n_a, dtype=bool)
    if zero_mask is not None:
        allowed &= ~np.asarray(zero_mask, dtype=bool)
    cols = _initial(n_a, solver.hint, dt, allowed)
    stride = max(1, n_a // _UNIFORM)
    sol = None
    for _ in range(_ROUNDS):
        idx = np.flatnonzero(cols)
        program = build_program(req, n_steps, dt, kind, last_sign, zero_mask, columns=idx)
        sol, raw = solver._run(program, n_steps, dt, idx)
        if sol.status not in ("optimal", "infeasible") or idx.size == allowed.sum():
            return sol
        if raw.dual is None:
            if sol.status == "optimal":
                return None
            # No certificate to price with: a denser uniform subset.
            stride = max(1, stride // 4)
            cols |= allowed & (np.arange(n_a) % stride == 0)
            continue
        if not exact and kind == "minimax" and sol.level <= 1.0 - MARGIN:
            break
        z = raw.dual
        r = _reduced_costs(req, n_steps, dt, kind, z, sol.status == "optimal")
        # Optimal master: a slot with r_j < 0 would lower the objective. Infeasible master
        # (Farkas pricing): z certifies infeasibility for every slot with r_j >= 0, so only
        # those with r_j < 0 can make the program feasible; none left proves it infeasible.
        violated = (r < -1e-8 * (1.0 + float(np.abs(z).max()))) & allowed & ~cols
        if not violated.any():
            break
        cols |= _dips(r, violated, _DIPS_PER_ROUND)
    else:
        return None  # not converged within the rounds: the caller solves the whole grid
    if sol.status == "optimal":
        a = sol.amplitudes
        keep = np.flatnonzero(np.abs(a) > 1e-6 * np.abs(a).max())
        solver.hint = (keep / max(n_a - 1, 1), dt)
    return sol
