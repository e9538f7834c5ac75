"""Benchmark: `sd.tune` on the shipped real measurements, side by side with the built-ins.

For each file and each firmware target, the table of the firmware's built-in shapers as its
calibration fits them, and the designed shaper at the smoothing of Klipper's fitted zv, mzv and
ei (vibrations % and the ratio to the built-in), with the wall time of each `tune` call (the
target: under 30 s on a 2-core machine). Run by hand: ``python benchmarks/tune.py``. Timings on
a shared machine are noisy; the calibration alone (the baseline every tune pays) is printed
from the same run.
"""

from __future__ import annotations

import time
from pathlib import Path

import shapedesign as sd
from shapedesign.measure import read_measurement
from shapedesign.tuning.builtins import calibrate
from shapedesign.tuning.score import PrinterSpectrum

DATA = Path(__file__).resolve().parents[1] / "problems" / "data"
FILES = ("ender3_x", "ender3_y", "voron24_x", "switchwire_y")
TARGETS = ("kalico", "rrf-3.6")


def main() -> None:
    print(
        f"{'file':13} {'built-in':9} {'target':8} {'smoothing':>9} {'built-in %':>10} "
        f"{'designed %':>10} {'ratio':>6} {'n':>2} {'tune s':>7}"
    )
    for name in FILES:
        path = DATA / f"{name}.csv"
        m = read_measurement(path)
        spectrum = PrinterSpectrum.from_psd(m.frequencies, m.series("xyz"))
        start = time.perf_counter()
        fits = {f.name: f for f in calibrate("klipper", spectrum)}
        baseline = time.perf_counter() - start
        print(f"{name}: Klipper calibration (baseline) {baseline:.1f} s")
        for builtin in ("zv", "mzv", "ei"):
            fit = fits[builtin]
            for target in TARGETS:
                start = time.perf_counter()
                r = sd.tune(path, firmware=target, max_smoothing=fit.smoothing)
                wall = time.perf_counter() - start
                ratio = r.vibrations / fit.vibrations if fit.vibrations > 0 else float("nan")
                print(
                    f"{name:13} {builtin:9} {target:8} {fit.smoothing:9.4f} "
                    f"{100 * fit.vibrations:10.3f} {100 * r.vibrations:10.3f} {ratio:6.3f} "
                    f"{r.shaper.n_impulses:2d} {wall:7.1f}"
                )
        start = time.perf_counter()
        r = sd.tune(path, firmware="kalico")
        print(
            f"{name}: default tune (kalico, bound = calibration's pick "
            f"{r.recommended}) {time.perf_counter() - start:.1f} s"
        )


if __name__ == "__main__":
    main()
