"""Joint multi-input shapers (Pao 1999) against independent single-input shapers, per problem.

The baseline, measured in the same run: one time-optimal single-input shaper per input for every
mode that input excites (``independent_specs``), which also meets the joint spec. Printed: the
longest input's duration, the design wall time, and whether the polish ran, for

* the dual-drive gantry (problems/dual_drive_gantry.yaml), equal and skewed moves;
* random two-input, two-mode problems (bands 10 %, 5 %, seeds fixed);
* a three-input XY stage sharing a frame mode.

Run by hand: ``python benchmarks/multi_input.py [--quick] [--baseline DIR]``. With
``--baseline`` (a checkout's root, e.g. a ``git worktree`` of the previous main) the joint design
runs in a fresh child process (:mod:`_child`, after a warm-up design) once with this checkout and
once with the baseline's, whose duration and time are printed beside (``ratio``: this
checkout's time over the baseline's). Times are wall-clock seconds on a shared machine: compare
the columns of one run, not runs with each other.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from _child import run_child

import shapedesign as sd
from shapedesign.design.multi_input import independent_specs

ROOT = Path(__file__).resolve().parent.parent


def _band(f, b, damping=0.02, width=0.2, tolerance=0.05):
    return {
        "frequency": {"min": f * (1 - width / 2), "max": f * (1 + width / 2)},
        "damping_ratio": damping,
        "tolerance": tolerance,
        "participation": list(b),
    }


def problems(quick: bool):
    gantry = sd.load_problem(ROOT / "problems" / "dual_drive_gantry.yaml")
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


def joint(spec, tree=None):
    """The joint design: ``(duration, time, polished, success)``, in a child for ``tree``."""
    if tree is not None:
        run = run_child(spec.model_dump(mode="json", exclude_none=True), tree)
        if run["outcome"] != "ok" or run.get("duration") is None:
            return float("nan"), run["time"], False, False
        return run["duration"], run["time"], run["polished"], run["success"]
    start = time.perf_counter()
    result = sd.design(spec)
    elapsed = time.perf_counter() - start
    return result.duration, elapsed, bool(result.statistics.get("polished")), result.success


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer random problems")
    parser.add_argument("--baseline", type=Path, help="checkout to compare with (its root)")
    args = parser.parse_args()
    head = f"{'problem':<22} | {'joint T (s)':>11} {'time (s)':>9} {'polish':>6} | "
    head += f"{'indep. T (s)':>12} {'time (s)':>9} | {'dT/T':>7}"
    if args.baseline is not None:
        head += f" | {'base T (s)':>10} {'time (s)':>9} {'polish':>6} {'ratio':>6}"
    print(head)
    print("-" * len(head))
    for name, spec in problems(args.quick):
        duration, t_joint, polished, ok = joint(spec, ROOT if args.baseline else None)
        start = time.perf_counter()
        parts = [sd.design(s) for s in independent_specs(spec) if s is not None]
        t_ind = time.perf_counter() - start
        ind = max(p.duration for p in parts)
        ok = ok and all(p.success for p in parts)
        line = (
            f"{name:<22} | {duration:11.4f} {t_joint:9.2f} {'yes' if polished else 'no':>6} | "
            f"{ind:12.4f} {t_ind:9.2f} | {100 * (duration / ind - 1):+6.1f}%"
        )
        if args.baseline is not None:
            b_duration, b_time, b_polished, b_ok = joint(spec, args.baseline)
            line += f" | {b_duration:10.4f} {b_time:9.2f} {'yes' if b_polished else 'no':>6}"
            line += f" {t_joint / b_time:6.2f}"
            ok = ok and b_ok
        print(line + ("" if ok else "  (a design failed)"), flush=True)


if __name__ == "__main__":
    main()
