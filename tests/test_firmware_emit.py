"""emit -> parse: every shaper that leaves the library loads and runs as designed, or is refused.

Cross-checks the writers against the readers (each firmware's own semantics), for library
shapers at several frequencies and damping ratios, designed-like shapers with 2-25 impulses and
negative ones; and pins which targets refuse what, with the reason.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapedesign import Shaper, firmware, library, residual_vibration
from shapedesign.firmware import FirmwareLimitError
from shapedesign.firmware.base import AMPLITUDE_TOLERANCE, mismatch

TARGETS = list(firmware.TARGETS)
LIBRARY = [
    (name, f, z)
    for name in ("zv", "zvd", "zvdd", "mzv", "ei", "ei2", "ei3", "sna", "um_zv")
    for f, z in ((25.0, 0.0), (40.0, 0.1), (62.5, 0.05), (48.0, 0.2))
]


def round_trip(shaper, target):
    """The emitted text and the shaper the target executes for it (``None`` when refused)."""
    try:
        text = firmware.emit(shaper, target)
    except FirmwareLimitError as exc:
        assert exc.reasons and str(exc).startswith(f"{target} cannot load")
        return None, exc
    t = firmware.get_target(target)
    executed = firmware.parse(text, target, axis="x")
    assert mismatch(executed, shaper, AMPLITUDE_TOLERANCE, t.time_tolerance(shaper)) is None
    return text, executed


@pytest.mark.parametrize("name, f, z", LIBRARY)
def test_library_shapers_round_trip_or_are_refused(name, f, z):
    shaper = library.get_shaper(name, frequency=f, damping_ratio=z)
    loaded = {t for t in TARGETS if round_trip(shaper, t)[0] is not None}
    if shaper.n_impulses <= 5:  # Kalico bleeding-edge's custom list: 5 pulses, 0.2 s
        assert "kalico-bleeding-edge" in loaded
    if shaper.n_impulses <= 5 and np.all(
        (shaper.partial_sums > -1e-12) & (shaper.partial_sums < 1 + 1e-12)
    ):
        assert {"rrf-3.5", "rrf-3.6"} <= loaded


def test_named_forms_are_written_when_a_named_type_reproduces_the_shaper():
    assert "shaper_type_x: zvd" in firmware.emit(library.zvd(40.0, 0.1), "kalico")
    assert "shaper_type_x: ei(v_tol=0.1)" in firmware.emit(
        library.ei(40, 0.1, tolerance=0.1), "klipper"
    )
    assert 'M593 P"zvd" F40 S0.1' in firmware.emit(library.zvd(40.0, 0.1), "rrf-3.6")
    assert "shaper_type_y: 3hump_ei" in firmware.emit(library.ei3(55.0, 0.1), "klipper", axis="y")
    # What each firmware's own named type executes comes back as that same named line.
    for target in TARGETS:
        for kind in firmware.TARGETS[target].named_types:
            shaper = firmware.named(target, kind, 45.0, 0.08)
            text, executed = round_trip(shaper, target)
            assert text is not None, (target, kind)
            assert kind in text.lower()  # its own name first, though another type may fit


def test_marlin_refuses_shapers_its_named_types_cannot_reproduce():
    with pytest.raises(FirmwareLimitError, match="only its named shapers") as info:
        firmware.emit(library.ei(40.0, 0.1), "marlin-ft")
    # Klipper master and Kalico bleeding-edge run the damped EI fit; 0.13 and Kalico main not.
    assert info.value.carriers == ["klipper", "kalico-bleeding-edge", "rrf-3.5", "rrf-3.6"]
    with pytest.raises(FirmwareLimitError):
        firmware.emit(library.zvd(40.0, 0.0), "marlin-ft")  # M493 I takes 0.01 at least


def test_library_damped_mzv_is_marlins_mzv_at_other_numbers_but_the_clock_refuses_it():
    # Marlin's mzv(40, 0.1) is a different shaper, but both are [1, sqrt2 K, K^2] spaced by
    # 0.375 damped periods, with Marlin's K(I) = exp(-I pi / sqrt(1 - I^2)) in place of MZV's
    # exp(-0.75 zeta pi / sqrt(1 - zeta^2)), so I = 0.0752 and A = 39.91 Hz give MZV(40, 0.1).
    target = library.mzv(40.0, 0.1)
    marlin_mzv = firmware.get_target("marlin-ft").named_type("mzv")
    assert marlin_mzv.shaper(39.912404087, 0.075164603, clocked=False).isclose(target, atol=1e-8)
    # On the 1 kHz clock its echoes land at 9 and 18 ms: V at 40 Hz, damping 0.1, is 3.6 %
    # where the design leaves 0 — refused, naming the executed V.
    executed = marlin_mzv.shaper(39.912404, 0.075165)
    assert np.allclose(executed.times, [0.0, 0.009, 0.018])
    assert residual_vibration(executed, 40.0, 0.1) == pytest.approx(0.036, abs=5e-4)
    with pytest.raises(FirmwareLimitError, match=r"as executed it leaves V = .* a difference"):
        firmware.emit(target, "marlin-ft")
    with pytest.raises(FirmwareLimitError, match=r"as executed it leaves V ="):
        firmware.emit(library.zv(60.0, 0.2), "marlin-ft")  # 6.3 % where 0 was designed


def test_a_shaper_without_its_own_type_keeps_the_firmware_order():
    # Marlin's own MZV on its clock (10 ms echoes) is also its EI at vtol = 3 - 2 sqrt 2 (the
    # same amplitudes, the spacing of the other frequency): unnamed, the firmware's order wins.
    mzv = firmware.named("marlin-ft", "mzv", 37.5, 0.1)
    assert np.allclose(mzv.times, [0.0, 0.01, 0.02])
    for name, code in (("", "C5"), ("EI", "C5"), ("ZVD", "C5"), ("mzv", "C8")):
        shaper = Shaper(mzv.amplitudes, mzv.times, name=name)
        text, executed = round_trip(shaper, "marlin-ft")
        assert text.startswith(f"M493 S1 X {code} "), name
        assert executed.name == ("ei" if code == "C5" else "mzv")


def test_name_first_on_klipper():
    mzv = library.mzv(40.0, 0.1)
    for name in ("MZV", "mzv", "", "ZVD"):  # ZVD's type does not carry it: the others are tried
        text, executed = round_trip(Shaper(mzv.amplitudes, mzv.times, name=name), "klipper")
        assert "shaper_type_x: mzv\nshaper_freq_x: 40\ndamping_ratio_x: 0.1\n" in text, name
        assert executed.name == "mzv"
    ei = library.ei(40.0, 0.1)
    assert "shaper_type_x: ei\n" in round_trip(ei, "klipper")[0]


@pytest.mark.parametrize("target", ["rrf-3.5", "rrf-3.6"])
def test_rrf_two_impulse_shapers_use_a_line_the_parser_accepts(target):
    zv = library.zv(40.0, 0.1)
    text, executed = round_trip(zv, target)
    h = text.split(" H", 1)[1].split()[0]
    # 3.6 pads one T to four slots and rejects one H with it: a zero impulse is added there;
    # 3.5.3 repeats a single T for every H, so one H and one T load.
    assert len(h.split(":")) == (2 if target == "rrf-3.6" else 1)
    assert executed.n_impulses == 2


def test_limits_are_refused_with_the_reason_and_the_carriers():
    six = library.zvdn(4, 40.0, 0.1)
    for target in ("rrf-3.5", "rrf-3.6"):
        with pytest.raises(FirmwareLimitError, match="6 impulses, at most 5") as info:
            firmware.emit(six, target)
        assert info.value.carriers == []  # Kalico bleeding-edge's table holds 5 pulses too
    long = Shaper([0.3, 0.4, 0.3], [0.0, 0.1, 0.21])  # no named type has these amplitudes
    with pytest.raises(
        FirmwareLimitError, match=r"lasts 0.21 s, kalico-bleeding-edge takes at most 0.2 s"
    ) as info:
        firmware.emit(long, "kalico-bleeding-edge")
    assert "rrf-3.6" in info.value.carriers
    unnormalised = Shaper([0.5, 0.6], [0.0, 0.01])
    with pytest.raises(FirmwareLimitError, match="sum to 1.1"):
        firmware.emit(unnormalised, "kalico-bleeding-edge")
    with pytest.raises(FirmwareLimitError, match="no custom impulse list"):
        firmware.emit(Shaper([0.3, 0.4, 0.3], [0.0, 0.01, 0.021]), "kalico")
    outside = Shaper([1.2, -0.4, 0.2], [0.0, 0.005, 0.01])
    with pytest.raises(FirmwareLimitError, match="running sums leave"):
        firmware.emit(outside, "rrf-3.5")
    assert round_trip(outside, "rrf-3.6")[0] is not None
    assert round_trip(outside, "kalico-bleeding-edge")[0] is not None
    with pytest.raises(ValueError, match="rrf-3.5 or rrf-3.6"):
        firmware.emit(library.zvd(40.0), "rrf")
    with pytest.raises(ValueError, match="axis must be one of x, y"):
        firmware.emit(library.zvd(40.0), "kalico-bleeding-edge", axis="z")


@st.composite
def designed(draw):
    """Positive (or signed) shapers like a designer's: n impulses within 0.19 s, ΣA = 1."""
    n = draw(st.integers(2, 25))
    signed = draw(st.booleans())
    steps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n - 1, max_size=n - 1)))
    times = np.concatenate([[0.0], np.cumsum(steps)]) * draw(st.floats(0.01, 0.19)) / steps.sum()
    raw = np.array(draw(st.lists(st.floats(0.05, 1.0), min_size=n, max_size=n)))
    if signed and n >= 3:
        raw[1] = -0.5 * raw[1]
    return Shaper(raw / raw.sum(), times)


@settings(max_examples=25, deadline=None)
@given(designed())
def test_designed_shapers_round_trip_on_custom_targets(shaper):
    text, executed = round_trip(shaper, "kalico-bleeding-edge")
    # Every one up to 5 pulses fits Kalico bleeding-edge's limits (0.2 s, 5 pulses).
    assert (text is not None) == (shaper.n_impulses <= 5)
    for target in ("rrf-3.5", "rrf-3.6"):
        text, result = round_trip(shaper, target)
        fits = shaper.n_impulses <= 5 and (
            target == "rrf-3.6" or np.all((shaper.partial_sums >= 0) & (shaper.partial_sums <= 1))
        )
        assert (text is not None) == fits, (target, result)
    if shaper.n_impulses > 5:  # no named type has more than five impulses
        assert round_trip(shaper, "klipper-0.13")[0] is None
        assert round_trip(shaper, "kalico")[0] is None


def test_readme_printer_section_says_what_the_code_gives():
    import pathlib
    import re

    readme = (pathlib.Path(__file__).parents[1] / "README.md").read_text()
    section = readme.split("## 3D printers", 1)[1].split("\n## ", 1)[0]
    block = re.findall(r"```python\n(.*?)```", section, re.S)[0]
    import shapedesign as sd

    names = {"sd": sd}
    for line in block.splitlines():
        code, _, claim = line.partition("#")
        if "=" in code.split("(")[0]:
            exec(code, names)  # noqa: S102 - the README's own assignment
            continue
        text = eval(code, names)  # noqa: S307 - the README's own expression
        if isinstance(text, str):
            for part in claim.split("(")[0].split(" / "):
                assert part.strip() in text, (part, text)
        else:
            f = 40.0
            v = float(sd.residual_vibration(text, f, 0.1))
            percent = float(re.search(r"([\d.]+) %", claim).group(1))
            assert round(100 * v, 1) == pytest.approx(percent, abs=0.05 if percent < 10 else 0.5)


def test_two_axes_are_written_as_the_firmware_runs_them_together():
    zvd, mzv = library.zvd(40.0, 0.1), library.mzv(50.0, 0.1)
    text = firmware.emit_axes({"x": zvd, "y": mzv}, "klipper")
    assert text.count("[input_shaper]") == 1
    assert firmware.parse(text, "klipper", "x").isclose(zvd, atol=1e-12)
    assert firmware.parse(text, "klipper", "y").isclose(mzv, atol=1e-12)
    # Marlin FTM V2: C sets the type of both axes, so MZV on X and ZVD on Y cannot be had.
    x = firmware.named("marlin-ft", "mzv", 37.5, 0.1)
    y = firmware.named("marlin-ft", "zvd", 50.0, 0.1)
    with pytest.raises(FirmwareLimitError, match="axis x: .* read together"):
        firmware.emit_axes({"x": x, "y": y}, "marlin-ft")
    same = firmware.named("marlin-ft", "mzv", 50.0, 0.05)
    text = firmware.emit_axes({"x": x, "y": same}, "marlin-ft")
    assert firmware.parse(text, "marlin-ft", "y").isclose(same, atol=1e-9)
    with pytest.raises(FirmwareLimitError, match="one setting serves several axes"):
        firmware.emit_axes({"x": zvd, "y": library.zvd(45.0, 0.1)}, "rrf-3.6")


@settings(max_examples=20, deadline=None)
@given(
    n=st.integers(3, 10),
    fraction=st.floats(0.0, 1.0),
    f=st.floats(15.0, 150.0),
    z=st.floats(0.0, 0.5),
)
def test_master_generalised_mzv_off_the_grid(n, fraction, f, z):
    # Any accepted mzv(n, t) cancels its own mode exactly (an independent check of the pulse
    # formula by the sensitivity module) and goes through emit and parse as master runs it.
    from shapedesign.firmware.klipper_defs import MZV_T_SINGULAR_FROM

    top = min(MZV_T_SINGULAR_FROM[n], 0.5 * (n - 1) - 1e-3)
    t = round(0.5 + fraction * (top - 0.5), 4)
    shaper = firmware.named("klipper", "mzv", f, z, n=n, t=t)
    assert shaper.n_impulses == n and residual_vibration(shaper, f, z) < 1e-9
    text = firmware.emit(shaper, "klipper")
    assert "shaper_type_x: mzv" in text
    assert firmware.parse(text, "klipper").isclose(shaper, atol=1e-6)


def test_library_shapers_reach_each_release_as_designed_or_are_refused():
    ei3 = library.ei3(40.0, 0.2)
    text, executed = round_trip(ei3, "kalico-bleeding-edge")
    assert "shaper_type_x: custom" in text  # its own 3hump_ei is another shaper
    assert executed.isclose(ei3, atol=1e-12)
    assert "shaper_type_x: 3hump_ei" in round_trip(ei3, "klipper")[0]
    for target in ("klipper-0.13", "kalico"):  # the new EI forms are not passed off there
        with pytest.raises(FirmwareLimitError, match="only its named shapers"):
            firmware.emit(ei3, target)
        with pytest.raises(FirmwareLimitError):
            firmware.emit(library.ei(40.0, 0.1), target)
