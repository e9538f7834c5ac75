"""What the library's named shapers become when each firmware release runs them.

For every target of ``sd.firmware.TARGETS`` and every library shaper (ZV, MZV, ZVD, EI, 2-hump
and 3-hump EI at 40 Hz, damping 0.1 and 0.2): the form ``emit`` writes (the release's named type,
master's parameterised form, a custom list, or refused), and the residual vibration at the
design mode of the shaper the release executes beside the library's own (the baseline, same
run). A second table: the release's *own* type of that name at 40 Hz, 0.1, where it differs
from the library's. A third: RepRapFirmware 3.6's step clock on three at-tolerance designs —
the worst V of the free optimum as executed, and the duration and time of the on-clock design
against the free one.

    python benchmarks/firmware_releases.py            # all three tables
    python benchmarks/firmware_releases.py --quick    # the first table at damping 0.1 only
"""

from __future__ import annotations

import argparse
import time

import shapedesign as sd
from shapedesign.firmware import FirmwareLimitError

LIBRARY = ("zv", "mzv", "zvd", "ei", "ei2", "ei3")
#: The release's type of the library shaper's kind, where it has one (RRF and Marlin spell them
#: differently; RRF has no ZV).
OWN = {"ei2": ("2hump_ei", "ei2", "2hei"), "ei3": ("3hump_ei", "ei3", "3hei")}


def written(shaper, target: str) -> tuple[str, sd.Shaper | None]:
    """The form emit writes for ``shaper`` on ``target`` and the shaper the release runs."""
    try:
        text = sd.firmware.emit(shaper, target)
    except FirmwareLimitError as exc:
        reason = exc.reasons[0]
        return "refused: " + (reason[:58] + "..." if len(reason) > 60 else reason), None
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    form = next((ln for ln in lines if "shaper_type" in ln), lines[0])
    return form.split(";")[0].strip(), sd.firmware.parse(text, target)


def library_table(dampings) -> None:
    print("library shaper at 40 Hz -> what each release executes; V at the design mode (%)")
    print(f"{'shaper':>8} {'zeta':>5} {'target':>21} | {'V lib':>6} {'V run':>6} | written")
    print("-" * 100)
    for z in dampings:
        for name in LIBRARY:
            shaper = sd.library.get_shaper(name, frequency=40.0, damping_ratio=z)
            base = 100 * float(sd.residual_vibration(shaper, 40.0, z))
            for target in sd.firmware.TARGETS:
                form, run = written(shaper, target)
                v = "" if run is None else f"{100 * sd.residual_vibration(run, 40.0, z):6.2f}"
                print(f"{name:>8} {z:5.2f} {target:>21} | {base:6.2f} {v:>6} | {form}")
        print()


def own_table() -> None:
    print("the release's own type at 40 Hz, damping 0.1: V at 40 Hz (%) beside the library's")
    print(f"{'kind':>8} {'target':>21} {'type':>9} | {'V lib':>6} {'V own':>6} | impulses")
    print("-" * 70)
    for name in LIBRARY:
        lib = sd.library.get_shaper(name, frequency=40.0, damping_ratio=0.1)
        for target, t in sd.firmware.TARGETS.items():
            kinds = [k for k in OWN.get(name, (name,)) if k in t.named_types]
            if not kinds:
                continue
            own = sd.firmware.named(target, kinds[0], 40.0, 0.1)
            v_lib = 100 * float(sd.residual_vibration(lib, 40.0, 0.1))
            v_own = 100 * float(sd.residual_vibration(own, 40.0, 0.1))
            print(f"{name:>8} {target:>21} {kinds[0]:>9} | {v_lib:6.2f} {v_own:6.2f} | "
                  f"{own.n_impulses}")  # fmt: skip
    print()


def clock_table() -> None:
    cases = {
        "35-45 Hz, 0.1, 5 %": [dict(frequency={"min": 35, "max": 45}, damping_ratio=0.1,
                                    tolerance=0.05)],
        "40 + 73 Hz": [dict(frequency=40, damping_ratio=0.1, tolerance=0.05),
                       dict(frequency=73, damping_ratio=0.05, tolerance=0.05)],
        "30-60 Hz, 0.05, 8 %": [dict(frequency={"min": 30, "max": 60}, damping_ratio=0.05,
                                     tolerance=0.08)],
    }  # fmt: skip
    print("rrf-3.6 (750 kHz step clock): the free optimum as executed, and the on-clock design")
    print(f"{'problem':>20} | {'free T (s)':>11} {'exec worst':>10} {'ok':>3} | "
          f"{'clock T (s)':>11} {'dT/T':>8} {'ok':>3} | {'free s':>6} {'clock s':>7}")  # fmt: skip
    print("-" * 100)
    for label, modes in cases.items():
        free = sd.ShaperSpec.model_validate({"name": "f", "modes": modes})
        t0 = time.perf_counter()
        r_free = sd.design(free)
        t_free = time.perf_counter() - t0
        run = sd.firmware.parse(sd.firmware.emit(r_free.shaper, "rrf-3.6"), "rrf-3.6")
        rep = sd.verify(run, free)
        clocked = free.model_copy(update={"firmware": "rrf-3.6"})
        t0 = time.perf_counter()
        r_clock = sd.design(clocked)
        t_clock = time.perf_counter() - t0
        run2 = sd.firmware.parse(sd.firmware.emit(r_clock.shaper, "rrf-3.6"), "rrf-3.6")
        ok2 = sd.verify(run2, free).passed
        dt = 100 * (r_clock.shaper.duration / r_free.shaper.duration - 1)
        ok1, ok2 = ("yes" if ok else "no" for ok in (rep.passed, ok2))
        print(f"{label:>20} | {r_free.shaper.duration:11.7f} {rep.worst_vibration:10.7f} "
              f"{ok1:>3} | {r_clock.shaper.duration:11.7f} {dt:+7.3f}% {ok2:>3} | "
              f"{t_free:6.2f} {t_clock:7.2f}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the first table at 0.1 only")
    args = parser.parse_args()
    library_table((0.1,) if args.quick else (0.1, 0.2))
    if not args.quick:
        own_table()
        clock_table()


if __name__ == "__main__":
    main()
