"""The independent check of a command: simulate the plant's own ODE, not the LP's grid."""

from __future__ import annotations

import numpy as np

from ..plants import Plant, simulate, zoh_matrices
from .result import TimeOptimalResult, TimeOptimalVerification

__all__ = ["verify_command", "dense_peak_deflection"]


def dense_peak_deflection(plant: Plant, grid: np.ndarray, dt: float, substeps: int = 20):
    """Largest ``|deflection|`` of the linear model under the grid input, sampled ``substeps``
    times per sample (exact ZOH propagation).

    Parameters
    ----------
    plant : Plant
        The linear model.
    grid : ndarray, shape (N,)
        Input samples, each held for ``dt``.
    dt : float
        Grid step in seconds.
    substeps : int
        Points per sample at which the deflection is read.
    """
    phi, gamma = zoh_matrices(plant.A, plant.B, dt / substeps)
    x = np.zeros(plant.n_states)
    peak = 0.0
    c, d = plant.deflection_C[0], plant.deflection_D[0, 0]
    for value in grid:
        for _ in range(substeps):
            peak = max(peak, abs(c @ x + d * value))
            x = phi @ x + gamma[:, 0] * value
    return peak


def verify_command(
    plant: Plant,
    result: TimeOptimalResult,
    distance: float,
    deflection_bound=None,
    fuel_bound=None,
    tolerance: float = 1e-6,
    nonlinear: bool = True,
    method: str = "Radau",
) -> TimeOptimalVerification:
    """Simulate ``result``'s command on ``plant`` with a stiff solver and check it.

    The ODE is integrated piecewise between the switch times (where the input jumps) with
    ``rtol = 1e-10``; ``tolerance`` bounds the terminal error relative to ``max(1, |distance|)``.

    Parameters
    ----------
    plant : Plant
        The plant, simulated on its own ODE.
    result : TimeOptimalResult
        The command to check.
    distance : float
        Move length, in the plant's position unit.
    deflection_bound : float or None
        Limit of ``|deflection|``, or none.
    fuel_bound : float or None
        Limit of ``integral |u| dt``, or none.
    tolerance : float
        Terminal error allowed, relative to ``max(1, |distance|)``.
    nonlinear : bool
        Simulate the plant's nonlinear ODE when it has one.
    method : str
        ``solve_ivp`` method (a stiff one: ``"Radau"``).
    """
    x_goal, _ = plant.rest_state(distance)
    tf = result.final_time
    period = 1.0 / max(f for f, _ in plant.modes)
    t = np.linspace(0.0, tf, int(np.clip(40 * tf / period, 200, 20000)) + 1)
    sim = simulate(
        plant,
        result.input,
        t,
        nonlinear=nonlinear,
        breakpoints=result.breakpoints[:-1],
        # The residual is computed below at t_f itself; simulate reads its own at
        # settle_time + settling_margin, so put that read-out at t_f exactly. For a move
        # shorter than the margin (a velocity-input crane's 12 speed-loop time constants) the
        # settle time is negative; clamping it at 0 read past the end of t and raised.
        settle_time=tf - plant.settling_margin,
        method=method,
        rtol=1e-10,
        atol=1e-12,
    )
    err = np.abs(sim.states[-1] - x_goal)
    names = plant.state_names or tuple(f"x{i}" for i in range(err.size))
    scale = max(1.0, abs(float(distance)))
    messages = []
    if err.max() > tolerance * scale:
        messages.append(f"terminal error {err.max():.3g} exceeds {tolerance * scale:.3g}")
    # The residual is read at t_f with the input already at u_final.
    x_f = sim.states[-1:]
    vib = float(plant.vibration_amplitude(t[-1:], x_f, np.full((1, 1), result.u_final)).max())
    peak = float(sim.peak_deflection.max())
    if deflection_bound is not None and peak > deflection_bound * (1 + 1e-3) + 1e-9:
        messages.append(f"peak deflection {peak:.6g} exceeds the bound {deflection_bound:.6g}")
    if result.refined:
        fuel = float(np.sum(np.abs(result.levels) * result.durations))
    else:
        fuel = float(np.sum(np.abs(result.grid_input)) * result.sample_time)
    if fuel_bound is not None and fuel > fuel_bound * (1 + 1e-6) + 1e-9:
        messages.append(f"fuel {fuel:.6g} exceeds the bound {fuel_bound:.6g}")
    return TimeOptimalVerification(
        passed=not messages,
        terminal_error=float(err.max()),
        state_errors=dict(zip(names, err.tolist(), strict=True)),
        residual_vibration=vib,
        peak_deflection=peak,
        fuel=fuel,
        method=method,
        nonlinear=bool(nonlinear and plant.is_nonlinear),
        tolerance=tolerance * scale,
        messages=messages,
    )
