"""From the LP's grid input to switch times, and their refinement with CasADi + IPOPT.

The grid solution of the time-optimal LP is saturated except at a few samples, where a switch
falls inside a sample. Each such sample is replaced by the switch time that keeps its area
(impulse), which gives the switching structure; IPOPT then moves the switch times off the grid
to the exact optimum: minimise the final time subject to the exact terminal conditions.
Stretches IPOPT leaves shorter than a sample (the spurious pulses of a grid optimum that
chatters) are folded away one at a time and the simpler structure re-solved, while that does
not lengthen the command.

With step amplitudes ``c_k = l_k - l_{k-1}`` at the switch times ``t_k`` the lifted terminal
state is ``x(T) = sum_k c_k W(T - t_k)``, ``W(tau) = int_0^tau e^{A s} B ds`` (the top-right block
of ``exp([[A, B], [0, 0]] tau)``), so one symbolic function ``W`` serves every switch. CasADi has
no general matrix exponential, so ``W`` is a Taylor series with scaling and squaring, exact to
rounding at the orders used; the result is re-checked with scipy's ``expm``.
"""

from __future__ import annotations

import numpy as np

from ..plants import zoh_matrices
from ._lp import LiftedModel

__all__ = ["extract_switches", "terminal_state", "refine_switches", "fold_stretch"]

_SAT = 1e-6  # a sample within this fraction of u_max of a level is saturated
#: IPOPT's budget for one switch-time solve, in iterations only (no CPU-time cap, so the
#: outcome is the same on a loaded machine). Started from the farthest move's structure a
#: solve takes 5-25 iterations (robust floating oscillators with 7-11 switches); a start with
#: spurious stretches, which the interior-point method removes by driving their durations to
#: the bound ``h >= 0``, took 50-200.
MAX_ITERATIONS = 400


def _nearest(value, levels):
    return levels[int(np.argmin(np.abs(levels - value)))]


def extract_switches(u, dt, u_max, allow_coast=False):
    """Levels and durations of a piecewise-constant input read off the LP's grid samples.

    Parameters
    ----------
    u : ndarray, shape (N,)
        Grid input.
    dt : float
        Sample time.
    u_max : float
    allow_coast : bool
        Include the level 0 (bang-off-bang inputs of fuel-limited problems).

    Returns
    -------
    levels, durations : ndarray, shape (m,)
        Consecutive levels differ; durations are positive and sum to about ``N dt``.
    """
    levels_set = np.array([-u_max, 0.0, u_max] if allow_coast else [-u_max, u_max])
    segments: list[list[float]] = []  # [level, duration]
    gap_area, gap_width = 0.0, 0.0

    def close_gap(next_level):
        nonlocal gap_area, gap_width
        if gap_width == 0.0:
            return
        prev = segments[-1][0] if segments else None
        if prev is None or next_level is None:
            # Leading or trailing partial samples: one saturated stretch of the same impulse.
            level = _nearest(np.sign(gap_area) * u_max, levels_set)
            if level != 0 and abs(gap_area) > 1e-12 * u_max * dt:
                segments.append([level, gap_area / level])
        elif prev != next_level:
            # Split the gap so that prev * a + next * (w - a) equals its area.
            a = (gap_area - next_level * gap_width) / (prev - next_level)
            a = float(np.clip(a, 0.0, gap_width))
            segments[-1][1] += a
            segments.append([next_level, gap_width - a])
        else:
            # A blip inside a run: a short excursion to the nearest other level.
            excess = gap_area - prev * gap_width
            others = levels_set[levels_set != prev]
            other = others[np.argmin(np.abs(others - (prev + np.sign(excess) * u_max)))]
            width = excess / (other - prev)
            if width > 1e-12 * dt:
                width = min(width, gap_width)
                segments[-1][1] += (gap_width - width) / 2
                segments.append([other, width])
                segments.append([prev, (gap_width - width) / 2])
            else:
                segments[-1][1] += gap_width
        gap_area, gap_width = 0.0, 0.0

    for value in np.asarray(u, dtype=float):
        level = _nearest(value, levels_set)
        if abs(value - level) <= _SAT * u_max:
            close_gap(level)
            if segments and segments[-1][0] == level:
                segments[-1][1] += dt
            else:
                segments.append([level, dt])
        else:
            gap_area += value * dt
            gap_width += dt
    close_gap(None)
    # Merge equal neighbours, drop empty stretches and leading or trailing coasts.
    merged: list[list[float]] = []
    for level, width in segments:
        if width <= 0:
            continue
        if merged and merged[-1][0] == level:
            merged[-1][1] += width
        else:
            merged.append([level, width])
    while merged and merged[0][0] == 0.0:
        merged.pop(0)
    while merged and merged[-1][0] == 0.0:
        merged.pop()
    if not merged:
        return np.zeros(0), np.zeros(0)
    arr = np.array(merged)
    return arr[:, 0], arr[:, 1]


def terminal_state(model: LiftedModel, levels, durations) -> np.ndarray:
    """Exact lifted state after the piecewise-constant input (scipy ``expm`` per segment)."""
    x = model.x0.copy()
    for level, h in zip(levels, durations, strict=True):
        phi, gamma = zoh_matrices(model.A, model.B, float(h))
        x = phi @ x + gamma[:, 0] * level
    return x


def _taylor_w(ca, aug_np, tau_max, order=18):
    """CasADi function ``tau -> W(tau)``: Taylor series of ``exp(aug tau)`` with squaring."""
    size = aug_np.shape[0]
    norm = float(np.abs(aug_np).sum(axis=0).max()) * tau_max
    squarings = max(0, int(np.ceil(np.log2(max(norm, 1e-300) / 0.25))))
    tau = ca.SX.sym("tau")
    x = ca.DM(aug_np) * (tau / 2**squarings)
    eye = ca.DM.eye(size)
    e = eye
    for k in range(order, 0, -1):  # Horner: I + X (I + X/2 (I + X/3 (...)))
        e = eye + ca.mtimes(x, e) / k
    for _ in range(squarings):
        e = ca.mtimes(e, e)
    n = size - 1
    return ca.Function("W", [tau], [e[:n, n]])


def refine_switches(
    model: LiftedModel,
    levels,
    durations,
    row_scale,
    fuel_bound=None,
    tolerance=1e-8,
    short=0.0,
):
    """Move the switch times to the exact minimum-time solution (CasADi + IPOPT).

    Parameters
    ----------
    model : LiftedModel
    levels, durations : ndarray, shape (m,)
        Switching structure and starting durations (from :func:`extract_switches`).
    row_scale : ndarray, shape (rank,)
        Scale of each terminal condition (the LP's row scaling).
    fuel_bound : float, optional
        ``sum |level_i| duration_i <= fuel_bound``.
    tolerance : float
        Largest accepted scaled terminal residual, checked with scipy's ``expm``.
    short : float
        Interior stretches the refinement leaves shorter than this (s; the grid's sample
        time) are tried without (:func:`_without_short_stretches`); 0 keeps the structure.

    Returns
    -------
    solution : tuple of ndarray (levels, durations), or None
        ``None`` when IPOPT fails or the exact residual is above ``tolerance``.
    message : str
    """
    import casadi as ca

    levels = np.asarray(levels, dtype=float)
    h0 = np.asarray(durations, dtype=float)
    size = model.A.shape[0]
    aug = np.zeros((size + 1, size + 1))
    aug[:size, :size] = model.A
    aug[:size, size] = model.B[:, 0]
    w = _taylor_w(ca, aug, tau_max=2.0 * h0.sum())
    # Rows in units of the input level: the LP's row scale is per unit of input, so with a
    # large u_max the terms of x(T) are u_max times larger than the residual IPOPT must reach.
    q = model.basis / (row_scale[None, :] * np.abs(levels).max())

    def solve(lv, hv):
        return _refine_structure(ca, w, q, model, lv, hv, fuel_bound, tolerance)

    found = solve(levels, h0)
    best, _, message = _without_short_stretches(solve, found, short, q.shape[1], tolerance)
    return best, message


def _refine_structure(ca, w, q, model, levels, h0, fuel_bound, tolerance):
    """IPOPT from one switching structure: ``(best, point, message)``.

    ``best`` is the refined ``(levels, durations)`` that meets the terminal conditions to
    ``tolerance`` (or ``None``), ``point`` the last structure IPOPT reached (or ``None``).
    """
    best, point, message = None, None, "switch-time refinement failed"
    # IPOPT keeps unneeded stretches at a sliver above zero; drop them (a stretch shorter than
    # 1e-6 of the move) and re-solve with the simpler structure until it stops changing.
    for _ in range(4):
        h_opt, message = _solve_durations(ca, w, q, model.target, levels, h0, fuel_bound)
        if h_opt is None:
            break
        point = _collapse(levels, h_opt, 1e-6 * h_opt.sum())
        if point[0].size < q.shape[1]:
            # Too few stretches left for the terminal conditions: the slivers are the tiny
            # pulses of a nearly degenerate optimum; keep them.
            point = _collapse(levels, h_opt, 0.0)
        residual = q.T @ (terminal_state(model, *point) - model.target)
        if np.all(np.abs(residual) <= tolerance):
            best, best_message = point, message
        if point[0].size == levels.size:
            break
        levels, h0 = point
    if best is None:
        if h_opt is not None:
            message = (
                f"refined switch times miss the terminal conditions by {np.abs(residual).max():.3g}"
            )
        return None, point, message
    return best, point, best_message


def _without_short_stretches(solve, found, short, fewest, tolerance, solves=6):
    """Fold away the short stretches IPOPT leaves of a chattering start, while that does not
    lengthen the command; ``(best, point, message)`` as :func:`_refine_structure` returns.

    A grid optimum that chatters starts IPOPT with spurious pulses. Where the terminal
    conditions hardly depend on them (a floating oscillator whose rigid-body move lasts nearly
    a whole number of periods), IPOPT shrinks them to a fraction of a sample but stops at an
    acceptable level before removing them, with extra switches and a residual near the
    tolerance. Each interior stretch shorter than ``short`` is folded into its neighbours
    (:func:`fold_stretch`), shortest first, and the simpler structure re-solved; it replaces
    the refined command when it meets the terminal conditions in no more time (to
    ``tolerance``, relative) -- the minimum-time command is unique -- or when nothing met them
    so far. A structure of fewer than ``fewest`` stretches (the number of terminal conditions)
    is not tried. Stops when no fold helps or after ``solves`` IPOPT solves.
    """
    best, point, message = found
    folded_away = 0
    while solves > 0 and (start := best or point) is not None:
        lv, hv = start
        interior = np.arange(1, lv.size - 1)
        candidates = interior[hv[interior] < short]
        for k in candidates[np.argsort(hv[candidates], kind="stable")][:solves]:
            folded = fold_stretch(lv, hv, k)
            if folded[0].size < fewest:
                continue
            solves -= 1
            best2, point2, message2 = solve(*folded)
            if best is None and (best2 is not None or point2 is not None):
                break
            if best2 is not None and best2[1].sum() <= best[1].sum() * (1 + tolerance):
                break
        else:
            break
        best, point, message = best2, point2, message2
        folded_away += 1
    if folded_away:
        message = f"{message}; short stretches folded away: {folded_away}"
    return best, point, message


def fold_stretch(levels, durations, k):
    """Remove stretch ``k``; its neighbours share its time (and merge when their levels
    agree).

    Parameters
    ----------
    levels, durations : ndarray, shape (m,)
        Switching structure (input levels) and stretch durations (s).
    k : int
        Interior stretch to remove, ``0 < k < m - 1``.

    Returns
    -------
    levels, durations : ndarray, shape (m - 1,) or (m - 2,)
        The same final time, one switch or two fewer.
    """
    h = np.array(durations, dtype=float)
    h[k - 1] += h[k] / 2
    h[k + 1] += h[k] / 2
    h[k] = 0.0
    return _collapse(levels, h, 0.0)


def _collapse(levels, durations, shortest):
    """Drop stretches shorter than ``shortest`` and merge neighbours with equal levels."""
    lv, hv = [], []
    for level, width in zip(levels, durations, strict=True):
        if width <= shortest:
            continue
        if lv and lv[-1] == level:
            hv[-1] += width
        else:
            lv.append(level)
            hv.append(width)
    return np.array(lv), np.array(hv)


def _solve_durations(ca, w, q, target, levels, h0, fuel_bound):
    """IPOPT: minimise the final time over the stretch durations; ``(h, message)``."""
    m = levels.size
    steps = np.diff(np.concatenate([[0.0], levels]))
    opti = ca.Opti()
    h = opti.variable(m)
    total = ca.sum1(h)
    x_end = 0
    elapsed = 0
    for k in range(m):
        x_end = x_end + steps[k] * w(total - elapsed)
        elapsed = elapsed + h[k]
    opti.minimize(total)
    opti.subject_to(ca.mtimes(ca.DM(q.T), x_end - ca.DM(target)) == 0)
    opti.subject_to(h >= 0)
    if fuel_bound is not None:
        opti.subject_to(ca.dot(ca.DM(np.abs(levels)), h) <= fuel_bound)
    opti.set_initial(h, h0)
    opti.solver(
        "ipopt",
        {"ipopt.sb": "yes", "ipopt.print_level": 0, "print_time": 0},
        {
            "tol": 1e-12,
            "constr_viol_tol": 1e-12,
            "max_iter": MAX_ITERATIONS,
        },
    )
    try:
        sol = opti.solve()
    except RuntimeError:
        status = opti.stats().get("return_status", "unknown")
        return None, f"switch-time refinement failed (IPOPT: {status})"
    h_opt = np.maximum(np.asarray(sol.value(h), dtype=float).ravel(), 0.0)
    return h_opt, "IPOPT: " + str(sol.stats().get("return_status", "solved"))
