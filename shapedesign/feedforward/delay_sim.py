"""Simulation of the delayed loop of seed Fig. 9.22 (:class:`~.delay.DelaySystem`), with or
without inverse-model feedforward; :mod:`.delay` explains the exact method used."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ..core import validation
from .delay import FEEDFORWARD_MODES, DelaySystem
from .trajectory import Trajectory

__all__ = ["DelayResponse", "simulate_delay_system"]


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

        Parameters
        ----------
        window : float
            Seconds at each end of the run.
        """
        w = validation.positive("window", window)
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
    duration, em, eb, n_sub, disturbance_preview = _checked(dict(locals()))
    T, tau = system.sample_time, system.delay
    m, b = system.mass, system.damping
    m_hat, b_hat = m * (1.0 + em), b * (1.0 + eb)
    n_samples = math.ceil(duration / T - 1e-9)
    h = T / n_sub
    t = np.arange(n_samples * n_sub + 1) * h
    t_k = np.arange(n_samples + 1) * T
    r0 = float(trajectory.position(0.0))
    r = np.asarray(trajectory.position(t), dtype=float) - r0
    if reference is None:
        ref = np.asarray(trajectory.position(t_k), dtype=float) - r0
    else:
        ref = validation.vector("reference", reference)
        if ref.size > n_samples + 1:
            ref = ref[: n_samples + 1]
        ref = np.concatenate([ref, np.full(n_samples + 1 - ref.size, ref[-1])]) - r0

    # Feedforward part of the output (continuous mode) and its effort at the controller.
    y_ff = np.zeros_like(t)
    u_ff_t = np.zeros_like(t)
    if feedforward == "continuous":
        y_ff = _inverse_response(r, h, m, b, m_hat, b_hat)
        u_ff_t = m_hat * trajectory.acceleration(t + tau) + b_hat * trajectory.velocity(t + tau)
    d_t, y_d, u_ff_t = _disturbance(system, disturbance, disturbance_preview, t, h, u_ff_t)
    # Held signal w_k for k = -(q + 1) .. n_samples (index offset q + 1).
    q = system.delay_split[0]
    w = np.zeros(n_samples + 2 + q)
    u_ff_k = np.zeros_like(w)
    if feedforward == "sampled":
        u_ff_k = _sampled_inverse(trajectory, m_hat, b_hat, T, tau, q, n_samples)
        w[:] = u_ff_k
        u_ff_t = np.append(np.repeat(u_ff_k[q + 1 :][:-1], n_sub), u_ff_k[-1])
    y_fb, u_fb_k = _feedback(system, ref, (y_ff, y_d), w, u_ff_k, n_samples, n_sub)
    y = y_fb + y_ff + y_d
    u_fb_t = np.append(np.repeat(u_fb_k[:-1], n_sub), u_fb_k[-1])
    error = r - y
    return DelayResponse(
        time=t,
        desired=r + r0,
        output=y + r0,
        error=error,
        effort=u_fb_t + u_ff_t,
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


def _checked(arguments: dict):
    """The checked arguments of :func:`simulate_delay_system` (``ValueError`` naming one)."""
    system, trajectory = arguments["system"], arguments["trajectory"]
    duration, feedforward = arguments["duration"], arguments["feedforward"]
    mass_error, damping_error = arguments["mass_error"], arguments["damping_error"]
    substeps, disturbance = arguments["substeps"], arguments["disturbance"]
    preview = arguments["disturbance_preview"]
    if not isinstance(system, DelaySystem):
        raise ValueError(f"system must be a DelaySystem, got {type(system).__name__}")
    if not isinstance(trajectory, Trajectory):
        raise ValueError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if feedforward not in FEEDFORWARD_MODES:
        raise ValueError(f"feedforward must be one of {FEEDFORWARD_MODES}, got {feedforward!r}")
    duration = validation.positive("duration", duration)
    em = validation.real("mass_error", mass_error, minimum=-1.0, strict=True)
    eb = validation.real("damping_error", damping_error, minimum=-1.0, strict=True)
    n_sub = validation.count("substeps", substeps, minimum=1)
    if disturbance is not None and not callable(disturbance):
        raise ValueError(f"disturbance must be a callable d(t), got {disturbance!r}")
    if preview is not None:
        if disturbance is None:
            raise ValueError("disturbance_preview needs a disturbance")
        preview = validation.nonnegative("disturbance_preview", preview)
    return duration, em, eb, n_sub, preview


def _disturbance(system, disturbance, preview, t, h, u_ff_t):
    """``(d(t), its output, u_ff_t)``: the disturbance and its feedforward reach the plant as a
    continuous force (first-order hold); the feedforward joins the controller's effort."""
    d_t = np.zeros_like(t)
    if disturbance is None:
        return d_t, np.zeros_like(t), u_ff_t
    tau = system.delay
    d_t = np.asarray(disturbance(t), dtype=float) * np.ones_like(t)
    net = d_t.copy()
    if preview is not None:
        lag = tau - min(preview, tau)
        # Exact zero when lag == 0: the same samples are subtracted.
        net = net - np.asarray(disturbance(t - lag), dtype=float) * np.ones_like(t)
        u_ff_t = u_ff_t - np.asarray(disturbance(t + preview), dtype=float)
    return d_t, _foh_response(system, net, h), u_ff_t


def _sampled_inverse(trajectory, m_hat, b_hat, T, tau, q, n_samples):
    """The held feedforward samples ``k = -(q + 1) .. n_samples``: the interval average of the
    inverse over the hold ``[kT + tau, (k+1)T + tau)``, so a held sample delivers the same
    impulse as the continuous inverse (no half-sample lag)."""
    t1 = np.arange(-(q + 1), n_samples + 1) * T + tau
    t2 = t1 + T
    return (
        m_hat * (trajectory.velocity(t2) - trajectory.velocity(t1))
        + b_hat * (trajectory.position(t2) - trajectory.position(t1))
    ) / T


def _feedback(system, ref, open_loop, w, u_ff_k, n_samples, n_sub):
    """The sampled feedback loop, exact between the hold and delay breakpoints.

    ``open_loop`` is ``(y_ff, y_d)``, the outputs the feedforward and the disturbance add;
    ``w`` (offset ``q + 1``) the held signal, filled in here. Returns the feedback part of the
    output on the fine grid and the feedback samples.
    """
    T, K = system.sample_time, system.gain
    q, rho = system.delay_split
    k_first = -(q + 1)
    h = T / n_sub
    # Output rows of the propagators from the start of a sample to each offset j h: offsets up
    # to rho still see the previous held value w_old, later ones start from the state at rho.
    offsets = np.arange(n_sub) * h
    n_before = int(np.sum(offsets <= rho))
    P_rho, G_rho = system._propagator(rho)
    P_T_rest, G_T_rest = system._propagator(T - rho)
    props = [system._propagator(o if o <= rho else o - rho) for o in offsets]
    C_P = np.array([P[0] for P, _ in props])  # (n_sub, 2)
    C_G = np.array([G[0] for _, G in props])  # (n_sub,)
    y_ff, y_d = open_loop
    x = np.zeros(2)
    y_fb = np.zeros(n_samples * n_sub + 1)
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
    return y_fb, u_fb_k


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
