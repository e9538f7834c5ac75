"""``simulate(plant, command, t)``: exact ZOH for linear plants, stiff ODE integration otherwise."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from .base import Plant
from .models import Crane

__all__ = ["SimulationResult", "simulate"]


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
            cache[dt] = plant.hold_matrices(dt)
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


def _simulate_rk4(plant, u, t, x0, nonlinear, h_max):
    """Classical Runge-Kutta with steps aligned to the samples (the input is constant on each)."""
    rhs = plant.ode if nonlinear else (lambda ti, xi, ui: plant.A @ xi + plant.B @ ui)
    x = np.empty((t.size, plant.n_states))
    x[0] = state = np.asarray(x0, dtype=float)
    for k in range(t.size - 1):
        span = t[k + 1] - t[k]
        n = max(1, int(np.ceil(span / h_max)))
        h, uk, tk = span / n, u[k], t[k]
        for i in range(n):
            ti = tk + i * h
            k1 = rhs(ti, state, uk)
            k2 = rhs(ti + h / 2, state + h / 2 * k1, uk)
            k3 = rhs(ti + h / 2, state + h / 2 * k2, uk)
            k4 = rhs(ti + h, state + h * k3, uk)
            state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[k + 1] = state
    return x


# Above this many input jumps a sampled command is integrated with sample-aligned RK4 steps
# instead of one adaptive solve per constant stretch (which would cost a solver start each).
_MAX_SEGMENTS = 200


def _last_change(t, changes, breakpoints) -> float:
    """When the command last changes (s): its last sample change or breakpoint, else ``t[-1]``."""
    if changes is not None:
        return float(t[changes[-1]]) if changes.size else float(t[0])
    if breakpoints is not None and np.size(breakpoints):
        return float(np.max(breakpoints))
    return float(t[-1])


def simulate(
    plant: Plant | Any,
    command: ArrayLike | Callable[[float], ArrayLike],
    t: ArrayLike,
    x0: ArrayLike | None = None,
    *,
    nonlinear: bool = True,
    breakpoints: ArrayLike | None = None,
    settle_time: float | None = None,
    method: str | None = None,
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
    plant : Plant, control.StateSpace, control.TransferFunction, scipy.signal.lti or dlti
        One of this library's plants, or a linear model (python-control or scipy.signal),
        simulated as :class:`~shapedesign.plants.LTIPlant`: its outputs are the model's ``y``,
        its modes the lightly damped ones :func:`~shapedesign.modes_from` finds. A discrete
        model steps on its own grid: ``t`` must advance by its sample time and ``command`` be
        sampled.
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
    method : str, optional
        ``solve_ivp`` method (``"Radau"``, ``"LSODA"``, ``"BDF"``, ``"RK45"``, ...) integrated
        piecewise between the input's jumps, or ``"RK4"``: classical Runge-Kutta with steps
        aligned to the samples of ``t`` (the input held over each; a fifth of ``max_step``).
        Default: ``"Radau"`` (stiff), or ``"RK4"`` for a sampled command with more than 200
        jumps, where one adaptive solve per constant stretch would be slow.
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
        from .lti import as_plant

        try:
            plant = as_plant(plant)
        except TypeError as exc:
            raise ValueError(f"plant: {exc}") from None
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2 or not np.all(np.diff(t) > 0) or not np.all(np.isfinite(t)):
        raise ValueError("t must hold at least two finite, strictly increasing times")
    x0 = np.zeros(plant.n_states) if x0 is None else np.asarray(x0, dtype=float).ravel()
    if x0.shape != (plant.n_states,):
        raise ValueError(f"x0 must have length {plant.n_states}, got {x0.shape}")
    u_of, u, changes = _command_function(command, t, plant.n_inputs)
    use_ode = callable(command) or (nonlinear and plant.is_nonlinear)
    if use_ode and plant.is_discrete:
        raise ValueError("a discrete-time model takes a sampled command, not a function of t")
    if not use_ode:
        x = _simulate_zoh(plant, u, t, x0)
    else:
        if max_step is None:
            # A twentieth of the shortest mode period (of the fastest pole if no mode flexes).
            rates = [f for f, _ in plant.modes] or [
                float(np.abs(np.linalg.eigvals(plant.A)).max(initial=1e-2)) / (2 * np.pi)
            ]
            max_step = 0.05 / max(rates)
        bps = breakpoints if changes is None else t[changes]
        use_nonlinear = nonlinear and plant.is_nonlinear
        many = changes is not None and changes.size > _MAX_SEGMENTS
        if method is None:
            method = "RK4" if many else "Radau"
        if method == "RK4":
            # Accuracy: a fifth of max_step; stability: inside RK4's region for the fastest
            # (e.g. speed-loop) eigenvalue of the linear model, |h lambda| <= 1 < 2.78.
            rho = float(np.abs(np.linalg.eigvals(plant.A)).max())
            x = _simulate_rk4(
                plant, u, t, x0, use_nonlinear, min(max_step / 5, 1 / max(rho, 1e-300))
            )
        else:
            ode = (bps, use_nonlinear, method, rtol, atol, max_step)
            x = _simulate_ode(plant, u_of, t, x0, *ode)
    if settle_time is None:
        settle_time = _last_change(t, changes, breakpoints)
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
        residual_vibration=float(residual.max(initial=0.0)),
        residual_by_mode=residual,
        peak_deflection=np.abs(deflection).max(axis=0),
    )
