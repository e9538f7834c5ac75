"""Plant models to simulate: spring-mass, floating oscillator, gantry crane, XY stage.

Each plant carries a linear state-space model ``dx/dt = A x + B u``, ``y = C x + D u`` (numpy
arrays) and, where the physics is nonlinear, an ODE :meth:`Plant.ode` for simulation (the crane's
pendulum, with a cable length that may change in time for hoisting). :func:`simulate` runs a
command through a plant and returns the states, outputs and the residual vibration: the
amplitude of the flexible coordinates' oscillation once the command has settled.

Frequencies are in Hz at the public boundary, damping is the ratio ``damping_ratio``, lengths in
metres (the crane) or any consistent unit, times in seconds.

Every plant's ``A`` and ``B`` are polynomials of degree two in its mode's natural frequency
``omega`` (they contain ``omega**2`` and ``zeta * omega``); :meth:`Plant.with_frequency` moves the
mode, which the robust time-optimal design uses to differentiate with respect to frequency.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from .sensitivity import check_damping_ratio, check_frequency

__all__ = [
    "Plant",
    "SpringMass",
    "TwoMass",
    "Crane",
    "XYStage",
    "SimulationResult",
    "simulate",
    "zoh_matrices",
]


def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number > 0, got {value!r}") from exc
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a finite number, got {value!r}") from exc
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _nonnegative(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number >= 0, got {value!r}") from exc
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return v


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

    def state_space(self):
        """The linear model as :class:`scipy.signal.StateSpace`."""
        from scipy.signal import StateSpace

        return StateSpace(self.A, self.B, self.C, self.D)

    @property
    def modes(self) -> list[tuple[float, float]]:
        """``(frequency in Hz, damping_ratio)`` of each flexible mode, one per deflection row."""
        raise NotImplementedError

    def with_frequency(self, frequency: float) -> Plant:
        """The same plant with its (first) mode moved to ``frequency`` Hz."""
        raise NotImplementedError(f"{type(self).__name__} cannot change its mode frequency")

    def rest_state(self, distance) -> tuple[np.ndarray, np.ndarray]:
        """State and input of the plant at rest, moved by ``distance``.

        Returns
        -------
        x : ndarray, shape (n_states,)
        u : ndarray, shape (n_inputs,)
            The constant input that holds it there (``A x + B u = 0``).
        """
        raise NotImplementedError(f"{type(self).__name__} has no rest-to-rest move")

    # -- simulation ---------------------------------------------------------------------------
    def ode(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Right-hand side ``dx/dt`` used by :func:`simulate` (the linear model by default)."""
        return self.A @ x + self.B @ u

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
        """Deflection each mode settles at under the constant input ``u`` (n, m): (n, r)."""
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


class _FirstMode:
    """``frequency`` and ``damping_ratio`` of the plant's first flexible mode."""

    @property
    def frequency(self) -> float:
        """Natural frequency of the (first) flexible mode in Hz."""
        return self.modes[0][0]

    @property
    def damping_ratio(self) -> float:
        """Damping ratio of the (first) flexible mode."""
        return self.modes[0][1]


def _second_order(frequency: float, damping_ratio: float) -> tuple[float, float]:
    f = float(check_frequency(frequency))
    z = float(check_damping_ratio(damping_ratio))
    return 2 * np.pi * f, z


@dataclass(frozen=True)
class SpringMass(Plant):
    """A mode driven through its base: ``x'' + 2 zeta omega x' + omega^2 x = omega^2 r``.

    The input ``r`` is the commanded position (a servo's setpoint, seed Fig. 9.15); the output is
    the position ``x``. States ``[x, v]``; deflection ``x - r``.

    Parameters
    ----------
    frequency : float
        Natural frequency in Hz.
    damping_ratio : float
        In ``[0, 1)``.
    """

    frequency: float
    damping_ratio: float = 0.0

    state_names = ("x", "v")
    input_names = ("r",)
    output_names = ("x",)

    def __post_init__(self):
        w, z = _second_order(self.frequency, self.damping_ratio)
        object.__setattr__(self, "frequency", w / (2 * np.pi))
        object.__setattr__(self, "damping_ratio", z)
        object.__setattr__(self, "A", np.array([[0.0, 1.0], [-w * w, -2 * z * w]]))
        object.__setattr__(self, "B", np.array([[0.0], [w * w]]))
        object.__setattr__(self, "C", np.array([[1.0, 0.0]]))
        object.__setattr__(self, "D", np.zeros((1, 1)))
        object.__setattr__(self, "deflection_C", np.array([[1.0, 0.0]]))
        object.__setattr__(self, "deflection_D", np.array([[-1.0]]))

    @property
    def modes(self):
        return [(self.frequency, self.damping_ratio)]

    def with_frequency(self, frequency: float) -> SpringMass:
        return SpringMass(frequency, self.damping_ratio)

    def rest_state(self, distance):
        d = float(distance)
        return np.array([d, 0.0]), np.array([d])


@dataclass(frozen=True)
class TwoMass(_FirstMode, Plant):
    """Floating oscillator: masses ``m1``, ``m2`` joined by spring ``k`` and damper ``c``.

    A force ``u`` acts on ``m1``. States ``[x1, x2, v1, v2]``, outputs ``[x1, x2]``, deflection
    ``x2 - x1``. The flexible mode has ``omega^2 = k (m1 + m2) / (m1 m2)`` and
    ``zeta = c / (2 sqrt(k mu))``, ``mu = m1 m2 / (m1 + m2)``; a rigid-body mode at zero.

    Parameters
    ----------
    m1, m2 : float
        Masses (> 0).
    k : float
        Spring stiffness (> 0).
    c : float
        Damping coefficient (>= 0).
    """

    m1: float
    m2: float
    k: float
    c: float = 0.0

    state_names = ("x1", "x2", "v1", "v2")
    input_names = ("force",)
    output_names = ("x1", "x2")

    def __post_init__(self):
        m1, m2 = _positive("m1", self.m1), _positive("m2", self.m2)
        k, c = _positive("k", self.k), _nonnegative("c", self.c)
        for name, v in (("m1", m1), ("m2", m2), ("k", k), ("c", c)):
            object.__setattr__(self, name, v)
        a = np.zeros((4, 4))
        a[0, 2] = a[1, 3] = 1.0
        a[2] = [-k / m1, k / m1, -c / m1, c / m1]
        a[3] = [k / m2, -k / m2, c / m2, -c / m2]
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", np.array([[0.0], [0.0], [1.0 / m1], [0.0]]))
        object.__setattr__(self, "C", np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]]))
        object.__setattr__(self, "D", np.zeros((2, 1)))
        object.__setattr__(self, "deflection_C", np.array([[-1.0, 1.0, 0.0, 0.0]]))
        object.__setattr__(self, "deflection_D", np.zeros((1, 1)))

    def equilibrium_deflection(self, u):
        # Under a constant force both masses accelerate at u / (m1 + m2); the spring pulls m2.
        return -u * self.m2 / (self.k * (self.m1 + self.m2))

    @property
    def modes(self):
        mu = self.m1 * self.m2 / (self.m1 + self.m2)
        w = np.sqrt(self.k / mu)
        return [(float(w / (2 * np.pi)), float(self.c / (2 * np.sqrt(self.k * mu))))]

    def with_frequency(self, frequency: float) -> TwoMass:
        w = 2 * np.pi * float(check_frequency(frequency))
        mu = self.m1 * self.m2 / (self.m1 + self.m2)
        # Keep the damping ratio: c scales with sqrt(k).
        k = w * w * mu
        return TwoMass(self.m1, self.m2, k, self.c * np.sqrt(k / self.k))

    def rest_state(self, distance):
        d = float(distance)
        return np.array([d, d, 0.0, 0.0]), np.zeros(1)


@dataclass(frozen=True)
class Crane(_FirstMode, Plant):
    """Gantry crane: trolley on a rail, payload on a cable of length ``L`` (seed §9.2.1).

    States ``[x, v, theta, omega]``: trolley position and velocity, cable angle from vertical
    (radians) and its rate. Outputs ``[x, payload_x]``, ``payload_x = x + L sin(theta)``.
    Deflection (the sway): ``L theta`` in metres.

    Nonlinear pendulum with a time-varying cable (hoisting), from the Lagrangian of a point mass
    hanging from the moving trolley::

        L theta'' + 2 L' theta' + g sin(theta) + a cos(theta) = 0

    ``a`` the trolley acceleration. Linearised: ``theta'' = -(g theta + a) / L``.

    Parameters
    ----------
    cable_length : float or callable
        ``L`` in metres, or ``L(t)`` for hoisting (the linear model uses ``L(0)``).
    g : float
        Gravity, m/s^2.
    input : {"acceleration", "velocity"}
        ``"acceleration"``: the input is the trolley acceleration. ``"velocity"``: the input
        is the velocity command of a trolley speed loop ``a = (u - v) / velocity_time_constant``
        (a crane's button sets a speed, seed Fig. 9.7).
    velocity_time_constant : float
        Seconds, the speed loop's time constant (``input="velocity"`` only).
    cable_rate : callable, optional
        ``dL/dt(t)``; by default a central difference of ``cable_length``.
    """

    cable_length: float | Callable[[float], float]
    g: float = 9.81
    input: str = "acceleration"
    velocity_time_constant: float = 0.05
    cable_rate: Callable[[float], float] | None = None

    state_names = ("x", "v", "theta", "theta_rate")
    output_names = ("x", "payload_x")

    def __post_init__(self):
        object.__setattr__(self, "g", _positive("g", self.g))
        if self.input not in ("acceleration", "velocity"):
            raise ValueError(f"input must be 'acceleration' or 'velocity', got {self.input!r}")
        tau = _positive("velocity_time_constant", self.velocity_time_constant)
        object.__setattr__(self, "velocity_time_constant", tau)
        if callable(self.cable_length):
            length0 = _positive("cable_length(0)", self.cable_length(0.0))
        else:
            length0 = _positive("cable_length", self.cable_length)
            object.__setattr__(self, "cable_length", length0)
        object.__setattr__(self, "nominal_length", length0)
        g, n = self.g, length0
        a = np.zeros((4, 4))
        a[0, 1] = a[2, 3] = 1.0
        a[3, 2] = -g / n
        b = np.zeros((4, 1))
        if self.input == "acceleration":
            b[1, 0], b[3, 0] = 1.0, -1.0 / n
        else:
            a[1, 1], a[3, 1] = -1.0 / tau, 1.0 / (tau * n)
            b[1, 0], b[3, 0] = 1.0 / tau, -1.0 / (tau * n)
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", b)
        object.__setattr__(self, "C", np.array([[1.0, 0, 0, 0], [1.0, 0, n, 0]]))
        object.__setattr__(self, "D", np.zeros((2, 1)))
        object.__setattr__(self, "deflection_C", np.array([[0.0, 0.0, n, 0.0]]))
        object.__setattr__(self, "deflection_D", np.zeros((1, 1)))

    @property
    def input_names(self):
        return ("trolley_acceleration",) if self.input == "acceleration" else ("trolley_velocity",)

    @property
    def modes(self):
        return [(float(np.sqrt(self.g / self.nominal_length) / (2 * np.pi)), 0.0)]

    def length(self, t: float) -> float:
        """Cable length at time ``t`` (metres)."""
        return float(self.cable_length(t)) if callable(self.cable_length) else self.cable_length

    def length_rate(self, t: float) -> float:
        """``dL/dt`` at time ``t`` (m/s)."""
        if not callable(self.cable_length):
            return 0.0
        if self.cable_rate is not None:
            return float(self.cable_rate(t))
        h = 1e-6 * max(1.0, abs(t))
        return (float(self.cable_length(t + h)) - float(self.cable_length(t - h))) / (2 * h)

    def with_frequency(self, frequency: float) -> Crane:
        w = 2 * np.pi * float(check_frequency(frequency))
        return Crane(self.g / (w * w), self.g, self.input, self.velocity_time_constant)

    def with_length(self, cable_length) -> Crane:
        """The same crane with another cable length (a float or a callable of time)."""
        return Crane(cable_length, self.g, self.input, self.velocity_time_constant)

    def rest_state(self, distance):
        return np.array([float(distance), 0.0, 0.0, 0.0]), np.zeros(1)

    @property
    def is_nonlinear(self) -> bool:
        return True

    @property
    def settling_margin(self) -> float:
        # The speed loop decays as exp(-t / tau): 12 tau leaves a fraction 6e-6 of it.
        return 12.0 * self.velocity_time_constant if self.input == "velocity" else 0.0

    def trolley_acceleration(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Trolley acceleration for states ``x`` (..., 4) and inputs ``u`` (..., 1)."""
        if self.input == "acceleration":
            return u[..., 0]
        return (u[..., 0] - x[..., 1]) / self.velocity_time_constant

    def ode(self, t, x, u):
        length, rate = self.length(t), self.length_rate(t)
        acc = float(self.trolley_acceleration(x, u))
        theta, w = x[2], x[3]
        wdot = -(self.g * np.sin(theta) + acc * np.cos(theta) + 2 * rate * w) / length
        return np.array([x[1], acc, w, wdot])

    def payload_position(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Horizontal payload position ``x + L(t) sin(theta)`` (nonlinear), shape (n,)."""
        lengths = np.array([self.length(ti) for ti in np.atleast_1d(t)])
        return x[:, 0] + lengths * np.sin(x[:, 2])

    def vibration_amplitude(self, t, x, u):
        """Sway amplitude in metres from the pendulum's energy about its equilibrium.

        Under a constant trolley acceleration ``a`` the equilibrium angle is ``-atan(a / g)``
        and the effective gravity ``sqrt(g^2 + a^2)``; the energy per unit mass fixes the swing
        angle ``Delta`` and the amplitude is ``L sin(Delta)`` (``L |theta|`` for small swings).
        """
        t = np.atleast_1d(t)
        acc = self.trolley_acceleration(x, u)
        g_eff = np.hypot(self.g, acc)
        dev = x[:, 2] + np.arctan2(acc, self.g)
        lengths = np.array([self.length(ti) for ti in t])
        energy = 0.5 * lengths**2 * x[:, 3] ** 2 + g_eff * lengths * (1 - np.cos(dev))
        swing = np.arccos(np.clip(1 - energy / (g_eff * lengths), -1.0, 1.0))
        return (lengths * np.sin(np.minimum(swing, np.pi / 2)))[:, None]


@dataclass(frozen=True)
class XYStage(_FirstMode, Plant):
    """XY stage with one flexible mode per axis (the painting robot of seed Fig. 9.18).

    Each axis's end point follows its commanded position through a second-order mode
    (a PD-controlled stage carrying a flexible beam): states ``[x, vx, y, vy]``, inputs
    ``[x_command, y_command]``, outputs ``[x, y]``; deflections ``x - x_command``,
    ``y - y_command``.
    """

    x_frequency: float
    y_frequency: float
    x_damping_ratio: float = 0.0
    y_damping_ratio: float = 0.0

    state_names = ("x", "vx", "y", "vy")
    input_names = ("x_command", "y_command")
    output_names = ("x", "y")

    def __post_init__(self):
        axes = [
            SpringMass(
                float(check_frequency(self.x_frequency, "x_frequency")),
                float(check_damping_ratio(self.x_damping_ratio, "x_damping_ratio")),
            ),
            SpringMass(
                float(check_frequency(self.y_frequency, "y_frequency")),
                float(check_damping_ratio(self.y_damping_ratio, "y_damping_ratio")),
            ),
        ]
        a, b = np.zeros((4, 4)), np.zeros((4, 2))
        for i, ax in enumerate(axes):
            a[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = ax.A
            b[2 * i : 2 * i + 2, i] = ax.B[:, 0]
        c = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", b)
        object.__setattr__(self, "C", c)
        object.__setattr__(self, "D", np.zeros((2, 2)))
        object.__setattr__(self, "deflection_C", c.copy())
        object.__setattr__(self, "deflection_D", -np.eye(2))

    @property
    def modes(self):
        return [
            (float(self.x_frequency), float(self.x_damping_ratio)),
            (float(self.y_frequency), float(self.y_damping_ratio)),
        ]

    def rest_state(self, distance):
        d = np.broadcast_to(np.asarray(distance, dtype=float), (2,))
        return np.array([d[0], 0.0, d[1], 0.0]), d.copy()


# -- simulation -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SimulationResult:
    """Output of :func:`simulate`.

    Attributes
    ----------
    time : ndarray, shape (n,)
    states : ndarray, shape (n, n_states)
    outputs : ndarray, shape (n, n_outputs)
        ``C x + D u`` (for the crane, ``payload_x`` is the nonlinear ``x + L sin(theta)``).
    inputs : ndarray, shape (n, n_inputs)
    vibration : ndarray, shape (n, n_modes)
        Free-oscillation amplitude of each mode at each time (see
        :meth:`Plant.vibration_amplitude`); meaningful where the input is constant.
    settle_time : float
        When the command stopped changing (seconds).
    residual_vibration : float
        Largest mode amplitude at the first sample at or after ``settle_time`` plus the
        plant's :attr:`~Plant.settling_margin`.
    residual_by_mode : ndarray, shape (n_modes,)
    peak_deflection : ndarray, shape (n_modes,)
        Largest ``|deflection|`` over the whole simulation (transient deflection).
    """

    time: np.ndarray
    states: np.ndarray
    outputs: np.ndarray
    inputs: np.ndarray
    vibration: np.ndarray
    settle_time: float
    residual_vibration: float
    residual_by_mode: np.ndarray
    peak_deflection: np.ndarray


def _command_function(command, t, n_inputs):
    """Return (u(t) for one time -> (m,), samples (n, m), change points)."""
    if callable(command):

        def u_of(ti):
            return np.broadcast_to(np.asarray(command(ti), dtype=float), (n_inputs,))

        samples = np.array([u_of(ti) for ti in t])
        return u_of, samples, None
    u = np.asarray(command, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    if u.ndim != 2 or u.shape != (t.size, n_inputs):
        raise ValueError(
            f"command must have shape ({t.size},) or ({t.size}, {n_inputs}) to match t, "
            f"got {np.asarray(command).shape}"
        )
    if not np.all(np.isfinite(u)):
        raise ValueError("command must be finite")

    def u_of(ti):
        k = int(np.clip(np.searchsorted(t, ti, side="right") - 1, 0, t.size - 1))
        return u[k]

    changes = np.nonzero(np.any(np.diff(u, axis=0) != 0, axis=1))[0] + 1
    return u_of, u, changes


def _simulate_zoh(plant, u, t, x0):
    """Exact response of the linear model to samples held over each interval of ``t``."""
    x = np.empty((t.size, plant.n_states))
    x[0] = x0
    cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for k in range(t.size - 1):
        dt = round(float(t[k + 1] - t[k]), 15)
        if dt not in cache:
            cache[dt] = zoh_matrices(plant.A, plant.B, dt)
        phi, gamma = cache[dt]
        x[k + 1] = phi @ x[k] + gamma @ u[k]
    return x


def _simulate_ode(plant, u_of, t, x0, breakpoints, nonlinear, method, rtol, atol, max_step):
    """Integrate the ODE piecewise between breakpoints (the input jumps there)."""
    rhs = plant.ode if nonlinear else (lambda ti, xi, ui: plant.A @ xi + plant.B @ ui)
    inner = np.zeros(0) if breakpoints is None else np.asarray(breakpoints, dtype=float).ravel()
    edges = np.unique(np.concatenate([[t[0], t[-1]], inner]))
    edges = edges[(edges >= t[0]) & (edges <= t[-1])]
    x = np.empty((t.size, plant.n_states))
    state = np.asarray(x0, dtype=float)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        # The input on [lo, hi) is read at the segment's midpoint so a jump at `lo` is respected.
        mid = 0.5 * (lo + hi)
        inside = (t >= lo) & ((t < hi) | (hi == edges[-1]))
        u_mid = u_of(mid)

        def f(ti, xi, u_mid=u_mid):
            return rhs(ti, xi, u_of(ti) if breakpoints is None else u_mid)

        # Evaluate at the requested times and at the segment's end, which seeds the next one.
        t_eval = np.unique(np.concatenate([t[inside], [hi]]))
        sol = solve_ivp(
            f,
            (lo, hi),
            state,
            method=method,
            t_eval=t_eval,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
        )
        if not sol.success:
            raise RuntimeError(f"ODE integration failed on [{lo}, {hi}]: {sol.message}")
        x[inside] = sol.y.T[np.searchsorted(t_eval, t[inside])]
        state = sol.y[:, -1]
    return x


def simulate(
    plant: Plant,
    command,
    t,
    x0=None,
    *,
    nonlinear: bool = True,
    breakpoints=None,
    settle_time: float | None = None,
    method: str = "Radau",
    rtol: float = 1e-9,
    atol: float = 1e-12,
    max_step: float | None = None,
) -> SimulationResult:
    """Simulate ``plant`` driven by ``command``.

    Linear plants (or ``nonlinear=False``) driven by a sampled command are solved exactly with
    the zero-order-hold recurrence; otherwise the ODE is integrated with ``solve_ivp`` (a stiff
    method by default) piecewise between the points where the input jumps.

    Parameters
    ----------
    plant : Plant
    command : array_like, shape (n,) or (n, n_inputs), or callable
        Samples at ``t``, each held until the next time (zero-order hold); or a function
        ``u(t)`` returning a number or an array of shape (n_inputs,).
    t : array_like, shape (n,)
        Increasing output times in seconds; the simulation starts at ``t[0]``.
    x0 : array_like, shape (n_states,), optional
        Initial state; default zero (at rest).
    nonlinear : bool
        Use the plant's nonlinear ODE when it has one (the crane's pendulum).
    breakpoints : array_like, optional
        Times where a callable command jumps (its switch times); the input is taken as constant
        between them. Sampled commands find their own.
    settle_time : float, optional
        When the command stops changing; default: the last change of a sampled command, the
        last breakpoint of a callable, else ``t[-1]``.
    method : str
        ``solve_ivp`` method (``"Radau"``, ``"LSODA"``, ``"BDF"``, ``"RK45"``, ...).
    rtol, atol : float
        Integrator tolerances.
    max_step : float, optional
        Largest integrator step; default a twentieth of the shortest mode period.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        If ``t`` is not increasing, ``command`` does not match ``t``, or ``x0`` has the wrong
        length.
    """
    if not isinstance(plant, Plant):
        raise ValueError(f"plant must be a Plant, got {type(plant).__name__}")
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2 or not np.all(np.diff(t) > 0) or not np.all(np.isfinite(t)):
        raise ValueError("t must hold at least two finite, strictly increasing times")
    x0 = np.zeros(plant.n_states) if x0 is None else np.asarray(x0, dtype=float).ravel()
    if x0.shape != (plant.n_states,):
        raise ValueError(f"x0 must have length {plant.n_states}, got {x0.shape}")
    u_of, u, changes = _command_function(command, t, plant.n_inputs)
    use_ode = callable(command) or (nonlinear and plant.is_nonlinear)
    if not use_ode:
        x = _simulate_zoh(plant, u, t, x0)
    else:
        if max_step is None:
            max_step = 0.05 / max(f for f, _ in plant.modes)
        bps = breakpoints if changes is None else t[changes]
        x = _simulate_ode(
            plant,
            u_of,
            t,
            x0,
            bps,
            nonlinear and plant.is_nonlinear,
            method,
            rtol,
            atol,
            max_step,
        )
    if settle_time is None:
        if changes is not None:
            settle_time = float(t[changes[-1]]) if changes.size else float(t[0])
        elif breakpoints is not None and len(breakpoints):
            settle_time = float(np.max(breakpoints))
        else:
            settle_time = float(t[-1])
    read_at = settle_time + plant.settling_margin
    after = np.nonzero(t >= read_at - 1e-12)[0]
    if after.size == 0:
        raise ValueError(f"t must extend to the settle time {read_at} s")
    vib = plant.vibration_amplitude(t, x, u)
    outputs = x @ plant.C.T + u @ plant.D.T
    if isinstance(plant, Crane):
        outputs[:, 1] = plant.payload_position(t, x) if nonlinear else outputs[:, 1]
    deflection = x @ plant.deflection_C.T + u @ plant.deflection_D.T
    residual = vib[after[0]]
    return SimulationResult(
        time=t,
        states=x,
        outputs=outputs,
        inputs=u,
        vibration=vib,
        settle_time=float(settle_time),
        residual_vibration=float(residual.max()),
        residual_by_mode=residual,
        peak_deflection=np.abs(deflection).max(axis=0),
    )
