"""Hypothesis strategies shared by the tests: random shapers and modes."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from shapedesign.shaper import Shaper

# Amplitudes keep clear of 0 so products of shapers (convolution) never vanish entirely.
amplitude = st.floats(0.01, 1.5) | st.floats(-1.5, -0.01)
frequency = st.floats(0.05, 50.0, allow_nan=False, allow_infinity=False)
damping = st.floats(0.0, 0.6, allow_nan=False, allow_infinity=False)


@st.composite
def shapers(draw, max_impulses: int = 7, max_duration: float = 3.0, positive: bool = False):
    """A shaper of 1..max_impulses impulses, first at 0, strictly increasing times (s)."""
    n = draw(st.integers(1, max_impulses))
    gaps = draw(
        st.lists(st.floats(1e-3, max_duration / max(n - 1, 1)), min_size=n - 1, max_size=n - 1)
    )
    times = np.concatenate([[0.0], np.cumsum(gaps)])
    amp = st.floats(0.01, 1.0) if positive else amplitude
    amps = np.array(draw(st.lists(amp, min_size=n, max_size=n)))
    if positive:
        amps = amps / amps.sum()
    return Shaper(amps, times)
