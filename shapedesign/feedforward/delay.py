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
from scipy.linalg import expm
from scipy.signal import ss2tf

from .. import _checks
from ..plants import zoh_matrices
from .trajectory import Trajectory

__all__ = [
    "DelaySystem",
    "DelayResponse",
    "FEEDFORWARD_MODES",
    "simulate_delay_system",
    "cosine_feedforward_amplitude",
    "cosine_feedforward_effort",
    "discrete_closed_loop",
]

#: Ways of applying the inverse-model feedforward in :func:`simulate_delay_system`.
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
        object.__setattr__(self, "mass", _checks.positive("mass", self.mass))
        object.__setattr__(self, "damping", _checks.nonnegative("damping", self.damping))
        object.__setattr__(self, "delay", _checks.nonnegative("delay", self.delay))
        object.__setattr__(self, "gain", _checks.nonnegative("gain", self.gain))
        object.__setattr__(self, "sample_time", _checks.positive("sample_time", self.sample_time))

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
    w = 2.0 * np.pi * _checks.positive("frequency", frequency)
    m = _checks.positive("mass", mass)
    b = _checks.nonnegative("damping", damping)
    return float(w * math.hypot(m * w, b)), float(math.atan2(m * w, b))


def cosine_feedforward_effort(t, frequency: float, mass: float, damping: float, delay: float):
    """Closed-form feedforward effort ``C1 sin(omega (t + tau) + C2)`` (seed Eq. 9.29), shape of t.

    Valid once the look-ahead has reached the start, ``t >= -tau``.
    """
    c1, c2 = cosine_feedforward_amplitude(frequency, mass, damping)
    tau = _checks.nonnegative("delay", delay)
    w = 2.0 * np.pi * frequency
    return c1 * np.sin(w * (np.asarray(t, dtype=float) + tau) + c2)


@dataclass(frozen=True)
class DelayResponse:
    """Simulation of :class:`DelaySystem` tracking a desired path.

    Arrays have shape (n,) on the output grid ``time`` (``substeps`` points per controller
    sample), except the ``sample_*`` arrays, which hold one value per controller sample.

    Attributes
    ----------
    time, desired, output, error : ndarray
        Seconds; ``r(t)``; plant output ``y(t)``; tracking error ``r - y``.
    effort, feedback_effort, feedforward_effort : ndarray
        Controller output (force) at the controller, before the delay, and its two parts
        (the feedforward part includes a disturbance feedforward). Feedforward sent before
        ``t = 0`` (the look-ahead) is not in these arrays.
    disturbance : ndarray
        The disturbance force acting on the plant (zeros without one).
    sample_time, sample_error : ndarray
        Controller instants ``kT`` and the error there.
    max_error, rms_error, final_error, max_effort : float
        Summaries; ``final_error`` is the largest ``|error|`` over the last 20 % of the run.
    stable : bool
        The feedback loop's spectral radius is below 1. With a perfect model and feedforward an
        unstable loop still tracks (it is never excited) until round-off grows.
    status : str
        ``"stable"`` or ``"unstable"``.
    """

    time: np.ndarray
    desired: np.ndarray
    output: np.ndarray
    error: np.ndarray
    effort: np.ndarray
    feedback_effort: np.ndarray
    feedforward_effort: np.ndarray
    sample_time: np.ndarray
    sample_error: np.ndarray
    spectral_radius: float
    feedforward: str
    mass_error: float
    damping_error: float
    disturbance: np.ndarray | None = None

    @property
    def max_error(self) -> float:
        return float(np.max(np.abs(self.error)))

    @property
    def rms_error(self) -> float:
        return float(np.sqrt(np.mean(self.error**2)))

    @property
    def final_error(self) -> float:
        n = max(1, self.error.size // 5)
        return float(np.max(np.abs(self.error[-n:])))

    @property
    def max_effort(self) -> float:
        return float(np.max(np.abs(self.effort)))

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def status(self) -> str:
        return "stable" if self.stable else "unstable"

    def summary(self) -> dict:
        """The summary numbers as a plain dict (for reports and JSON)."""
        return {
            "feedforward": self.feedforward,
            "mass_error": self.mass_error,
            "damping_error": self.damping_error,
            "max_error": self.max_error,
            "rms_error": self.rms_error,
            "final_error": self.final_error,
            "max_effort": self.max_effort,
            "spectral_radius": self.spectral_radius,
            "status": self.status,
        }

    def error_growth(self, window: float) -> float:
        """``max|e|`` over the last ``window`` seconds divided by that over the first ``window``.

        Above 1: the error is growing (an unstable or badly excited loop).
        """
        w = _checks.positive("window", window)
        early = np.max(np.abs(self.error[self.time <= self.time[0] + w]))
        late = np.max(np.abs(self.error[self.time >= self.time[-1] - w]))
        return float(late / early) if early > 0 else float("inf")


def simulate_delay_system(
    system: DelaySystem,
    trajectory: Trajectory,
    duration: float,
    *,
    feedforward: str = "continuous",
    mass_error: float = 0.0,
    damping_error: float = 0.0,
    reference=None,
    disturbance=None,
    disturbance_preview: float | None = None,
    substeps: int = 20,
) -> DelayResponse:
    """Simulate the loop of seed Fig. 9.22 with or without inverse-model feedforward.

    Parameters
    ----------
    system : DelaySystem
        The true plant and controller.
    trajectory : Trajectory
        Desired output ``r(t)``; the plant starts at rest at ``r(0)``.
    duration : float
        Seconds to simulate (rounded up to whole samples).
    feedforward : {"none", "continuous", "sampled"}
        ``"continuous"``: the inverse model applied as a continuous signal, switched on ``tau``
        before the path starts (the look-ahead of seed Eq. 9.25). ``"sampled"``: one value per
        controller sample (from ``-tau`` on), the inverse averaged over its hold interval.
        ``"none"``: feedback only (seed Fig. 9.25).
    mass_error, damping_error : float
        Relative model errors: the feedforward uses ``m (1 + mass_error)`` and
        ``b (1 + damping_error)``; each must be ``> -1``.
    reference : array_like, shape (n_samples,), optional
        Reference samples ``r_k`` for the feedback (e.g. a ZPETC command, seed Fig. 9.39),
        replacing ``r(kT)``; missing trailing samples hold the last one. The error is still
        measured against ``trajectory``.
    disturbance : callable, optional
        A force ``d(t)`` acting directly on the plant (after the actuator delay), vectorised,
        zero for ``t < 0``.
    disturbance_preview : float, optional
        Disturbance feedforward (seed Fig. 9.21): the disturbance is measured this many
        seconds (``>= 0``) before it acts, and ``-d`` is added to the controller's output.
        Through the actuator delay the plant receives ``-d(t - tau + min(preview, tau))``:
        the cancellation is exact when the measurement comes at least ``tau`` early. ``None``
        (default): no disturbance feedforward.
    substeps : int
        Output points per controller sample (>= 1).

    Returns
    -------
    DelayResponse

    Raises
    ------
    ValueError
        Naming the argument: unknown ``feedforward``, errors ``<= -1``, a non-positive
        ``duration``, a malformed ``reference``.
    """
    if not isinstance(system, DelaySystem):
        raise ValueError(f"system must be a DelaySystem, got {type(system).__name__}")
    if not isinstance(trajectory, Trajectory):
        raise ValueError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if feedforward not in FEEDFORWARD_MODES:
        raise ValueError(f"feedforward must be one of {FEEDFORWARD_MODES}, got {feedforward!r}")
    duration = _checks.positive("duration", duration)
    em = _checks.real("mass_error", mass_error, minimum=-1.0, strict=True)
    eb = _checks.real("damping_error", damping_error, minimum=-1.0, strict=True)
    n_sub = _checks.count("substeps", substeps, minimum=1)
    if disturbance is not None and not callable(disturbance):
        raise ValueError(f"disturbance must be a callable d(t), got {disturbance!r}")
    if disturbance_preview is not None:
        if disturbance is None:
            raise ValueError("disturbance_preview needs a disturbance")
        disturbance_preview = _checks.nonnegative("disturbance_preview", disturbance_preview)

    T, K, tau = system.sample_time, system.gain, system.delay
    m, b = system.mass, system.damping
    m_hat, b_hat = m * (1.0 + em), b * (1.0 + eb)
    q, rho = system.delay_split
    n_samples = math.ceil(duration / T - 1e-9)
    h = T / n_sub
    t = np.arange(n_samples * n_sub + 1) * h
    t_k = np.arange(n_samples + 1) * T
    r0 = float(trajectory.position(0.0))
    r = np.asarray(trajectory.position(t), dtype=float) - r0

    if reference is None:
        ref = np.asarray(trajectory.position(t_k), dtype=float) - r0
    else:
        ref = _checks.vector("reference", reference)
        if ref.size > n_samples + 1:
            ref = ref[: n_samples + 1]
        ref = np.concatenate([ref, np.full(n_samples + 1 - ref.size, ref[-1])]) - r0

    def inverse(times):
        return m_hat * trajectory.acceleration(times) + b_hat * trajectory.velocity(times)

    # Feedforward part of the output (continuous mode) and its effort at the controller.
    y_ff = np.zeros_like(t)
    u_ff_t = np.zeros_like(t)
    if feedforward == "continuous":
        y_ff = _inverse_response(r, h, m, b, m_hat, b_hat)
        u_ff_t = inverse(t + tau)
    # Disturbance and its feedforward reach the plant as a continuous force (first-order hold).
    d_t = np.zeros_like(t)
    y_d = np.zeros_like(t)
    if disturbance is not None:
        d_t = np.asarray(disturbance(t), dtype=float) * np.ones_like(t)
        net = d_t.copy()
        if disturbance_preview is not None:
            lag = tau - min(disturbance_preview, tau)
            # Exact zero when lag == 0: the same samples are subtracted.
            net = net - np.asarray(disturbance(t - lag), dtype=float) * np.ones_like(t)
            u_ff_t = u_ff_t - np.asarray(disturbance(t + disturbance_preview), dtype=float)
        y_d = _foh_response(system, net, h)
    # Held signal w_k for k = -(q + 1) .. n_samples (index offset q + 1).
    k_first = -(q + 1)
    w = np.zeros(n_samples + 1 - k_first)
    u_ff_k = np.zeros_like(w)
    if feedforward == "sampled":
        # Interval average of the inverse over the hold [kT + tau, (k+1)T + tau): the held
        # sample delivers the same impulse as the continuous inverse (no half-sample lag).
        t1 = np.arange(k_first, n_samples + 1) * T + tau
        t2 = t1 + T
        u_ff_k = (
            m_hat * (trajectory.velocity(t2) - trajectory.velocity(t1))
            + b_hat * (trajectory.position(t2) - trajectory.position(t1))
        ) / T
        w[:] = u_ff_k
        u_ff_t = np.repeat(u_ff_k[-k_first:][:-1], n_sub)
        u_ff_t = np.append(u_ff_t, u_ff_k[-1])

    # Output rows of the propagators from the start of a sample to each offset j h: offsets up
    # to rho still see the previous held value w_old, later ones start from the state at rho.
    offsets = np.arange(n_sub) * h
    n_before = int(np.sum(offsets <= rho))
    P_rho, G_rho = system._propagator(rho)
    P_T_rest, G_T_rest = system._propagator(T - rho)
    props = [system._propagator(o if o <= rho else o - rho) for o in offsets]
    C_P = np.array([P[0] for P, _ in props])  # (n_sub, 2)
    C_G = np.array([G[0] for _, G in props])  # (n_sub,)

    x = np.zeros(2)
    y_fb = np.zeros_like(t)
    u_fb_k = np.zeros(n_samples + 1)
    for k in range(n_samples + 1):
        y_k = x[0] + y_ff[k * n_sub] + y_d[k * n_sub]
        u_fb_k[k] = K * (ref[k] - y_k)
        w[k - k_first] = u_fb_k[k] + u_ff_k[k - k_first]
        if k == n_samples:
            y_fb[-1] = x[0]
            break
        w_old, w_new = w[k - q - 1 - k_first], w[k - q - k_first]
        x_rho = P_rho @ x + G_rho * w_old
        i0, i1 = k * n_sub, k * n_sub + n_before
        y_fb[i0:i1] = C_P[:n_before] @ x + C_G[:n_before] * w_old
        y_fb[i1 : i0 + n_sub] = C_P[n_before:] @ x_rho + C_G[n_before:] * w_new
        x = P_T_rest @ x_rho + G_T_rest * w_new

    y = y_fb + y_ff + y_d
    u_fb_t = np.append(np.repeat(u_fb_k[:-1], n_sub), u_fb_k[-1])
    effort = u_fb_t + u_ff_t
    error = r - y
    return DelayResponse(
        time=t,
        desired=r + r0,
        output=y + r0,
        error=error,
        effort=effort,
        feedback_effort=u_fb_t,
        feedforward_effort=u_ff_t,
        sample_time=t_k,
        sample_error=error[::n_sub],
        spectral_radius=system.spectral_radius,
        feedforward=feedforward,
        mass_error=em,
        damping_error=eb,
        disturbance=d_t,
    )


def _foh_response(system: DelaySystem, force: np.ndarray, h: float) -> np.ndarray:
    """Plant output from rest for a force given on the output grid, linear between samples."""
    M = np.zeros((4, 4))
    M[0, 1] = 1.0
    M[1, 1] = -system.damping / system.mass
    M[1, 2] = 1.0 / system.mass
    M[2, 3] = 1.0 / h  # the force ramps by `slope` over one step
    E = expm(M * h)
    Phi, g0, g1 = E[:2, :2], E[:2, 2], E[:2, 3]
    x = np.zeros(2)
    y = np.zeros_like(force)
    slopes = np.diff(force)
    for i, slope in enumerate(slopes):
        x = Phi @ x + g0 * force[i] + g1 * slope
        y[i + 1] = x[0]
    return y


def _inverse_response(r, h, m, b, m_hat, b_hat):
    """Output of the true plant driven by the model inverse: ``H(s) r`` (see module notes).

    ``H = m_hat/m + c / (m s + b)`` with ``c = b_hat - b m_hat / m``; the first-order part is
    discretised exactly for an input linear between the output samples (first-order hold).
    """
    c = b_hat - b * m_hat / m
    y = (m_hat / m) * r
    if c == 0.0:
        return y
    # z' = (-b z + c r) / m with r linear on each step: exact step from the augmented expm.
    M = np.zeros((3, 3))
    M[0, 0] = -b / m
    M[0, 1] = c / m
    M[1, 2] = 1.0 / h
    E = expm(M * h)
    z = np.zeros_like(r)
    for i in range(r.size - 1):
        # State [z, r, slope]: r advances linearly over the step.
        slope = r[i + 1] - r[i]
        z[i + 1] = E[0, 0] * z[i] + E[0, 1] * r[i] + E[0, 2] * slope
    return y + z
