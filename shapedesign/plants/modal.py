"""Poles, residues and step amplitudes of a state-space model: the :class:`SystemMode` list.

The eigen-decomposition ``A = V diag(p) V^-1`` gives the transfer matrix
``G(s) = D + sum_i R_i / (s - p_i)`` with residues ``R_i = C v_i w_i^H B / (w_i^H v_i)``. A unit
step on input ``j`` makes the pole pair ``p, conj(p)`` oscillate in output ``i`` with amplitude
``2 |R_ij / p|`` (``2 |R_ij / (z - 1)|`` for a discrete pole ``z``); relative to the largest
among the modes that is the mode's ``participation``. :func:`system_modes` classifies every
pole by the inclusion rule of :func:`~shapedesign.plants.interop.modes_from`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from .realisation import state_space_of

__all__ = ["RIGID_TOLERANCE", "SystemMode", "Pole", "analyse_poles", "system_modes"]

RIGID_TOLERANCE = 1e-6
# Poles closer than this (relative to the largest magnitude) are one repeated pole.
_CLUSTER_TOLERANCE = 1e-8


@dataclass(frozen=True)
class SystemMode:
    """One pole pair (or real pole) of a model and why it is, or is not, a shaper mode.

    Attributes
    ----------
    frequency : float
        Natural frequency ``|p| / (2 pi)`` in Hz (0 for a rigid-body mode).
    damping_ratio : float
        ``-Re p / |p|`` (1 for a real pole).
    pole : complex
        The continuous-time pole in rad/s (upper half-plane member of a pair); for a discrete
        model ``log(z) / dt``.
    residue : ndarray, shape (n_outputs, n_inputs), complex
        Residue of the transfer matrix at the pole (discrete models: at ``z``); zeros for a
        rigid-body mode, whose residue is not defined by a simple pole.
    amplitude : float
        Largest step-response oscillation ``2 |R_ij / p|`` over the input-output pairs, in the
        output's unit per unit input (0 when the mode is not excited or not observed).
    participation : float
        ``amplitude`` relative to the largest amplitude among the oscillatory modes (0 to 1).
    included : bool
        True when the mode is returned as a spec mode by
        :func:`~shapedesign.plants.interop.modes_from`.
    note : str
        Why a mode was left out (empty when included).
    """

    frequency: float
    damping_ratio: float
    pole: complex
    residue: np.ndarray
    amplitude: float
    participation: float
    included: bool
    note: str = ""


@dataclass(frozen=True)
class Pole:
    """One eigenvalue cluster in the upper half-plane (or on the real axis).

    Attributes
    ----------
    eigenvalue : complex
        The eigenvalue of ``A`` (``z`` for a discrete model).
    s : complex
        The continuous-time pole in rad/s (``log(z) / dt`` for a discrete model).
    projector : ndarray, shape (n, n), complex, or None
        Spectral projector ``V (W^H V)^-1 W^H`` of the cluster; ``None`` when it is defective
        or rigid.
    rigid : bool
        True for a pole at the origin (a rigid-body mode).
    """

    eigenvalue: complex
    s: complex
    projector: np.ndarray | None
    rigid: bool


def _clusters(A: np.ndarray, dt: float | None) -> list[Pole]:
    w, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    s_all = w if dt is None else np.log(w.astype(complex)) / dt
    scale = max(float(np.abs(s_all).max(initial=0.0)), 1e-300)
    order = np.lexsort((s_all.imag, s_all.real))
    used = np.zeros(w.size, dtype=bool)
    poles = []
    for i in order:
        if used[i] or s_all[i].imag < -_CLUSTER_TOLERANCE * scale:
            continue
        members = np.nonzero(~used & (np.abs(s_all - s_all[i]) <= _CLUSTER_TOLERANCE * scale))[0]
        used[members] = True
        # The conjugate partners are handled with this cluster (a real projector 2 Re P).
        used[np.abs(s_all - np.conj(s_all[i])) <= _CLUSTER_TOLERANCE * scale] = True
        s = complex(s_all[members].mean())
        rigid = abs(s) <= RIGID_TOLERANCE * scale
        V, W = vr[:, members], vl[:, members]
        M = W.conj().T @ V
        projector = None
        if not rigid and np.linalg.cond(M) < 1e10:
            projector = V @ np.linalg.solve(M, W.conj().T)
        eig = complex(w[members].mean())
        poles.append(Pole(eig, complex(s.real, abs(s.imag)), projector, rigid))
    return sorted(poles, key=lambda p: (abs(p.s), p.s.real))


def _describe(pole: Pole, B, C, dt):
    """(frequency Hz, damping ratio, residue, step amplitude) of one pole cluster."""
    s = pole.s
    freq = abs(s) / (2 * np.pi)
    zeta = min(1.0, -s.real / abs(s)) if abs(s) > 0 else 1.0
    if pole.projector is None:
        return freq, zeta, np.zeros((C.shape[0], B.shape[1]), dtype=complex), 0.0
    residue = C @ pole.projector @ B
    denom = abs(pole.eigenvalue - 1.0) if dt is not None else abs(pole.eigenvalue)
    pair = 2.0 if abs(s.imag) > 0 else 1.0
    return freq, zeta, residue, float(pair * np.abs(residue).max(initial=0.0) / denom)


def _classify(pole, zeta, amplitude, largest, max_damping_ratio, min_participation, dt):
    """Why a pole is not a shaper mode ('' when it is one)."""
    if pole.rigid:
        return "rigid-body mode (pole at the origin): it moves the machine, it does not vibrate"
    if pole.s.real > RIGID_TOLERANCE * abs(pole.s):
        return f"unstable pole {pole.s:.6g} rad/s: stabilise the loop before shaping its input"
    if pole.projector is None:
        return "repeated (defective) pole: no simple residue, give its mode explicitly"
    if pole.s.imag == 0:
        return "real pole: decays without oscillating"
    if dt is not None and abs(pole.s.imag) * dt >= np.pi * (1 - 1e-9):
        return "pole at the Nyquist frequency: not a mode the sample rate can resolve"
    if zeta > max_damping_ratio:
        return f"damping ratio {zeta:.3g} above max_damping_ratio = {max_damping_ratio:g}"
    share = amplitude / largest if largest > 0 else 0.0
    if share < min_participation:
        return (
            f"participation {share:.3g} below min_participation = {min_participation:g} "
            "(barely excited by the inputs or seen at the outputs)"
        )
    return ""


def analyse_poles(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    dt: float | None,
    max_damping_ratio: float,
    min_participation: float,
) -> list[tuple[SystemMode, Pole]]:
    """Every pole cluster of ``(A, B, C)`` with its :class:`SystemMode`, lowest frequency first.

    Parameters
    ----------
    A, B, C : ndarray
        State-space matrices, shapes (n, n), (n, m) and (p, n); ``D`` plays no part.
    dt : float or None
        Sample time in seconds of a discrete model (``x[k+1] = A x[k] + B u[k]``); ``None``
        for continuous time.
    max_damping_ratio, min_participation : float
        The inclusion rule (see :func:`system_modes`).

    Returns
    -------
    list of (SystemMode, Pole)
        Each cluster's description and its eigen-data (an :class:`~shapedesign.plants.LTIPlant`
        measures its modes with the projectors).

    Raises
    ------
    ValueError
        For ``max_damping_ratio`` or ``min_participation`` out of range.
    """
    if not 0.0 <= float(max_damping_ratio) < 1.0:
        raise ValueError(f"max_damping_ratio must lie in [0, 1), got {max_damping_ratio!r}")
    if not 0.0 <= float(min_participation) <= 1.0:
        raise ValueError(f"min_participation must lie in [0, 1], got {min_participation!r}")
    if A.shape[0] == 0:
        return []
    poles = _clusters(A, dt)
    described = [_describe(p, B, C, dt) for p in poles]
    oscillatory = [d[3] for p, d in zip(poles, described, strict=True) if p.s.imag > 0]
    largest = max(oscillatory, default=0.0)
    out = []
    for pole, (freq, zeta, residue, amplitude) in zip(poles, described, strict=True):
        note = _classify(pole, zeta, amplitude, largest, max_damping_ratio, min_participation, dt)
        share = amplitude / largest if largest > 0 and pole.s.imag > 0 else 0.0
        residue.setflags(write=False)
        mode = SystemMode(
            frequency=0.0 if pole.rigid else float(freq),
            damping_ratio=float(zeta),
            pole=pole.s,
            residue=residue,
            amplitude=amplitude,
            participation=float(share),
            included=not note,
            note=note and f"{0.0 if pole.rigid else freq:.6g} Hz: {note}",
        )
        out.append((mode, pole))
    return out


def system_modes(
    system: Any, max_damping_ratio: float = 0.3, min_participation: float = 0.01
) -> tuple[SystemMode, ...]:
    """Every pole (pair) of ``system`` as a :class:`SystemMode`, lowest frequency first.

    :func:`~shapedesign.plants.interop.modes_from` returns the included ones as spec modes.

    Parameters
    ----------
    system : control model, scipy.signal.lti or dlti, or Plant
        Any model :func:`~shapedesign.plants.interop.state_space_of` realises.
    max_damping_ratio : float
        Largest damping ratio counted as lightly damped (the inclusion rule), in ``[0, 1)``.
    min_participation : float
        Smallest step-response oscillation, relative to the strongest mode's, counted as
        excited, in ``[0, 1]``.

    Returns
    -------
    tuple of SystemMode
        Included or not; each left-out mode's ``note`` says why.

    Raises
    ------
    TypeError, ValueError
        As :func:`~shapedesign.plants.interop.modes_from` does.
    """
    A, B, C, _, dt = state_space_of(system)
    return tuple(m for m, _ in analyse_poles(A, B, C, dt, max_damping_ratio, min_participation))
