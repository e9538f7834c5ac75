"""Benchmark: time-optimal rest-to-rest commands, shapedesign against a switch-time shooting.

Run by hand (no assertions)::

    python benchmarks/command_time_optimal.py
    python benchmarks/command_time_optimal.py --quick

Cases: the floating oscillator m1 = m2 = k = 1, |u| <= 1, distance 1, with 0, 1 and 2 robust
derivatives; a 2 m crane (acceleration input, |a| <= 1 m/s^2, 1 m). For each it prints the
final time and median wall time of

* ``shapedesign.command.time_optimal`` end to end (grid LP + bisection + IPOPT refinement +
  Radau verification), and its parts: the LP oracle (one HiGHS dual-simplex solve at the
  optimal grid size) against the same LP in HiGHS' interior-point method and in Clarabel;
* the baseline most scripts use: ``scipy.optimize.least_squares`` on the switch times of a
  bang-bang input whose switch count is *given* (3, 5, 7), from an evenly spaced guess over the
  rigid-body time, with the exact terminal conditions; it does not find the count itself and,
  from that guess, does not always converge.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.optimize import least_squares, linprog

from shapedesign.command import time_optimal
from shapedesign.command._lp import lift, terminal_conditions
from shapedesign.command._switching import terminal_state
from shapedesign.plants import Crane, TwoMass


def _median_time(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _baseline(plant, distance, u_max, r, n_switches, rigid_time):
    model = lift(plant, distance, r, 0.01)
    levels = u_max * (-1.0) ** np.arange(n_switches + 1)
    q = model.basis

    def residual(h):
        return q.T @ (terminal_state(model, levels, np.abs(h)) - model.target)

    guess = np.full(n_switches + 1, 1.5 * rigid_time / (n_switches + 1))
    sol = least_squares(residual, guess, xtol=1e-14, ftol=1e-14, gtol=1e-14)
    ok = np.abs(residual(sol.x)).max() < 1e-8
    return float(np.abs(sol.x).sum()) if ok else float("nan")


def _lp_backends(plant, distance, u_max, r, dt, n):
    model = lift(plant, distance, r, dt)
    _, _, a_eq, rhs, _ = terminal_conditions(model, dt, n)
    bounds = [(-u_max, u_max)] * n
    out = {}
    for method in ("highs-ds", "highs-ipm"):
        t, _ = _median_time(
            lambda m=method: linprog(np.zeros(n), A_eq=a_eq, b_eq=rhs, bounds=bounds, method=m),
            5,
        )
        out[method] = t
    try:
        import clarabel
        from scipy import sparse

        # Equalities (zero cone), then -u <= u_max and u <= u_max (nonnegative cone).
        a = sparse.csc_matrix(np.vstack([a_eq, np.eye(n), -np.eye(n)]))
        b = np.concatenate([rhs, np.full(2 * n, u_max)])
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.direct_solve_method = "qdldl"
        cones = [clarabel.ZeroConeT(a_eq.shape[0]), clarabel.NonnegativeConeT(2 * n)]

        def solve():
            return clarabel.DefaultSolver(
                sparse.csc_matrix((n, n)), np.zeros(n), a, b, cones, settings
            ).solve()

        out["clarabel"], _ = _median_time(solve, 5)
    except ImportError:  # pragma: no cover
        out["clarabel"] = float("nan")
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    repeats = 1 if args.quick else 3
    cases = [
        ("two-mass", TwoMass(1.0, 1.0, 1.0), 1.0, 1.0, 0, 3, 2 * np.sqrt(2.0)),
        ("two-mass robust", TwoMass(1.0, 1.0, 1.0), 1.0, 1.0, 1, 5, 2 * np.sqrt(2.0)),
        ("two-mass robust2", TwoMass(1.0, 1.0, 1.0), 1.0, 1.0, 2, 7, 2 * np.sqrt(2.0)),
        ("crane 2 m", Crane(2.0), 1.0, 1.0, 0, 3, 2.0),
    ]
    if args.quick:
        cases = cases[:2]
    print(
        f"{'case':18s} {'t_f (ours)':>11s} {'time':>8s} {'sw':>3s} | "
        f"{'t_f (lsq)':>11s} {'time':>8s} | LP oracle: highs-ds  highs-ipm  clarabel"
    )
    for name, plant, d, u, r, n_sw, rigid in cases:
        t_ours, res = _median_time(lambda p=plant, d=d, u=u, r=r: time_optimal(p, d, u, r), repeats)
        t_base, tf_base = _median_time(
            lambda p=plant, d=d, u=u, r=r, k=n_sw, g=rigid: _baseline(p, d, u, r, k, g), repeats
        )
        n = int(round(res.grid_final_time / res.sample_time))
        lp = _lp_backends(plant, d, u, r, res.sample_time, n)
        print(
            f"{name:18s} {res.final_time:11.6f} {t_ours:8.3f} {res.n_switches:3d} | "
            f"{tf_base:11.6f} {t_base:8.3f} | {1e3 * lp['highs-ds']:8.1f} ms "
            f"{1e3 * lp['highs-ipm']:8.1f} ms {1e3 * lp['clarabel']:8.1f} ms"
        )
    print("verification (Radau, piecewise between switches) ran inside every 'ours' time.")


if __name__ == "__main__":
    main()
