"""Library arguments: a value that cannot be used raises, naming the argument, instead of being
silently dropped, coerced or turned into a meaningless result."""

from __future__ import annotations

import math

import numpy as np
import pytest
from cli_helpers import assert_bad_input, run

import shapedesign as sd
from shapedesign.export.files import export_shaper
from shapedesign.realtime import FilterState


@pytest.mark.parametrize(
    "amplitudes, times, name",
    [
        ([1.0, math.nan], [0.0, 1.0], "amplitudes"),
        ([0.5, 0.5], [0.0, math.inf], "times"),
        ([0.5, 0.5], [math.nan, 1.0], "times"),
        ([0.5, -math.inf], [0.0, 1.0], "amplitudes"),
        ([0.5, "x"], [0.0, 1.0], "amplitudes"),
    ],
)
def test_from_impulses_refuses_values_that_are_not_finite(amplitudes, times, name):
    with pytest.raises(ValueError, match=f"^{name} must"):
        sd.Shaper.from_impulses(amplitudes, times)


def test_from_impulses_still_merges_sorts_and_checks_tol():
    s = sd.Shaper.from_impulses([0.25, 0.5, 0.25], [1.0, 0.5, 0.5])
    assert s.isclose(sd.Shaper([0.75, 0.25], [0.0, 0.5]))
    with pytest.raises(ValueError, match="^tol must"):
        sd.Shaper.from_impulses([1.0], [0.0], tol=-1.0)


def test_filter_step_refuses_nan_like_process_and_keeps_its_state():
    f = sd.ShaperFilter(sd.library.zvd(10.0), sample_time=0.01)
    before = [f.step(1.0) for _ in range(3)]
    state = f.state
    for bad in (math.nan, math.inf, "1.0x", None):
        with pytest.raises(ValueError, match="^u must be"):
            f.step(bad)
    with pytest.raises(ValueError, match="block must be finite"):
        f.process([1.0, math.nan])
    assert f.samples == 3 and np.array_equal(f.state.pending, state.pending)
    assert before == [0.25, 0.25, 0.25]  # impulses at 0, 5 and 10 samples


def test_restore_refuses_a_state_holding_nan():
    f = sd.ShaperFilter(sd.library.zvd(10.0), sample_time=0.01)
    f.process(np.ones(4))
    data = f.state.to_dict()
    data["pending"][1] = math.nan
    with pytest.raises(ValueError, match="pending must be finite, got nan at index 1"):
        f.restore(FilterState.from_dict(data))
    with pytest.raises(ValueError, match="pending must be finite"):
        FilterState(pending=[0.0, math.inf], shaper=f.shaper, sample_time=0.01)


def test_scheduled_filter_state_refuses_nan():
    from shapedesign.realtime import ScheduledFilterState

    with pytest.raises(ValueError, match="history must be finite"):
        ScheduledFilterState(history=[0.0, math.nan], phase=[0.0, 0.0])


def test_a_sample_time_longer_than_the_shaper_is_refused_by_export():
    zv = sd.library.zv(4.0)  # 0.125 s
    for fmt in ("csv", "c"):
        with pytest.raises(ValueError, match=r"sample_time = 0\.5 s is longer than the shaper"):
            export_shaper(zv, fmt, sample_time=0.5)
    # On-grid shapers and single impulses are fine at any sample time.
    assert "0.5" in export_shaper(sd.Shaper([0.5, 0.5], [0.0, 0.5]), "csv", sample_time=0.5)
    assert export_shaper(sd.Shaper([1.0], [0.0]), "csv", sample_time=0.5)


def test_export_with_a_sample_time_longer_than_the_shaper_exits_2(tmp_path):
    shaper = tmp_path / "zv.json"
    shaper.write_text(sd.library.zv(4.0).to_json())
    out = tmp_path / "zv.csv"
    result = run("export", shaper, "--format", "csv", "--sample-time", "0.5", "-o", out)
    assert_bad_input(result, "zv.json", "sample_time = 0.5 s is longer than the shaper")
    assert not out.exists()


def test_zpetc_of_a_static_gain_is_its_inverse():
    c = sd.zpetc([2.0], [1.0])
    desired = np.array([0.0, 1.0, 2.0, 2.0])
    assert np.allclose(c.filter(desired), desired / 2.0)
    assert c.tracking_response(0.3) == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [{"amplitudes": [1.0], "times": [0.0]}, [1.0], None])
def test_vibration_functions_name_the_shaper_argument(bad):
    for function in (sd.residual_vibration, sd.vibration_derivative):
        with pytest.raises(TypeError, match="^shaper must be a Shaper"):
            function(bad, 1.0)
    with pytest.raises(TypeError, match="^shaper must be a Shaper"):
        sd.insensitivity(bad, 1.0)
