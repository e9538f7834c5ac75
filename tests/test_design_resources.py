"""No spec may blow up memory or run unbounded (issue 11, item 1), and per-impulse amplitude
bounds mean what they say (item 4).

Each hard case runs in a child process under an address-space limit (``RLIMIT_AS``) and a
wall-clock timeout, so a regression fails the test instead of taking the machine down: the
answer must come back (a verified shaper, a failure status, or a refusal naming the field).
"""

from __future__ import annotations

import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.design.extract import merge_runs
from shapedesign.design.resources import DEFAULT_MEMORY_LIMIT_MB, ResourceError, check, estimate

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from _child import run_child  # noqa: E402  (the benchmarks' bounded child process)

# Address space of a child: the default budget plus the interpreter, numpy, CasADi and Clarabel.
_ADDRESS_MB = DEFAULT_MEMORY_LIMIT_MB + 1500
# Generous: these runs take seconds on an idle 2-core machine; a regression takes minutes.
_TIMEOUT = 150


def _band(lo, hi, tol=0.05):
    return {"frequency": {"min": lo, "max": hi}, "tolerance": tol}


def _zv(f):
    return {"frequency": f, "zero_vibration": True}


def _design(problem: dict) -> dict:
    """Design ``problem`` in a child process under the limits (see benchmarks/_child.py)."""
    out = run_child(problem, ROOT, timeout=_TIMEOUT, address_limit_mb=_ADDRESS_MB)
    assert out["outcome"] == "ok", out
    if out["status"] == "refused":
        out["refused"] = out["message"]
    return out


# -- refused before any work -------------------------------------------------------------------
REFUSED = {
    # 1e-9 s on a 1 Hz mode: 4e10 slots up to the search cap (21 GB until killed before).
    "sample_time 1e-9": ({"modes": [_zv(1.0)], "sample_time": 1e-9}, "sample_time"),
    # A spectrum to 5 kHz: a 1 us grid over 0.5 s solved whole (MemoryError before).
    "spectrum to 5 kHz": (
        {
            "objective": "min-weighted-vibration",
            "max_duration": 0.5,
            "spectrum": {"frequencies": [1, 10, 100, 1000, 5000], "weights": [1] * 5},
        },
        "resolution.time_step",
    ),
    # 20 convolved modes: at least 2^20 impulses (minutes before).
    "20 convolved modes": (
        {"modes": [_zv(1.0 + 0.37 * i) for i in range(20)], "multimode": "convolved"},
        "multimode",
    ),
}


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_over_budget_specs_are_refused_with_the_numbers(name):
    problem, field = REFUSED[name]
    out = _design(problem)
    assert "refused" in out, out
    text = out["refused"]
    assert text.startswith(f"field {field}:"), text
    assert "MB" in text and "budget" in text and "to fit, use" in text


def test_memory_limit_from_the_problem_and_the_cli(tmp_path):
    problem = {"modes": [_band(0.8, 1.2)], "sample_time": 1e-5}
    spec = sd.ShaperSpec(**problem)
    assert check(spec).within_budget
    peak_mb = estimate(spec).peak / 2**20
    tight = sd.ShaperSpec(**problem, resources={"memory_limit": peak_mb / 2})
    with pytest.raises(ResourceError, match="field sample_time: .*budget"):
        sd.design(tight)
    from shapedesign.cli import main

    path = tmp_path / "p.yaml"
    path.write_text(
        "modes:\n  - frequency: {min: 0.8, max: 1.2}\n    tolerance: 0.05\nsample_time: 1.0e-5\n"
    )
    assert main(["solve", str(path), "--memory-limit", f"{peak_mb / 2:g}"]) == 2
    assert main(["solve", str(path), "--memory-limit", "-3"]) == 2


# -- answered within the budget ----------------------------------------------------------------
ANSWERED = {
    # Modes at 0.5-0.7 Hz and 50-60 Hz: a 4.8 GiB array and MemoryError after 66 s before.
    "0.5-0.7 Hz + 50-60 Hz": ({"modes": [_band(0.5, 0.7), _band(50, 60)]}, True),
    # Zero vibration at 0.3, 10 and 25 Hz (MemoryError before).
    "0.3, 10, 25 Hz": ({"modes": [_zv(0.3), _zv(10.0), _zv(25.0)]}, True),
    # A 1 Hz ZV on a 0.1 ms controller grid (4 GB and minutes before): two impulses 0.5 s apart.
    "sample_time 1e-4": ({"modes": [_zv(1.0)], "sample_time": 1e-4}, True),
    # Every slot >= 0.5 and summing to 1: at most two slots (28 s and 5.7 GB before).
    "amplitudes.min 0.5": (
        {"modes": [_band(0.8, 1.2)], "amplitudes": {"min": 0.5, "max": 1.0}},
        False,
    ),
    # Partial sums pinned to 1: only the unit impulse (71 s and 8.2 GB before).
    "partial_sums {1, 1}": (
        {
            "modes": [_band(0.8, 1.2)],
            "amplitudes": {"min": -1.0, "max": 1.0},
            "partial_sums": {"min": 1.0, "max": 1.0},
        },
        False,
    ),
    # Impulses of at most 0.01 (9.7 GB building the CasADi polish before): no polish of 100
    # impulses is built, and no per-impulse shaper is claimed.
    "amplitudes.max 0.01": (
        {"modes": [_band(0.8, 1.2)], "amplitudes": {"min": 0.0, "max": 0.01}},
        False,
    ),
}


@pytest.mark.parametrize("name", sorted(ANSWERED))
def test_hard_specs_are_answered_within_the_budget(name):
    problem, success = ANSWERED[name]
    out = _design(problem)
    assert "refused" not in out, out
    assert out["peak_mb"] < DEFAULT_MEMORY_LIMIT_MB
    assert out["success"] is success, out["message"]
    if success:
        shaper = sd.Shaper(out["amplitudes"], out["times"])
        assert sd.verify(shaper, problem).passed
    if name == "sample_time 1e-4":
        np.testing.assert_allclose(out["times"], [0.0, 0.5], atol=1e-9)
    if name == "amplitudes.max 0.01":
        assert "no shaper with every impulse within the amplitude bounds" in out["message"]


def test_export_on_a_1ns_grid_stays_small():
    # The shaper moved onto a 1e-9 s grid: a few occupied slots, not 10^9 (29 GiB before).
    tracemalloc.start()
    try:
        taps = sd.library.zvd(1.0).discretize(1e-9)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert taps.n_impulses <= 6 and taps.amplitudes.sum() == pytest.approx(1.0)
    assert peak < 2**20


def test_sweep_count_is_capped():
    from shapedesign.batch.parameter_sweep import MAX_POINTS, parse_range

    with pytest.raises(ValueError, match="COUNT 100,000,000 exceeds"):
        parse_range("0.5:2:100000000")
    assert parse_range(f"0.5:2:{MAX_POINTS}").size == MAX_POINTS


# -- per-impulse amplitude bounds (item 4) -----------------------------------------------------
@pytest.mark.parametrize("bounds", [(-0.464, 1.0), (0.0, 0.1)])
def test_per_impulse_bounds_hold_or_the_design_fails(bounds):
    lo, hi = bounds
    problem = {"modes": [_band(0.8, 1.2)], "amplitudes": {"min": lo, "max": hi}}
    out = _design(problem)
    a, t = np.asarray(out["amplitudes"]), np.asarray(out["times"])
    # Impulses closer than a design-grid step act as one: merge such runs, then check.
    dt = 1.0 / (200 * 1.2)
    grid_t = np.arange(int(round(t[-1] / dt)) + 1) * dt
    on_grid = np.allclose(t / dt, np.round(t / dt), atol=1e-6)
    merged = a
    if on_grid:
        grid_a = np.zeros(grid_t.size)
        grid_a[np.round(t / dt).astype(int)] = a
        merged = merge_runs(grid_a, grid_t, zero=1e-12).amplitudes
    within = bool(np.all((merged >= lo - 1e-6) & (merged <= hi + 1e-6)))
    if out["success"]:
        assert within, (merged, out["message"])
        assert sd.verify(sd.Shaper(a, t), problem).passed
    else:
        assert "no shaper with every impulse within the amplitude bounds" in out["message"]
