"""Independent verification of a shaper against a problem spec.

The verifier knows nothing about how a shaper was made: it imports no solver, only numpy, the
one residual-vibration implementation (:mod:`shapedesign.sensitivity`) and the spec. It
evaluates the residual vibration (seed chapter Eq. 9.1-9.3, design.md §1) on a grid
``spec.resolution.verify_factor`` times denser in each direction than the design grid
(:meth:`~shapedesign.spec.Mode.grid_counts`) over the whole frequency x damping box of every
mode, and checks every other requirement of the spec: zero vibration and its derivatives at the
nominal mode, unity DC gain, amplitude and partial-sum bounds, alignment with the sample grid,
the duration limit and the shape of the time vector.

Comparisons use one small relative slack, :data:`RELATIVE_SLACK` = 1e-6: time-optimal shapers
touch their tolerance exactly (EI has ``V = Vtol`` at the design frequency, design.md §1), so a
strict comparison would reject correct optima for rounding error in the last digits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from .objective import Objective
from .sensitivity import insensitivity as _insensitivity
from .shaper import Shaper
from .spec import ShaperSpec
from .verify_checks import (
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
    plain_float,
    structure_checks,
    weighted_check,
    zero_vibration_checks,
)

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


@dataclass(frozen=True)
class VerificationReport:
    """Result of :func:`verify`.

    Attributes
    ----------
    passed : bool
        Every check passed.
    checks : tuple of Check
    worst_vibration : float
        Largest residual vibration found over every mode point the verifier evaluated: the
        dense boxes of modes with a tolerance (or whose vibration is the objective) and the
        nominal points of zero-vibration modes.
    worst_points : list of WorstPoint
        Per evaluated mode, the local maxima of ``V`` on its dense grid above 0.9 x tolerance
        (always including the mode's largest value), refined between neighbouring grid points,
        largest first, at most 8 per mode; modes in ``spec.modes`` order.
    insensitivity : dict of int to float
        For each mode with a tolerance: ``I(Vtol)`` at its nominal frequency and damping
        (computed on first access: it costs more than the rest of the check).
    grid_sizes : dict of int to (int, int)
        Dense grid ``(n_frequency, n_damping)`` of each evaluated mode.
    shaper : Shaper
    spec : ShaperSpec
    """

    passed: bool
    checks: tuple[Check, ...]
    worst_vibration: float
    worst_points: list[WorstPoint]
    grid_sizes: dict[int, tuple[int, int]]
    shaper: Shaper = field(repr=False)
    spec: ShaperSpec = field(repr=False)

    @cached_property
    def insensitivity(self) -> dict[int, float]:
        out = {}
        for i, mode in enumerate(self.spec.modes):
            if mode.has_band:
                f0, z0 = mode.nominal
                out[i] = _insensitivity(
                    self.shaper, f0, z0, float(mode.tolerance), slack=RELATIVE_SLACK
                )
        return out

    def __bool__(self) -> bool:
        return self.passed

    @property
    def failed(self) -> tuple[Check, ...]:
        """The checks that did not pass."""
        return tuple(c for c in self.checks if not c.passed)

    def check(self, name: str) -> Check:
        """The check called ``name``; ``KeyError`` if there is none.

        Parameters
        ----------
        name : str
            The check's name, e.g. ``"dc_gain"``.
        """
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict:
        """Plain data (JSON-ready): lists, floats, strings, ``None`` for missing limits."""
        return {
            "passed": bool(self.passed),
            "worst_vibration": plain_float(self.worst_vibration),
            "checks": [c.to_dict() for c in self.checks],
            "worst_points": [p.to_dict() for p in self.worst_points],
            "insensitivity": [
                {"mode_index": int(i), "insensitivity": float(v)}
                for i, v in sorted(self.insensitivity.items())
            ],
            "grid_sizes": [
                {"mode_index": int(i), "frequency_points": n_f, "damping_points": n_z}
                for i, (n_f, n_z) in sorted(self.grid_sizes.items())
            ],
            "shaper": self.shaper.to_dict(),
        }

    def summary(self) -> str:
        """A few readable lines: verdict, then one line per check."""
        head = "PASSED" if self.passed else f"FAILED ({len(self.failed)} of {len(self.checks)})"
        lines = [
            f"verification {head}: {self.shaper.n_impulses} impulses, "
            f"duration {self.shaper.duration:.6g} s, worst vibration {self.worst_vibration:.6g}"
        ]
        width = max((len(c.name) for c in self.checks), default=0)
        for c in self.checks:
            mark = "ok  " if c.passed else "FAIL"
            limit = "-" if c.limit is None else f"{c.limit:.6g}"
            lines.append(
                f"  {mark} {c.name:<{width}}  value {c.value:<12.6g} limit {limit:<10} {c.detail}"
            )
        for i, value in sorted(self.insensitivity.items()):
            lines.append(f"  mode[{i}] insensitivity I(Vtol) = {value:.6f}")
        return "\n".join(lines)


def verify(shaper, spec) -> VerificationReport:
    """Check a shaper against every requirement of a problem spec, independently of any solver.

    Parameters
    ----------
    shaper : Shaper or mapping, or a sequence of them
        A :class:`Shaper`, or its plain-data form ``{"amplitudes", "times"}`` (also a design
        result's JSON with a ``"shaper"`` entry). For a multi-input spec (``inputs > 1``) one
        per input (or a result with ``"shapers"``), checked by
        :func:`shapedesign.verify_multi.verify_inputs`, which also simulates the modal model.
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
        (``min-vibration``, no tolerance) and the weighted spectrum report their values as
        information (``passed=True``, ``limit=None``).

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
        from .verify_multi import verify_inputs

        return verify_inputs(shaper, spec)
    shaper = as_shaper(shaper)
    checks = structure_checks(shaper, spec)
    worst_points: list[WorstPoint] = []
    grids: dict[int, tuple[int, int]] = {}
    worst = 0.0
    for i, mode in enumerate(spec.modes):
        objective = is_objective_mode(mode, spec)
        if mode.has_band or objective:
            freqs, zetas = dense_grid(mode, spec)
            grids[i] = (freqs.size, zetas.size)
            points = box_points(shaper, i, mode, freqs, zetas)
            peak = points[0]
            worst = max(worst, peak.vibration)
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
    if Objective(spec.objective).weighted and spec.spectrum is not None:
        checks.append(weighted_check(shaper, spec))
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
