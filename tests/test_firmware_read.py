"""Each firmware's reading of hand-written config text in its documented syntax.

The lines are written the way the firmwares' documentation shows them (Klipper
Resonance_Compensation.md / Config_Reference.md, Kalico's custom shaper, RRF M593 for 3.5 and
3.6, Marlin M493), not produced by our writers; the expected shapers are worked out by hand
from the firmware semantics in shared/reference/firmware.md.
"""

import numpy as np
import pytest

from shapedesign import Shaper, firmware, library, residual_vibration
from shapedesign.firmware import FirmwareConfigError

KLIPPER_DOC = """
[input_shaper]
shaper_freq_x: 45.2
shaper_type_x: mzv
shaper_freq_y: 37.6
shaper_type_y: ei
"""


@pytest.mark.parametrize("target", list(firmware.TARGETS)[:4])
def test_klipper_section_from_the_documentation(target):
    x = firmware.parse(KLIPPER_DOC, target, axis="x")
    y = firmware.parse(KLIPPER_DOC, target, axis="y")
    assert x.isclose(library.mzv(45.2, 0.1), atol=1e-12)  # damping_ratio defaults to 0.1
    # The damped EI fit on master and bleeding-edge; the old closed form (V = 0.05, K-scaled
    # undamped EI) on v0.13.0 and Kalico main.
    if target in ("klipper", "kalico-bleeding-edge"):
        assert y.isclose(library.ei(37.6, 0.1), atol=1e-12)
    else:
        k = np.exp(-0.1 * np.pi / np.sqrt(0.99))
        a = np.array([0.2625, 0.475 * k, 0.2625 * k * k])
        td = 1 / (37.6 * np.sqrt(0.99))
        assert y.isclose(Shaper(a / a.sum(), [0, td / 2, td]), atol=1e-12)
    assert firmware.parse(KLIPPER_DOC, target).isclose(x, atol=0)  # first axis found


def test_klipper_run_time_command_and_rejections():
    cmd = "SET_INPUT_SHAPER SHAPER_FREQ_X=52.5 SHAPER_TYPE_X=zvd DAMPING_RATIO_X=0.05"
    assert firmware.parse(cmd, "klipper").isclose(library.zvd(52.5, 0.05), atol=1e-12)
    custom = "[input_shaper]\nshaper_type_x: custom\nshaper_a_x: 1, 1\nshaper_t_x: 0, 0.01\n"
    with pytest.raises(FirmwareConfigError, match="unsupported shaper type 'custom'"):
        firmware.parse(custom, "klipper")
    with pytest.raises(FirmwareConfigError, match="shaper_freq_x"):
        firmware.parse("[input_shaper]\nshaper_type_x: zv\n", "klipper")
    off = "[input_shaper]\nshaper_type_x: zv\nshaper_freq_x: 0\n"  # 0 turns shaping off
    assert firmware.parse(off, "klipper") == Shaper([1.0], [0.0])
    for text, what in (
        ("shaper_type_x: MZV\nshaper_freq_x: 40", "case-sensitive"),
        ("shaper_type_x: ei\nshaper_freq_x: 40\ndamping_ratio_x: 0.5", r"\[0, 0.4\]"),
        ("shaper_type_x: mzv(n=11)\nshaper_freq_x: 40", "at most 10"),
    ):
        with pytest.raises(FirmwareConfigError, match=what):
            firmware.parse(text, "klipper")
    with pytest.raises(FirmwareConfigError, match="no shaper parameters|unsupported"):
        firmware.parse("shaper_type_x: mzv(n=4)\nshaper_freq_x: 40", "klipper-0.13")
    mixed = "SET_INPUT_SHAPER SHAPER_TYPE_X=MZV SHAPER_FREQ_X=40"  # the command lower-cases
    assert firmware.parse(mixed, "klipper").isclose(library.mzv(40, 0.1), atol=1e-12)
    with pytest.raises(FirmwareConfigError, match="no shaper_type"):
        firmware.parse("[printer]\nkinematics: corexy\n", "klipper")


def test_kalico_custom_lists():
    text = """[input_shaper]
shaper_type_y: custom
shaper_a_y: 1, 2,
   1  # a continuation line
shaper_t_y: 0.010, 0.0225, 0.035
"""
    s = firmware.parse(text, "kalico-bleeding-edge", axis="y")
    with pytest.raises(FirmwareConfigError, match="unsupported shaper type 'custom'"):
        firmware.parse(text, "kalico", axis="y")  # Kalico main has no custom type
    assert s.isclose(Shaper([0.25, 0.5, 0.25], [0.0, 0.0125, 0.025]), atol=1e-15)
    negative = (
        "SET_INPUT_SHAPER SHAPER_TYPE_X=custom SHAPER_A_X=1.5,-1,0.5 SHAPER_T_X=0,0.004,0.008"
    )
    assert firmware.parse(negative, "kalico-bleeding-edge").isclose(
        Shaper([1.5, -1, 0.5], [0, 0.004, 0.008])
    )
    bad = {
        "shaper_a_x: 1, 0.0005\nshaper_t_x: 0, 0.01": "non-zero",
        "shaper_a_x: 1, 1\nshaper_t_x: 0.01, 0": "not ordered",
        "shaper_a_x: 1, 1\nshaper_t_x: 0, 0.0005": "too small",
        "shaper_a_x: 1, 1\nshaper_t_x: 0, 0.25": "too large",
        "shaper_a_x: 1, 1, 1\nshaper_t_x: 0, 0.01": "same length",
        "shaper_a_x: -1, 0.5\nshaper_t_x: 0, 0.01": "sum up to a positive",
        f"shaper_a_x: {', '.join(['1'] * 6)}\nshaper_t_x: "
        + ", ".join(str(0.001 * i) for i in range(6)): "at most 5",
    }
    for body, message in bad.items():
        with pytest.raises(FirmwareConfigError, match=message):
            firmware.parse("[input_shaper]\nshaper_type_x: custom\n" + body, "kalico-bleeding-edge")


def test_the_same_m593_line_means_two_shapers():
    line = 'M593 P"custom" H0.25:0.5 T0.0125:0.025 ; a 3.5 user writes running sums'
    v35 = firmware.parse(line, "rrf-3.5")
    v36 = firmware.parse(line, "rrf-3.6")
    # RRF stores H and T as 32-bit floats: 0.0125 s is 0.012500000186 s (to 1e-9 here).
    assert v35.isclose(Shaper([0.25, 0.25, 0.5], [0.0, 0.0125, 0.0375]), atol=1e-9)
    assert v36.isclose(Shaper([0.25, 0.5, 0.25], [0.0, 0.0125, 0.025]), atol=1e-12)
    assert not v35.isclose(Shaper([0.25, 0.25, 0.5], [0.0, 0.0125, 0.0375]), atol=1e-12)
    # The numbers: a 3.5 EI / ZVD line read by 3.6 leaves 39 % / 42 % at 40 Hz.
    for shaper, expected in ((library.ei(40.0, 0.1), 0.389), (library.zvd(40.0, 0.1), 0.422)):
        text = firmware.emit(shaper, "rrf-3.5") if shaper.name == "EI" else None
        text = text or firmware.TARGETS["rrf-3.5"].write_custom(shaper, "x")
        moved = firmware.parse(text, "rrf-3.6")
        assert float(residual_vibration(moved, 40.0, 0.1)) == pytest.approx(expected, abs=1e-3)


@pytest.mark.parametrize("target", ["rrf-3.5", "rrf-3.6"])
def test_m593_named_state_and_rejections(target):
    s = firmware.parse('M593 P"zvd" F40.5 S0.1', target)
    assert np.allclose(s.amplitudes, library.zvd(40.5, 0.1).amplitudes, atol=1e-12)
    assert np.max(np.abs(s.times - library.zvd(40.5, 0.1).times)) <= 1 / 750_000
    # F without P selects zvd from power-on "none"; later lines change only what they name.
    assert firmware.parse("M593 F40.5 S0.1", target).isclose(s, atol=0)
    two = firmware.parse('M593 P"ei3" F30\nM593 S0.05 ; damping only', target)
    assert two.isclose(firmware.named(target, "ei3", 30.0, 0.05), atol=1e-14)
    assert firmware.parse('M593 P"none"', target) == Shaper([1.0], [0.0])
    # Two impulses: one H value and one T value. 3.6 pads the single T to four slots and
    # rejects the line; 3.5.3 repeats it for every H.
    if target == "rrf-3.6":
        with pytest.raises(FirmwareConfigError, match="Number of delays"):
            firmware.parse('M593 P"custom" H0.5 T0.0125', target)
    else:
        two = firmware.parse('M593 P"custom" H0.5 T0.0125', target)
        assert two.isclose(Shaper([0.5, 0.5], [0.0, 0.0125]), atol=1e-9)
        three = firmware.parse('M593 P"custom" H0.25:0.75 T0.01', target)
        assert three.isclose(Shaper([0.25, 0.5, 0.25], [0.0, 0.01, 0.02]), atol=1e-9)
    # RRF lower-cases the type and drops '-', '_' and spaces; H/T need F, S or P on the line.
    assert firmware.parse('M593 P"EI-3" F30', target).isclose(
        firmware.parse('M593 P"ei3" F30', target), atol=0
    )
    ignored = firmware.parse('M593 P"custom" H0.5:0.3 T0.01:0.02\nM593 H0.1:0.1', target)
    assert ignored.isclose(firmware.parse('M593 P"custom" H0.5:0.3 T0.01:0.02', target), atol=0)
    # Power-on damping: 0.1 on 3.5.3, 0.05 on 3.6.
    default = firmware.parse('M593 P"zvd" F40', target)
    s_default = 0.05 if target == "rrf-3.6" else 0.1
    assert default.isclose(firmware.parse(f'M593 P"zvd" F40 S{s_default}', target), atol=0)
    with pytest.raises(FirmwareConfigError, match="array too long"):
        firmware.parse('M593 P"custom" H0.1:0.1:0.1:0.1:0.1 T0.01:0.02:0.03:0.04:0.05', target)
    with pytest.raises(FirmwareConfigError, match="Unknown input shaper type 'zv'"):
        firmware.parse('M593 P"zv" F40', target)
    with pytest.raises(FirmwareConfigError, match="S1.5"):
        firmware.parse('M593 P"zvd" F40 S1.5', target)
    with pytest.raises(FirmwareConfigError, match="in quotes"):
        firmware.parse("M593 Pzvd F40", target)  # would otherwise be read as F alone
    with pytest.raises(FirmwareConfigError, match="no M593"):
        firmware.parse("G28\nM92 X80", target)


def test_m593_custom_without_t_spaces_impulses_half_a_damped_period():
    half = 0.5 / (40.0 * np.sqrt(1 - 0.1**2))
    s35 = firmware.parse('M593 P"custom" H0.4 F40 S0.1', "rrf-3.5")
    s36 = firmware.parse('M593 P"custom" H0.4 F40 S0.1', "rrf-3.6")
    assert s35.isclose(Shaper([0.4, 0.6], [0.0, half]), atol=1e-8)  # H0.4 as a 32-bit float
    assert s36.amplitudes == pytest.approx([0.4, 0.6]) and abs(s36.times[1] - half) < 2e-6


def test_marlin_m493_lines():
    s = firmware.parse("M493 S1 X C2 A40 I0.1 ; ZVD on X", "marlin-ft", axis="x")
    assert np.allclose(s.amplitudes, library.zvd(40.0, 0.1).amplitudes, atol=1e-12)
    assert s.times * 1000 == pytest.approx([0.0, 13.0, 26.0])
    both = "M493 S1 C8 A37.5 I0.15"  # no X/Y flag: both axes
    y = firmware.parse(both, "marlin-ft", axis="y")
    assert y.isclose(firmware.named("marlin-ft", "mzv", 37.5, 0.15), atol=1e-14)
    # FTM V2: C sets the type of every shaped axis; A, I, Q only the flagged ones.
    other = firmware.parse("M493 S1 Y C1 A40 I0.1", "marlin-ft", axis="x")
    assert other.isclose(firmware.named("marlin-ft", "zv", 37.0, 0.1), atol=1e-14)  # X's A, I
    two = "M493 S1 X C8 A40 I0.1 ; MZV meant for X\nM493 S1 Y C2 A50 I0.05 ; ZVD for Y"
    x, y = (firmware.parse(two, "marlin-ft", axis=a) for a in "xy")
    assert x.isclose(firmware.named("marlin-ft", "zvd", 40.0, 0.1), atol=1e-14)  # not MZV
    assert y.isclose(firmware.named("marlin-ft", "zvd", 50.0, 0.05), atol=1e-14)
    ei = firmware.parse("M493 X C5 A50 I0.1 Q0.1", "marlin-ft")
    assert ei.isclose(firmware.named("marlin-ft", "ei", 50.0, 0.1, vtol=0.1), atol=1e-14)
    for line, message in (("M493 C9", "ompensator"), ("M493 C2 A600", "Base Frequency"),
                          ("M493 C2 A40 I0", "Zeta"), ("M493 A40", "Wrong mode")):  # fmt: skip
        with pytest.raises(FirmwareConfigError, match=message):
            firmware.parse(line, "marlin-ft")
