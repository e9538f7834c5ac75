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

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .objective import Objective
from .sensitivity import insensitivity as _insensitivity
from .sensitivity import mode_moments, residual_vibration, weighted_vibration
from .shaper import Shaper
from .spec import Mode, ShaperSpec, load_problem, parse_problem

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

#: Relative slack on every limit (tolerances, bounds, duration, DC gain): optimal shapers sit
#: exactly on their limits, so the comparison ``value <= limit * (1 + 1e-6)`` accepts them and
#: still rejects any violation an engineer could measure.
RELATIVE_SLACK = 1e-6

#: Limit on the scaled zero-vibration moments ``|M_k|`` (see :func:`sensitivity.mode_moments`),
#: multiplied by ``sum |A_i|``. ``|M_0|`` is the residual vibration at the nominal mode, so 1e-6
#: means "one part per million of an unshaped step"; the derivative moments are scaled by
#: ``t_n^k`` and are of the same order, so one limit serves every order.
MOMENT_LIMIT = 1e-6

# Local maxima above this fraction of the tolerance are reported as worst points, at most
# _MAX_POINTS per mode: enough for an exchange loop to add as new constraint points.
_POINT_FRACTION = 0.9
_MAX_POINTS = 8


def _slack(limit: float) -> float:
    """Absolute slack for a limit: relative, but never smaller than for a limit of 1."""
    return RELATIVE_SLACK * max(1.0, abs(limit))


def _plain(value):
    """JSON-ready form of a float: non-finite values become ``None``."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class Check:
    """One requirement and whether the shaper meets it.

    Attributes
    ----------
    name : str
        E.g. ``"dc_gain"``, ``"mode[0].vibration"``, ``"mode[1].derivative_1"``.
    value : float
        What was measured (units as in ``detail``).
    limit : float or None
        What it was compared with; ``None`` for information-only checks.
    passed : bool
    detail : str
        Human-readable context: which mode, where the worst value sits, how it is compared.
    """

    name: str
    value: float
    limit: float | None
    passed: bool
    detail: str = ""

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "value": _plain(self.value),
            "limit": _plain(self.limit),
            "passed": bool(self.passed),
            "detail": self.detail,
        }


@dataclass(frozen=True)
class WorstPoint:
    """A local maximum of the residual vibration on a mode's dense verification grid.

    Readable as attributes and, for plain-data consumers, by key (``point["frequency"]``).

    Attributes
    ----------
    mode_index : int
        Index into ``spec.modes``.
    frequency : float
        Hz.
    damping_ratio : float
    vibration : float
        ``V`` there.
    tolerance : float or None
        The mode's ``Vtol``; ``None`` when the mode's vibration is an objective, not a limit.
    """

    mode_index: int
    frequency: float
    damping_ratio: float
    vibration: float
    tolerance: float | None

    def __getitem__(self, key: str):
        if key not in self.__dataclass_fields__:
            raise KeyError(key)
        return getattr(self, key)

    def to_dict(self) -> dict:
        return {
            "mode_index": int(self.mode_index),
            "frequency": float(self.frequency),
            "damping_ratio": float(self.damping_ratio),
            "vibration": float(self.vibration),
            "tolerance": _plain(self.tolerance),
        }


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
        """The check called ``name``; ``KeyError`` if there is none."""
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict:
        """Plain data (JSON-ready): lists, floats, strings, ``None`` for missing limits."""
        return {
            "passed": bool(self.passed),
            "worst_vibration": _plain(self.worst_vibration),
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


# -- inputs ---------------------------------------------------------------------------------------
def _as_shaper(shaper) -> Shaper:
    if isinstance(shaper, Shaper):
        return shaper
    if isinstance(shaper, Mapping):
        return Shaper.from_dict(dict(shaper))
    raise ValueError(
        f"shaper must be a Shaper or a mapping with amplitudes and times, "
        f"got {type(shaper).__name__}"
    )


def _as_spec(spec) -> ShaperSpec:
    if isinstance(spec, ShaperSpec):
        return spec
    if isinstance(spec, Mapping):
        return parse_problem(dict(spec))
    if isinstance(spec, (str, Path)):
        return load_problem(spec)
    raise ValueError(
        f"spec must be a ShaperSpec, a mapping or a problem file path, got {type(spec).__name__}"
    )


# -- the dense grid -------------------------------------------------------------------------------
def dense_grid(mode: Mode, spec: ShaperSpec) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (Hz) and damping ratios of a mode's verification grid.

    ``verify_factor`` times the design grid's point count in each direction that has a range;
    a single frequency or damping ratio stays a single point.

    Returns
    -------
    frequencies : ndarray, shape (n_f,)
    damping_ratios : ndarray, shape (n_z,)
    """
    factor = spec.resolution.verify_factor
    n_f, n_z = mode.grid_counts(spec.resolution)
    (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
    freqs = np.linspace(f_lo, f_hi, n_f * factor) if f_hi > f_lo else np.array([f_lo])
    zetas = np.linspace(z_lo, z_hi, n_z * factor) if z_hi > z_lo else np.array([z_lo])
    return freqs, zetas


def _local_maxima(v: np.ndarray) -> np.ndarray:
    """Indices ``(k, 2)`` of the points of ``v`` (n_z, n_f) not below any of their 8 neighbours."""
    padded = np.pad(v, 1, constant_values=-np.inf)
    is_max = np.ones(v.shape, dtype=bool)
    n_z, n_f = v.shape
    for dz in (-1, 0, 1):
        for df in (-1, 0, 1):
            if dz or df:
                is_max &= v >= padded[1 + dz : 1 + dz + n_z, 1 + df : 1 + df + n_f]
    return np.argwhere(is_max)


def _refine(shaper, axis_values, fixed, index, along_frequency, v_here):
    """Parabolic refinement of a grid maximum along one axis, within one grid step.

    Returns ``(coordinate, V)``: the refined point when it raises ``V``, else the grid point.
    """
    x = axis_values
    if not 0 < index < x.size - 1:
        return x[index], v_here
    pts = x[index - 1 : index + 2]
    vals = (
        residual_vibration(shaper, pts, fixed)
        if along_frequency
        else residual_vibration(shaper, fixed, pts)
    )
    denom = vals[0] - 2.0 * vals[1] + vals[2]
    if denom >= 0:
        return x[index], v_here
    h = x[index + 1] - x[index]
    x_new = x[index] + 0.5 * h * (vals[0] - vals[2]) / denom
    x_new = float(np.clip(x_new, pts[0], pts[2]))
    v_new = (
        residual_vibration(shaper, x_new, fixed)
        if along_frequency
        else residual_vibration(shaper, fixed, x_new)
    )
    return (x_new, v_new) if v_new > v_here else (x[index], v_here)


def _box_points(shaper, index, mode, freqs, zetas):
    """Worst points of one mode's dense box; the first is the mode's largest ``V``."""
    v = np.asarray(residual_vibration(shaper, freqs[None, :], zetas[:, None]), dtype=float)
    v = v.reshape(zetas.size, freqs.size)
    peak = float(v.max())
    limit = mode.tolerance if mode.tolerance is not None else peak
    candidates = _local_maxima(v)
    values = v[candidates[:, 0], candidates[:, 1]]
    keep = values > _POINT_FRACTION * limit
    keep[np.argmax(values)] = True  # always report the largest value
    order = np.argsort(-values[keep], kind="stable")
    step_f = freqs[1] - freqs[0] if freqs.size > 1 else 0.0
    step_z = zetas[1] - zetas[0] if zetas.size > 1 else 0.0
    points: list[WorstPoint] = []
    for iz, jf in candidates[keep][order]:
        f, vf = _refine(shaper, freqs, zetas[iz], jf, True, v[iz, jf])
        z, vz = _refine(shaper, zetas, f, iz, False, vf)
        # Equal neighbours (a maximum between two grid points) refine to the same point.
        if any(
            abs(p.frequency - f) <= step_f * 1.01 and abs(p.damping_ratio - z) <= step_z * 1.01
            for p in points
        ):
            continue
        points.append(WorstPoint(index, float(f), float(z), float(vz), mode.tolerance))
        if len(points) == _MAX_POINTS:
            break
    points.sort(key=lambda p: -p.vibration)
    return points


def _describe_box(mode: Mode, n_f: int, n_z: int) -> str:
    (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
    f_txt = f"f = {f_lo:g} Hz" if f_hi == f_lo else f"f in [{f_lo:g}, {f_hi:g}] Hz"
    z_txt = f"zeta = {z_lo:g}" if z_hi == z_lo else f"zeta in [{z_lo:g}, {z_hi:g}]"
    return f"{f_txt} x {z_txt} on {n_f} x {n_z} points"


# -- the checks -----------------------------------------------------------------------------------
def _structure_checks(shaper: Shaper, spec: ShaperSpec) -> list[Check]:
    a, t = shaper.amplitudes, shaper.times
    checks = []
    steps = np.diff(t)
    min_step = float(steps.min()) if steps.size else math.inf
    checks.append(
        Check(
            "times",
            min_step,
            0.0,
            bool(t[0] == 0.0 and (steps.size == 0 or min_step > 0)),
            f"first time {t[0]:g} s (must be 0); smallest step between impulses in s (must be > 0)",
        )
    )
    gain = float(a.sum())
    checks.append(
        Check(
            "dc_gain",
            abs(gain - 1.0),
            _slack(1.0),
            abs(gain - 1.0) <= _slack(1.0),
            f"|sum A - 1| with sum A = {gain:.12g} (unity DC gain)",
        )
    )
    bounds = [("amplitudes", a, spec.amplitudes)]
    if spec.partial_sums is not None:
        bounds.append(("partial_sums", shaper.partial_sums, spec.partial_sums))
    for label, values, bound in bounds:
        lo, hi = float(values.min()), float(values.max())
        k_lo, k_hi = int(np.argmin(values)), int(np.argmax(values))
        checks.append(
            Check(
                f"{label}.min",
                lo,
                bound.min,
                lo >= bound.min - _slack(bound.min),
                f"smallest of {label} (index {k_lo}) must be >= {bound.min:g}",
            )
        )
        checks.append(
            Check(
                f"{label}.max",
                hi,
                bound.max,
                hi <= bound.max + _slack(bound.max),
                f"largest of {label} (index {k_hi}) must be <= {bound.max:g}",
            )
        )
    if spec.sample_time is not None:
        k = t / spec.sample_time
        off = float(np.max(np.abs(k - np.round(k))))
        checks.append(
            Check(
                "sample_alignment",
                off,
                1e-9,
                shaper.is_aligned(spec.sample_time),
                f"largest distance of an impulse from the {spec.sample_time:g} s grid, in samples",
            )
        )
    if spec.max_duration is not None:
        checks.append(
            Check(
                "duration",
                shaper.duration,
                spec.max_duration,
                shaper.duration <= spec.max_duration * (1.0 + RELATIVE_SLACK),
                "time of the last impulse in s",
            )
        )
    return checks


def _zero_vibration_checks(shaper: Shaper, index: int, mode: Mode) -> tuple[list[Check], float]:
    f, z = mode.nominal
    moments = mode_moments(shaper.amplitudes, shaper.times, f, z, mode.derivatives)
    limit = MOMENT_LIMIT * float(np.abs(shaper.amplitudes).sum())
    checks = []
    for k, m in enumerate(np.abs(moments)):
        name = f"mode[{index}].zero_vibration" if k == 0 else f"mode[{index}].derivative_{k}"
        what = "residual vibration" if k == 0 else f"scaled moment M_{k} (derivative {k})"
        checks.append(
            Check(
                name,
                float(m),
                limit,
                bool(m <= limit),
                f"{what} at the nominal mode f = {f:g} Hz, zeta = {z:g}",
            )
        )
    return checks, float(abs(moments[0]))


def _is_objective_mode(mode: Mode, spec: ShaperSpec) -> bool:
    """A mode whose vibration is minimised rather than limited."""
    return (
        mode.tolerance is None
        and not mode.zero_vibration
        and not Objective(spec.objective).time_optimal
    )


def _weighted_check(shaper: Shaper, spec: ShaperSpec) -> Check:
    freqs = np.asarray(spec.spectrum.frequencies, dtype=float)
    weights = np.asarray(spec.spectrum.weights, dtype=float)
    rms = float(np.sqrt(weighted_vibration(shaper, freqs, weights) / weights.sum()))
    return Check(
        "weighted_vibration",
        rms,
        None,
        True,
        f"information (the objective): weighted RMS sqrt(sum w V^2 / sum w) over "
        f"{freqs.size} spectrum frequencies, undamped",
    )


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
    spec = _as_spec(spec)
    if spec.inputs > 1:
        from .verify_multi import verify_inputs

        return verify_inputs(shaper, spec)
    shaper = _as_shaper(shaper)
    checks = _structure_checks(shaper, spec)
    worst_points: list[WorstPoint] = []
    grids: dict[int, tuple[int, int]] = {}
    worst = 0.0
    for i, mode in enumerate(spec.modes):
        objective = _is_objective_mode(mode, spec)
        if mode.has_band or objective:
            freqs, zetas = dense_grid(mode, spec)
            grids[i] = (freqs.size, zetas.size)
            points = _box_points(shaper, i, mode, freqs, zetas)
            peak = points[0]
            worst = max(worst, peak.vibration)
            worst_points.extend(points)
            where = (
                f"mode {i}: {_describe_box(mode, *grids[i])}; worst at "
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
            zv_checks, v_nominal = _zero_vibration_checks(shaper, i, mode)
            checks.extend(zv_checks)
            worst = max(worst, v_nominal)
    if Objective(spec.objective).weighted and spec.spectrum is not None:
        checks.append(_weighted_check(shaper, spec))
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
    """:func:`verify` for a shaper in plain-data form (e.g. parsed from a result JSON)."""
    spec = _as_spec(spec)
    return verify(data if spec.inputs > 1 else _as_shaper(data), spec)
