"""The length search of the designer and the command planner: :func:`shapedesign.solvers.bisect`.

Feasibility is monotone in the grid length, and the probes report the minimax level ``v*``
(feasible iff ``v* <= 1``); whatever the shape of ``v*(n)``, the search must return the
smallest feasible length (to within ``slack``) in few probes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from shapedesign.solvers import bisect


@dataclass
class _Probe:
    level: float

    @property
    def feasible(self) -> bool:
        return self.level <= 1.0


def _search(levels, lo, hi, slack=0, interpolate=True):
    calls = []

    def probe(n):
        calls.append(n)
        return _Probe(float(levels(n)))

    found, result = bisect(probe, lo, hi, probe(hi), levels(lo), slack, interpolate)
    return found, result, calls[1:]


@st.composite
def monotone_levels(draw):
    """A decreasing ``v*(n)`` on ``[lo, hi]`` crossing 1 inside, of random shape."""
    lo = draw(st.integers(0, 500))
    width = draw(st.integers(2, 3000))
    hi = lo + width
    answer = draw(st.integers(lo + 1, hi))
    power = draw(st.floats(0.2, 5.0))
    top = draw(st.floats(1.5, 50.0))

    def levels(n):
        # Infeasible (above 1) below the answer, steeply or flatly by the power; feasible from it.
        if n < answer:
            return 1.0 + 1e-9 + ((answer - 1 - n) / width) ** power * (top - 1.0)
        return 1.0 - 0.5 * (n - answer + 1) / (width + 1)

    return levels, lo, hi, answer


@given(monotone_levels(), st.sampled_from([0, 1, 2]), st.booleans())
def test_the_smallest_feasible_length_is_found(case, slack, interpolate):
    levels, lo, hi, answer = case
    found, result, calls = _search(levels, lo, hi, slack, interpolate)
    assert result.feasible and levels(found) <= 1.0
    assert answer <= found <= answer + slack
    assert all(lo < n < hi for n in calls)
    # The bracket halves at least every three probes.
    assert len(calls) <= 3 * math.ceil(math.log2(hi - lo + 1)) + 3


def test_a_sharp_then_flat_level_takes_few_probes():
    # The single-mode band of benchmarks/design_scaling.py on its coarse grid: v* = 3.94 at 45
    # steps, 0.81 at 68, and crossing 1 between 60 and 61 (measured levels, interpolated).
    n = np.array([45, 60, 61, 62, 64, 65, 68])
    v = np.array([3.9409, 1.0022, 0.9789, 0.9554, 0.9078, 0.8836, 0.8085])

    def levels(k):
        return float(np.exp(np.interp(k, n, np.log(v))))

    found, _, calls = _search(levels, 45, 68, slack=2)
    assert found == 61
    assert len(calls) <= 3, calls
