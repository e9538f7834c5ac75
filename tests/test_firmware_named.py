"""The firmware's own named shapers: what each firmware executes, pinned to numbers.

References: the formulas of shared/reference/firmware.md and the firmware sources' semantics
(Klipper shaper_defs.py, RRF AxisShaper.cpp 3.5/3.6, Marlin ft_motion/shaping.cpp), the
library's closed forms, and the residual vibration formula (seed Eq. 9.1-9.3).
"""

import numpy as np
import pytest

from shapedesign import firmware, library, residual_vibration


def vib(shaper, f, z):
    return float(residual_vibration(shaper, f, z))


@pytest.mark.parametrize("target", ["rrf-3.5", "rrf-3.6"])
def test_rrf_mzv_puts_the_smallest_amplitude_first_and_misses_its_mode(target):
    s = firmware.named(target, "mzv", 40.0, 0.1)
    # Smallest first: Klipper's (the library's) MZV amplitudes in reverse order.
    assert s.amplitudes == pytest.approx(library.mzv(40.0, 0.1).amplitudes[::-1], abs=1e-12)
    assert vib(s, 40.0, 0.1) == pytest.approx(0.1623, abs=2e-4)  # ~16 % at its own mode
    assert vib(library.mzv(40.0, 0.1), 40.0, 0.1) < 1e-12
    # Exact only undamped, where the reversal is a mirror image of a symmetric shaper.
    # (3.6 truncates 3/8 of the damped period to whole step clocks: V about 1e-4.)
    assert vib(firmware.named(target, "mzv", 40.0, 0.0), 40.0, 0.0) < 5e-4


@pytest.mark.parametrize("target", ["rrf-3.5", "rrf-3.6"])
@pytest.mark.parametrize("kind, lib", [("ei2", library.ei2), ("ei3", library.ei3)])
def test_rrf_multi_hump_ei_scales_fitted_times_by_the_damped_period(target, kind, lib):
    z = 0.2
    rrf, ref = firmware.named(target, kind, 40.0, z), lib(40.0, z)
    stretched = ref.times / np.sqrt(1.0 - z * z)
    assert np.max(np.abs(rrf.times - stretched)) <= 2.0 / 750_000  # 3.6 rounds to clocks
    # The last amplitude is 1 - sum of the fitted others, not the normalised fit.
    assert rrf.dc_gain == pytest.approx(1.0, abs=1e-12)


def test_rrf_zvd_family_is_the_exact_zvd_to_the_step_clock():
    clock = 1.0 / 750_000
    for kind, n in (("zvd", 1), ("zvdd", 2), ("zvddd", 3)):
        ref = library.zvdn(n, 47.3, 0.07)
        for target in ("rrf-3.5", "rrf-3.6"):
            s = firmware.named(target, kind, 47.3, 0.07)
            assert np.allclose(s.amplitudes, ref.amplitudes, atol=1e-12)
            assert np.max(np.abs(s.times - ref.times)) <= clock
    # 3.6 rounds the damped period to whole clocks, then divides in integers.
    t36 = firmware.named("rrf-3.6", "zvd", 47.3, 0.07).times * 750_000
    assert np.allclose(t36, np.round(t36), atol=1e-6)


def test_marlin_mzv_uses_the_zv_damping_factor():
    mzv = firmware.get_target("marlin-ft").named_type("mzv")
    formula = mzv.shaper(40.0, 0.1, clocked=False)
    assert vib(formula, 40.0, 0.1) == pytest.approx(0.0251, abs=1e-4)  # firmware.md: ~2.5 %
    k = np.exp(-0.1 * np.pi / np.sqrt(0.99))
    assert formula.amplitudes == pytest.approx(
        np.array([1, np.sqrt(2) * k, k * k]) / (1 + np.sqrt(2) * k + k * k)
    )
    # On the machine the echo spacing is rounded to the 1 kHz trajectory clock: 9.42 -> 9 ms.
    executed = firmware.named("marlin-ft", "mzv", 40.0, 0.1)
    assert executed.times * 1000 == pytest.approx([0.0, 9.0, 18.0])
    assert vib(executed, 40.0, 0.1) == pytest.approx(0.0468, abs=1e-4)


def test_marlin_ei_types_are_k_scaled_undamped_formulas_on_the_clock():
    s = firmware.named("marlin-ft", "ei", 40.0, 0.1, vtol=0.05)
    k = np.exp(-0.1 * np.pi / np.sqrt(0.99))
    raw = np.array([0.2625, 0.475 * k, 0.2625 * k * k])
    assert s.amplitudes == pytest.approx(raw / raw.sum(), abs=1e-7)  # Marlin's 32-bit floats
    assert not np.allclose(s.amplitudes, raw / raw.sum(), rtol=0, atol=1e-12)
    assert s.times * 1000 == pytest.approx([0.0, 13.0, 26.0])  # round(12.56 ms) = 13, then 2x
    s3 = firmware.named("marlin-ft", "3hei", 40.0, 0.1)
    assert s3.times[-1] * 1000 == pytest.approx(52.0)  # spacing rounded once, multiplied by 4
    with pytest.raises(ValueError, match="damping_ratio must be in"):
        firmware.named("marlin-ft", "zvd", 40.0, 0.0)  # M493 I takes 0.01..1


@pytest.mark.parametrize("z", [0.05, 0.1, 0.2])
@pytest.mark.parametrize("f", [30.0, 55.5])
def test_klipper_and_library_ei_family_agree(f, z):
    for kind, lib in (("ei", library.ei), ("2hump_ei", library.ei2), ("3hump_ei", library.ei3)):
        k, ref = firmware.named("klipper", kind, f, z), lib(f, z)
        assert np.max(np.abs(k.amplitudes - ref.amplitudes)) < 1e-9
        assert np.max(np.abs(k.times - ref.times)) < 1e-9
    for kind, lib in (("zv", library.zv), ("zvd", library.zvd), ("mzv", library.mzv)):
        assert firmware.named("klipper", kind, f, z).isclose(lib(f, z), atol=1e-12)


def test_klipper_ei_undamped_is_the_fit_not_the_exact_shaper():
    # Klipper evaluates its damped fit at zeta = 0 too; the library switches to the exact EI.
    k, ref = firmware.named("klipper", "ei", 40.0, 0.0), library.ei(40.0, 0.0)
    assert np.max(np.abs(k.amplitudes - ref.amplitudes)) == pytest.approx(6.125e-4, rel=1e-3)


def test_named_rejects_unknown_names_and_parameters():
    with pytest.raises(ValueError, match="unsupported shaper type 'zvdd'.*2hump_ei"):
        firmware.named("klipper", "zvdd", 40.0, 0.1)
    with pytest.raises(ValueError, match="has no named shaper"):
        firmware.named("rrf-3.6", "zv", 40.0, 0.1)
    with pytest.raises(ValueError, match="frequency must be in"):
        firmware.named("rrf-3.6", "zvd", 2000.0, 0.1)
    with pytest.raises(ValueError, match="unknown firmware target"):
        firmware.named("grbl", "zv", 40.0, 0.1)
    with pytest.raises(ValueError, match="rrf-3.5 or rrf-3.6"):
        firmware.named("rrf", "zvd", 40.0, 0.1)


def test_target_limits_are_exposed():
    t = firmware.TARGETS
    be = t["kalico-bleeding-edge"]
    assert (be.max_impulses, be.max_duration, be.accepts_custom) == (5, 0.2, True)
    assert not t["kalico"].accepts_custom and not t["klipper-0.13"].accepts_custom
    assert list(t) == [
        "klipper", "klipper-0.13", "kalico", "kalico-bleeding-edge", "rrf-3.5", "rrf-3.6",
        "marlin-ft",
    ]  # fmt: skip
    assert (t["rrf-3.6"].max_impulses, t["rrf-3.5"].max_impulses) == (5, 5)
    assert not t["klipper"].accepts_custom and not t["marlin-ft"].accepts_custom
    assert set(t["klipper"].named_types) == {"zv", "mzv", "zvd", "ei", "2hump_ei", "3hump_ei"}
    assert set(t["rrf-3.6"].named_types) == {"zvd", "zvdd", "zvddd", "mzv", "ei2", "ei3"}
    assert t["rrf-3.6"].clock == pytest.approx(1 / 750_000)
    assert t["marlin-ft"].clock == pytest.approx(1e-3)
    assert t["klipper"].check(library.ei(40.0)) != []  # named-only: the custom list never fits
