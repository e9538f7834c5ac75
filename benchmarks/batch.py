"""Benchmark: designs per second of the crane schedule, in this process and on a Dask cluster.

Run by hand (no assertions)::

    python benchmarks/batch.py                  # 50 and 200 designs, 1 and 2 workers
    python benchmarks/batch.py --sizes 200 --workers 2

The specs are those of ``problems/sweeps/crane_schedule.yaml`` (double-pendulum crane, two
bands, convolved) with the cable-length grid widened to the batch size (2-10 m). For each size
it prints, side by side from the same run:

* **in-process**: ``shapedesign.batch.run(specs, workers=0)`` after one warm-up design (the
  baseline: what ``--jobs 1`` does);
* **cluster, cold**: ``run(specs, workers=N)`` — starts a ``distributed.LocalCluster`` of N
  processes, warms them up, designs, shuts down: what a user's first call costs;
* **cluster, warm**: ``run(specs, client=...)`` on a cluster already running (the steady
  rate, e.g. a long-lived ``distributed.Client``), for each worker count.

Every table is checked row for row against the in-process one (statuses and durations).
Beside the wall-clock rate it prints the CPU seconds per design (the ``cpu_time`` column: the
workers' own thread time) and the cores the run actually got (CPU seconds / wall seconds).
The machine's other load goes straight into these figures: the script prints the load average
before and after.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from shapedesign.batch import engine, run
from shapedesign.batch.rows import warm_up
from shapedesign.batch.sweeps import load_sweep, parse_sweep

CRANE = Path(__file__).resolve().parent.parent / "problems" / "sweeps" / "crane_schedule.yaml"


def crane_specs(n: int) -> list[dict]:
    """The crane schedule's specs at ``n`` cable lengths from 2 to 10 m."""
    sweep = load_sweep(CRANE)
    section = {
        "constants": sweep.constants,
        "grid": {"cable_length": {"start": 2.0, "stop": 10.0, "num": n}},
        "derived": sweep.derived,
        "set": sweep.assignments,
    }
    return parse_sweep(section, sweep.base, path=CRANE).specs()


def timed(label: str, call) -> tuple[float, object]:
    start = time.perf_counter()
    table = call()
    return time.perf_counter() - start, table


def same(a, b) -> bool:
    return list(a["status"]) == list(b["status"]) and np.allclose(
        a["duration"].to_numpy(float), b["duration"].to_numpy(float), rtol=1e-9, equal_nan=True
    )


def cpu(table) -> float:
    """CPU seconds the designs of a table used (their threads' time, on whichever worker)."""
    return float(table["cpu_time"].sum())


def _autogroup() -> str:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()
    except OSError:
        return "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="50,200", help="batch sizes, comma separated")
    parser.add_argument("--workers", default="1,2", help="worker counts, comma separated")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    counts = [int(w) for w in args.workers.split(",")]
    print(f"cores: {engine.machine_cores()}, load average before: {os.getloadavg()}", flush=True)
    warm_up()
    rows = []
    for n in sizes:
        specs = crane_specs(n)
        base_time, base = timed("in-process", lambda s=specs: run(s, workers=0))
        rows.append((n, "in-process", 0, base_time, True, cpu(base)))
        print(f"  {n} designs in-process: {base_time:.2f} s", flush=True)
        for w in counts:
            cold, table = timed("cold", lambda s=specs, w=w: run(s, workers=w))
            rows.append(
                (n, "cluster, cold (start-up included)", w, cold, same(table, base), cpu(table))
            )
            with engine.local_client(w) as client:
                run(specs[:w], client=client)  # registers the warm-up plugin, as a session would
                warm, table = timed("warm", lambda s=specs, c=client: run(s, client=c))
            rows.append((n, "cluster, warm", w, warm, same(table, base), cpu(table)))
            print(f"  {n} designs, {w} workers: cold {cold:.2f} s, warm {warm:.2f} s", flush=True)
    print(f"load average after: {os.getloadavg()}\n")
    print(
        f"{'designs':>7}  {'engine':<34} {'workers':>7} {'time (s)':>9} {'designs/s':>10} "
        f"{'vs in-process':>13} {'CPU s/design':>12} {'cores got':>9}  same rows"
    )
    for n, label, w, seconds, ok, cpu_s in rows:
        base = next(r[3] for r in rows if r[0] == n and r[1] == "in-process")
        print(
            f"{n:>7}  {label:<34} {w or '-':>7} {seconds:>9.2f} {n / seconds:>10.2f} "
            f"{base / seconds:>12.2f}x {cpu_s / n:>12.3f} {cpu_s / seconds:>9.2f}  "
            f"{'yes' if ok else 'NO'}"
        )
    print(
        "\ncores got = CPU seconds of the designs / wall seconds: how much of the machine the "
        "run had.\nWith session autogroups (kernel.sched_autogroup_enabled = "
        f"{_autogroup()}) a busy machine gives a session its share whatever number of "
        "processes it runs."
    )


if __name__ == "__main__":
    main()
