"""The designer learns the firmware's limits: ``firmware:`` and ``max_impulses:`` in a problem.

Cross-checks: the limited design never beats the unlimited optimum (a lower bound on its
duration), it always loads on the target (emit succeeds, and the executed shaper is the
verified one), and an impossible limit is reported as infeasible with the best shaper found.
"""

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.design.limits import merge_to
from shapedesign.spec import ProblemError, parse_problem


def spec_for(band, firmware=None, tolerance=0.05, **extra):
    modes = [{"frequency": {"min": band[0], "max": band[1]}, "damping_ratio": 0.1,
              "tolerance": tolerance}]  # fmt: skip
    return parse_problem({"modes": modes, "firmware": firmware, **extra})


def test_a_design_that_fits_is_returned_unchanged():
    free = sd.design(spec_for((30, 70)))
    limited = sd.design(spec_for((30, 70), "kalico-bleeding-edge"))
    assert limited.success and limited.shaper.isclose(free.shaper, atol=1e-12)
    assert "loads on kalico-bleeding-edge" in limited.message
    sd.firmware.emit(limited.shaper, "kalico-bleeding-edge")


def test_an_rrf36_design_at_its_tolerance_is_made_for_the_step_clock():
    # The free optimum sits at its tolerance; RRF 3.6 rounds its delays to 750 kHz and it fails
    # as executed (V = 0.050005 against 0.05). The design is re-solved inside a margin and
    # returned as executed: it verifies after export -> read back, and costs a few 1e-5.
    free = sd.design(spec_for((35, 45)))
    executed_free = sd.firmware.parse(sd.firmware.emit(free.shaper, "rrf-3.6"), "rrf-3.6")
    assert not sd.verify(executed_free, spec_for((35, 45))).passed
    limited = sd.design(spec_for((35, 45), "rrf-3.6"))
    assert limited.success and "re-solved" in limited.message, limited.message
    executed = sd.firmware.parse(sd.firmware.emit(limited.shaper, "rrf-3.6"), "rrf-3.6")
    assert executed.isclose(limited.shaper, atol=1e-9)
    assert sd.verify(executed, spec_for((35, 45))).passed
    assert free.shaper.duration <= limited.shaper.duration <= 1.001 * free.shaper.duration
    assert np.allclose(limited.shaper.times * 750_000, np.rint(limited.shaper.times * 750_000))


def test_the_klipper_family_search_gives_master_parameterised_members():
    from shapedesign.design import firmware_forms
    from shapedesign.design.limits import _fast_objective
    from shapedesign.design.requirements import requirements
    from shapedesign.firmware.klipper import Klipper

    class Small(Klipper):  # master with a 4-pulse table: the search over n = 3, 4 and ei
        pulse_capacity = 4

    spec = spec_for((35, 45))
    value = _fast_objective(spec, requirements(spec))
    found = firmware_forms.family_candidates(spec, Small(), value, 40.0)
    assert [(s.name, s.n_impulses) for s in found] == [("ei", 3), ("mzv", 3), ("mzv", 4)]
    plain_ei = sd.firmware.named("klipper", "ei", 41.0, 0.1)
    assert value(found[0]) <= value(plain_ei)  # v_tol searched from its default, 0.05
    for shaper in found:
        text = sd.firmware.emit(shaper, "klipper")
        assert "mzv(n=" in text or "ei(v_tol=" in text or "shaper_type_x: mzv\n" in text
        assert sd.firmware.parse(text, "klipper").isclose(shaper, atol=1e-6)
    assert firmware_forms.family_candidates(spec, sd.firmware.get_target("kalico"), value, 40) == []


def test_fewer_impulses_than_the_optimum_needs():
    free = sd.design(spec_for((30, 60)))
    assert free.success and free.shaper.n_impulses == 4
    limited = sd.design(spec_for((30, 60), max_impulses=3))
    assert limited.success, limited.message
    assert limited.shaper.n_impulses <= 3 and limited.verification.passed
    assert limited.shaper.duration >= free.shaper.duration  # the unlimited optimum bounds it
    assert limited.statistics["unlimited_impulses"] == 4


@pytest.mark.parametrize("target", ["klipper", "marlin-ft"])
def test_named_only_targets_get_one_of_their_named_shapers(target):
    result = sd.design(spec_for((35, 55), target))
    assert result.success, result.message
    text = sd.firmware.emit(result.shaper, target)  # loads, by name
    executed = sd.firmware.parse(text, target)
    assert np.max(np.abs(executed.amplitudes - result.shaper.amplitudes)) < 1e-6
    assert sd.verify(executed, spec_for((35, 55))).passed


def test_an_impossible_limit_is_infeasible_with_the_best_shaper():
    zvd = parse_problem(
        {
            "modes": [
                {"frequency": 40.0, "damping_ratio": 0.1, "zero_vibration": True, "derivatives": 1}
            ],
            "max_impulses": 2,
        }  # fmt: skip
    )
    result = sd.design(zvd)
    assert result.status == sd.DesignStatus.INFEASIBLE and not result.success
    assert result.shaper is None or result.shaper.n_impulses <= 2
    assert "2 impulses" in result.message


def test_merge_to_keeps_weight_and_large_impulses():
    s = sd.library.zvdn(4, 40.0, 0.1)  # 6 impulses
    m = merge_to(s, 3)
    assert m.n_impulses == 3 and m.dc_gain == pytest.approx(1.0)
    assert m.times[0] == 0.0 and m.duration <= s.duration


def test_problem_keys_are_validated():
    with pytest.raises(ProblemError, match="rrf-3.5 or rrf-3.6"):
        spec_for((30, 60), "rrf")
    with pytest.raises(ProblemError, match="unknown firmware target"):
        spec_for((30, 60), "grbl")
    with pytest.raises(ProblemError, match="max_impulses"):
        spec_for((30, 60), max_impulses=0)
    assert spec_for((30, 60), "RRF-3.6").firmware == "rrf-3.6"
