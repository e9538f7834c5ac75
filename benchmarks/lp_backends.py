"""Benchmark: the time-optimal grid LPs through the backend registry, backend against backend.

Run by hand (no assertions)::

    python benchmarks/lp_backends.py
    python benchmarks/lp_backends.py --repeats 3

For each case (floating oscillator m1 = m2 = k = 1, |u| <= 1, distance 1: nominal, robust with
1 and 2 frequency derivatives, a fuel bound of 3, a deflection bound of 60 % of the free
peak), at the shortest feasible grid found by ``time_optimal``, it prints the median time of
one LP solve inside each backend (``Solution.solve_time``) -- HiGHS dual simplex (the default,
a vertex), HiGHS interior point with crossover, Clarabel (an interior point), Clarabel plus
the move to a vertex that ``solve_program`` adds -- and then ``time_optimal`` end to end with
``backend="highs"`` beside ``backend="clarabel"`` (final times must agree).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from shapedesign import solvers as backends
from shapedesign.command import time_optimal
from shapedesign.command._lp import GridProblem, grid_program, lift, solve_program
from shapedesign.plants import TwoMass

PLANT = TwoMass(1.0, 1.0, 1.0)


def _cases():
    free_peak = time_optimal(PLANT, 1.0, 1.0, refine=False).verification.peak_deflection
    return [
        ("nominal", {}),
        ("robust r=1", {"robust_derivatives": 1}),
        ("robust r=2", {"robust_derivatives": 2}),
        ("fuel <= 3", {"fuel_bound": 3.0}),
        ("deflection", {"deflection_bound": 0.6 * free_peak}),
    ]


def _median(values):
    return statistics.median(values) * 1e3


def _lp_times(kwargs, repeats):
    res = time_optimal(PLANT, 1.0, 1.0, refine=False, verify=False, **kwargs)
    dt = res.sample_time
    n = int(round(res.grid_final_time / dt))
    problem = GridProblem(
        lift(PLANT, 1.0, kwargs.get("robust_derivatives", 0), dt),
        dt,
        1.0,
        deflection=(PLANT.deflection_C, PLANT.deflection_D),
        deflection_bound=kwargs.get("deflection_bound"),
        fuel_bound=kwargs.get("fuel_bound"),
    )
    program = grid_program(problem, n)
    out = {"n": n, "rows": program.A_eq.shape[0] + program.A_ub.shape[0]}
    for label, name, options in (
        ("highs-ds", "highs", {}),
        ("highs-ipm", "highs", {"method": "highs-ipm"}),
        ("clarabel", "clarabel", {}),
    ):
        solve = backends.get(name)
        times = [solve(program, **options).solve_time for _ in range(repeats)]
        out[label] = _median(times)
    moved = [solve_program(program, "clarabel") for _ in range(repeats)]
    out["clarabel+vertex"] = _median([m.solve_time for m in moved])
    out["solves"] = moved[-1].solves
    out["status"] = moved[-1].status
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    cases = _cases()
    print("One grid LP at the shortest feasible grid, median ms inside the backend")
    head = f"{'case':12s} {'N':>4s} {'rows':>5s}"
    cols = ("highs-ds", "highs-ipm", "clarabel", "clarabel+vertex")
    print(head + "".join(f"{c:>17s}" for c in cols) + "  solves")
    for name, kwargs in cases:
        t = _lp_times(kwargs, args.repeats)
        line = f"{name:12s} {t['n']:4d} {t['rows']:5d}" + "".join(f"{t[c]:17.3f}" for c in cols)
        print(f"{line}  {t['solves']} ({t['status']})")
    print()
    print("time_optimal end to end (bisection + refinement + Radau verification), median s")
    print(f"{'case':12s} {'highs':>9s} {'clarabel':>9s}  final time highs / clarabel")
    for name, kwargs in cases:
        row = {}
        for b in ("highs", "clarabel"):
            runs = []
            for _ in range(max(1, args.repeats // 3)):
                t0 = time.perf_counter()
                res = time_optimal(PLANT, 1.0, 1.0, backend=b, **kwargs)
                runs.append(time.perf_counter() - t0)
            row[b] = (statistics.median(runs), res.final_time, res.success)
        h, c = row["highs"], row["clarabel"]
        agree = abs(h[1] - c[1])
        print(
            f"{name:12s} {h[0]:9.3f} {c[0]:9.3f}  {h[1]:.9f} / {c[1]:.9f}  "
            f"|diff| {agree:.1e}  success {h[2]}/{c[2]}"
        )
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=6)
    raise SystemExit(main())
