"""Joint multi-input shapers (Pao 1999) against independent single-input shapers, per problem.

The baseline, measured in the same run: one time-optimal single-input shaper per input for every
mode that input excites (``independent_specs``), which also meets the joint spec. Printed: the
longest input's duration, the design wall time, and whether the polish ran, for

* the dual-drive gantry (problems/dual_drive_gantry.yaml), equal and skewed moves;
* random two-input, two-mode problems (bands 10 %, 5 %, seeds fixed);
* a three-input XY stage sharing a frame mode.

Run by hand: ``python benchmarks/multi_input.py [--quick]``. Times are wall-clock seconds on a
shared machine: compare the columns of one run, not runs with each other.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import shapedesign as sd
from shapedesign.design.multi_input import independent_specs


def _band(f, b, damping=0.02, width=0.2, tolerance=0.05):
    return {
        "frequency": {"min": f * (1 - width / 2), "max": f * (1 + width / 2)},
        "damping_ratio": damping,
        "tolerance": tolerance,
        "participation": list(b),
    }


def problems(quick: bool):
    gantry = sd.load_problem("problems/dual_drive_gantry.yaml")
    yield "gantry, equal move", gantry
    yield "gantry, move [1, 0.6]", gantry.model_copy(update={"directions": [1.0, 0.6]})
    rng = np.random.default_rng(7)
    for k in range(2 if quick else 6):
        f1 = rng.uniform(2, 4)
        f2 = f1 * rng.uniform(1.5, 3)
        modes = [_band(f1, rng.uniform(-1, 1, 2)), _band(f2, rng.uniform(-1, 1, 2), 0.0)]
        yield f"random {k}", sd.ShaperSpec(inputs=2, modes=modes)
    frame = [_band(6.0, [1, 1, 1]), _band(14.0, [1, 0, -1]), _band(21.0, [0.5, -1, 0.5])]
    yield "XY stage, 3 inputs", sd.ShaperSpec(inputs=3, modes=frame)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer random problems")
    args = parser.parse_args()
    head = f"{'problem':<22} | {'joint T (s)':>11} {'time (s)':>9} {'polish':>6} | "
    head += f"{'indep. T (s)':>12} {'time (s)':>9} | {'dT/T':>7}"
    print(head)
    print("-" * len(head))
    for name, spec in problems(args.quick):
        start = time.perf_counter()
        joint = sd.design(spec)
        t_joint = time.perf_counter() - start
        start = time.perf_counter()
        parts = [sd.design(s) for s in independent_specs(spec) if s is not None]
        t_ind = time.perf_counter() - start
        ind = max(p.duration for p in parts)
        ok = joint.success and all(p.success for p in parts)
        polished = "yes" if joint.statistics.get("polished") else "no"
        print(
            f"{name:<22} | {joint.duration:11.4f} {t_joint:9.2f} {polished:>6} | "
            f"{ind:12.4f} {t_ind:9.2f} | {100 * (joint.duration / ind - 1):+6.1f}%"
            + ("" if ok else "  (a design failed)")
        )


if __name__ == "__main__":
    main()
