"""``max_impulses`` as a search with an honest outcome (issue 24).

A limit the search meets returns a verified shaper within it; one it does not meet is
``not-found`` -- a search that found nothing has proven nothing -- with the best shaper found
within the limit and the shortest verified one found just above it (``above_limit``); only a
limit that is proven too small (zero vibration with ``n`` derivatives needs ``n + 2`` impulses,
one impulse leaves ``V = 1``) is ``infeasible``. The statuses flow to the command line's exit
code and JSON like every other failure. Cross-checks: the unlimited optimum bounds every
shaper of the spec from below, and every shaper returned passes the independent verifier on a
grid far denser than the design's.
"""

import json

import numpy as np
import pytest
from cli_helpers import run, write

import shapedesign as sd
from shapedesign.spec import parse_problem


def _band(lo, hi, tol=0.05):
    return {"frequency": {"min": lo, "max": hi}, "damping_ratio": 0.0, "tolerance": tol}


# One wide band: 5 impulses at the optimum; two impulses cannot hold 5 % over 0.5-1.5 Hz
# (V of a pair is |a1 + a2 exp(j w T)|, at most 5 % only near one frequency), but nothing
# proves that to the search, which must say so.
WIDE = [_band(0.5, 1.5)]
THREE = [_band(0.9, 1.1), _band(4.0, 4.9), _band(18.0, 22.0)]


@pytest.fixture(scope="module")
def wide_two():
    lines = []
    spec = parse_problem({"modes": WIDE, "max_impulses": 2})
    return sd.design(spec, progress=lines.append), lines


def test_a_limit_the_search_cannot_meet_is_not_found_not_infeasible(wide_two):
    result, _ = wide_two
    assert result.status is sd.DesignStatus.NOT_FOUND and not result.success
    assert result.status == "not-found" and result.status != "infeasible"
    assert "search" in result.message and "not a proof" in result.message
    # The best shaper found within the limit: at most 2 impulses, failing the tolerance.
    assert result.shaper is not None and result.shaper.n_impulses <= 2
    assert result.verification is not None and not result.verification.passed
    assert result.verification.worst_vibration > 0.05


def test_not_found_carries_the_shortest_verified_shaper_above_the_limit(wide_two):
    result, _ = wide_two
    above = result.above_limit
    assert above is not None and above.n_impulses > 2
    free = sd.design(sd.ShaperSpec(modes=WIDE))
    assert free.success
    dense = parse_problem({"modes": WIDE, "resolution": {"verify_factor": 100}})
    assert sd.verify(above, dense).passed
    # No shaper of the spec is shorter than its time-optimal one.
    assert above.duration >= free.shaper.duration * (1 - 1e-9)
    assert above.n_impulses <= free.shaper.n_impulses
    assert f"{above.n_impulses} impulses" in result.message
    doc = result.to_dict()
    assert doc["status"] == "not-found" and doc["success"] is False
    assert doc["above_limit"]["times"] == pytest.approx(list(above.times))


def test_the_search_reports_its_progress(wide_two):
    _, lines = wide_two
    assert lines and all(isinstance(line, str) for line in lines)
    assert any("without the limits" in line for line in lines)
    assert any("max_impulses 2" in line for line in lines)


@pytest.mark.parametrize(
    ("mode", "limit", "needs"),
    [
        ({"frequency": 2.0, "zero_vibration": True, "derivatives": 2}, 3, "4 impulses"),
        ({"frequency": 2.0, "damping_ratio": 0.1, "zero_vibration": True}, 1, "2 impulses"),
        (_band(0.8, 1.2, 0.5), 1, "one impulse"),
    ],
)
def test_a_limit_proven_too_small_stays_infeasible(mode, limit, needs):
    result = sd.design(parse_problem({"modes": [mode], "max_impulses": limit}))
    assert result.status is sd.DesignStatus.INFEASIBLE and not result.success
    assert "proven" in result.message and needs in result.message
    assert result.shaper is None or result.shaper.n_impulses <= limit


def test_zero_vibration_at_its_minimum_count_is_met():
    # ZVD needs three impulses and has exactly three: the proof does not overreach.
    spec = {"modes": [{"frequency": 2.0, "zero_vibration": True, "derivatives": 1}]}
    result = sd.design(parse_problem({**spec, "max_impulses": 3}))
    assert result.success, result.message
    assert result.shaper.isclose(sd.library.zvd(2.0), atol=1e-6)


def test_not_found_exits_1_with_success_false_in_the_json(tmp_path):
    problem = write(
        tmp_path / "wide.yaml",
        """
        modes:
          - frequency: {min: 0.5, max: 1.5}
            damping_ratio: 0.0
            tolerance: 0.05
        max_impulses: 2
        """,
    )
    out = tmp_path / "r.json"
    result = run("solve", str(problem), "--json", str(out))
    assert result.exit_code == 1, result.output
    assert "not-found" in result.output
    doc = json.loads(out.read_text())
    assert doc["status"] == "not-found" and doc["success"] is False
    assert len(doc["shaper"]["amplitudes"]) <= 2 and len(doc["above_limit"]["amplitudes"]) > 2


def test_three_modes_down_to_12_impulses_for_a_fraction_of_a_percent():
    # Issue 24's case: 17 impulses at the optimum (1.0146560 s, the design without the limit,
    # a lower bound of every shaper of these bands); 12 found at +0.19 % (1.016543 s).
    limited = sd.design(parse_problem({"modes": THREE, "max_impulses": 12}))
    assert limited.success, limited.message
    assert limited.statistics["unlimited_impulses"] == 17
    assert limited.shaper.n_impulses <= 12
    optimum = 1.0146560
    assert optimum * (1 - 1e-6) <= limited.shaper.duration <= 1.005 * optimum
    dense = parse_problem({"modes": THREE, "resolution": {"verify_factor": 100}})
    assert sd.verify(limited.shaper, dense).passed
    assert np.all(limited.shaper.amplitudes > 0)
