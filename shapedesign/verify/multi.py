"""Independent verification of multi-input shapers (one per actuator) against a spec.

With several inputs exciting the same modes (Pao, *Multi-input shaping design for vibration
reduction*, Automatica 35, 1999), input ``j`` is commanded a step ``d_j`` shaped by its own
shaper ``(A_jk, t_jk)``, and mode ``i`` sees ``sum_j b_ij u_j`` through its modal input gains
``b_ij`` (``participation``). Its residual vibration, relative to what the unshaped steps of the
inputs would leave each on its own, is::

    V_i = | sum_j b_ij d_j sum_k A_jk exp(-zeta omega (T - t_jk)) exp(j omega_d t_jk) |
          / sum_j |b_ij d_j|

with ``T`` the last impulse over all inputs: the single-input ``V`` of the one impulse sequence
``(w_ij A_jk, t_jk)`` over every input, ``w_ij = b_ij d_j / sum_j |b_ij d_j|``
(:meth:`~shapedesign.spec.ShaperSpec.input_weights`), evaluated with the one kernel of
:mod:`shapedesign.sensitivity`. One input alone gives the single-input ``V``; inputs whose
excitations cancel (``b`` and ``-b`` moved together) give 0 without any shaping.

Besides the dense check over each mode's frequency x damping box, the zero-vibration moments and
each input's own bounds, the verifier simulates the modal state-space model of the machine itself
(exact zero-order hold between the impulse times, :func:`shapedesign.plants.base.zoh_matrices`)
and checks that the free-vibration amplitude it leaves agrees with the formula to
:data:`SIMULATION_LIMIT`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from types import SimpleNamespace

import numpy as np

from ..plants.base import zoh_matrices
from ..sensitivity import vibration_kernels
from ..shaper import Shaper
from ..spec import ShaperSpec
from ..spec.objective import Objective
from .checks import (
    RELATIVE_SLACK,
    Check,
    WorstPoint,
    as_shaper,
    as_spec,
    dense_grid,
    describe_box,
    is_objective_mode,
    local_maxima,
    structure_checks,
    zero_vibration_checks,
)
from .optimality import optimality_check
from .report import VerificationReport

__all__ = [
    "SIMULATION_LIMIT",
    "MultiVerificationReport",
    "effective_impulses",
    "input_vibration",
    "simulated_vibration",
    "verify_inputs",
    "as_shapers",
]

#: Largest difference between the formula's ``V`` and the simulated modal model's allowed.
SIMULATION_LIMIT = 1e-6

# Dense-grid points evaluated at once (bounds the kernel arrays to a few tens of MB).
_CHUNK_POINTS = 100_000
# Local maxima reported per mode (the designer's exchange loop adds them as constraint points).
_MAX_POINTS = 8
_POINT_FRACTION = 0.9


def effective_impulses(shapers, weights) -> tuple[np.ndarray, np.ndarray]:
    """The impulses ``(w_j A_jk, t_jk)`` of every input in one sequence (not merged, not sorted).

    Parameters
    ----------
    shapers : sequence of Shaper, length n_inputs
    weights : array_like, shape (n_inputs,)
        A mode's input weights (:meth:`~shapedesign.spec.ShaperSpec.input_weights`).

    Returns
    -------
    amplitudes, times : ndarray, shape (total impulses,)
    """
    w = np.asarray(weights, dtype=float)
    if w.shape != (len(shapers),):
        raise ValueError(f"weights must have one entry per shaper ({len(shapers)}), got {w.shape}")
    amps = np.concatenate([wj * s.amplitudes for wj, s in zip(w, shapers, strict=True)])
    times = np.concatenate([s.times for s in shapers])
    return amps, times


def input_vibration(shapers, weights, frequency, damping_ratio=0.0) -> np.ndarray:
    """Residual vibration ``V`` of a mode under several inputs' shapers (Pao 1999).

    Parameters
    ----------
    shapers : sequence of Shaper, length n_inputs
    weights : array_like, shape (n_inputs,)
        The mode's input weights ``b_j d_j / sum |b_j d_j|``.
    frequency, damping_ratio : array_like
        Hz and ratio, broadcast together.

    Returns
    -------
    ndarray, shape broadcast(frequency, damping_ratio).shape
        ``|sum_j w_j sum_k A_jk exp(-zeta omega (T - t_jk)) exp(j omega_d t_jk)|`` with ``T`` the
        last impulse over all inputs (kernel: :func:`shapedesign.sensitivity.vibration_kernels`).
    """
    amps, times = effective_impulses(shapers, weights)
    f, z = np.broadcast_arrays(np.asarray(frequency, float), np.asarray(damping_ratio, float))
    flat_f, flat_z = f.ravel(), z.ravel()
    out = np.empty(flat_f.size)
    for lo in range(0, flat_f.size, _CHUNK_POINTS):
        sl = slice(lo, lo + _CHUNK_POINTS)
        c, s = vibration_kernels(times, flat_f[sl], flat_z[sl])
        out[sl] = np.hypot(c @ amps, s @ amps)
    return out.reshape(f.shape)


def simulated_vibration(shapers, spec: ShaperSpec, mode_index: int, frequency, damping_ratio):
    """``V`` of one mode read off a simulation of its modal state-space model.

    The mode ``q'' + 2 zeta omega q' + omega^2 q = omega^2 sum_j b_j u_j`` is driven by the shaped
    steps ``u_j(t) = d_j sum_{t_jk <= t} A_jk`` and propagated exactly (zero-order hold) from one
    impulse time to the next. At the last impulse ``T`` the deviation ``e = q - sum_j b_j d_j``
    leaves the free oscillation of amplitude ``X = sqrt(e^2 + ((q' + zeta omega e) / omega_d)^2)``;
    an unshaped unit step leaves ``1 / sqrt(1 - zeta^2)``, so
    ``V = X sqrt(1 - zeta^2) / sum_j |b_j d_j|``.

    Parameters
    ----------
    shapers : sequence of Shaper
    spec : ShaperSpec
    mode_index : int
    frequency : float
        Hz.
    damping_ratio : float

    Returns
    -------
    float
    """
    mode = spec.modes[mode_index]
    n = spec.inputs
    b = np.asarray(mode.participation or [1.0] * n, dtype=float)
    d = np.asarray(spec.directions or [1.0] * n, dtype=float)
    omega = 2.0 * np.pi * float(frequency)
    zeta = float(damping_ratio)
    a_mat = np.array([[0.0, 1.0], [-(omega**2), -2.0 * zeta * omega]])
    b_mat = np.vstack([np.zeros(n), omega**2 * b])
    events = np.unique(np.concatenate([s.times for s in shapers]))
    state = np.zeros(2)
    u = np.zeros(n)
    for k, t in enumerate(events):
        for j, s in enumerate(shapers):
            u[j] += d[j] * float(s.amplitudes[s.times == t].sum())
        if k + 1 < events.size:
            phi, gamma = zoh_matrices(a_mat, b_mat, float(events[k + 1] - t))
            state = phi @ state + gamma @ u
    e = state[0] - float(b @ d)
    omega_d = omega * np.sqrt(1.0 - zeta * zeta)
    amplitude = np.hypot(e, (state[1] + zeta * omega * e) / omega_d)
    return float(amplitude * np.sqrt(1.0 - zeta * zeta) / np.abs(b * d).sum())


@dataclass(frozen=True)
class MultiVerificationReport(VerificationReport):
    """:class:`~shapedesign.verify.VerificationReport` of a multi-input design.

    ``shaper`` is the first input's shaper; ``shapers`` holds all of them, one per input.
    ``insensitivity`` is the width of the band around each toleranced mode's nominal frequency
    on which the mode's joint ``V`` stays within its tolerance, over the nominal frequency.
    """

    shapers: tuple = ()

    @cached_property
    def insensitivity(self) -> dict[int, float]:
        out = {}
        for i, mode in enumerate(self.spec.modes):
            if mode.has_band:
                out[i] = _joint_insensitivity(self.shapers, self.spec, i)
        return out

    def to_dict(self) -> dict:
        data = super().to_dict()
        data["shapers"] = [s.to_dict() for s in self.shapers]
        return data

    def summary(self) -> str:
        lines = super().summary().splitlines()
        durations = ", ".join(f"{s.duration:.6g}" for s in self.shapers)
        lines[0] = (
            f"verification {'PASSED' if self.passed else 'FAILED'}: {len(self.shapers)} inputs, "
            f"durations {durations} s, worst vibration {self.worst_vibration:.6g}"
        )
        return "\n".join(lines)


def _joint_insensitivity(shapers, spec, index, max_ratio=4.0, steps=4000):
    """``I(Vtol)`` of one mode's joint ``V`` at its nominal point (contiguous band / f0)."""
    mode = spec.modes[index]
    f0, z0 = mode.nominal
    limit = float(mode.tolerance) * (1.0 + RELATIVE_SLACK)
    w = spec.input_weights(index)
    edges = []
    for ratios in (np.linspace(1.0, max_ratio, steps), np.linspace(1.0, 1.0 / max_ratio, steps)):
        v = input_vibration(shapers, w, f0 * ratios, z0)
        if v[0] > limit:
            return 0.0
        above = np.flatnonzero(v > limit)
        k = int(above[0]) if above.size else steps - 1
        # Linear interpolation between the last point inside and the first outside.
        lo, hi = ratios[max(k - 1, 0)], ratios[k]
        frac = 0.0 if not above.size else (limit - v[k - 1]) / (v[k] - v[k - 1])
        edges.append(lo + frac * (hi - lo))
    return float(edges[0] - edges[1])


def as_shapers(shapers, spec: ShaperSpec) -> tuple[Shaper, ...]:
    """One :class:`Shaper` per input from shapers, their plain data or a result mapping.

    Parameters
    ----------
    shapers : Shaper, mapping or sequence of them
        One shaper per input: :class:`Shaper` objects or their plain data
        ``{"amplitudes", "times"}``, or a result mapping with a ``"shapers"`` list. A single
        shaper (or mapping) stands for a one-input problem.
    spec : ShaperSpec
        The problem; ``spec.inputs`` is the count required.

    Returns
    -------
    tuple of Shaper
        In input order.

    Raises
    ------
    ValueError
        Naming ``shapers`` when the count does not match ``spec.inputs``.
    """
    if isinstance(shapers, Mapping) and "shapers" in shapers:
        shapers = shapers["shapers"]
    if isinstance(shapers, (Shaper, Mapping)):
        shapers = [shapers]
    out = tuple(as_shaper(s) for s in shapers)
    if len(out) != spec.inputs:
        raise ValueError(f"shapers must hold one shaper per input ({spec.inputs}), got {len(out)}")
    return out


def box_points(shapers, spec, index, freqs, zetas):
    """Worst points (local maxima of the joint ``V``) of one mode's dense box; largest first."""
    mode = spec.modes[index]
    v = input_vibration(shapers, spec.input_weights(index), freqs[None, :], zetas[:, None])
    peak = float(v.max())
    limit = mode.tolerance if mode.tolerance is not None else peak
    cand = local_maxima(v)
    values = v[cand[:, 0], cand[:, 1]]
    keep = values > _POINT_FRACTION * limit
    keep[np.argmax(values)] = True
    order = np.argsort(-values[keep], kind="stable")[:_MAX_POINTS]
    return [
        WorstPoint(index, float(freqs[jf]), float(zetas[iz]), float(v[iz, jf]), mode.tolerance)
        for iz, jf in cand[keep][order]
    ]


def _input_checks(shapers, spec) -> list[Check]:
    """Each input's own structure checks (times, DC gain, bounds, sample grid, duration)."""
    checks = []
    for j, s in enumerate(shapers):
        for c in structure_checks(s, spec):
            checks.append(Check(f"input[{j}].{c.name}", c.value, c.limit, c.passed, c.detail))
    return checks


def _mode_checks(shapers, spec, index, simulate):
    """Vibration, zero-vibration and simulation checks of one mode; also its worst points."""
    mode = spec.modes[index]
    w = spec.input_weights(index)
    checks, points, grid, worst = [], [], None, 0.0
    if mode.has_band or is_objective_mode(mode, spec):
        freqs, zetas = dense_grid(mode, spec)
        grid = (freqs.size, zetas.size)
        points = box_points(shapers, spec, index, freqs, zetas)
        peak = points[0]
        worst = peak.vibration
        where = (
            f"mode {index}: {describe_box(mode, *grid)}, inputs weighted {_weights_text(w)}; "
            f"worst at f = {peak.frequency:.6g} Hz, zeta = {peak.damping_ratio:.4g}"
        )
        tol = mode.tolerance
        checks.append(
            Check(
                f"mode[{index}].vibration",
                peak.vibration,
                tol,
                True if tol is None else peak.vibration <= tol * (1.0 + RELATIVE_SLACK),
                where if tol is not None else f"information (the objective): {where}",
            )
        )
    if mode.zero_vibration:
        # The joint moments are the single-input ones of every input's impulses in one list.
        amps, times = effective_impulses(shapers, w)
        zero_checks, v_nominal = zero_vibration_checks(
            SimpleNamespace(amplitudes=amps, times=times), index, mode
        )
        checks.extend(zero_checks)
        worst = max(worst, v_nominal)
    if simulate:
        checks.append(_simulation_check(shapers, spec, index))
    return checks, points, grid, worst


def _weights_text(w) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in w) + "]"


def _simulation_check(shapers, spec, index) -> Check:
    """Formula against the simulated modal model at the nominal point and the box corners."""
    mode = spec.modes[index]
    (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
    pts = {mode.nominal, (f_lo, z_lo), (f_lo, z_hi), (f_hi, z_lo), (f_hi, z_hi)}
    w = spec.input_weights(index)
    gap, where = 0.0, mode.nominal
    for f, z in sorted(pts):
        formula = float(input_vibration(shapers, w, f, z))
        diff = abs(simulated_vibration(shapers, spec, index, f, z) - formula)
        if diff >= gap:
            gap, where = diff, (f, z)
    return Check(
        f"mode[{index}].simulation",
        gap,
        SIMULATION_LIMIT,
        gap <= SIMULATION_LIMIT,
        f"|V formula - V simulated| of the modal state-space model at {len(pts)} points "
        f"(largest at f = {where[0]:g} Hz, zeta = {where[1]:g})",
    )


def verify_inputs(shapers, spec, simulate: bool = True) -> MultiVerificationReport:
    """Check one shaper per input against every requirement of a multi-input spec.

    Parameters
    ----------
    shapers : sequence of Shaper or mapping
        One per input (``spec.inputs``), or a result mapping with ``"shapers"``.
    spec : ShaperSpec, mapping or path
    simulate : bool
        Also simulate the modal state-space model (``mode[i].simulation`` checks).

    Returns
    -------
    MultiVerificationReport
        Checks ``input[j].times``, ``input[j].dc_gain``, ``input[j].amplitudes.min/max``,
        ``input[j].partial_sums.min/max``, ``input[j].sample_alignment``,
        ``input[j].duration`` (as the single-input verifier, per input); per mode
        ``mode[i].vibration`` (the joint ``V`` over the dense box), ``mode[i].zero_vibration``
        and ``mode[i].derivative_k`` (the joint moments) and ``mode[i].simulation``; for
        ``min-vibration``, ``optimality``: the worst joint ``V / tolerance`` against the
        lower bound of :mod:`shapedesign.verify.optimum` (each input's shaper a probability
        measure of its own).
    """
    spec = as_spec(spec)
    shapers = as_shapers(shapers, spec)
    checks = _input_checks(shapers, spec)
    worst_points, grids, worst = [], {}, 0.0
    ratios = []  # worst joint V / scale of each minimised mode: the min-vibration objective
    for i, mode in enumerate(spec.modes):
        mode_checks, points, grid, peak = _mode_checks(shapers, spec, i, simulate)
        checks.extend(mode_checks)
        worst_points.extend(points)
        worst = max(worst, peak)
        if grid is not None:
            grids[i] = grid
            ratios.append(points[0].vibration / (mode.tolerance or 1.0))
    if Objective(spec.objective).minimax and ratios:
        checks.append(optimality_check(spec, max(ratios)))
    return MultiVerificationReport(
        passed=all(c.passed for c in checks),
        checks=tuple(checks),
        worst_vibration=worst,
        worst_points=worst_points,
        grid_sizes=grids,
        shaper=shapers[0],
        spec=spec,
        shapers=shapers,
    )
