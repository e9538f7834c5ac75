"""User code against the public API, type-checked by tests/test_packaging.py (never run)."""

from __future__ import annotations

import numpy as np
from scipy import signal

import shapedesign as sd
from shapedesign.plants import SimulationResult, SpringMass, TwoMass, modes_from, simulate
from shapedesign.spec import Mode, Range

s = sd.Shaper(amplitudes=[0.25, 0.5, 0.25], times=[0.0, 0.5, 1.0])
arr: np.ndarray = s.amplitudes
duration: float = s.duration
both: sd.Shaper = s.convolve(sd.library.zv(2.0)) * sd.library.zvd(3.0, damping_ratio=0.05)
v = sd.residual_vibration(both, np.array([1.8, 2.0]), damping_ratio=0.01)
width: float = sd.insensitivity(s, 1.0, damping_ratio=0.0, tolerance=0.05)
shaped: np.ndarray = s.shape([0.0, 1.0, 1.0], sample_time=0.001)
on_grid: sd.Shaper = s.discretize(0.001, method="linear")
fir = s.to_lti(0.001)

mode = Mode(frequency=Range(min=0.8, max=1.2), tolerance=0.05)
spec = sd.ShaperSpec(modes=[mode], sample_time=0.001)
loaded: sd.ShaperSpec = sd.load_problem("crane.yaml")
result: sd.DesignResult = sd.design(spec)
ok: bool = result.success
if result.shaper is not None:
    report: sd.VerificationReport = sd.verify(result.shaper, spec)
    passed: bool = report.passed

derived = modes_from(signal.lti([4.0], [1.0, 0.1, 4.0]), uncertainty=0.1)
spec2 = sd.ShaperSpec(modes=derived)
t = np.arange(0.0, 1.0, 0.001)
run: SimulationResult = simulate(SpringMass(2.0, 0.01), np.ones_like(t), t)
run2: SimulationResult = simulate(TwoMass(1.0, 1.0, 10.0), lambda ti: 1.0, t, breakpoints=[0.0])
residual: float = run.residual_vibration
