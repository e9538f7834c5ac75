"""Benchmark: `sd.tune` for every release on real measurements, beside the built-ins.

For each measurement and each built-in type as Klipper master's calibration fits it (zv, mzv,
ei, 2hump_ei, 3hump_ei), the best loadable shaper at that built-in's smoothing for the custom
lists (``kalico-bleeding-edge``, ``rrf-3.6``: at most 5 pulses) and for Klipper master's
parameterised family (``klipper``): vibrations % and the ratio to the built-in's, with the wall
and CPU time of each ``tune`` call (fits and design together). Baseline, timed in the same run:
the project's reimplementation of each release's calibration (all five types fitted and the
recommendation made), Klipper master and v0.13.0. The measurements: the four shipped CSVs
(``problems/data``) and one not tuned against (``tests/data/ender3_y_20210130.csv``, another
CC0 resonance test of the same Ender 3 from bassco/klipper-configs). Ratios are skipped where
the built-in leaves under 0.1 % (nothing left to halve). Run by hand:
``python benchmarks/tune.py [--quick]``; timings on a shared machine are noisy, so read times as
ratios to the baseline of the same run. Then the other question: max_accel at vibrations <= 2 %
(``max_vibrations``), as a ratio to the best built-in's at those vibrations.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import shapedesign as sd
from shapedesign.measure import read_measurement
from shapedesign.tuning.builtins import calibrate, recommend
from shapedesign.tuning.score import PrinterSpectrum

ROOT = Path(__file__).resolve().parents[1]
FILES = {
    "ender3_x": ROOT / "problems" / "data" / "ender3_x.csv",
    "ender3_y": ROOT / "problems" / "data" / "ender3_y.csv",
    "voron24_x": ROOT / "problems" / "data" / "voron24_x.csv",
    "switchwire_y": ROOT / "problems" / "data" / "switchwire_y.csv",
    "ender3_y_0130*": ROOT / "tests" / "data" / "ender3_y_20210130.csv",
}
BUILTINS = ("zv", "mzv", "ei", "2hump_ei", "3hump_ei")
TARGETS = ("kalico-bleeding-edge", "rrf-3.6", "klipper")


def timed(call, *args, **kwargs):
    wall, cpu = time.perf_counter(), time.process_time()
    out = call(*args, **kwargs)
    return out, time.perf_counter() - wall, time.process_time() - cpu


def main(quick: bool = False) -> None:
    rows, baseline = [], []
    print(
        f"{'file':14} {'built-in':8} {'target':20} {'smooth':>7} {'built %':>8} {'best %':>8} "
        f"{'ratio':>6} {'n':>2} {'wall s':>6} {'cpu s':>6}"
    )
    for label, path in FILES.items():
        m = read_measurement(path)
        spectrum = PrinterSpectrum.from_psd(m.frequencies, m.series("xyz"), m.divided)
        for release in ("klipper", "klipper-0.13"):
            _, wall, cpu = timed(lambda r, s: recommend(calibrate(r, s), r), release, spectrum)
            baseline.append((wall, cpu))
        fits = {f.name: f for f in calibrate("klipper", spectrum)}
        for builtin in BUILTINS[:3] if quick else BUILTINS:
            fit = fits[builtin]
            for target in TARGETS:
                r, wall, cpu = timed(sd.tune, path, firmware=target, max_smoothing=fit.smoothing)
                ratio = r.vibrations / fit.vibrations if fit.vibrations > 1e-3 else float("nan")
                rows.append((label, builtin, target, ratio, wall, cpu, r.success))
                print(
                    f"{label:14} {builtin:8} {target:20} {fit.smoothing:7.4f} "
                    f"{100 * fit.vibrations:8.3f} {100 * r.vibrations:8.3f} {ratio:6.3f} "
                    f"{r.shaper.n_impulses:2d} {wall:6.2f} {cpu:6.2f}"
                )
    print()
    base = np.array(baseline)
    print(
        f"baseline: a release's calibration (5 types + recommendation), median "
        f"{np.median(base[:, 0]):.2f} s wall, {np.median(base[:, 1]):.2f} s cpu"
    )
    for target in TARGETS:
        mine = [row for row in rows if row[2] == target]
        ratios = np.array([row[3] for row in mine])
        ratios = ratios[np.isfinite(ratios)]
        held = [row[3] for row in mine if row[0].endswith("*") and np.isfinite(row[3])]
        walls = np.array([row[4] for row in mine])
        cpus = np.array([row[5] for row in mine])
        print(
            f"{target:20}: ratio median {np.median(ratios):.3f} worst {ratios.max():.3f} "
            f"(held-out file: {', '.join(f'{x:.3f}' for x in held) or '-'}); failures "
            f"{sum(not row[6] for row in mine)}/{len(mine)}; time median {np.median(walls):.2f} "
            f"s wall ({np.median(walls) / np.median(base[:, 0]):.1f}x the baseline), "
            f"{np.median(cpus):.2f} s cpu"
        )


def gains(bound: float = 0.02) -> None:
    """The other question: max_accel at vibrations <= ``bound``, over the best built-in's."""
    print(f"\nmax_accel at vibrations <= {100 * bound:g} %: the answer over the best built-in")
    found = {t: [] for t in TARGETS}
    for label, path in FILES.items():
        for target in TARGETS:
            r, wall, cpu = timed(sd.tune, path, firmware=target, max_vibrations=bound)
            gain = r.extra.get("max_accel_gain", float("nan"))
            found[target].append(gain)
            print(
                f"{label:14} {target:20} {r.max_accel:7.0f} mm/s² = {gain:.3f} x "
                f"{r.extra.get('reference', '-')}  ({wall:.2f} s wall, {cpu:.2f} s cpu)"
            )
    for target, values in found.items():
        print(f"{target:20}: gain median {np.nanmedian(values):.3f}, least {np.nanmin(values):.3f}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
    gains()
