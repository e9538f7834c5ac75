"""Feedforward by plant inversion for a mass-damper with a time delay (seed §9.3.1).

Plant (seed Eq. 9.24): ``G_p(s) = e^{-s tau} / (m s^2 + b s)``, under a digital proportional
controller ``u_k = K (r(kT) - y(kT))`` held by a zero-order hold at the rate ``1/T``. The
feedforward is the inverse (seed Eq. 9.25): ``u_ff(t) = m r''(t + tau) + b r'(t + tau)`` — the
delay in the inverse's denominator becomes a look-ahead of ``tau`` on the desired path.

Simulation method (exact, no ODE integrator): the plant is linear, so the output is the sum of
the response to the held feedback samples and the response to the feedforward.

* The held, delayed feedback is piecewise constant with breakpoints at ``kT`` and ``kT + tau``;
  the state is propagated between them with the exact matrix exponential.
* The feedforward leaves the controller ``tau`` early and reaches the plant delayed by ``tau``,
  so the plant receives ``m_hat r'' + b_hat r'`` at the present time. Its effect through the
  true plant is therefore the *proper* transfer function
  ``H(s) = (m_hat s + b_hat) / (m s + b) = m_hat/m + (b_hat - b m_hat/m) / (m s + b)`` applied
  to ``r``: exactly ``r`` for a perfect model (so the perfect-model error is round-off), and a
  first-order filter (discretised with a first-order hold) otherwise.

``feedforward="sampled"`` is the digital implementation instead: one value per controller
sample, held with the feedback. Each value is the inverse averaged over its hold interval
(``m_hat [r'(t2) - r'(t1)] / T + b_hat [r(t2) - r(t1)] / T``), so a held sample delivers the
same impulse as the continuous inverse; what is left is an inter-sample error of order
``(omega T)^2``.

A measured disturbance force (seed Fig. 9.21) can be added, with or without its feedforward
``-d`` sent ahead by the time the measurement precedes the disturbance; it reaches the plant as
a continuous force, simulated with a first-order hold on the output grid.

Reading of the seed's figures: with the zero-order hold at 10 Hz *plus* 0.1 s of transport
delay the ``K = 7`` loop grows as ``e^{0.24 t}`` (spectral radius 1.0245 per sample). The seed's
Fig. 9.23-9.24 (``K = 7`` step effort within +-20 over 10 s) match a loop whose total delay is
0.1 s — continuous P control with ``tau = 0.1`` (``sample_time`` -> 0), or 10 Hz with
``delay = 0.05`` — which grows as ``e^{0.09 t}``. Either way ``K = 1, 3`` are stable and
``K = 7`` is not, which is what the figures show.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import ss2tf

from ..core import validation
from ..plants import zoh_matrices

__all__ = [
    "DelaySystem",
    "FEEDFORWARD_MODES",
    "cosine_feedforward_amplitude",
    "cosine_feedforward_effort",
    "discrete_closed_loop",
]

#: Ways of applying the inverse-model feedforward in
#: :func:`~shapedesign.feedforward.delay_sim.simulate_delay_system`.
FEEDFORWARD_MODES = ("none", "continuous", "sampled")


@dataclass(frozen=True)
class DelaySystem:
    """Mass-damper with input delay under digital proportional control (seed Fig. 9.22).

    Parameters
    ----------
    mass : float
        ``m > 0`` (force / acceleration).
    damping : float
        Viscous coefficient ``b >= 0`` (force / velocity).
    delay : float
        Input delay ``tau >= 0`` in seconds.
    gain : float
        Proportional feedback gain ``K >= 0`` (force / position).
    sample_time : float
        Controller sample period ``T > 0`` in seconds.

    Notes
    -----
    The defaults are the seed's example: 10 Hz controller, 0.1 s delay, ``m = 1``, ``b = 0.5``.
    """

    mass: float = 1.0
    damping: float = 0.5
    delay: float = 0.1
    gain: float = 1.0
    sample_time: float = 0.1

    def __post_init__(self):
        object.__setattr__(self, "mass", validation.positive("mass", self.mass))
        object.__setattr__(self, "damping", validation.nonnegative("damping", self.damping))
        object.__setattr__(self, "delay", validation.nonnegative("delay", self.delay))
        object.__setattr__(self, "gain", validation.nonnegative("gain", self.gain))
        object.__setattr__(
            self, "sample_time", validation.positive("sample_time", self.sample_time)
        )

    @property
    def delay_split(self) -> tuple[int, float]:
        """``(q, rho)`` with ``tau = q T + rho``, ``0 <= rho < T`` (rho snapped to 0 or T)."""
        T = self.sample_time
        q = math.floor(self.delay / T + 1e-9)
        rho = self.delay - q * T
        if rho < 1e-9 * T:
            rho = 0.0
        return q, rho

    def _propagator(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH step of the plant ``[y, y']`` over ``dt`` seconds: ``(Phi, Gamma)``."""
        a = np.array([[0.0, 1.0], [0.0, -self.damping / self.mass]])
        phi, gamma = zoh_matrices(a, np.array([[0.0], [1.0 / self.mass]]), dt)
        return phi, gamma[:, 0]

    def closed_loop_matrix(self) -> np.ndarray:
        """Sample-to-sample state matrix of the feedback loop, shape (n, n).

        State ``[y_k, y'_k, w_{k-1}, ..., w_{k-q-1}]`` where ``w`` is the held controller output.
        """
        Phi_cl, _, _ = _closed_loop_ss(self)
        return Phi_cl

    @property
    def spectral_radius(self) -> float:
        """Largest closed-loop eigenvalue modulus; the loop is stable when it is ``< 1``."""
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop_matrix()))))


def _closed_loop_ss(system: DelaySystem):
    """Discrete closed loop from reference samples ``r_k`` to ``y_k`` as ``(Phi, Gamma, C)``."""
    T, K = system.sample_time, system.gain
    q, rho = system.delay_split
    # w_k is applied on [kT + tau, (k+1)T + tau): during sample k the plant sees w_{k-q-1} on
    # [kT, kT + rho) and w_{k-q} on [kT + rho, (k+1)T).
    P_rho, G_rho = system._propagator(rho)
    P_rest, G_rest = system._propagator(T - rho)
    Phi = P_rest @ P_rho
    g_old = P_rest @ G_rho  # multiplies w_{k-q-1}
    g_new = G_rest  # multiplies w_{k-q}
    n_w = q + 1  # stored past outputs w_{k-1} .. w_{k-q-1}
    n = 2 + n_w
    A = np.zeros((n, n))
    B = np.zeros(n)
    C = np.zeros(n)
    C[0] = 1.0
    A[:2, :2] = Phi
    A[:2, 2 + q] += g_old  # w_{k-q-1} is the last stored entry
    # w_k = K (r_k - y_k): enters the plant now when q == 0, else it is stored.
    if q == 0:
        A[:2, 0] += -K * g_new
        B[:2] += K * g_new
    else:
        A[:2, 2 + q - 1] += g_new
    # Shift register: new w_{k} goes into slot 0, slot i takes slot i-1.
    A[2, 0] = -K
    B[2] = K
    for i in range(1, n_w):
        A[2 + i, 2 + i - 1] = 1.0
    return A, B, C


def discrete_closed_loop(system: DelaySystem, tolerance: float = 1e-12):
    """The sampled closed loop ``G_c(z^-1) = z^-d B_c(z^-1) / A_c(z^-1)`` (seed Eq. 9.32).

    Exact for the ZOH controller of :class:`DelaySystem` (fractional delays included).

    Parameters
    ----------
    system : DelaySystem
    tolerance : float
        Leading numerator coefficients below ``tolerance * max|B|`` are pure delay.

    Returns
    -------
    b : ndarray, shape (m + 1,)
        ``B_c`` coefficients in powers of ``z^-1``, ``b[0] != 0``.
    a : ndarray, shape (n + 1,)
        ``A_c`` coefficients, ``a[0] = 1``.
    delay : int
        ``d >= 1`` samples.
    """
    if not isinstance(system, DelaySystem):
        raise ValueError(f"system must be a DelaySystem, got {type(system).__name__}")
    if system.gain == 0.0:
        raise ValueError("system.gain must be > 0: with K = 0 there is no closed loop")
    A, B, C = _closed_loop_ss(system)
    num, den = ss2tf(A, B[:, None], C[None, :], np.zeros((1, 1)))
    num = np.atleast_1d(np.squeeze(num))
    den = np.atleast_1d(np.squeeze(den))
    # num(z)/den(z) with equal lengths: dividing by z^n turns them into z^-1 polynomials.
    big = np.max(np.abs(num))
    lead = int(np.argmax(np.abs(num) > tolerance * big))
    b = num[lead:].copy()
    b = np.trim_zeros(np.where(np.abs(b) > tolerance * big, b, 0.0), "b")
    a = np.trim_zeros(np.where(np.abs(den) > tolerance, den, 0.0), "b")
    return b / a[0], a / a[0], lead


def cosine_feedforward_amplitude(frequency: float, mass: float, damping: float):
    """Amplitude and phase of the inverse-model effort for ``r = 1 - cos(omega t)``.

    From seed Eq. 9.27-9.28, ``u_ff(t) = m omega^2 cos(omega(t+tau)) + b omega sin(omega(t+tau))
    = C1 sin(omega(t+tau) + C2)`` with

        C1 = omega sqrt(m^2 omega^2 + b^2),   C2 = atan2(m omega, b).

    The seed's Eq. 9.30 prints ``sqrt(m^2 omega^2 + b)``; matching the two quadrature terms
    (``C1 cos C2 = b omega``, ``C1 sin C2 = m omega^2``) gives ``b^2``. ``C2`` agrees with the
    seed's ``tan^-1(m omega / b)`` (atan2 keeps it right when ``b = 0``).

    Parameters
    ----------
    frequency : float
        Trajectory frequency in Hz.
    mass, damping : float
        Model ``m > 0`` and ``b >= 0``.

    Returns
    -------
    C1 : float
        Effort amplitude (force).
    C2 : float
        Phase in radians.
    """
    w = 2.0 * np.pi * validation.positive("frequency", frequency)
    m = validation.positive("mass", mass)
    b = validation.nonnegative("damping", damping)
    return float(w * math.hypot(m * w, b)), float(math.atan2(m * w, b))


def cosine_feedforward_effort(t, frequency: float, mass: float, damping: float, delay: float):
    """Closed-form feedforward effort ``C1 sin(omega (t + tau) + C2)`` (seed Eq. 9.29), shape of t.

    Valid once the look-ahead has reached the start, ``t >= -tau``.

    Parameters
    ----------
    t : float or ndarray
        Time in seconds.
    frequency : float
        Frequency of the cosine path, Hz.
    mass : float
        Plant mass, kg.
    damping : float
        Plant damping, N s/m.
    delay : float
        Actuator delay, s.
    """
    c1, c2 = cosine_feedforward_amplitude(frequency, mass, damping)
    tau = validation.nonnegative("delay", delay)
    w = 2.0 * np.pi * frequency
    return c1 * np.sin(w * (np.asarray(t, dtype=float) + tau) + c2)
