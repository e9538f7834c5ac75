"""Benchmark: residual vibration of a 3-impulse shaper on 1,000 x 1,000 (frequency, damping) points.

Run by hand (no assertions)::

    python benchmarks/sensitivity.py

Target (issue 2): "well under a second" for ``sd.residual_vibration`` on the full grid. Printed
beside a baseline measured in the same run: the same numbers from a plain Python loop over the
impulses with NumPy arrays per impulse (what a straightforward implementation of Eq. 9.1-9.3
does), and the scalar triple loop on a 100 x 100 sub-grid, scaled up.

Second table (issue 3, item 5): the verifier's dense grid for a damping range (1,420 frequencies
x 220 damping ratios) with 3- and 5-impulse shapers. ``sd.residual_vibration`` now sums one
kernel column per impulse in real arithmetic; "before" is the complex kernel matrix times the
amplitudes, which is what it computed until then (the same kernel helper, evaluated whole).
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from shapedesign import library
from shapedesign.sensitivity import _complex_kernel, residual_vibration

N = 1000
REPEATS = 5


def per_impulse_loop(shaper, f, z):
    """Eq. 9.1-9.3 with one NumPy pass per impulse (baseline)."""
    w = 2 * np.pi * f
    wd = w * np.sqrt(1 - z * z)
    tn = shaper.times[-1]
    c = np.zeros(np.broadcast(f, z).shape)
    s = np.zeros_like(c)
    for a, t in zip(shaper.amplitudes, shaper.times, strict=True):
        decay = a * np.exp(z * w * (t - tn))
        c += decay * np.cos(wd * t)
        s += decay * np.sin(wd * t)
    return np.hypot(c, s)


def scalar_loop(shaper, fs, zs):
    out = np.empty((zs.size, fs.size))
    for i, z in enumerate(zs):
        for j, f in enumerate(fs):
            w = 2 * math.pi * f
            wd = w * math.sqrt(1 - z * z)
            c = s = 0.0
            for a, t in zip(shaper.amplitudes, shaper.times, strict=True):
                e = a * math.exp(z * w * (t - shaper.times[-1]))
                c += e * math.cos(wd * t)
                s += e * math.sin(wd * t)
            out[i, j] = math.hypot(c, s)
    return out


def median_time(fn, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def kernel_matrix(shaper, f, z):
    """The previous evaluation: the (points x impulses) complex kernel times the amplitudes."""
    ff, zz = np.broadcast_arrays(f, z)
    t = shaper.times
    kernel = _complex_kernel(t, ff.ravel(), zz.ravel(), float(t.max()))
    return np.abs(kernel @ shaper.amplitudes).reshape(ff.shape)


def dense_verification_table():
    f = np.linspace(0.8, 1.2, 1420)[None, :]
    z = np.linspace(0.0, 0.1, 220)[:, None]
    print(f"dense verification grid {f.size} x {z.size} (median of {REPEATS})")
    for shaper in (library.ei(1.0), library.ei2(1.0)):
        t_new, v = median_time(lambda s=shaper: residual_vibration(s, f, z))
        t_old, v_old = median_time(lambda s=shaper: kernel_matrix(s, f, z))
        assert np.allclose(v, v_old, atol=1e-13)
        print(
            f"  {shaper.n_impulses}-impulse {shaper.name:4s} sd.residual_vibration "
            f"{t_new * 1e3:7.1f} ms   before (kernel matrix) {t_old * 1e3:7.1f} ms"
        )


def main():
    shaper = library.zvd(1.0)
    f = np.linspace(0.2, 3.0, N)[None, :]
    z = np.linspace(0.0, 0.9, N)[:, None]
    t_lib, v = median_time(lambda: residual_vibration(shaper, f, z))
    t_loop, v_loop = median_time(lambda: per_impulse_loop(shaper, f, z))
    sub_f, sub_z = f.ravel()[::10], z.ravel()[::10]
    t_scalar, v_scalar = median_time(lambda: scalar_loop(shaper, sub_f, sub_z), repeats=1)
    assert np.allclose(v, v_loop, atol=1e-12) and np.allclose(v[::10, ::10], v_scalar, atol=1e-12)
    print(f"3-impulse ZVD, {N} x {N} points (median of {REPEATS})")
    print(f"  sd.residual_vibration     {t_lib * 1e3:8.1f} ms   (target: well under 1000 ms)")
    print(f"  per-impulse NumPy loop    {t_loop * 1e3:8.1f} ms   (baseline)")
    print(f"  scalar Python loop        {t_scalar * 100 * 1e3:8.1f} ms   (100 x 100, scaled x100)")
    dense_verification_table()


if __name__ == "__main__":
    main()
