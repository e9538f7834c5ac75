"""Benchmark: time-optimal rest-to-rest commands, shapedesign against a switch-time shooting,
and issue 24's robust two-mass campaign beside a baseline checkout in the same run.

Run by hand (no assertions)::

    git worktree add --detach /tmp/base 01da9b4        # the baseline, e.g. the previous main
    python benchmarks/command_time_optimal.py --baseline /tmp/base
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

Campaign (issue 24): four two-mass plants with 2-3 robust derivatives (one under a fuel
bound), each solved in a fresh child process (``PYTHONPATH`` the checkout; a warm-up command
first, so imports are not timed) by this checkout and, with ``--baseline``, by the baseline's;
it prints each one's wall and CPU seconds, final time, whether the switch times were refined,
and the ratio of the times. The machine is shared, so compare the two columns of one run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, linprog

from shapedesign.command import time_optimal
from shapedesign.command._lp import lift, terminal_conditions
from shapedesign.command._switching import terminal_state
from shapedesign.plants import Crane, TwoMass

ROOT = Path(__file__).resolve().parent.parent

#: Issue 24's campaign: (m1, m2, k, c), distance, u_max, robust_derivatives, fuel_bound; all
#: with verify_tolerance 1e-6.
CAMPAIGN = [
    ((3.931, 2.696, 57.7017, 0.0), 0.9119, 2.63, 2, None),
    ((4.502, 4.963, 492.821, 1.164), 0.9658, 245.0, 3, None),
    ((2.143, 1.068, 181.278, 0.1474), 1.142, 12.77, 3, None),
    ((0.9926, 2.229, 102.231, 0.6093), 0.8384, 11.07, 2, 6.574),
]

# The child: one campaign case with the library on PYTHONPATH, one JSON line back.
_CHILD = """
import json, sys, time
import shapedesign
from shapedesign.command import time_optimal
from shapedesign.plants import TwoMass
params, distance, u_max, r, fuel = json.loads(sys.argv[1])
time_optimal(TwoMass(1.0, 1.0, 1.0), 1.0, 1.0)  # warm-up: imports and first use
wall, cpu = time.perf_counter(), time.process_time()
res = time_optimal(TwoMass(*params), distance, u_max, robust_derivatives=r, fuel_bound=fuel,
                   verify_tolerance=1e-6)
print(json.dumps({"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu,
                  "status": str(res.status.value), "success": bool(res.success),
                  "final_time": float(res.final_time), "refined": bool(res.refined),
                  "switches": int(res.n_switches), "library": shapedesign.__file__,
                  "message": res.message}))
"""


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


def _campaign_child(case, tree, timeout):
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1")
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _CHILD, json.dumps(case)],
            capture_output=True,
            text=True,
            env=env,
            timeout=timeout,
            cwd=tree,  # python -c puts the working directory first on sys.path
        )
    except subprocess.TimeoutExpired:
        return {"status": f"timeout {timeout:g} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        tail = (proc.stderr or "").strip().splitlines()[-1:] or [f"exit {proc.returncode}"]
        return {"status": "crash: " + tail[0][:60]}
    return json.loads(lines[-1])


def _show(out):
    if "wall" not in out:
        return f"{out['status']:>38s}"
    if out["status"] != "optimal" or not out["success"]:
        return f"{out['wall']:7.2f} {out['cpu']:7.2f} {out['status']:>22s}"
    how = "refined" if out["refined"] else "grid"
    return (
        f"{out['wall']:7.2f} {out['cpu']:7.2f} {out['final_time']:10.6f} {how:>7s} "
        f"{out['switches']:3d}"
    )


def campaign(baseline, timeout):
    """Issue 24's four robust two-mass cases, this checkout beside ``baseline`` (or alone)."""
    head = f"{'wall s':>7s} {'cpu s':>7s} {'t_f (s)':>10s} {'':>7s} {'sw':>3s}"
    where = f"this checkout ({ROOT})" + (f" | baseline ({baseline}), cpu ratio" if baseline else "")
    print(f"\ncampaign (issue 24): {where}")
    print(f"{'':20s} {head}" + (f" | {head} |" if baseline else ""))
    for i, case in enumerate(CAMPAIGN):
        new = _campaign_child(case, ROOT, timeout)
        label = f"case {i} (r = {case[3]}{', fuel' if case[4] else ''})"
        line = f"{label:20s} {_show(new)}"
        assert new.get("library", str(ROOT)).startswith(str(ROOT)), new
        if baseline:
            old = _campaign_child(case, baseline, timeout)
            assert old.get("library", str(baseline)).startswith(str(baseline)), old
            ratio = old["cpu"] / new["cpu"] if "cpu" in old and "cpu" in new else float("nan")
            line += f" | {_show(old)} | {ratio:6.1f}x"
        print(line, flush=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--baseline", type=Path, help="a checkout to run the campaign beside")
    parser.add_argument("--campaign-only", action="store_true")
    parser.add_argument("--timeout", type=float, default=900.0, help="per campaign child (s)")
    args = parser.parse_args()
    if not args.campaign_only:
        _switch_time_cases(args.quick)
    if not args.quick:
        campaign(args.baseline, args.timeout)


def _switch_time_cases(quick):
    repeats = 1 if quick else 3
    cases = [
        ("two-mass", TwoMass(1.0, 1.0, 1.0), 1.0, 1.0, 0, 3, 2 * np.sqrt(2.0)),
        ("two-mass robust", TwoMass(1.0, 1.0, 1.0), 1.0, 1.0, 1, 5, 2 * np.sqrt(2.0)),
        ("two-mass robust2", TwoMass(1.0, 1.0, 1.0), 1.0, 1.0, 2, 7, 2 * np.sqrt(2.0)),
        ("crane 2 m", Crane(2.0), 1.0, 1.0, 0, 3, 2.0),
    ]
    if quick:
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
