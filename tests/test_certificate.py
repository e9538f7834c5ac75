"""The certificate's relaxation (:meth:`GridSolver.infeasible`, :func:`peak_points`).

Cross-checks: the relaxed decision equals the full program's at every grid length around the
optimum (a relaxation may only prove infeasibility, never invent it), and the peak points of
an EI shaper are its three humps and their neighbours, where ``V`` is known in closed form.
"""

import importlib

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.spec import parse_problem

_search = importlib.import_module("shapedesign.design.search")
_formulation = importlib.import_module("shapedesign.design.formulation")


def _band(lo, hi, damping=0.0):
    return {"frequency": {"min": lo, "max": hi}, "damping_ratio": damping, "tolerance": 0.05}


@pytest.mark.parametrize("modes", [[_band(0.8, 1.2)], [_band(0.8, 1.2, {"min": 0.0, "max": 0.05})]])
def test_the_relaxed_certificate_decides_as_the_full_program(modes):
    spec = parse_problem({"modes": modes})
    shaper = sd.design(spec).shaper
    req = _formulation.requirements(spec)
    dt = _formulation.base_time_step(spec)
    likely = _search.peak_points(shaper, req)
    n_opt = int(np.floor(shaper.duration / dt + 1e-9))
    decisions = []
    for n in range(n_opt - 4, n_opt + 3):
        relaxed = _search.GridSolver(req, sd.solvers.get("clarabel")).infeasible(n, dt, likely)
        full = _search.GridSolver(req, sd.solvers.get("clarabel")).solve(n, dt)
        assert relaxed == (not full.feasible), n
        decisions.append(relaxed)
    # Infeasible below the polished optimum, feasible from a step above it.
    assert decisions[0] and not decisions[-1]


def test_the_peak_points_of_an_ei_are_its_hump_the_band_edges_and_their_neighbours():
    # An EI at 1 Hz, 5 %: V = 5 % with dV/df = 0 at 1 Hz, zeros at 0.86 and 1.14 Hz, and V
    # rising beyond them to the edges of a 0.6-1.4 Hz band (Singhose et al. 1994).
    spec = parse_problem({"modes": [_band(0.6, 1.4)]})
    req = _formulation.requirements(spec)
    near = _search.peak_points(sd.library.ei(1.0, 0.0, tolerance=0.05), req)
    order = np.argsort(req.frequency)
    f = req.frequency[order]
    v = np.asarray(sd.residual_vibration(sd.library.ei(1.0, 0.0, tolerance=0.05), f, 0.0))
    middle = np.flatnonzero((f > 0.9) & (f < 1.1))
    humps = middle[v[middle] == v[middle].max()]  # the point nearest the hump's top
    # The top is V = 5 % at 1 Hz; the grid's points straddle it 0.006 Hz away.
    assert humps.size in (1, 2) and v[humps].max() == pytest.approx(0.05, abs=2e-4)
    n = f.size
    expected = np.zeros(n, dtype=bool)
    for k in [0, n - 1, *humps]:
        expected[order[max(k - 1, 0) : k + 2]] = True
    np.testing.assert_array_equal(near, expected)
