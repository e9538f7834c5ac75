"""Residual payload sway of a hoisting crane: fixed vs scheduled shapers (nonlinear simulation).

Run by hand: ``python benchmarks/realtime_hoisting.py``. A trolley speed command of 0.5 m/s
(speed loop, :class:`shapedesign.plants.Crane` with ``input="velocity"``) runs while the cable
is hoisted or lowered along a cosine profile; the command is shaped by

* nothing (``unshaped``);
* a ZVD designed at the mid cable length (``fixed mid``);
* :class:`~shapedesign.realtime.ScheduledShaperFilter` on a 7-entry ZVD table over
  2-8 m, with ``timing="time"`` and ``timing="phase"`` and each interpolation.

It prints the residual sway (metres, read by :func:`shapedesign.plants.simulate` once the command
has settled) and, for the table itself, the worst residual vibration ``V`` between entries.
An undamped ZVD has the same amplitudes and the same impulse phases (0, pi, 2 pi) at every cable
length, so with ``timing="phase"`` the three interpolations give the same command here; they
differ for tables whose damping or shaper type changes along the parameter.
"""

from __future__ import annotations

import numpy as np

from shapedesign import library
from shapedesign.plants import Crane, simulate
from shapedesign.realtime import (
    SCHEDULE_INTERPOLATIONS,
    ScheduledShaperFilter,
    ShaperFilter,
    ShaperSchedule,
)
from shapedesign.sensitivity import residual_vibration

G = 9.81
DT = 0.01
SPEED = 0.5


def crane_hz(length):
    return np.sqrt(G / np.asarray(length, dtype=float)) / (2 * np.pi)


def cosine_profile(l0: float, l1: float, duration: float):
    """Cable length L(t) moving from l0 to l1 along half a cosine, and dL/dt."""

    def length(t):
        s = min(max(t / duration, 0.0), 1.0)
        return l0 + (l1 - l0) * 0.5 * (1 - np.cos(np.pi * s))

    def rate(t):
        if not 0.0 < t < duration:
            return 0.0
        return (l1 - l0) * 0.5 * np.pi / duration * np.sin(np.pi * t / duration)

    return length, rate


def main() -> None:
    table = np.linspace(2.0, 8.0, 7)
    schedules = {
        i: ShaperSchedule.from_function(
            table, lambda L: library.zvd(crane_hz(L)), i, frequency=crane_hz
        )
        for i in SCHEDULE_INTERPOLATIONS
    }
    sweep = np.linspace(2.0, 8.0, 601)
    print("worst V of the interpolated table between entries (at the true mode):")
    for i, s in schedules.items():
        print(f"  {i:<8} {s.residual_vibration(sweep).max():.2e}")
    fixed = library.zvd(float(crane_hz(5.0)))
    print(f"  fixed ZVD at 5 m over 2-8 m: {residual_vibration(fixed, crane_hz(sweep)).max():.3f}")
    print()

    scenarios = [
        ("lower 2->8 m in 20 s, move 10 s", 2.0, 8.0, 20.0, 10.0),
        ("hoist 8->2 m in 20 s, move 10 s", 8.0, 2.0, 20.0, 10.0),
        ("lower 2->8 m in 8 s, move 5 s", 2.0, 8.0, 8.0, 5.0),
        ("hoist 8->2 m in 8 s, move 5 s", 8.0, 2.0, 8.0, 5.0),
        ("lower 2->8 m in 40 s, move 20 s", 2.0, 8.0, 40.0, 20.0),
    ]
    columns = ["unshaped", "fixed mid"] + [
        f"{t}/{i}" for t in ("time", "phase") for i in SCHEDULE_INTERPOLATIONS
    ]
    print("residual sway, metres (trolley at 0.5 m/s; smaller is better)")
    print(f"{'scenario':<34}" + "".join(f"{c:>15}" for c in columns))
    for label, l0, l1, hoist, move in scenarios:
        length, rate = cosine_profile(l0, l1, hoist)
        crane = Crane(length, input="velocity", cable_rate=rate)
        t = np.arange(0.0, hoist + 30.0, DT)
        base = np.where(t < move, SPEED, 0.0)
        measured = np.array([length(ti) for ti in t])
        commands = [base, ShaperFilter(fixed, DT).process(base)]
        for timing in ("time", "phase"):
            for i in SCHEDULE_INTERPOLATIONS:
                f = ScheduledShaperFilter(schedules[i], DT, timing)
                commands.append(f.process(base, measured))
        sway = [simulate(crane, c, t, method="RK45").residual_vibration for c in commands]
        print(f"{label:<34}" + "".join(f"{v:>15.4f}" for v in sway))


if __name__ == "__main__":
    main()
