"""Throughput of the streaming shaper beside scipy.signal.lfilter, in one run.

Run by hand: ``python benchmarks/realtime.py [--samples N]``. For a 3-impulse (ZVD, 2 Hz) and a
20-impulse (ZVD^18, 10 Hz) shaper at 1 kHz it prints samples per second of

* ``ShaperFilter.step``, one Python call per sample;
* ``ShaperFilter.process`` on blocks of 1,000 samples;
* ``scipy.signal.lfilter`` with the equivalent FIR (the shaper's impulses as taps on the sample
  grid), streamed block by block with its state ``zi`` — the same job as ``process``;
* the generated C99 filter (``shapedesign.realtime.codegen``) compiled with ``-O2``, when a C
  compiler is found (outputs checked against ``process`` first);
* ``ScheduledShaperFilter`` ``process`` (blocks of 1,000) and ``step``, the parameter changing
  every sample.

Targets (issue 7): ``process`` at least as fast as ``lfilter``; ``step`` at most 1 us per sample
for 3 impulses. Timings are the best of several repeats.
"""

from __future__ import annotations

import argparse
import platform
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy
from scipy.signal import lfilter

from shapedesign import library
from shapedesign.realtime import ScheduledShaperFilter, ShaperFilter, ShaperSchedule, generate_c

SAMPLE_TIME = 1e-3
BLOCK = 1000

C_MAIN = r"""
#include <stdio.h>
#include <time.h>
#include "bench.h"
static double in[%(n)d], out[%(n)d];
int main(void) {
    size_t k; int r; double best = 1e30, sum = 0.0;
    bench_state s;
    for (k = 0; k < %(n)du; ++k) in[k] = (double)((k * 7919u) %% 1000u) / 500.0 - 1.0;
    for (r = 0; r < 5; ++r) {
        clock_t t0 = clock();
        bench_reset(&s, 0.0);
        bench_process(&s, in, out, %(n)du);
        {
            double dt = (double)(clock() - t0) / CLOCKS_PER_SEC;
            if (dt < best) best = dt;
        }
        sum += out[%(n)d - 1];
    }
    printf("%%.9g %%.17g\n", best, sum);
    for (k = 0; k < 16; ++k) printf("%%.17g\n", out[k + 1000]);
    return 0;
}
"""


def best_of(fn, repeats: int) -> float:
    """Smallest wall time of ``repeats`` calls of ``fn`` (seconds)."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def equivalent_fir(filt: ShaperFilter) -> np.ndarray:
    """Dense FIR taps of the sample-aligned shaper: b[k_i] = A_i."""
    taps = np.zeros(filt.delay_samples + 1)
    taps[filt.delays] = filt.amplitudes
    return taps


def bench_c(filt: ShaperFilter, n: int) -> float | None:
    """Samples per second of the generated C filter, or None without a compiler."""
    cc = shutil.which("gcc") or shutil.which("cc") or shutil.which("clang")
    if cc is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        code = generate_c(filt, name="bench")
        code.write(tmp)
        Path(tmp, "main.c").write_text(C_MAIN % {"n": n})
        exe = str(Path(tmp, "bench"))
        subprocess.run([cc, "-std=c99", "-O2", "-o", exe, "main.c", "bench.c"], cwd=tmp, check=True)
        lines = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.split()
    seconds = float(lines[0])
    # Check the C output against process() on the same input before trusting its speed.
    u = (np.arange(n) * 7919 % 1000).astype(float) / 500.0 - 1.0
    ref = ShaperFilter(filt.shaper, filt.sample_time).process(u)[1000:1016]
    c_out = np.array(lines[2:], dtype=float)
    if not np.allclose(c_out, ref, rtol=0, atol=1e-9):
        raise RuntimeError("generated C filter disagrees with process()")
    return n / seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200_000, help="samples per measurement")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    n, reps = args.samples - args.samples % BLOCK, args.repeats
    rng = np.random.default_rng(0)
    u = rng.normal(size=n)
    blocks = u.reshape(-1, BLOCK)

    print(
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"{platform.machine()}; {n} samples at {1 / SAMPLE_TIME:.0f} Hz, blocks of {BLOCK}, "
        f"best of {reps}\n"
    )
    header = (
        f"{'shaper':<22}{'taps':>6}  {'step':>14}  {'process':>14}  {'lfilter':>14}  "
        f"{'C step':>14}  {'process/lfilter':>15}"
    )
    print(header)
    print("-" * len(header))
    for label, shaper in (
        ("ZVD 2 Hz (3 imp.)", library.zvd(2.0)),
        ("ZVD^18 10 Hz (20 imp.)", library.zvdn(18, 10.0)),
    ):
        filt = ShaperFilter(shaper, SAMPLE_TIME)
        assert filt.shaper.n_impulses == shaper.n_impulses  # aligned: no split impulses
        taps = equivalent_fir(filt)
        step = filt.step

        def run_step(step=step):
            for v in u.tolist():
                step(v)

        def run_process(filt=filt):
            filt.reset()
            for b in blocks:
                filt.process(b)

        def run_lfilter(taps=taps):
            zi = np.zeros(taps.size - 1)
            for b in blocks:
                _, zi = lfilter(taps, [1.0], b, zi=zi)

        # Same numbers from all three before timing them.
        filt.reset()
        ref = filt.process(u[:5000])
        np.testing.assert_allclose(lfilter(taps, [1.0], u[:5000]), ref, atol=1e-12)
        filt.reset()
        np.testing.assert_array_equal([filt.step(v) for v in u[:5000]], ref)

        filt.reset()
        t_step = best_of(run_step, max(1, reps // 2))
        t_proc = best_of(run_process, reps)
        t_lf = best_of(run_lfilter, reps)
        c_rate = bench_c(filt, n)
        c_text = "n/a" if c_rate is None else f"{c_rate:11.3e}/s"
        print(
            f"{label:<22}{taps.size:>6}  {n / t_step:11.3e}/s  {n / t_proc:11.3e}/s  "
            f"{n / t_lf:11.3e}/s  {c_text:>14}  {t_lf / t_proc:14.1f}x"
        )
        print(
            f"{'  us per sample':<28}{t_step / n * 1e6:11.4f}    {t_proc / n * 1e6:11.4f}    "
            f"{t_lf / n * 1e6:11.4f}    " + ("" if c_rate is None else f"{1e6 / c_rate:11.4f}")
        )

    # The scheduled filter: crane ZVD table, cable length changing every sample.
    hz = lambda length: np.sqrt(9.81 / length) / (2 * np.pi)  # noqa: E731
    sched = ShaperSchedule.from_function(
        np.linspace(2.0, 8.0, 7), lambda L: library.zvd(hz(L)), frequency=hz
    )
    lengths = np.linspace(2.0, 8.0, n).reshape(-1, BLOCK)
    print()
    for timing in ("time", "phase"):
        sf = ScheduledShaperFilter(sched, SAMPLE_TIME, timing)

        def run_sched(sf=sf):
            sf.reset()
            for b, p in zip(blocks, lengths, strict=True):
                sf.process(b, p)

        m = min(n, 50_000)
        flat = lengths.ravel()[:m].tolist()

        def run_sched_step(sf=sf, flat=flat, m=m):
            sf.reset()
            step = sf.step
            for v, p in zip(u[:m].tolist(), flat, strict=True):
                step(v, p)

        t = best_of(run_sched, max(1, reps // 2))
        t_step = best_of(run_sched_step, 1)
        print(
            f"ScheduledShaperFilter (crane ZVD table, timing={timing!r}, "
            f"{sf.history_length} samples of history): process {n / t:.3e} samples/s "
            f"({t / n * 1e6:.3f} us/sample), step {m / t_step:.3e} samples/s "
            f"({t_step / m * 1e6:.2f} us/sample)"
        )


if __name__ == "__main__":
    main()
