"""The multi-input polish's NLP is the verifier's problem, written in CasADi MX.

Its constraint vector and objective, evaluated at random shapers (one per input), equal the
verifier's numbers: ``(V / scale)^2`` of :func:`~shapedesign.verify.multi.input_vibration` at
the band points, the zero-vibration moments (:func:`mode_moments`) of the inputs' weighted
impulses, then each input's unity gain, partial sums and end.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from strategies import shapers

import shapedesign as sd
from shapedesign.design.multi_polish import _Problem
from shapedesign.design.multi_program import multi_requirements
from shapedesign.sensitivity import mode_moments
from shapedesign.verify.multi import effective_impulses, input_vibration

ca = pytest.importorskip("casadi")

# A damped band and a zero-vibration mode of second order (two inputs, shortest shapers), and
# a band as the objective beside an undamped zero-vibration mode (three inputs).
SPECS = (
    sd.ShaperSpec(
        inputs=2,
        modes=[
            {
                "frequency": {"min": 2.0, "max": 3.0},
                "damping_ratio": {"min": 0.0, "max": 0.05},
                "tolerance": 0.05,
                "participation": [1.0, -0.4],
            },
            {
                "frequency": 7.0,
                "damping_ratio": 0.03,
                "zero_vibration": True,
                "derivatives": 2,
                "participation": [0.5, 1.0],
            },
        ],
    ),
    sd.ShaperSpec(
        inputs=3,
        modes=[
            {"frequency": {"min": 4.0, "max": 6.0}, "participation": [1.0, 1.0, 1.0]},
            {"frequency": 12.0, "zero_vibration": True, "participation": [-0.5, 0.5, 0.2]},
        ],
        objective="min-vibration",
        max_duration=3.0,
    ),
)


@cache
def _requirements(index: int):
    return multi_requirements(SPECS[index])


@st.composite
def problems(draw):
    """A spec's index and one random shaper per input, the longest of positive duration."""
    index = draw(st.sampled_from(range(len(SPECS))))
    starts = [draw(shapers(max_impulses=5)) for _ in range(SPECS[index].inputs)]
    assume(max(s.duration for s in starts) > 1e-3)
    return index, starts


def _expected(mreq, starts, minimax, level, unit):
    """The rows of the NLP (times in ``unit`` s), from the verifier's functions, in its order."""
    req = mreq.req
    sel = np.ones(req.frequency.size, bool) if minimax else req.hard
    weights = mreq.point_weights[sel]
    v = [
        input_vibration(starts, w, f, z)
        for w, f, z in zip(weights, req.frequency[sel], req.damping_ratio[sel], strict=True)
    ]
    rows = [(np.array(v) / req.scale[sel]) ** 2 - (level if minimax else 0.0)]
    for owner, (f0, z0, nd) in zip(mreq.zero_owner, req.zero_modes, strict=True):
        amps, times = effective_impulses(starts, mreq.weights[owner])
        moments = mode_moments(amps, times, f0, z0, nd)
        rows.append(np.column_stack([moments.real, moments.imag]).ravel())
    longest = int(np.argmax([s.duration for s in starts]))
    end = starts[longest].duration
    for j, s in enumerate(starts):
        rows.append([s.amplitudes.sum()])
        if s.n_impulses > 1:
            rows.append(np.cumsum(s.amplitudes)[:-1])
            rows.append([(s.duration - (end if j != longest else 0.0)) / unit])
    return np.concatenate(rows)


@given(problems(), st.floats(0.0, 2.0), st.floats(0.2, 5.0))
def test_multi_polish_rows_are_the_verifier_numbers(problem, level, units):
    """``units``: the longest duration in the NLP's time unit (1 for a polish's start)."""
    index, starts = problem
    mreq = _requirements(index)
    spec = SPECS[index]
    end = max(s.duration for s in starts)
    unit = end / units
    nlp = _Problem(mreq, starts, spec.objective, spec.max_duration, unit)
    x = [*(s.amplitudes for s in starts), *(np.diff(s.times) / unit for s in starts)]
    x = np.concatenate(x + ([[level]] if nlp.minimax else []))
    fn = ca.Function("rows", [nlp.nlp["x"]], [nlp.nlp["g"], nlp.nlp["f"]])
    g, f = (np.asarray(out, dtype=float).ravel() for out in fn(x))
    want = _expected(mreq, starts, nlp.minimax, level, unit)
    assert g.shape == want.shape == nlp.lbg.shape == nlp.ubg.shape
    scale = max(np.abs(s.amplitudes).sum() for s in starts)
    np.testing.assert_allclose(g, want, rtol=1e-9, atol=1e-11 * scale**2)
    assert f[0] == pytest.approx(level if nlp.minimax else units, rel=1e-12)
