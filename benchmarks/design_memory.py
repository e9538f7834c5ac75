"""Benchmark: peak memory and time of the hard specs of issue 11, beside the budget.

Run by hand (no assertions)::

    git worktree add --detach /tmp/base <commit>        # the baseline, e.g. the previous main
    python benchmarks/design_memory.py --baseline /tmp/base

The cases are those of ``tests/test_design_resources.py`` (specs that blew up memory or ran for
minutes). Each runs in a fresh child process (:mod:`_child`) under an address-space limit
(``--address-limit``, MB) and a timeout, with this checkout and with the baseline's: the
outcome ("ok" with the status, "memory" for a MemoryError or a kill, "timeout"), the wall time
and the child's peak resident memory (imports included), beside the designer's default memory
budget.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from _child import run_child

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_design_resources import ANSWERED, REFUSED  # noqa: E402  (the same hard cases)


def _cell(run):
    if run is None:
        return f"{'-':>22} {'-':>8} {'-':>8}"
    if run["outcome"] != "ok":
        return f"{run['outcome']:>22} {run['time']:>8.1f} {'-':>8}"
    what = run["status"] + (" (ok)" if run["success"] else "")
    return f"{what[:22]:>22} {run['time']:>8.1f} {run['peak_mb']:>8.0f}"


def main(argv=None):
    from shapedesign.design.resources import DEFAULT_MEMORY_LIMIT_MB

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, help="checkout to compare with (its root)")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per child")
    parser.add_argument("--address-limit", type=int, default=8000, help="MB per child")
    args = parser.parse_args(argv)
    cases = {name: problem for name, (problem, _) in {**REFUSED, **ANSWERED}.items()}
    print(
        f"budget {DEFAULT_MEMORY_LIMIT_MB} MB (default); children limited to "
        f"{args.address_limit} MB of address space and {args.timeout:g} s; peak = ru_maxrss "
        "incl. imports; 2-core machine, other jobs running"
    )
    head = f"{'outcome':>22} {'time s':>8} {'peak MB':>8}"
    print(f"{'case':<24} | {'this checkout':^40} | {'baseline':^40}")
    print(f"{'':<24} | {head} | {head}")
    print("-" * 112)
    for name, problem in cases.items():
        new = run_child(problem, ROOT, args.timeout, args.address_limit)
        base = None
        if args.baseline is not None:
            base = run_child(problem, args.baseline, args.timeout, args.address_limit)
        print(f"{name:<24} | {_cell(new)} | {_cell(base)}")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
