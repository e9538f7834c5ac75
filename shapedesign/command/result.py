"""What :func:`~shapedesign.command.time_optimal` returns: the command, its status and its check."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..solvers.status import Status
from ._lp import DEFAULT_BACKEND

__all__ = ["TimeOptimalResult", "TimeOptimalVerification", "STATUSES"]

#: Values of :attr:`TimeOptimalResult.status`.
STATUSES = (
    Status.OPTIMAL.value,
    Status.INFEASIBLE.value,
    Status.SOLVER_ERROR.value,
    Status.VERIFICATION_FAILED.value,
)

#: Statuses that carry a command (the verification-failed one keeps it for inspection).
_WITH_COMMAND = (Status.OPTIMAL, Status.VERIFICATION_FAILED)


@dataclass(frozen=True)
class TimeOptimalVerification:
    """Simulation check of a command (stiff ODE on the plant model, not the LP's grid).

    Attributes
    ----------
    passed : bool
        Terminal error within tolerance, and the deflection and fuel bounds hold.
    terminal_error : float
        ``max |x(t_f) - x_goal|`` over the states.
    state_errors : dict
        ``{state name: |x_i(t_f) - x_goal_i|}``.
    residual_vibration : float
        Free-oscillation amplitude of the mode at ``t_f`` (see ``Plant.vibration_amplitude``).
    peak_deflection : float
        Largest ``|deflection|`` on a dense time grid over ``[0, t_f]``.
    fuel : float
        ``integral |u| dt``.
    method : str
        ``solve_ivp`` method used.
    nonlinear : bool
        Whether the plant's nonlinear ODE was simulated (the crane's pendulum).
    tolerance : float
    messages : list of str
        Why the check failed, if it did.
    """

    passed: bool
    terminal_error: float
    state_errors: dict
    residual_vibration: float
    peak_deflection: float
    fuel: float
    method: str
    nonlinear: bool
    tolerance: float
    messages: list = field(default_factory=list)


@dataclass(frozen=True, eq=False)
class TimeOptimalResult:
    """Outcome of :func:`time_optimal`.

    Attributes
    ----------
    status : shapedesign.solvers.Status
        ``"optimal"``, ``"infeasible"``, ``"solver-error"`` or ``"verification-failed"`` (a
        command was found but its simulation check failed; compares equal to the text).
    message : str
    final_time : float
        Seconds (NaN unless a command was found).
    levels : ndarray, shape (m,)
        Input on each stretch of the bang-bang command (empty if not refined).
    durations : ndarray, shape (m,)
        Length of each stretch, seconds.
    sample_time : float
        Grid of the LP.
    grid_input : ndarray, shape (N,)
        The LP's input samples (each held for ``sample_time``).
    grid_final_time : float
        ``N * sample_time``, the shortest feasible grid final time.
    refined : bool
        Whether ``levels`` / ``durations`` come from the switch-time refinement; otherwise
        the command is ``grid_input``.
    u_final : float
        Input holding the plant at the goal after ``final_time``.
    robust_derivatives : int
    solve_time : float
        Wall-clock seconds.
    backend : str
        Registry name of the backend that solved the grid LPs.
    verification : TimeOptimalVerification or None
    """

    status: Status
    message: str
    final_time: float = float("nan")
    levels: np.ndarray = field(default_factory=lambda: np.zeros(0))
    durations: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sample_time: float = float("nan")
    grid_input: np.ndarray = field(default_factory=lambda: np.zeros(0))
    grid_final_time: float = float("nan")
    refined: bool = False
    u_final: float = 0.0
    robust_derivatives: int = 0
    solve_time: float = 0.0
    backend: str = DEFAULT_BACKEND
    verification: TimeOptimalVerification | None = None

    def __post_init__(self):
        object.__setattr__(self, "status", Status(self.status))

    @property
    def success(self) -> bool:
        """Optimal and, when verified, the verification passed."""
        ok = self.status is Status.OPTIMAL
        return ok and (self.verification is None or self.verification.passed)

    @property
    def switch_times(self) -> np.ndarray:
        """Times (s) at which the input changes inside ``(0, final_time)``, shape (m - 1,)."""
        if self.refined:
            return np.cumsum(self.durations)[:-1]
        if self.grid_input.size == 0:
            return np.zeros(0)
        jumps = np.nonzero(np.diff(self.grid_input) != 0)[0] + 1
        return jumps * self.sample_time

    @property
    def n_switches(self) -> int:
        return int(self.switch_times.size)

    @property
    def breakpoints(self) -> np.ndarray:
        """Switch times and the final time: where the input jumps."""
        return np.append(self.switch_times, self.final_time)

    def input(self, t):
        """The command ``u(t)`` (vectorised): the input before ``final_time``, ``u_final`` after.

        Parameters
        ----------
        t : float or ndarray
            Time in seconds.
        """
        t = np.asarray(t, dtype=float)
        if self.status not in _WITH_COMMAND:
            raise ValueError(f"no command: status is {self.status.value!r}")
        if self.refined:
            edges = np.concatenate([[0.0], np.cumsum(self.durations)])
            # The command ends at final_time exactly (a sum, which can differ from the running
            # sum by an ulp): input(final_time) is u_final, as breakpoints say.
            edges[-1] = self.final_time
            values = self.levels
        else:
            edges = np.arange(self.grid_input.size + 1) * self.sample_time
            values = self.grid_input
        k = np.searchsorted(edges, t, side="right") - 1
        inside = (k >= 0) & (k < values.size)
        out = np.where(inside, values[np.clip(k, 0, values.size - 1)], self.u_final)
        out = np.where(t < 0, 0.0, out)
        return float(out) if out.ndim == 0 else out

    def sampled(self, sample_time: float, duration: float | None = None) -> np.ndarray:
        """Samples for a controller running at ``sample_time``: the mean of the input over each
        interval ``[k dt, (k+1) dt)``, so every sample carries the exact impulse of its interval.

        Parameters
        ----------
        sample_time : float
            The controller's sample period in seconds.
        duration : float, optional
            Seconds to sample; default ``final_time``.

        Returns
        -------
        ndarray, shape (ceil(duration / sample_time),)
            ``duration`` defaults to ``final_time``.
        """
        if not np.isfinite(sample_time) or sample_time <= 0:
            raise ValueError(f"sample_time must be finite and > 0, got {sample_time!r}")
        total = self.final_time if duration is None else float(duration)
        n = int(np.ceil(total / sample_time - 1e-9))
        edges = np.arange(n + 1) * sample_time
        cut = np.unique(np.concatenate([edges, self.breakpoints[self.breakpoints < edges[-1]]]))
        mids = 0.5 * (cut[:-1] + cut[1:])
        area = self.input(mids) * np.diff(cut)
        owner = np.searchsorted(edges, mids, side="right") - 1
        return np.bincount(owner, weights=area, minlength=n)[:n] / sample_time

    def to_dict(self) -> dict:
        """Plain data for JSON output."""
        out = {
            "status": self.status.value,
            "success": self.success,
            "message": self.message,
            "final_time": self.final_time,
            "switch_times": self.switch_times.tolist(),
            "levels": self.levels.tolist(),
            "durations": self.durations.tolist(),
            "refined": self.refined,
            "sample_time": self.sample_time,
            "grid_final_time": self.grid_final_time,
            "u_final": self.u_final,
            "robust_derivatives": self.robust_derivatives,
            "solve_time": self.solve_time,
            "backend": self.backend,
        }
        if self.verification is not None:
            v = self.verification
            out["verification"] = {
                "passed": v.passed,
                "terminal_error": v.terminal_error,
                "residual_vibration": v.residual_vibration,
                "peak_deflection": v.peak_deflection,
                "fuel": v.fuel,
                "messages": list(v.messages),
            }
        return out
