"""Seed §9.3 cases, reproduced: numbers behind Fig. 9.23-9.38 and the time each run takes.

Run by hand: ``python benchmarks/feedforward_seed_cases.py``. Prints tables; no assertions
(the tests pin the behaviour).
"""

from __future__ import annotations

import time

import numpy as np

from shapedesign.feedforward import (
    DelaySystem,
    FrictionSystem,
    Trajectory,
    as_shaper,
    discrete_closed_loop,
    simulate_delay_system,
    simulate_friction_system,
    zpetc,
)


def _timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def delay_cases() -> None:
    print("Delay system (seed §9.3.1): m = 1, b = 0.5, tau = 0.1 s, 10 Hz, r = 1 - cos(pi t)")
    print(f"{'K':>3} {'rho':>7} {'mode':>10} {'error':>6} {'max|e|':>10} {'growth':>8} "
          f"{'max|u|':>8} {'ms':>6}")  # fmt: skip
    path = Trajectory.cosine(0.5)
    for k in (1.0, 3.0, 7.0):
        system = DelaySystem(gain=k)
        for mode, err in (("none", 0.0), ("continuous", 0.0), ("continuous", 0.05),
                          ("continuous", 0.10), ("sampled", 0.0)):  # fmt: skip
            res, dt = _timed(
                simulate_delay_system, system, path, 10.0, feedforward=mode,
                mass_error=err, damping_error=err,
            )  # fmt: skip
            print(
                f"{k:3.0f} {system.spectral_radius:7.4f} {mode:>10} {err:6.2f} "
                f"{res.max_error:10.3g} {res.error_growth(2.0):8.2f} {res.max_effort:8.2f} "
                f"{1e3 * dt:6.1f}"
            )


def friction_cases() -> None:
    print("\nFriction system (seed §9.3.2): mA 1, mB 0.5, k 15, c 0.3, mu 0.3 (F_c = 2.94)")
    print(f"{'period':>6} {'K':>3} {'ff':>5} {'error':>6} {'rms A':>9} {'rms B':>9} "
          f"{'stick':>6} {'events':>6} {'ms':>6}")  # fmt: skip
    for period, duration in ((8.0, 20.0), (10.0, 25.0)):
        path = Trajectory.cosine(1.0 / period)
        for k in (1.0, 3.0, 5.0, 7.0, 9.0):
            system = FrictionSystem(gain=k)
            for ff, err in ((False, 0.0), (True, 0.0), (True, 0.05), (True, 0.1),
                            (True, 0.15), (True, 0.2)):  # fmt: skip
                model = system.with_model_error(err) if err else None
                res, dt = _timed(
                    simulate_friction_system, system, path, duration, feedforward=ff,
                    model=model,
                )  # fmt: skip
                print(
                    f"{period:6.0f} {k:3.0f} {ff!s:>5} {err:6.2f} {res.base_rms_error:9.3g} "
                    f"{res.appendage_rms_error:9.3g} {res.stick_fraction:6.2f} "
                    f"{len(res.events):6d} {1e3 * dt:6.1f}"
                )


def zpetc_cases() -> None:
    print("\nZPETC of the K = 3 delay loop (seed §9.3.4)")
    b, a, d = discrete_closed_loop(DelaySystem(gain=3.0))
    freqs = np.linspace(0.0, 5.0, 2001)
    for margin in (0.0, 0.05):
        c, dt = _timed(zpetc, b, a, d, margin=margin, sample_time=0.1)
        h = c.tracking_response(freqs)
        conv = as_shaper(c)
        print(
            f"margin {margin:4.2f}: preview {c.preview} samples, max|Im H| "
            f"{np.max(np.abs(h.imag)):.2e}, H(0) {h[0].real:.12f}, |H| in "
            f"[{np.min(h.real):.3f}, {np.max(h.real):.3f}], shaper: {conv.status}, "
            f"{1e3 * dt:.2f} ms"
        )
        if conv.success:
            print(f"    {conv.shaper}")


if __name__ == "__main__":
    delay_cases()
    friction_cases()
    zpetc_cases()
