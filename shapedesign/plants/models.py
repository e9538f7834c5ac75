"""Plant models: spring-mass, floating oscillator, gantry crane, XY stage (seed §9.2)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core import validation
from ..core.validation import check_damping_ratio, check_frequency
from .base import FirstMode, Plant, second_order

__all__ = ["SpringMass", "TwoMass", "Crane", "XYStage", "PLANTS", "make_plant"]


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
        w, z = second_order(self.frequency, self.damping_ratio)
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
class TwoMass(FirstMode, Plant):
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
        m1, m2 = validation.positive("m1", self.m1), validation.positive("m2", self.m2)
        k, c = validation.positive("k", self.k), validation.nonnegative("c", self.c)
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
class Crane(FirstMode, Plant):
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
        object.__setattr__(self, "g", validation.positive("g", self.g))
        if self.input not in ("acceleration", "velocity"):
            raise ValueError(f"input must be 'acceleration' or 'velocity', got {self.input!r}")
        tau = validation.positive("velocity_time_constant", self.velocity_time_constant)
        object.__setattr__(self, "velocity_time_constant", tau)
        if callable(self.cable_length):
            length0 = validation.positive("cable_length(0)", self.cable_length(0.0))
        else:
            length0 = validation.positive("cable_length", self.cable_length)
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
        """Cable length at time ``t`` (metres).

        Parameters
        ----------
        t : float or ndarray
            Time in seconds.
        """
        return float(self.cable_length(t)) if callable(self.cable_length) else self.cable_length

    def length_rate(self, t: float) -> float:
        """``dL/dt`` at time ``t`` (m/s).

        Parameters
        ----------
        t : float or ndarray
            Time in seconds.
        """
        if not callable(self.cable_length):
            return 0.0
        if self.cable_rate is not None:
            return float(self.cable_rate(t))
        h = 1e-6 * max(1.0, abs(t))
        return (float(self.cable_length(t + h)) - float(self.cable_length(t - h))) / (2 * h)

    def with_frequency(self, frequency: float) -> Crane:
        """A crane of fixed cable length ``g / (2 pi frequency)^2`` (hoisting is dropped).

        Parameters
        ----------
        frequency : float
            Mode frequency in Hz.
        """
        w = 2 * np.pi * float(check_frequency(frequency))
        return Crane(self.g / (w * w), self.g, self.input, self.velocity_time_constant)

    def with_length(self, cable_length) -> Crane:
        """The same crane with another cable length (a float or a callable of time).

        Parameters
        ----------
        cable_length : float or callable
            Cable length in m (or a function of time).
        """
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
        """Trolley acceleration in m/s^2 for states ``x`` and inputs ``u``, shape (...,).

        Parameters
        ----------
        x : ndarray, shape (..., 4)
            States ``[x, v, theta, theta_rate]``.
        u : ndarray, shape (..., 1)
            The trolley acceleration in m/s^2 (``input="acceleration"``) or the speed loop's
            velocity command in m/s (``input="velocity"``).
        """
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
        """Horizontal payload position ``x + L(t) sin(theta)`` (nonlinear), shape (n,).

        Parameters
        ----------
        t : ndarray, shape (n,)
            Sample times in seconds, at which the cable length is read.
        x : ndarray, shape (n, 4)
            The states at those times, one row each.
        """
        lengths = np.array([self.length(ti) for ti in np.atleast_1d(t)])
        return x[:, 0] + lengths * np.sin(x[:, 2])

    def vibration_amplitude(self, t, x, u):
        """Sway amplitude in metres from the pendulum's energy about its equilibrium.

        Under a constant trolley acceleration ``a`` the equilibrium angle is ``-atan(a / g)``
        and the effective gravity ``sqrt(g^2 + a^2)``; the energy per unit mass fixes the swing
        angle ``Delta`` and the amplitude is ``L sin(Delta)`` (``L |theta|`` for small swings).

        Parameters
        ----------
        t : ndarray, shape (n,)
            Sample times in seconds (the cable may be hoisted in between).
        x : ndarray, shape (n, 4)
            States ``[x, v, theta, theta_rate]``, one row per sample.
        u : ndarray, shape (n, 1)
            Inputs, as :meth:`trolley_acceleration` reads them.

        Returns
        -------
        ndarray, shape (n, 1)
            Sway amplitude in metres.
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
class XYStage(FirstMode, Plant):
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


#: Plant kinds by name (the ``plant: {type: ...}`` tags of a YAML ``kind: command`` problem).
PLANTS = {
    "spring_mass": SpringMass,
    "two_mass": TwoMass,
    "crane": Crane,
    "xy_stage": XYStage,
}


def make_plant(kind: str, **params) -> Plant:
    """Build a plant by name with its keyword parameters, e.g.
    ``make_plant("two_mass", m1=1, m2=1, k=1)``.

    Parameters
    ----------
    kind : str
        A key of :data:`PLANTS`.
    **params : keyword arguments
        The plant's constructor arguments.

    Raises
    ------
    ValueError
        Unknown ``kind`` (the message lists the valid ones), or a parameter the plant does not
        take or rejects (the message names it).
    """
    try:
        cls = PLANTS[kind]
    except (KeyError, TypeError):
        raise ValueError(f"kind must be one of {', '.join(PLANTS)}; got {kind!r}") from None
    try:
        return cls(**params)
    except TypeError as exc:
        raise ValueError(f"plant {kind!r}: {exc}") from None
