"""The design of a spec without firmware or impulse-count limits, from options to result.

:func:`design_unlimited` resolves the backend and the options, hands a multi-input spec to
:mod:`.multi_input`, runs the time-optimal (:mod:`.time_optimal`) or fixed-duration
(:mod:`.fixed_duration`) design and wraps its outcome in a :class:`~.result.DesignResult`.
:func:`shapedesign.design` checks the spec first and sends specs with limits to :mod:`.limits`,
which designs without them here and then fits the result.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from .. import solvers as backends
from ..spec.objective import Objective
from .context import Context, tidy
from .fixed_duration import fixed_duration
from .formulation import requirements
from .outcome import design_result
from .result import DesignResult
from .time_optimal import convolved, min_duration

__all__ = ["design_unlimited"]


def _objective(spec, shaper) -> float:
    """The objective value of ``shaper`` under ``spec`` (see ``DesignResult.objective_value``)."""
    objective = Objective(spec.objective)
    return (
        shaper.duration if objective.time_optimal else objective.value(shaper, requirements(spec))
    )


def _check_backend_fits(name: str, spec) -> None:
    """Refuse, before any solve, a linear-programming backend for a problem with cones."""
    if backends.solves_cones(name):
        return
    needs = []
    if spec.band_modes:
        needs.append("tolerance bands (a second-order cone per band point)")
    if spec.objective == "min-vibration":
        needs.append("a minimised vibration (second-order cones)")
    if spec.objective == "min-weighted-vibration":
        needs.append("a quadratic weighted-vibration objective")
    if needs:
        raise ValueError(
            f"backend {name!r} solves linear programs only, and this problem has "
            f"{' and '.join(needs)}; use backend 'clarabel' or 'cvxpy'"
        )


def design_unlimited(spec, backend: str | None = None, **options) -> DesignResult:
    """:func:`shapedesign.design` for a validated spec without ``firmware`` or ``max_impulses``.

    Parameters
    ----------
    spec : ShaperSpec
        The problem, its resources already checked (:func:`.resources.check`).
    backend : str, optional
        Cone-program backend; default ``spec.solver.backend``.
    **options
        As for :func:`shapedesign.design`.

    Returns
    -------
    DesignResult
    """
    start = time.perf_counter()
    if (
        spec.multimode == "convolved"
        and len(spec.modes) > 1
        and not Objective(spec.objective).time_optimal
    ):
        # A convolution multiplies per-mode shapers and adds their durations: there is no
        # per-mode share of a fixed max_duration or of one spectrum to optimise separately.
        raise ValueError(
            f"multimode: 'convolved' applies to objective min-duration only (it convolves "
            f"per-mode time-optimal shapers); objective {spec.objective} needs multimode: "
            "'concurrent' (one problem over all modes)"
        )
    name = backend or spec.solver.backend
    solve = backends.get(name)
    _check_backend_fits(name, spec)
    polish = bool(options.pop("polish", spec.solver.polish))
    backend_options = dict(options)
    if name == "cvxpy" and backend_options.get("solver") is None:
        backend_options["solver"] = spec.solver.cvxpy_solver
    custom = bool(backend_options.get("constraints") or backend_options.get("objective"))
    if custom and name != "cvxpy":
        raise ValueError("constraints and objective callables need backend='cvxpy'")
    polish = polish and spec.sample_time is None and not custom
    if spec.inputs > 1:
        if custom:
            raise ValueError("constraints and objective callables are single-input only")
        from .multi_input import design_inputs

        return design_inputs(spec, name, solve, backend_options, polish)
    ctx = Context(spec, solve, backend_options, polish)
    if Objective(spec.objective).time_optimal:
        if spec.multimode == "convolved" and len(spec.modes) > 1:
            out = convolved(ctx, spec)
        else:
            out = min_duration(ctx, spec)
    else:
        out = fixed_duration(ctx, spec, Objective(spec.objective))
    if out.shaper is not None:
        shaper, report = tidy(out.shaper, out.report, spec)
        value = out.objective_value
        if shaper is not out.shaper and not math.isnan(value):
            value = _objective(spec, shaper)
        out = replace(out, shaper=shaper, report=report, objective_value=value)
    return design_result(out, ctx, name, start)
