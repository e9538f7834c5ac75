"""A linear model (python-control, scipy.signal or matrices) as a :class:`Plant`.

:func:`as_plant` wraps a model as an :class:`LTIPlant`, so :func:`~shapedesign.plants.simulate`
runs commands through it (the exact zero-order-hold recurrence, or a discrete model's own
steps) and measures each mode's residual vibration.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .base import Plant
from .modal import SystemMode, analyse_poles
from .realisation import sample_time_of, state_space_of

__all__ = ["LTIPlant", "as_plant"]


@dataclass(frozen=True, eq=False)
class LTIPlant(Plant):
    """A linear model as a :class:`Plant`: ``dx/dt = A x + B u`` (or, with ``sample_time``,
    ``x[k+1] = A x[k] + B u[k]``), ``y = C x + D u``.

    Its modes are the ones :func:`~shapedesign.plants.interop.modes_from` includes. The
    deflection of each mode is that mode's part of the output that sees it most (the output row
    with the largest residue), measured from the mode's equilibrium under the current input:
    ``2 Re(c P (x - x_eq))`` with ``P`` the mode's spectral projector and ``P x_eq = -P B u / p``
    (discrete: ``P B u / (1 - z)``). In free motion ``c P (x - x_eq)`` turns as ``e^{p t}``
    (``z^k``), so the mode's vibration amplitude is exactly ``2 |c P (x - x_eq)|``.

    Parameters
    ----------
    A, B, C, D : ndarray
        Shapes (n, n), (n, m), (p, n), (p, m).
    sample_time : float, optional
        Seconds per step of a discrete model; ``None`` for continuous time.
    max_damping_ratio, min_participation : float
        The inclusion rule of :func:`~shapedesign.plants.interop.modes_from`.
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
        dt = sample_time_of(self.sample_time, "sample_time")
        rule = (self.max_damping_ratio, self.min_participation)
        found = analyse_poles(self.A, self.B, self.C, dt, *rule)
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
        """``(Phi, Gamma)`` of one input sample held for ``dt`` seconds.

        A continuous model is discretised exactly (:func:`~shapedesign.plants.zoh_matrices`);
        a discrete model steps only on its own sample time, where ``(Phi, Gamma) = (A, B)``.

        Parameters
        ----------
        dt : float
            Hold interval in seconds; for a discrete model, its ``sample_time``.

        Returns
        -------
        phi : ndarray, shape (n, n)
        gamma : ndarray, shape (n, m)

        Raises
        ------
        ValueError
            For a discrete model, when ``dt`` is not its sample time.
        """
        if self.sample_time is None:
            return super().hold_matrices(dt)
        if abs(dt - self.sample_time) > 1e-9 * self.sample_time:
            raise ValueError(
                f"t must step by the model's sample time {self.sample_time} s, got a step of {dt} s"
            )
        return self.A, self.B

    def vibration_amplitude(self, t: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``2 |c P (x - x_eq(u))|`` per mode: its free oscillation's envelope.

        Parameters
        ----------
        t : ndarray, shape (n,)
            Sample times in seconds (the amplitude does not depend on them).
        x : ndarray, shape (n, n_states)
            States, one row per sample.
        u : ndarray, shape (n, n_inputs)
            Inputs held at those samples.

        Returns
        -------
        ndarray, shape (n, n_modes)
            In the unit of the output that sees each mode most.
        """
        modal_c, modal_d = self._modal
        return 2 * np.abs(x @ modal_c.T + u @ modal_d.T)


def as_plant(system: Any, **rule: float) -> Plant:
    """``system`` as a :class:`Plant` for :func:`~shapedesign.plants.simulate`.

    A :class:`Plant` is returned as it is; a python-control or scipy.signal model, continuous or
    discrete, becomes an :class:`LTIPlant`.

    Parameters
    ----------
    system : control.StateSpace, control.TransferFunction, scipy.signal.lti, scipy.signal.dlti \
or Plant
        The model; a discrete one keeps its sample time (seconds).
    **rule : float
        ``max_damping_ratio`` and ``min_participation``: which poles are the plant's modes (the
        inclusion rule of :func:`~shapedesign.plants.interop.modes_from`; ignored for a
        :class:`Plant`).

    Returns
    -------
    Plant

    Raises
    ------
    TypeError
        If ``system`` is not a supported model.
    """
    if isinstance(system, Plant):
        return system
    A, B, C, D, dt = state_space_of(system)
    return LTIPlant(A, B, C, D, sample_time=dt, **rule)
