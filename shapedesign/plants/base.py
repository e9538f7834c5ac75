"""The :class:`Plant` interface and exact zero-order-hold discretisation."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ..core.validation import check_damping_ratio, check_frequency

__all__ = ["Plant", "zoh_matrices"]


def zoh_matrices(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation ``x_{k+1} = Phi x_k + Gamma u_k``.

    Both come from one matrix exponential of the augmented matrix ``[[A, B], [0, 0]] dt``
    (Van Loan 1978), which is exact for singular ``A`` (rigid-body modes) too.

    Parameters
    ----------
    a : ndarray, shape (n, n)
    b : ndarray, shape (n, m)
    dt : float
        Hold interval in seconds.

    Returns
    -------
    phi : ndarray, shape (n, n)
    gamma : ndarray, shape (n, m)
    """
    n, m = b.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a
    aug[:n, n:] = b
    e = expm(aug * dt)
    return e[:n, :n], e[:n, n:]


class Plant:
    """Base class: a linear model plus the ODE used for simulation.

    Subclasses set the arrays ``A`` (n, n), ``B`` (n, m), ``C`` (p, n), ``D`` (p, m), the names
    of states, inputs and outputs, and the flexible coordinates ``deflection_C`` (r, n),
    ``deflection_D`` (r, m): the physical deflection of each mode (spring stretch, payload
    sway) is ``deflection_C @ x + deflection_D @ u``. Under a constant input the modes oscillate
    about :meth:`equilibrium_deflection`.
    """

    # Set by every subclass (declared here for type checkers).
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    deflection_C: np.ndarray
    deflection_D: np.ndarray

    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()

    # -- linear model -------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.B.shape[1])

    def hold_matrices(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(Phi, Gamma)`` of one input sample held for ``dt`` seconds (:func:`zoh_matrices`).

        ``x[k+1] = Phi x[k] + Gamma u[k]`` steps the linear model from one sample to the next.

        Parameters
        ----------
        dt : float
            Hold interval in seconds (> 0).

        Returns
        -------
        phi : ndarray, shape (n_states, n_states)
        gamma : ndarray, shape (n_states, n_inputs)
        """
        return zoh_matrices(self.A, self.B, dt)

    def state_space(self):
        """The linear model as :class:`scipy.signal.StateSpace`."""
        from scipy.signal import StateSpace

        return StateSpace(self.A, self.B, self.C, self.D)

    @property
    def modes(self) -> list[tuple[float, float]]:
        """``(frequency in Hz, damping_ratio)`` of each flexible mode, one per deflection row."""
        raise NotImplementedError

    def with_frequency(self, frequency: float) -> Plant:
        """The same plant with its (first) mode moved to ``frequency`` Hz.

        Parameters
        ----------
        frequency : float
            Mode frequency in Hz.
        """
        raise NotImplementedError(f"{type(self).__name__} cannot change its mode frequency")

    def rest_state(self, distance) -> tuple[np.ndarray, np.ndarray]:
        """State and input of the plant at rest, moved by ``distance``.

        Parameters
        ----------
        distance : float
            Move length, in the plant's position unit.

        Returns
        -------
        x : ndarray, shape (n_states,)
        u : ndarray, shape (n_inputs,)
            The constant input that holds it there (``A x + B u = 0``).
        """
        raise NotImplementedError(f"{type(self).__name__} has no rest-to-rest move")

    # -- simulation ---------------------------------------------------------------------------
    def ode(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Right-hand side ``dx/dt`` used by :func:`simulate` (the linear model by default).

        Parameters
        ----------
        t : float
            Time in seconds (a nonlinear plant's dynamics may change with it).
        x : ndarray, shape (n_states,)
            The state at ``t``.
        u : ndarray, shape (n_inputs,)
            The input held at ``t``.

        Returns
        -------
        ndarray, shape (n_states,)
        """
        return self.A @ x + self.B @ u

    @property
    def is_discrete(self) -> bool:
        """True for a model that steps on its own sample grid (``x[k+1] = A x[k] + B u[k]``)."""
        return False

    @property
    def is_nonlinear(self) -> bool:
        """True when :meth:`ode` is not the linear model."""
        return False

    @property
    def settling_margin(self) -> float:
        """Seconds after the command settles until the plant's non-flexible dynamics have.

        The residual vibration is read this long after the command's last change (a speed
        loop's lag must die out before the free oscillation can be measured).
        """
        return 0.0

    def equilibrium_deflection(self, u: np.ndarray) -> np.ndarray:
        """Deflection each mode settles at under the constant input ``u`` (n, m): (n, r).

        Parameters
        ----------
        u : ndarray, shape (n, n_inputs)
            Constant inputs, one row per sample (the plant's input unit).
        """
        return np.zeros((u.shape[0], self.deflection_C.shape[0]))

    def vibration_amplitude(self, t: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Amplitude of each mode's free oscillation about its equilibrium.

        For a mode with deflection ``q`` (from equilibrium) and rate ``dq/dt`` the free motion
        is ``a e^{-zeta omega t} cos(omega_d t + phi)`` with
        ``a = sqrt(q^2 + ((dq/dt + zeta omega q) / omega_d)^2)``.

        Parameters
        ----------
        t : ndarray, shape (n,)
        x : ndarray, shape (n, n_states)
        u : ndarray, shape (n, n_inputs)

        Returns
        -------
        ndarray, shape (n, n_modes)
            In the deflection's unit (metres of payload sway for the crane).
        """
        q = x @ self.deflection_C.T + u @ self.deflection_D.T - self.equilibrium_deflection(u)
        # Rate of the deflection; the input is held constant here (after the command settles).
        qdot = x @ (self.deflection_C @ self.A).T + u @ (self.deflection_C @ self.B).T
        out = np.empty_like(q)
        for i, (f, z) in enumerate(self.modes):
            w = 2 * np.pi * f
            wd = w * np.sqrt(1 - z * z)
            out[:, i] = np.hypot(q[:, i], (qdot[:, i] + z * w * q[:, i]) / wd)
        return out


class FirstMode:
    """``frequency`` and ``damping_ratio`` of the plant's first flexible mode."""

    @property
    def frequency(self) -> float:
        """Natural frequency of the (first) flexible mode in Hz."""
        return self.modes[0][0]

    @property
    def damping_ratio(self) -> float:
        """Damping ratio of the (first) flexible mode."""
        return self.modes[0][1]


def second_order(frequency: float, damping_ratio: float) -> tuple[float, float]:
    """``(omega, zeta)``: a checked mode's natural frequency in rad/s and its damping ratio.

    Parameters
    ----------
    frequency : float
        Hz.
    damping_ratio : float
        In ``[0, 1)``.
    """
    f = float(check_frequency(frequency))
    z = float(check_damping_ratio(damping_ratio))
    return 2 * np.pi * f, z
