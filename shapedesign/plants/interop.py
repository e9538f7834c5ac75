"""python-control and scipy.signal interop: modes of an LTI model, and LTI models as plants.

:func:`modes_from` reads the lightly damped modes of a linear model, a ``control.StateSpace`` /
``control.TransferFunction`` (python-control, the optional extra ``shapedesign[control]``), a
``scipy.signal.lti`` / ``dlti`` or one of this library's :class:`~shapedesign.plants.Plant`
models, and returns them as spec :class:`~shapedesign.spec.Mode` entries ready for
:class:`~shapedesign.ShaperSpec` (:mod:`.participation` adds a multi-input model's modal input
gains). :func:`as_plant` wraps a model as an :class:`LTIPlant`, so
:func:`~shapedesign.plants.simulate` runs commands through it (the exact zero-order-hold
recurrence, or a discrete model's own steps) and measures each mode's residual vibration.

The modal quantities come from the eigen-decomposition ``A = V diag(p) V^-1`` of a state-space
realisation: the transfer matrix is ``G(s) = D + sum_i R_i / (s - p_i)`` with residues
``R_i = C v_i w_i^H B / (w_i^H v_i)`` (``v_i``, ``w_i`` the right and left eigenvectors). A unit
step on input ``j`` excites the conjugate pole pair ``p, conj(p)`` in output ``i`` with an
oscillation of amplitude ``2 |R_ij / p|`` (``2 |R_ij / (z - 1)|`` for a discrete pole ``z``);
that amplitude, relative to the largest among the modes, is the mode's ``participation``.
Frequencies are in Hz (``|p| / 2 pi``), damping ratios are ``-Re p / |p|``.
"""

from __future__ import annotations

import sys
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from .base import Plant

__all__ = [
    "SystemMode",
    "ModeList",
    "LTIPlant",
    "modes_from",
    "system_modes",
    "as_plant",
    "state_space_of",
]

#: Poles this close to the origin, relative to the largest pole magnitude, are rigid-body modes.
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
        True when the mode is returned as a spec mode by :func:`modes_from`.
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


class ModeList(list):
    """The spec modes :func:`modes_from` found: a list of :class:`~shapedesign.spec.Mode`.

    Use it wherever a list of modes goes (``ShaperSpec(modes=...)``). Besides the modes it
    carries ``system_modes``: every :class:`SystemMode` of the model, included or not, in order of
    frequency; ``notes``: one line for each mode left out, saying why.
    """

    system_modes: tuple[SystemMode, ...]

    def __init__(self, modes=(), system_modes: tuple[SystemMode, ...] = ()):
        super().__init__(modes)
        self.system_modes = tuple(system_modes)

    @property
    def included(self) -> tuple[SystemMode, ...]:
        """The :class:`SystemMode` behind each returned spec mode, in the same order."""
        return tuple(m for m in self.system_modes if m.included)

    @property
    def notes(self) -> tuple[str, ...]:
        return tuple(m.note for m in self.system_modes if not m.included)


# -- realisations ------------------------------------------------------------------------------
def _control_module():
    """python-control if it is loaded: a python-control model means it is (and importing it
    here would load matplotlib for nothing)."""
    return sys.modules.get("control")


def _dt(value, what: str) -> float | None:
    """Sample time of a model: None for continuous time."""
    if value is None or value is False or value == 0:
        return None
    if value is True:
        raise ValueError(f"{what} is discrete with an unspecified sample time (dt=True); give dt")
    dt = float(value)
    if not np.isfinite(dt) or dt <= 0:
        raise ValueError(f"{what} has sample time dt={value!r}; expected a number of seconds > 0")
    return dt


def _tf_blocks(num, den):
    """State space of a transfer matrix ``num[i][j] / den[i][j]``, one block per channel."""
    from scipy.signal import BadCoefficients, tf2ss

    n_out, n_in = len(num), len(num[0])
    blocks = []
    for i in range(n_out):
        for j in range(n_in):
            with warnings.catch_warnings():
                # A model converted from state space carries ~1e-16 leading numerator terms;
                # scipy strips them and warns, the realisation is still exact.
                warnings.simplefilter("ignore", BadCoefficients)
                a, b, c, d = tf2ss(np.atleast_1d(num[i][j]), np.atleast_1d(den[i][j]))
            blocks.append((i, j, a, b, c, d))
    n = sum(a.shape[0] for *_, a, _b, _c, _d in blocks)
    A, B, C = np.zeros((n, n)), np.zeros((n, n_in)), np.zeros((n_out, n))
    D = np.zeros((n_out, n_in))
    k = 0
    for i, j, a, b, c, d in blocks:
        r = a.shape[0]
        A[k : k + r, k : k + r] = a
        B[k : k + r, j] = b[:, 0]
        C[i, k : k + r] = c[0]
        D[i, j] = d[0, 0]
        k += r
    return A, B, C, D


def state_space_of(
    system: Any,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]:
    """A state-space realisation ``(A, B, C, D, dt)`` of a linear model.

    Parameters
    ----------
    system : control.StateSpace, control.TransferFunction, scipy.signal.lti, scipy.signal.dlti \
or Plant
        ``dt`` is ``None`` for continuous time, else the sample time in seconds.

    Raises
    ------
    TypeError
        For any other object.
    ValueError
        For a discrete model without a numeric sample time, or a non-finite matrix.
    """
    from scipy import signal

    control = _control_module()
    name = type(system).__name__
    if isinstance(system, Plant):
        mats = (system.A, system.B, system.C, system.D)
        dt = getattr(system, "sample_time", None) if system.is_discrete else None
    elif control is not None and isinstance(system, control.StateSpace):
        mats, dt = (system.A, system.B, system.C, system.D), _dt(system.dt, name)
    elif control is not None and isinstance(system, control.TransferFunction):
        mats, dt = _tf_blocks(system.num, system.den), _dt(system.dt, name)
    elif isinstance(system, (signal.lti, signal.dlti)):
        ss = system.to_ss()
        mats = (ss.A, ss.B, ss.C, ss.D)
        dt = _dt(system.dt, name) if isinstance(system, signal.dlti) else None
    else:
        raise TypeError(
            f"system must be a control.StateSpace/TransferFunction, a scipy.signal lti/dlti or "
            f"a shapedesign Plant, got {name}"
        )
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in mats)
    if not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise ValueError(f"{name} has non-finite entries in its state-space matrices")
    return A, B, C, D, dt


# -- modal decomposition ---------------------------------------------------------------------
@dataclass(frozen=True)
class _Pole:
    """One eigenvalue cluster in the upper half-plane (or on the real axis)."""

    eigenvalue: complex  # of A (z for discrete models)
    s: complex  # continuous-time pole, rad/s
    projector: np.ndarray | None  # complex spectral projector V M^-1 W^H; None when defective
    rigid: bool


def _clusters(A: np.ndarray, dt: float | None) -> list[_Pole]:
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
        poles.append(_Pole(eig, complex(s.real, abs(s.imag)), projector, rigid))
    return sorted(poles, key=lambda p: (abs(p.s), p.s.real))


def _describe(pole: _Pole, B, C, dt):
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


def _analyse(A, B, C, dt, max_damping_ratio, min_participation) -> list[tuple[SystemMode, _Pole]]:
    """Every pole cluster of ``(A, B, C)`` with its :class:`SystemMode`."""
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

    Parameters are those of :func:`modes_from`, which returns the included ones as spec modes.
    """
    A, B, C, _, dt = state_space_of(system)
    return tuple(m for m, _ in _analyse(A, B, C, dt, max_damping_ratio, min_participation))


def modes_from(
    system: Any,
    *,
    tolerance: float | None = 0.05,
    uncertainty: float = 0.0,
    zero_vibration: bool = False,
    max_damping_ratio: float = 0.3,
    min_participation: float = 0.01,
) -> ModeList:
    """The lightly damped modes of a linear model, as spec modes.

    A pole pair ``p, conj(p)`` becomes a mode of frequency ``|p| / 2 pi`` Hz and damping ratio
    ``-Re p / |p|`` when all of these hold (the inclusion rule):

    - it is not a rigid-body mode: ``|p| > 1e-6 max |p_k|`` (a free mass or an integrator moves
      the machine, it does not vibrate; such modes are skipped with a note);
    - it is stable, oscillatory (``Im p > 0``) and below the Nyquist frequency of a discrete
      model;
    - it is lightly damped: ``damping_ratio <= max_damping_ratio``;
    - it is excited: its step-response oscillation ``2 max_ij |R_ij / p|`` is at least
      ``min_participation`` times the largest among the oscillatory modes (a mode the inputs do
      not reach, or the outputs do not see, needs no shaping).

    Parameters
    ----------
    system : control.StateSpace, control.TransferFunction, scipy.signal.lti, scipy.signal.dlti \
or Plant
        The model, continuous or discrete (discrete poles ``z`` map to ``s = log(z) / dt``).
    tolerance : float or None
        Residual vibration each mode must stay below over its band (0.05 = 5 %); ``None`` with
        ``zero_vibration`` for exact zeros only.
    uncertainty : float
        Relative half-width of each mode's frequency band: ``f (1 -+ uncertainty)``; 0 gives a
        single frequency. In ``[0, 1)``.
    zero_vibration : bool
        Also ask for exact zero vibration at each nominal mode.
    max_damping_ratio : float
        Largest damping ratio that counts as lightly damped, in ``[0, 1)``.
    min_participation : float
        Smallest participation (step-response oscillation relative to the strongest mode) that
        counts as excited, in ``[0, 1]``.

    Returns
    -------
    ModeList
        A list of :class:`~shapedesign.spec.Mode`, lowest frequency first (for a model with
        several inputs, :func:`shapedesign.plants.participation.input_modes` adds each mode's
        ``participation``), with
        ``.system_modes`` (every pole pair with its residue, amplitude and participation) and
        ``.notes`` (why each left-out mode was left out).

    Raises
    ------
    TypeError
        If ``system`` is not a supported model.
    ValueError
        For an argument out of range, or a discrete model without a numeric sample time.

    Examples
    --------
    >>> import scipy.signal
    >>> w = 2 * 3.141592653589793 * 2.0
    >>> modes = modes_from(scipy.signal.lti([w * w], [1, 0.1 * w, w * w]))
    >>> round(modes[0].frequency, 9), round(modes[0].damping_ratio, 9)
    (2.0, 0.05)
    """
    from ..spec import Mode

    if not 0.0 <= float(uncertainty) < 1.0:
        raise ValueError(f"uncertainty must lie in [0, 1), got {uncertainty!r}")
    if tolerance is None and not zero_vibration:
        raise ValueError("give a tolerance, or zero_vibration=True")
    found = system_modes(system, max_damping_ratio, min_participation)
    modes = []
    for m in found:
        if not m.included:
            continue
        f = m.frequency
        band: float | dict = (
            f
            if uncertainty == 0
            else {
                "min": f * (1 - uncertainty),
                "max": f * (1 + uncertainty),
            }
        )
        entry: dict = {"frequency": band, "damping_ratio": m.damping_ratio}
        if uncertainty:
            entry["nominal_frequency"] = f
        if tolerance is not None:
            entry["tolerance"] = tolerance
        if zero_vibration:
            entry["zero_vibration"] = True
        modes.append(Mode(**entry))
    return ModeList(modes, found)


# -- LTI models as plants ------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class LTIPlant(Plant):
    """A linear model as a :class:`Plant`: ``dx/dt = A x + B u`` (or, with ``sample_time``,
    ``x[k+1] = A x[k] + B u[k]``), ``y = C x + D u``.

    Its modes are the ones :func:`modes_from` includes. The deflection of each mode is that
    mode's part of the output that sees it most (the output row with the largest residue),
    measured from the mode's equilibrium under the current input: ``2 Re(c P (x - x_eq))`` with
    ``P`` the mode's spectral projector and ``P x_eq = -P B u / p`` (discrete: ``P B u / (1 - z)``).
    In free motion ``c P (x - x_eq)`` turns as ``e^{p t}`` (``z^k``), so the mode's vibration
    amplitude is exactly ``2 |c P (x - x_eq)|``.

    Parameters
    ----------
    A, B, C, D : ndarray
        Shapes (n, n), (n, m), (p, n), (p, m).
    sample_time : float, optional
        Seconds per step of a discrete model; ``None`` for continuous time.
    max_damping_ratio, min_participation : float
        The inclusion rule of :func:`modes_from`.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    sample_time: float | None = None
    max_damping_ratio: float = 0.3
    min_participation: float = 0.01
    mode_details: tuple[SystemMode, ...] = field(init=False, repr=False)
    _modal: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self):
        for key in ("A", "B", "C", "D"):
            object.__setattr__(self, key, np.atleast_2d(np.asarray(getattr(self, key), float)))
        n, m, p = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        if self.A.shape != (n, n) or self.B.shape != (n, m) or self.C.shape != (p, n):
            raise ValueError(
                f"A, B, C must have shapes (n, n), (n, m), (p, n), got "
                f"{self.A.shape}, {self.B.shape}, {self.C.shape}"
            )
        if self.D.shape != (p, m):
            raise ValueError(f"D must have shape ({p}, {m}), got {self.D.shape}")
        dt = _dt(self.sample_time, "sample_time")
        found = _analyse(self.A, self.B, self.C, dt, self.max_damping_ratio, self.min_participation)
        found = [(mode, pole) for mode, pole in found if mode.included]
        object.__setattr__(self, "mode_details", tuple(mode for mode, _ in found))
        rows_c, rows_d = [], []
        for mode, pole in found:
            c = self.C[int(np.argmax(np.abs(mode.residue).max(axis=1)))]
            lam = pole.eigenvalue
            # -P x_eq per unit input: P B / p for dx/dt = A x + B u, -P B / (1 - z) for steps.
            shift = pole.projector / lam if dt is None else -pole.projector / (1.0 - lam)
            rows_c.append(c @ pole.projector)
            rows_d.append(c @ shift @ self.B)
        n_modes = len(found)
        modal_c = np.array(rows_c, dtype=complex).reshape(n_modes, n)
        modal_d = np.array(rows_d, dtype=complex).reshape(n_modes, m)
        object.__setattr__(self, "_modal", (modal_c, modal_d))
        object.__setattr__(self, "deflection_C", 2 * modal_c.real)
        object.__setattr__(self, "deflection_D", 2 * modal_d.real)

    @property
    def modes(self) -> list[tuple[float, float]]:
        return [(d.frequency, d.damping_ratio) for d in self.mode_details]

    @property
    def is_discrete(self) -> bool:
        return self.sample_time is not None

    def hold_matrices(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        if self.sample_time is None:
            return super().hold_matrices(dt)
        if abs(dt - self.sample_time) > 1e-9 * self.sample_time:
            raise ValueError(
                f"t must step by the model's sample time {self.sample_time} s, got a step of {dt} s"
            )
        return self.A, self.B

    def vibration_amplitude(self, t: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``2 |c P (x - x_eq(u))|`` per mode: its free oscillation's envelope, shape (n, r)."""
        modal_c, modal_d = self._modal
        return 2 * np.abs(x @ modal_c.T + u @ modal_d.T)


def as_plant(system: Any, **rule: float) -> Plant:
    """``system`` as a :class:`Plant` for :func:`~shapedesign.plants.simulate`.

    A :class:`Plant` is returned as it is; a python-control or scipy.signal model, continuous or
    discrete, becomes an :class:`LTIPlant` (``rule``: ``max_damping_ratio``,
    ``min_participation``).

    Raises
    ------
    TypeError
        If ``system`` is not a supported model.
    """
    if isinstance(system, Plant):
        return system
    A, B, C, D, dt = state_space_of(system)
    return LTIPlant(A, B, C, D, sample_time=dt, **rule)
