"""Benchmark: time-optimal specified-insensitivity shapers, shapedesign.design against SLSQP.

Run by hand (no assertions)::

    python benchmarks/design.py           # I = 0.1 ... 0.9, zeta = 0 and zeta in [0, 0.1]
    python benchmarks/design.py --quick   # fewer bands, one repeat

For each band ``[f0 (1 - I/2), f0 (1 + I/2)]`` at Vtol = 5 % (f0 = 1 Hz) it prints the
duration reached and the median wall time of

* ``shapedesign.design(spec)`` end to end (search + polish + verification), and
* the method existing Python tools use: ``scipy.optimize.minimize(method="SLSQP")`` over the
  impulse amplitudes and times, started from the EI family (EI, two-hump and three-hump EI at
  the band centre), minimising the duration subject to ``V <= Vtol`` on the spec's design grid,
  ``sum A = 1`` and ``A >= 0``; the best verified start is its answer. Its time is that of all
  starts together (the method needs them: no single guess works across the bands).

Every shaper, from either method, is checked by :func:`shapedesign.verify.verify` on its dense
grid; an unverified shaper counts as a failure. Target (issue 3): single mode, zeta = 0,
I = 0.4, at most 0.3 s median end to end and never longer than SLSQP's duration.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings

import numpy as np
from scipy.optimize import minimize

from shapedesign import library
from shapedesign.sensitivity import vibration_kernels
from shapedesign.shaper import Shaper
from shapedesign.spec import ShaperSpec
from shapedesign.verify.single import verify

TOLERANCE = 0.05
F0 = 1.0
GUESSES = ("ei", "ei2", "ei3")


def band_spec(insensitivity: float, damping) -> ShaperSpec:
    """Positive, time-optimal shaper with V <= 5 % over the band of width I around F0."""
    half = 0.5 * insensitivity * F0
    return ShaperSpec(
        name=f"SI I={insensitivity:g}",
        modes=[
            {
                "frequency": {"min": F0 - half, "max": F0 + half},
                "damping_ratio": damping,
                "tolerance": TOLERANCE,
            }
        ],
    )


def design_grid(spec: ShaperSpec):
    """The spec's design grid (Mode.grid_counts), flattened: frequencies and damping ratios."""
    mode = spec.modes[0]
    n_f, n_z = mode.grid_counts(spec.resolution)
    (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
    f = np.linspace(f_lo, f_hi, n_f)
    z = np.linspace(z_lo, z_hi, n_z) if n_z > 1 else np.array([z_lo])
    ff, zz = np.meshgrid(f, z)
    return ff.ravel(), zz.ravel()


# -- the SLSQP baseline ---------------------------------------------------------------------------
def slsqp_from(guess: Shaper, freqs, zetas, tolerance=TOLERANCE):
    """SLSQP over x = (A_1..A_n, t_2..t_n), minimising t_n.

    Returns
    -------
    shaper : Shaper or None
        None when the result is not a valid impulse sequence.
    on_grid : bool
        SLSQP converged and the result meets ``V <= tolerance`` on the design grid.
    """
    n = guess.n_impulses

    def split(x):
        return x[:n], np.concatenate([[0.0], x[n:]])

    def vibration_margin(x):
        a, t = split(x)
        c, s = vibration_kernels(t, freqs, zetas, end_time=max(t[-1], t.max()))
        # tol^2 - V^2 is smooth where V is not (V = 0 at the zeros of the curve).
        return tolerance**2 - ((c @ a) ** 2 + (s @ a) ** 2)

    constraints = [
        {"type": "ineq", "fun": vibration_margin},
        {"type": "eq", "fun": lambda x: np.sum(x[:n]) - 1.0},
        {"type": "ineq", "fun": lambda x: np.diff(np.concatenate([[0.0], x[n:]]))},
    ]
    bounds = [(0.0, 1.0)] * n + [(0.0, None)] * (n - 1)
    x0 = np.concatenate([guess.amplitudes, guess.times[1:]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = minimize(
            lambda x: x[-1],
            x0,
            jac=lambda x: np.eye(x.size)[-1],
            method="SLSQP",
            bounds=bounds,
            constraints=constraints,
            options={"maxiter": 300, "ftol": 1e-10},
        )
    a, t = split(res.x)
    try:
        shaper = Shaper.from_impulses(np.clip(a, 0.0, None), t)
    except ValueError:
        return None, False
    on_grid = bool(res.success) and bool(np.all(vibration_margin(res.x) >= -1e-9))
    return shaper, on_grid


def guess_shaper(name: str, damping_mid: float) -> Shaper:
    # The multi-hump damped fits exist for 5 % only, which is what this benchmark uses.
    return library.get_shaper(name, frequency=F0, damping_ratio=damping_mid, tolerance=TOLERANCE)


def run_slsqp(spec: ShaperSpec):
    """SLSQP over the EI-family starts.

    Returns
    -------
    verified : float or None
        Shortest duration (s) among the starts that pass :func:`verify`.
    on_grid : float or None
        Shortest duration among the converged starts that meet the design grid only.
    failures : int
        Starts that did not give a verified shaper.
    """
    freqs, zetas = design_grid(spec)
    z_mid = spec.modes[0].nominal[1]
    verified, on_grid, failures = None, None, 0
    for name in GUESSES:
        shaper, grid_ok = slsqp_from(guess_shaper(name, z_mid), freqs, zetas)
        if shaper is not None and grid_ok:
            on_grid = shaper.duration if on_grid is None else min(on_grid, shaper.duration)
        if shaper is None or not verify(shaper, spec).passed:
            failures += 1
            continue
        verified = shaper.duration if verified is None else min(verified, shaper.duration)
    return verified, on_grid, failures


# -- shapedesign.design ----------------------------------------------------------------------------
def load_designer():
    try:
        from shapedesign.design import design
    except ImportError as exc:  # the designer may not be installed in this checkout yet
        print(f"(shapedesign.design not available: {exc}; its columns are blank)", file=sys.stderr)
        return None
    return design


def check_designed(result, spec: ShaperSpec):
    """(duration or None, failed?) of a DesignResult, verified again here (outside the timing)."""
    ok = bool(result.success) and result.shaper is not None and verify(result.shaper, spec).passed
    return (result.shaper.duration if ok else None), not ok


def timed(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return out, statistics.median(times)


def fmt(value, spec="{:.4f}"):
    return "-" if value is None else spec.format(value)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="three bands, one repeat")
    parser.add_argument("--repeats", type=int, default=None, help="timing repeats (default 3)")
    args = parser.parse_args(argv)
    bands = (0.2, 0.4, 0.8) if args.quick else tuple(round(0.1 * k, 1) for k in range(1, 10))
    repeats = args.repeats or (1 if args.quick else 3)
    dampings = ((0.0, "0"), ({"min": 0.0, "max": 0.1}, "[0,0.1]"))
    design = load_designer()

    header = (
        f"{'zeta':>8} {'I':>4} | {'design T (s)':>12} {'time (s)':>9} {'fail':>4} | "
        f"{'SLSQP T (s)':>11} {'time (s)':>9} {'fail':>5} | {'dT/T':>8}"
    )
    print(f"Vtol = {TOLERANCE:g}, f0 = {F0:g} Hz, median of {repeats} run(s); T = duration")
    print("SLSQP T: shortest verified start; * = no start verified, shortest meeting its grid")
    print(header)
    print("-" * len(header))
    for damping, label in dampings:
        for insensitivity in bands:
            spec = band_spec(insensitivity, damping)
            d_dur = d_time = None
            d_fail = "-"
            if design is not None:
                try:
                    result, d_time = timed(lambda s=spec: design(s), repeats)
                    d_dur, failed = check_designed(result, spec)
                    d_fail = "yes" if failed else "no"
                except Exception as exc:  # a crash of the designer is a failure, not a stop
                    d_fail = f"err: {type(exc).__name__}"
            (s_dur, s_grid, s_fail), s_time = timed(lambda s=spec: run_slsqp(s), repeats)
            s_text = fmt(s_dur) if s_dur is not None else fmt(s_grid) + ("*" if s_grid else "")
            s_ref = s_dur if s_dur is not None else s_grid
            rel = None if d_dur is None or s_ref is None else (d_dur - s_ref) / s_ref
            print(
                f"{label:>8} {insensitivity:>4.1f} | {fmt(d_dur):>12} {fmt(d_time, '{:.3f}'):>9} "
                f"{d_fail:>4} | {s_text:>11} {s_time:>9.3f} {s_fail:>3}/{len(GUESSES)} | "
                f"{fmt(rel, '{:+.2%}'):>8}"
            )
            sys.stdout.flush()


if __name__ == "__main__":
    main()
