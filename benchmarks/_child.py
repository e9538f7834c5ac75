"""Run one design in a child process and measure it: shared by the scaling and memory benchmarks.

The parent starts ``python benchmarks/_child.py`` with ``PYTHONPATH`` pointing at the checkout
under test (this worktree, or the baseline's), sends the problem as JSON on stdin and reads one
JSON line back: status, wall time, the shaper, and the child's peak resident memory
(``ru_maxrss``, imports included). An address-space limit (``RLIMIT_AS``) and a wall-clock
timeout bound every child, so a baseline that would blow up memory or hang is reported as such
instead of taking the machine down.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def run_child(problem, tree, timeout=600.0, address_limit_mb=8000, cli_args=None, repeats=1):
    """Design ``problem`` (a mapping) with the library in ``tree``; a dict of measurements.

    The child first designs a small warm-up problem (so imports and first-use set-up are not
    timed), then ``problem`` ``repeats`` times; ``time`` is the median.

    ``cli_args``: run ``shapedesign solve`` on the problem written as YAML with these extra
    arguments instead of :func:`shapedesign.design` (for CLI-only options).
    Keys: ``outcome`` ("ok", "timeout", "memory" or "crash"), ``status`` ("refused" for a
    spec the library refuses with a ``ValueError``), ``success``,
    ``time`` (s, inside the child), ``peak_mb``, ``amplitudes``, ``times``, ``message``; without
    ``cli_args`` also ``duration`` (s, the longest input's for a multi-input spec) and
    ``polished``.
    """
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1")
    limit = int(address_limit_mb) * 1024 * 1024

    def limit_memory():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    payload = json.dumps({"problem": problem, "cli_args": cli_args, "repeats": repeats})
    start = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, str(HERE / "_child.py")],
            input=payload,
            capture_output=True,
            text=True,
            env=env,
            timeout=timeout,
            preexec_fn=limit_memory,
        )
    except subprocess.TimeoutExpired:
        return {"outcome": "timeout", "time": time.perf_counter() - start}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        tail = (proc.stderr or "").strip().splitlines()[-1:] or [f"exit {proc.returncode}"]
        memory = "MemoryError" in proc.stderr or proc.returncode in (-9, 137)
        return {
            "outcome": "memory" if memory else "crash",
            "time": time.perf_counter() - start,
            "message": tail[0][:120],
        }
    out = json.loads(lines[-1])
    out["outcome"] = "ok"
    return out


def _main():
    request = json.loads(sys.stdin.read())
    problem, cli_args = request["problem"], request["cli_args"]
    import statistics

    import shapedesign as sd

    sd.design({"modes": [{"frequency": {"min": 0.9, "max": 1.1}, "tolerance": 0.05}]})
    times = []
    for _ in range(max(1, int(request.get("repeats", 1)))):
        start = time.perf_counter()
        out = _design(problem, cli_args)
        times.append(time.perf_counter() - start)
    out["time"] = statistics.median(times)
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps(out))


def _design(problem, cli_args):
    if cli_args is not None:
        import tempfile

        import yaml

        from shapedesign.cli import main

        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "problem.yaml"
            path.write_text(yaml.safe_dump(problem))
            out_json = Path(tmp) / "out.json"
            try:
                code = main(["solve", str(path), "--json", str(out_json), *cli_args])
            except SystemExit as exc:
                code = exc.code
            data = json.loads(out_json.read_text()) if out_json.exists() else {}
        shaper = data.get("shaper") or {}
        out = {
            "status": data.get("status", f"exit {code}"),
            "success": bool(data.get("success", False)),
            "exit_code": code,
            "amplitudes": shaper.get("amplitudes"),
            "times": shaper.get("times"),
            "message": data.get("message", ""),
        }
    else:
        import shapedesign as sd

        try:
            result = sd.design(problem)
        except ValueError as exc:  # refused before any work (the resource model)
            return {"status": "refused", "success": False, "message": str(exc)}
        shaper = result.shaper
        out = {
            "status": str(getattr(result.status, "value", result.status)),
            "success": bool(result.success),
            "amplitudes": None if shaper is None else [float(a) for a in shaper.amplitudes],
            "times": None if shaper is None else [float(t) for t in shaper.times],
            "duration": None if shaper is None else float(result.duration),
            "polished": bool((result.statistics or {}).get("polished")),
            "message": result.message,
        }
    return out


if __name__ == "__main__":
    _main()
