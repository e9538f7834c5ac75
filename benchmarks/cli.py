"""Command-line timings, run by hand: ``python benchmarks/cli.py``.

Prints, in one run:

- start-up of ``shapedesign --help`` and ``shapedesign list`` (no solver, no matplotlib) beside
  ``python -c "import cvxpy, casadi, matplotlib.pyplot"`` (what eager imports would cost);
- ``shapedesign solve`` of every shipped problem (wall time, including start-up);
- a 10-point insensitivity sweep of problems/crane.yaml with ``--jobs 1`` and ``--jobs 2``.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXE = [sys.executable, "-m", "shapedesign.cli"]


def wall(args, repeat: int = 3) -> float:
    """Median wall-clock seconds of a subprocess."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(args, cwd=ROOT, capture_output=True, check=False)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    print("start-up (median of 3, s)")
    heavy = wall([sys.executable, "-c", "import cvxpy, casadi, matplotlib.pyplot"])
    print(f"  shapedesign --help        {wall([*EXE, '--help']):7.3f}")
    print(f"  shapedesign list          {wall([*EXE, 'list']):7.3f}")
    print(f"  baseline: import cvxpy, casadi, matplotlib.pyplot  {heavy:7.3f}")
    print("solve (one run each, s, including start-up)")
    for path in sorted((ROOT / "problems").glob("*.yaml")):
        print(f"  {path.name:40s} {wall([*EXE, 'solve', str(path)], repeat=1):7.3f}")
    sweep = [*EXE, "sweep", "problems/crane.yaml", "--insensitivity", "0.1:1.0:10"]
    serial = wall([*sweep, "--jobs", "1"], repeat=1)
    parallel = wall([*sweep, "--jobs", "2"], repeat=1)
    print("sweep of problems/crane.yaml, 10 insensitivities (s)")
    print(f"  --jobs 1 (baseline)       {serial:7.3f}")
    print(f"  --jobs 2                  {parallel:7.3f}   speed-up {serial / parallel:4.2f}x")


if __name__ == "__main__":
    main()
