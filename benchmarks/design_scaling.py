"""Benchmark: the designer at scale (issue 15), this checkout against a baseline checkout.

Run by hand (no assertions)::

    git worktree add --detach /tmp/base <commit>        # the baseline, e.g. the previous main
    python benchmarks/design_scaling.py --baseline /tmp/base
    python benchmarks/design_scaling.py --repeats 1 --case three-modes   # one case, no baseline

Every case runs in a fresh child process (:mod:`_child`) under an address-space limit and a
timeout, once with this checkout and once with the baseline's, in the same run. For each it
prints the wall time inside the child (median over ``--repeats``), the impulse count, the
child's peak resident memory (imports included, about 150 MB of it), and the independent dense
check: :func:`shapedesign.verify.verify` of this checkout, run in the parent with a verification
grid ``--verify-factor`` times denser than the design grid (the designer's own verification
uses 20), plus, for signed bounds, every impulse within the amplitude bounds. ``ratio`` is this
checkout's time over the baseline's; below each case, both durations and their ratio (issue 15:
no longer than the baseline's). The goal column is issues 15 and 24's tables. The
``max_impulses`` cases run with the limit on both checkouts, and once more without it on this
checkout (the unlimited optimum, a lower bound of every shaper of the bands) in the same run:
the line below them gives its time and what the limit costs in duration.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from _child import run_child

ROOT = Path(__file__).resolve().parent.parent


def _band(lo, hi, tol=0.05, damping=0.0):
    return {"frequency": {"min": lo, "max": hi}, "damping_ratio": damping, "tolerance": tol}


_DAMPED = {"min": 0.0, "max": 0.05}
_THREE = [_band(0.9, 1.1), _band(4.0, 4.9), _band(18.0, 22.0)]
_FIVE = [_band(0.9, 1.1), _band(2.7, 3.3), _band(5.4, 6.6), _band(10.8, 13.2), _band(18.0, 22.0)]
# Issue 24: the newcomer's three bands (14 impulses at the optimum), and four modes a decade
# apart with damping ranges, each mode its own tolerance.
_NEW = [_band(1.0, 1.4), _band(5.0, 7.0), _band(15.0, 20.0)]


def _damped(lo, hi, z_lo, z_hi, tol):
    damping = {"min": z_lo, "max": z_hi} if z_hi > z_lo else z_lo
    return {"frequency": {"min": lo, "max": hi}, "damping_ratio": damping, "tolerance": tol}


_FOUR = [
    _damped(0.1955, 0.2788, 0.0245, 0.0852, 0.0208),
    _damped(0.5616, 0.7312, 0.111, 0.1565, 0.086),
    _damped(1.998, 2.875, 0.0, 0.0, 0.0197),
    _damped(5.734, 6.713, 0.0091, 0.0876, 0.0686),
]

#: name -> (problem, goal text, goal: max seconds, max impulses, max MB or None)
CASES = {
    "single": (
        {"modes": [_band(0.8, 1.2)]},
        "<=0.1 s median, <=5 imp",
        (0.1, 5, None),
    ),
    "wide-band": (
        {"modes": [_band(0.4, 1.6)]},
        "<=1 s, polished, <=8 imp",
        (1.0, 8, None),
    ),
    "three-modes": (
        {"modes": _THREE},
        "<=5 s, <=12 imp, <=400 MB",
        (5.0, 12, 400),
    ),
    "five-modes": (
        {"modes": _FIVE},
        "<=10 s, <=20 imp, <=500 MB",
        (10.0, 20, 500),
    ),
    # The firmware limit of issue 13 on the same bands: the shortest shaper found with at most
    # the goal's impulse count; the baseline runs the unlimited design (the duration floor).
    "three-max-12": (
        {"modes": _THREE, "max_impulses": 12},
        "max_impulses 12: <=5 s",
        (5.0, 12, 400),
    ),
    "five-max-20": (
        {"modes": _FIVE, "max_impulses": 20},
        "max_impulses 20: <=10 s",
        (10.0, 20, 500),
    ),
    "new-max-12": (
        {"modes": _NEW, "max_impulses": 12},
        "12 or not-found, <=30 s",
        (30.0, 12, 500),
    ),
    "four-modes": (
        {"modes": _FOUR},
        "<=15 s (issue 24)",
        (15.0, None, 500),
    ),
    "crane-1ms": (
        {"modes": [_band(0.16, 0.24, damping=_DAMPED)], "sample_time": 0.001},
        "<=5 s, <=10 imp, <=400 MB",
        (5.0, 10, 400),
    ),
    "10Hz-50us": (
        {"modes": [_band(8.0, 12.0, damping=_DAMPED)], "sample_time": 5e-5},
        "<=2 s, <=10 imp",
        (2.0, 10, None),
    ),
    "signed": (
        {"modes": [_band(0.8, 1.2)], "amplitudes": {"min": -0.5, "max": 1.0}},
        "<=1 s, <=9 imp, in bounds",
        (1.0, 9, None),
    ),
}


#: Cases timed as the median of ``--repeats`` runs (the others run once).
FAST = ("single", "signed")


def dense_check(problem, run, verify_factor):
    """Independent check of a child's shaper with this checkout: ``(passed, worst, note)``."""
    from shapedesign.shaper import Shaper
    from shapedesign.spec import parse_problem
    from shapedesign.verify.single import verify

    if run.get("outcome") != "ok" or not run.get("amplitudes"):
        return False, None, run.get("outcome", "no shaper")
    dense = dict(problem, resolution={"verify_factor": verify_factor})
    spec = parse_problem(dense)
    shaper = Shaper(np.asarray(run["amplitudes"]), np.asarray(run["times"]))
    report = verify(shaper, spec)
    lo, hi = spec.amplitudes.min, spec.amplitudes.max
    slack = 1e-6 * max(1.0, abs(lo), abs(hi))
    in_bounds = bool(np.all((shaper.amplitudes >= lo - slack) & (shaper.amplitudes <= hi + slack)))
    note = "" if in_bounds else "amplitude out of bounds"
    return report.passed and in_bounds, report.worst_vibration, note


def measure(problem, tree, repeats, timeout, limit_mb):
    return run_child(problem, tree, timeout, limit_mb, repeats=repeats)


def _cell(run, check):
    if run is None:
        return f"{'-':>8} {'-':>4} {'-':>7} {'-':>6}"
    if run.get("outcome") != "ok":
        what = f"{run['outcome']} {run['time']:.0f}s"
        return f"{what:>8} {'-':>4} {'-':>7} {'-':>6}"
    n = len(run["amplitudes"] or [])
    ok = "ok" if check[0] and run["success"] else ("FAIL" if not run["success"] else "dense!")
    return f"{run['time']:>8.3f} {n:>4d} {run['peak_mb']:>7.0f} {ok:>6}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, help="checkout to compare with (its root)")
    parser.add_argument("--tree", type=Path, default=ROOT, help="checkout measured (default: this)")
    parser.add_argument("--case", action="append", choices=sorted(CASES), help="only these")
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats (median)")
    parser.add_argument("--timeout", type=float, default=400.0, help="seconds per child run")
    parser.add_argument("--memory-limit", type=int, default=8000, help="MB of address space")
    parser.add_argument("--verify-factor", type=int, default=100, help="dense check density")
    args = parser.parse_args(argv)
    names = args.case or list(CASES)
    head = f"{'time s':>8} {'imp':>4} {'peak MB':>7} {'check':>6}"
    print(
        "Times inside a fresh child process after a warm-up design (median of "
        f"{args.repeats} for {', '.join(FAST)}, else one run); peak MB = ru_maxrss incl. "
        "imports; check = success and dense verify "
        f"(x{args.verify_factor}) and amplitude bounds; 2-core machine, other jobs running."
    )
    print(f"{'case':<12} {'goal':<26} | {'this checkout':^29} | {'baseline':^29} | {'ratio':>6}")
    print(f"{'':<12} {'':<26} | {head} | {head} | {'':>6}")
    print("-" * 118)
    for name in names:
        problem, goal, _ = CASES[name]
        # The slow cases take minutes on the baseline: one run of those is enough to compare.
        reps = args.repeats if name in FAST else 1
        new = measure(problem, args.tree, reps, args.timeout, args.memory_limit)
        base = None
        if args.baseline is not None:
            base = measure(problem, args.baseline, reps, args.timeout, args.memory_limit)
        check_new = dense_check(problem, new, args.verify_factor)
        check_base = dense_check(problem, base, args.verify_factor) if base else None
        print(
            f"{name:<12} {goal:<26} | {_cell(new, check_new)} | {_cell(base, check_base)} | "
            f"{_ratio(new, base):>6}"
        )
        if "max_impulses" in problem:
            floor = {k: v for k, v in problem.items() if k != "max_impulses"}
            free = measure(floor, args.tree, 1, args.timeout, args.memory_limit)
            print(f"{'':<12}   {_limit_line(new, base, free)}")
        elif _durations(new, base):
            print(f"{'':<12}   {_durations(new, base)}")
        for label, run, check in (("this", new, check_new), ("base", base, check_base)):
            if run is not None and (check[2] or not run.get("success", True)):
                print(f"{'':<12}   {label}: {check[2]} {run.get('status', '')}: "
                      f"{run.get('message', '')[:150]}")  # fmt: skip
        sys.stdout.flush()


def _ok(run):
    return run is not None and run.get("outcome") == "ok"


def _ratio(new, base):
    return f"{new['time'] / base['time']:.3f}" if _ok(new) and _ok(base) else "-"


def _durations(new, base):
    if not (_ok(new) and _ok(base) and new.get("times") and base.get("times")):
        return ""
    t_new, t_base = new["times"][-1], base["times"][-1]
    return f"duration {t_new:.7g} s, baseline {t_base:.7g} s, ratio {t_new / t_base:.6f}"


def _limit_line(new, base, free):
    """A ``max_impulses`` case against the unlimited design of its bands (this checkout)."""
    if not (_ok(free) and free.get("times")):
        return f"unlimited (this checkout): {free.get('outcome')}"
    floor = free["times"][-1]
    count = len(free["amplitudes"])
    text = f"unlimited (this checkout) {free['time']:.3f} s, {count} imp, {floor:.7g} s"
    for label, run in (("this", new), ("baseline", base)):
        if _ok(run) and run.get("times"):
            t = run["times"][-1]
            text += f"; {label} {run.get('status')} {t:.7g} s (+{100 * (t / floor - 1):.3g} %)"
    return text


if __name__ == "__main__":
    main()
