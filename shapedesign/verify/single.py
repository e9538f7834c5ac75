"""Independent verification of a shaper against a problem spec.

The verifier knows nothing about how a shaper was made: it imports no solver or designer, only
numpy, the one residual-vibration implementation (:mod:`shapedesign.sensitivity`) and the spec
(an objective-only problem's bound, :mod:`.optimum`, loads the solver layer for a convex
relaxation of its own when it needs one). It evaluates the residual vibration (seed chapter
Eq. 9.1-9.3, design.md §1) on a grid ``spec.resolution.verify_factor`` times denser in each
direction than the design grid (:meth:`~shapedesign.spec.Mode.grid_counts`) over the whole
frequency x damping box of every mode, and checks every other requirement of the spec: zero
vibration and its derivatives at the nominal mode, unity DC gain, amplitude and partial-sum
bounds, alignment with the sample grid, the duration limit, the shape of the time vector and,
for ``min-vibration`` and ``min-weighted-vibration``, the objective against a lower bound
(:mod:`.optimality`).

Comparisons use one small relative slack, :data:`RELATIVE_SLACK` = 1e-6: time-optimal shapers
touch their tolerance exactly (EI has ``V = Vtol`` at the design frequency, design.md §1), so a
strict comparison would reject correct optima for rounding error in the last digits.
"""

from __future__ import annotations

from ..spec.objective import Objective
from .checks import (
    MOMENT_LIMIT,
    RELATIVE_SLACK,
    Check,
    WorstPoint,
    as_shaper,
    as_spec,
    box_points,
    dense_grid,
    describe_box,
    is_objective_mode,
    structure_checks,
    weighted_check,
    zero_vibration_checks,
)
from .optimality import optimality_check
from .report import VerificationReport

__all__ = [
    "RELATIVE_SLACK",
    "MOMENT_LIMIT",
    "Check",
    "WorstPoint",
    "VerificationReport",
    "verify",
    "verify_dict",
    "dense_grid",
]


def verify(shaper, spec) -> VerificationReport:
    """Check a shaper against every requirement of a problem spec, independently of any solver.

    Parameters
    ----------
    shaper : Shaper or mapping, or a sequence of them
        A :class:`Shaper`, or its plain-data form ``{"amplitudes", "times"}`` (also a design
        result's JSON with a ``"shaper"`` entry). For a multi-input spec (``inputs > 1``) one
        per input (or a result with ``"shapers"``), checked by
        :func:`shapedesign.verify.multi.verify_inputs`, which also simulates the modal model.
    spec : ShaperSpec, mapping or path
        The problem; a mapping is validated with :func:`~shapedesign.spec.parse_problem`, a path
        loaded with :func:`~shapedesign.spec.load_problem`.

    Returns
    -------
    VerificationReport
        ``passed`` is True when every check passes. The checks are: ``times``; ``dc_gain``;
        ``amplitudes.min/max``; ``partial_sums.min/max`` (when set); ``sample_alignment`` (when
        ``sample_time`` is set); ``duration`` (when ``max_duration`` is set); for each mode with
        a tolerance ``mode[i].vibration``, the largest ``V`` over its frequency x damping box on
        the dense grid; for each zero-vibration mode ``mode[i].zero_vibration`` and
        ``mode[i].derivative_k``, the scaled moments of :func:`sensitivity.mode_moments` (limit
        :data:`MOMENT_LIMIT` x ``sum |A|``). Modes whose vibration is the objective
        (``min-vibration``, no tolerance) report their values as information; the weighted
        spectrum's ``weighted_vibration`` is limited by ``max_weighted_vibration`` when the
        problem gives one. For ``min-vibration`` and ``min-weighted-vibration``,
        ``optimality`` certifies the objective against a lower bound from a convex
        relaxation of the problem (:mod:`shapedesign.verify.optimum`): it fails a shaper more
        than ``optimality_margin`` (default 5 %) above the bound.

    Raises
    ------
    ValueError
        If ``shaper`` or ``spec`` is not usable (a :class:`~shapedesign.spec.ProblemError` for a
        bad spec).

    Examples
    --------
    >>> import shapedesign as sd
    >>> spec = sd.ShaperSpec(modes=[{"frequency": {"min": 0.8003, "max": 1.1997},
    ...                              "tolerance": 0.05}])
    >>> sd.verify(sd.library.ei(1.0), spec).passed
    True
    """
    spec = as_spec(spec)
    if spec.inputs > 1:
        from .multi import verify_inputs

        return verify_inputs(shaper, spec)
    shaper = as_shaper(shaper)
    checks = structure_checks(shaper, spec)
    worst_points: list[WorstPoint] = []
    grids: dict[int, tuple[int, int]] = {}
    worst = 0.0
    ratios = []  # worst V / scale of each minimised mode: the min-vibration objective
    for i, mode in enumerate(spec.modes):
        objective = is_objective_mode(mode, spec)
        if mode.has_band or objective:
            freqs, zetas = dense_grid(mode, spec)
            grids[i] = (freqs.size, zetas.size)
            points = box_points(shaper, i, mode, freqs, zetas)
            peak = points[0]
            worst = max(worst, peak.vibration)
            ratios.append(peak.vibration / (float(mode.tolerance) if mode.has_band else 1.0))
            worst_points.extend(points)
            where = (
                f"mode {i}: {describe_box(mode, *grids[i])}; worst at "
                f"f = {peak.frequency:.6g} Hz, zeta = {peak.damping_ratio:.4g}"
            )
            if mode.has_band:
                tol = float(mode.tolerance)
                checks.append(
                    Check(
                        f"mode[{i}].vibration",
                        peak.vibration,
                        tol,
                        peak.vibration <= tol * (1.0 + RELATIVE_SLACK),
                        where,
                    )
                )
            else:
                checks.append(
                    Check(
                        f"mode[{i}].vibration",
                        peak.vibration,
                        None,
                        True,
                        f"information (objective {spec.objective}, no tolerance): {where}",
                    )
                )
        if mode.zero_vibration:
            zv_checks, v_nominal = zero_vibration_checks(shaper, i, mode)
            checks.extend(zv_checks)
            worst = max(worst, v_nominal)
    objective = Objective(spec.objective)
    if objective.weighted and spec.spectrum is not None:
        checks.append(weighted_check(shaper, spec))
        checks.append(optimality_check(spec, checks[-1].value))
    elif objective.minimax and ratios:
        checks.append(optimality_check(spec, max(ratios)))
    return VerificationReport(
        passed=all(c.passed for c in checks),
        checks=tuple(checks),
        worst_vibration=worst,
        worst_points=worst_points,
        grid_sizes=grids,
        shaper=shaper,
        spec=spec,
    )


def verify_dict(data, spec) -> VerificationReport:
    """:func:`verify` for a shaper in plain-data form (e.g. parsed from a result JSON).

    Parameters
    ----------
    data : dict
        A shaper's plain data (or a result JSON with ``"shaper"``).
    spec : ShaperSpec
        The problem.
    """
    spec = as_spec(spec)
    return verify(data if spec.inputs > 1 else as_shaper(data), spec)
