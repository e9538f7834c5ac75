"""The verifier's parts: check records, limits, the dense grid and the checks themselves.

:func:`shapedesign.verify.verify` (one input) and :func:`shapedesign.verify.multi.verify_inputs`
(several) assemble their reports from these; every vibration number comes from
:mod:`shapedesign.sensitivity`, no solver is involved.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..sensitivity import mode_moments, residual_vibration, weighted_vibration
from ..shaper import Shaper
from ..spec import Mode, ShaperSpec, load_problem, parse_problem
from ..spec.objective import Objective

__all__ = [
    "RELATIVE_SLACK",
    "MOMENT_LIMIT",
    "Check",
    "WorstPoint",
    "plain_float",
    "as_shaper",
    "as_spec",
    "dense_grid",
    "local_maxima",
    "box_points",
    "describe_box",
    "structure_checks",
    "zero_vibration_checks",
    "is_objective_mode",
    "weighted_check",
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


def plain_float(value):
    """JSON-ready form of a float: non-finite values become ``None``.

    Parameters
    ----------
    value : float or None
        The number.
    """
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
            "value": plain_float(self.value),
            "limit": plain_float(self.limit),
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
            "tolerance": plain_float(self.tolerance),
        }


# -- inputs ---------------------------------------------------------------------------------------
def as_shaper(shaper) -> Shaper:
    """``shaper`` as a :class:`Shaper` (``ValueError`` for anything else).

    Parameters
    ----------
    shaper : Shaper or mapping
        A shaper or its plain data ``{"amplitudes", "times"}``.
    """
    if isinstance(shaper, Shaper):
        return shaper
    if isinstance(shaper, Mapping):
        return Shaper.from_dict(dict(shaper))
    raise ValueError(
        f"shaper must be a Shaper or a mapping with amplitudes and times, "
        f"got {type(shaper).__name__}"
    )


def as_spec(spec) -> ShaperSpec:
    """``spec`` as a :class:`ShaperSpec`: validated from a mapping or loaded from a file.

    Parameters
    ----------
    spec : ShaperSpec, mapping or path
        The problem.
    """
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

    Parameters
    ----------
    mode : Mode
        The mode of the spec.
    spec : ShaperSpec
        The problem.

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


def local_maxima(v: np.ndarray) -> np.ndarray:
    """Indices ``(k, 2)`` of the points of ``v`` (n_z, n_f) not below any of their 8 neighbours.

    Parameters
    ----------
    v : ndarray, shape (n_z, n_f)
        Values on a grid.
    """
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


def box_points(shaper, index, mode, freqs, zetas):
    """Worst points of one mode's dense box; the first is the mode's largest ``V``.

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    index : int
        Index of the mode in the spec.
    mode : Mode
        The mode of the spec.
    freqs : ndarray, shape (n_f,)
        The dense grid's frequencies, Hz.
    zetas : ndarray, shape (n_z,)
        Its damping ratios.
    """
    v = np.asarray(residual_vibration(shaper, freqs[None, :], zetas[:, None]), dtype=float)
    v = v.reshape(zetas.size, freqs.size)
    peak = float(v.max())
    limit = mode.tolerance if mode.tolerance is not None else peak
    candidates = local_maxima(v)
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


def describe_box(mode: Mode, n_f: int, n_z: int) -> str:
    """A mode's dense box in words, e.g. ``f in [0.8, 1.2] Hz x zeta = 0 on 400 x 1 points``.

    Parameters
    ----------
    mode : Mode
        The mode.
    n_f : int
        Frequencies of the dense grid.
    n_z : int
        Damping ratios of the dense grid.
    """
    (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
    f_txt = f"f = {f_lo:g} Hz" if f_hi == f_lo else f"f in [{f_lo:g}, {f_hi:g}] Hz"
    z_txt = f"zeta = {z_lo:g}" if z_hi == z_lo else f"zeta in [{z_lo:g}, {z_hi:g}]"
    return f"{f_txt} x {z_txt} on {n_f} x {n_z} points"


# -- the checks -----------------------------------------------------------------------------------
def structure_checks(shaper: Shaper, spec: ShaperSpec) -> list[Check]:
    """The checks of the impulse list itself: times, DC gain, bounds, sample grid, duration.

    Parameters
    ----------
    shaper : Shaper
        The shaper to check.
    spec : ShaperSpec
        Its problem (bounds, ``sample_time``, ``max_duration``).
    """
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


def zero_vibration_checks(shaper: Shaper, index: int, mode: Mode) -> tuple[list[Check], float]:
    """The scaled moments ``|M_k|`` of a zero-vibration mode against :data:`MOMENT_LIMIT`.

    Parameters
    ----------
    shaper : Shaper
        The shaper to check.
    index : int
        The mode's index in the spec (names the checks).
    mode : Mode
        The mode, with its nominal point and ``derivatives``.

    Returns
    -------
    checks : list of Check
    vibration : float
        ``V`` at the nominal mode (``|M_0|``).
    """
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


def is_objective_mode(mode: Mode, spec: ShaperSpec) -> bool:
    """A mode whose vibration is minimised rather than limited.

    Parameters
    ----------
    mode : Mode
        The mode of the spec.
    spec : ShaperSpec
        The problem.
    """
    return (
        mode.tolerance is None
        and not mode.zero_vibration
        and not Objective(spec.objective).time_optimal
    )


def weighted_check(shaper: Shaper, spec: ShaperSpec) -> Check:
    """The weighted RMS vibration over the spectrum: against ``max_weighted_vibration`` when the
    problem gives one, else for information (the objective, which ``optimality`` certifies).

    Parameters
    ----------
    shaper : Shaper
        The shaper.
    spec : ShaperSpec
        A problem with a spectrum.
    """
    freqs = np.asarray(spec.spectrum.frequencies, dtype=float)
    weights = np.asarray(spec.spectrum.weights, dtype=float)
    rms = float(np.sqrt(weighted_vibration(shaper, freqs, weights) / weights.sum()))
    what = f"weighted RMS sqrt(sum w V^2 / sum w) over {freqs.size} spectrum frequencies, undamped"
    limit = spec.max_weighted_vibration
    if limit is None:
        return Check("weighted_vibration", rms, None, True, f"information (the objective): {what}")
    passed = rms <= float(limit) * (1.0 + RELATIVE_SLACK)
    return Check(
        "weighted_vibration", rms, float(limit), passed, f"{what} (max_weighted_vibration)"
    )
