"""Time-optimal and robust time-optimal rest-to-rest commands with actuator limits.

Seed §9.2.8 ("if the actuator limits are well known and the fastest move times are desired,
command generation can be used to develop the time-optimal command profiles", refs. 33-37:
Singer & Seering; Singh & Vadali 1993; Liu & Wie 1992; Pao & Singhose). The method:

1. **Grid LP.** The input is piecewise constant on a grid of ``sample_time``; the plant is
   discretised exactly (zero-order hold, augmented matrix exponential); the rest-to-rest
   terminal conditions — and, for ``robust_derivatives = r``, their first ``r`` derivatives with
   respect to the mode frequency — are linear in the samples, as are ``|u| <= u_max``, the
   transient deflection bound and the fuel bound: a linear program, built as a cone program
   without cones and solved through the designer's backend registry
   (:func:`shapedesign.command._lp.solve_program`; HiGHS' dual simplex by default).
2. **Bisection** on the number of samples: feasibility is monotone in the final time (a
   feasible input can wait at the goal), so the shortest feasible grid final time is found with
   a doubling search and a bisection.
3. **Refinement.** The grid input is bang-bang (or bang-off-bang under a fuel bound) except at
   the samples a switch falls in; the switch times are read off and moved off the grid by IPOPT
   (CasADi) to the exact optimum. Under a deflection bound the optimum has singular arcs, so the
   grid solution is returned as is.
4. **Verification** by simulating the plant's own ODE with a stiff solver (Radau), integrated
   piecewise between the switches, independently of the LP's discretisation.

Every argument of :func:`time_optimal` after the plant is a plain number, so a YAML problem
``kind: command`` maps onto it field by field.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import _checks
from .. import solvers as backends
from ..plants import Plant, simulate, zoh_matrices
from ._bounds import SampleCapError, memory_samples, sample_cap_message, search_plan
from ._lp import DEFAULT_BACKEND, GridProblem, lift, solve_grid, terminal_conditions
from ._switching import extract_switches, refine_switches

__all__ = [
    "time_optimal",
    "verify_command",
    "TimeOptimalResult",
    "TimeOptimalVerification",
    "STATUSES",
]

#: Values of :attr:`TimeOptimalResult.status`.
STATUSES = ("optimal", "infeasible", "solver-error")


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
    status : {"optimal", "infeasible", "solver-error"}
    message : str
    final_time : float
        Seconds (NaN unless optimal).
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

    status: str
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

    @property
    def success(self) -> bool:
        """Optimal and, when verified, the verification passed."""
        ok = self.status == "optimal"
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
        """The command ``u(t)`` (vectorised): the input before ``final_time``, ``u_final`` after."""
        t = np.asarray(t, dtype=float)
        if self.status != "optimal":
            raise ValueError(f"no command: status is {self.status!r}")
        if self.refined:
            edges = np.concatenate([[0.0], np.cumsum(self.durations)])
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
            "status": self.status,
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


def _check_positive(name, value, allow_none=False):
    return None if value is None and allow_none else _checks.positive(name, value)


def _shortest_grid(problem: GridProblem, n_min: int, n_max: int):
    """Smallest feasible sample count in ``[n_min, n_max]``: doubling, then bisection."""
    lo, n = n_min - 1, n_min
    best = None
    while True:
        sol = solve_grid(problem, n)
        if sol.status == "optimal":
            best = (n, sol)
            break
        if sol.status != "infeasible":
            return None, sol
        lo = n
        if n >= n_max:
            return None, sol
        n = min(2 * n, n_max)
    hi = best[0]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        sol = solve_grid(problem, mid)
        if sol.status == "optimal":
            hi, best = mid, (mid, sol)
        elif sol.status == "infeasible":
            lo = mid
        else:
            return None, sol
    return best, None


def _resolve_short_move(best, problem, plant, d, r, n_min, samples_per_period, rounds=3):
    """A finer automatic grid for a move much shorter than a mode period.

    The default time step is a fraction of the mode period; a strong actuator (large
    ``u_max``) can finish the move in a few such samples, where the grid, not the actuator,
    would set the final time. While the move spans fewer than ``samples_per_period / 2``
    samples, divide the step by an integer ``k`` (so the current optimum stays representable
    and feasible at ``k`` times as many samples) and search again.
    """
    for _ in range(rounds):
        n = best[0]
        if 2 * n >= samples_per_period:
            break
        k = -(-samples_per_period // n)
        dt = problem.sample_time / k
        finer = replace(problem, model=lift(plant, d, r, dt), sample_time=dt)
        found, _ = _shortest_grid(finer, n_min, n * k)
        if found is None:
            break
        best, problem = found, finer
    return best, problem


def _refine_from_grid(model, grid, dt, n, u_max, fuel_bound, folds=0):
    """Switch structure of a grid input, refined by IPOPT: ``(levels, durations)`` or None.

    With ``folds > 0``, on failure the shortest interior stretch is folded into its neighbours
    and the refinement retried, up to ``folds`` times.
    """
    levels, durations = extract_switches(grid, dt, u_max, allow_coast=fuel_bound is not None)
    if not levels.size:
        return None, "no switching structure"
    *_, scale = terminal_conditions(model, dt, n)
    # A grid optimum that chatters (short excursions between saturated stretches) gives too
    # many switches for IPOPT to sort out; fold the shortest interior stretch into its
    # neighbours and try again.
    for _ in range(folds + 1):
        refined, note = refine_switches(model, levels, durations, scale, fuel_bound)
        if refined is not None or levels.size <= 3:
            return refined, note
        levels, durations = _fold_shortest(levels, durations)
    return refined, note


def _fold_shortest(levels, durations):
    """Remove the shortest interior stretch; its neighbours share its time (and merge when
    their levels agree)."""
    k = 1 + int(np.argmin(durations[1:-1]))
    h = durations.copy()
    h[k - 1] += h[k] / 2
    h[k + 1] += h[k] / 2
    out_l, out_h = [], []
    for i, (level, width) in enumerate(zip(levels, h, strict=True)):
        if i == k:
            continue
        if out_l and out_l[-1] == level:
            out_h[-1] += width
        else:
            out_l.append(level)
            out_h.append(width)
    return np.array(out_l), np.array(out_h)


def _dense_peak_deflection(plant: Plant, grid: np.ndarray, dt: float, substeps: int = 20):
    """Largest ``|deflection|`` of the linear model under the grid input, sampled ``substeps``
    times per sample (exact ZOH propagation)."""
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
        # The residual is computed below at t_f itself; keep simulate's read-out inside [0, t_f].
        settle_time=max(0.0, tf - plant.settling_margin),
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


def time_optimal(
    plant: Plant,
    distance: float,
    u_max: float,
    robust_derivatives: int = 0,
    deflection_bound: float | None = None,
    fuel_bound: float | None = None,
    sample_time: float | None = None,
    samples_per_period: int = 60,
    max_final_time: float | None = None,
    max_samples: int = 4000,
    refine: bool = True,
    verify: bool = True,
    verify_nonlinear: bool = True,
    verify_tolerance: float = 1e-6,
    backend: str = DEFAULT_BACKEND,
    backend_options: dict | None = None,
) -> TimeOptimalResult:
    """Shortest rest-to-rest command with ``|u| <= u_max`` (robust, deflection- or fuel-limited).

    Parameters
    ----------
    plant : Plant
        A single-input plant with a rest-to-rest move (:class:`~shapedesign.plants.TwoMass`,
        :class:`~shapedesign.plants.Crane`, :class:`~shapedesign.plants.SpringMass`).
    distance : float
        Move length (m or the plant's unit). YAML ``distance``.
    u_max : float
        Actuator limit ``|u| <= u_max`` in the input's unit (N, m/s^2, ...). YAML ``u_max``.
    robust_derivatives : int
        0: the terminal state is exact for the nominal mode. ``r >= 1``: also its first ``r``
        derivatives with respect to the mode frequency vanish (robust time-optimal; Liu & Wie
        1992, Singh & Vadali 1993), at most 4. For the floating oscillator 1 and 2 refine to
        5 and 7 switches; higher orders may keep the (verified) grid command when the LP's
        optimum chatters. YAML ``robust_derivatives``.
    deflection_bound : float, optional
        ``|deflection| <= deflection_bound`` at every grid sample (spring stretch, payload sway
        in m); the command then has singular arcs and is returned on the grid.
        YAML ``deflection_bound``.
    fuel_bound : float, optional
        ``integral |u| dt <= fuel_bound`` (reaction jets; the command becomes bang-off-bang).
        YAML ``fuel_bound``.
    sample_time : float, optional
        LP grid in seconds; default the shortest mode period over ``samples_per_period``.
        YAML ``sample_time``.
    samples_per_period : int
        See ``sample_time``. YAML ``samples_per_period``.
    max_final_time : float, optional
        Give up (status ``"infeasible"``) if no command this short exists. Default: 4 times
        the rigid-body lower bound (the bang-bang time of the plant as a rigid body, or under
        a fuel bound the coasting time at the fastest speed the fuel allows) plus 10 periods
        of the slowest mode (:func:`shapedesign.command._bounds.default_cap`). When a
        necessary lower bound on the final time already exceeds it (a deflection bound too
        small for the spring to move the payload in time: ``t_f >= 2 sqrt(|d| / (|kappa| D))``
        with ``y'' = kappa * deflection``), the result is ``"infeasible"`` at once, saying so.
        YAML ``max_final_time``.
    max_samples : int
        Largest LP grid. The grid is also limited so that one LP's dense constraint matrix
        stays within 16 MiB (about 1,020 samples with a deflection bound, 720 with a fuel bound);
        the message of an ``"infeasible"`` result names the cap that stopped the search.
    refine : bool
        Refine the switch times with CasADi + IPOPT. YAML ``refine``.
    verify : bool
        Simulate the result with a stiff ODE solver. YAML ``verify``.
    verify_nonlinear : bool
        Verify on the plant's nonlinear ODE when it has one. YAML ``verify_nonlinear``.
    verify_tolerance : float
        Terminal error allowed by the verification, relative to ``max(1, |distance|)``.
        YAML ``verify_tolerance``.
    backend : str
        Backend of the grid LPs, a name in :func:`shapedesign.solvers.available`.
        ``"highs"`` (dual simplex) returns vertices, which the switch extraction reads
        directly; an interior-point backend (``"clarabel"``) costs a second solve per LP that
        moves its solution to a vertex of the optimal face (it can be a different vertex,
        so the refined command agrees to the refinement's accuracy, not bit for bit).
    backend_options : dict, optional
        Options for the backend (e.g. ``{"method": "highs-ipm"}``, Clarabel settings).

    Returns
    -------
    TimeOptimalResult
        ``status`` is ``"optimal"``, ``"infeasible"`` (no command within ``max_final_time``,
        or limits no input can meet) or ``"solver-error"``; failures never raise.

    Raises
    ------
    ValueError
        Bad arguments, naming the argument; a ``SampleCapError`` (a ``ValueError`` naming
        ``sample_time``) when ``max_samples`` or the LP memory cap, not the final-time cap,
        stops the search (the move needs more samples of this ``sample_time`` than allowed: a
        question of the grid, not an infeasible move).

    Examples
    --------
    >>> from shapedesign.plants import TwoMass
    >>> res = time_optimal(TwoMass(1, 1, 1), distance=1.0, u_max=1.0)
    >>> res.status, res.n_switches
    ('optimal', 3)
    """
    start = time.perf_counter()
    if not isinstance(plant, Plant):
        raise ValueError(f"plant must be a Plant, got {type(plant).__name__}")
    if plant.n_inputs != 1:
        raise ValueError(f"plant must have one input, {type(plant).__name__} has {plant.n_inputs}")
    try:
        d = float(distance)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"distance must be a number, got {distance!r}") from exc
    if not np.isfinite(d) or d == 0:
        raise ValueError(f"distance must be finite and non-zero, got {distance!r}")
    u_max = _check_positive("u_max", u_max)
    if int(robust_derivatives) != robust_derivatives or not 0 <= robust_derivatives <= 4:
        raise ValueError(f"robust_derivatives must be an integer 0..4, got {robust_derivatives!r}")
    r = int(robust_derivatives)
    backends.get(backend)  # ValueError naming ``backend`` when unknown
    if backend_options is not None and not isinstance(backend_options, dict):
        raise ValueError(f"backend_options must be a dict, got {type(backend_options).__name__}")
    deflection_bound = _check_positive("deflection_bound", deflection_bound, allow_none=True)
    fuel_bound = _check_positive("fuel_bound", fuel_bound, allow_none=True)
    if int(samples_per_period) != samples_per_period or samples_per_period < 4:
        raise ValueError(f"samples_per_period must be an integer >= 4, got {samples_per_period!r}")
    if int(max_samples) != max_samples or max_samples < 8:
        raise ValueError(f"max_samples must be an integer >= 8, got {max_samples!r}")
    period = 1.0 / max(f for f, _ in plant.modes)
    dt = period / samples_per_period if sample_time is None else None
    dt = _check_positive("sample_time", sample_time) if dt is None else dt
    if max_final_time is not None:
        max_final_time = _check_positive("max_final_time", max_final_time)

    def done(status, message, **kw):
        return TimeOptimalResult(
            status=status,
            message=message,
            sample_time=dt,
            robust_derivatives=r,
            solve_time=time.perf_counter() - start,
            backend=backend,
            **kw,
        )

    model = lift(plant, d, r, dt)
    if abs(model.u_final) > u_max:
        return done(
            "infeasible",
            f"holding the goal needs |u| = {abs(model.u_final):.6g} > u_max = {u_max:.6g}",
        )
    problem = GridProblem(
        model,
        dt,
        u_max,
        deflection=(plant.deflection_C, plant.deflection_D),
        deflection_bound=deflection_bound,
        fuel_bound=fuel_bound,
        backend=backend,
        backend_options=dict(backend_options or {}),
    )
    n_min = max(model.basis.shape[1], 2)
    plan = search_plan(
        plant, d, u_max, deflection_bound, fuel_bound, dt, n_min, max_final_time, max_samples
    )
    if isinstance(plan, str):
        return done("infeasible", plan)
    n_start, n_max, limit, by_samples = plan
    best, failure = _shortest_grid(problem, n_start, n_max)
    overshoot = ""
    if best is not None and best[0] == n_start > n_min:
        # The search started at a lower bound (with a margin) and found it feasible at once:
        # look below it too, so the result is the shortest grid all the same.
        best, failure = _shortest_grid(problem, n_min, n_start)
    if best is not None and sample_time is None:
        best, problem = _resolve_short_move(best, problem, plant, d, r, n_min, samples_per_period)
        dt = problem.sample_time
        model = problem.model
    # The deflection bound holds at the samples; between them the deflection can overshoot it
    # slightly. Tighten the bound by the overshoot seen in a dense simulation and re-solve.
    for _ in range(4):
        if best is None or deflection_bound is None:
            break
        peak = _dense_peak_deflection(plant, best[1].x, dt)
        if peak <= deflection_bound * (1 + 1e-6):
            break
        tighter = problem.deflection_bound * deflection_bound / peak * (1 - 1e-4)
        problem = replace(problem, deflection_bound=tighter)
        overshoot = (
            f"; the grid command of {best[0]} samples met deflection_bound at the samples but "
            f"peaked at {peak:.4g} between them, and with the bound tightened to {tighter:.4g} "
            "none fits (a smaller sample_time resolves the deflection better)"
        )
        best, failure = _shortest_grid(problem, best[0], n_max)
    if best is None:
        if failure.status == "infeasible" and by_samples and not overshoot:
            why = f"no command meets the limits within {n_max} samples"
            raise SampleCapError(sample_cap_message(dt, n_max, limit, why))
        if failure.status == "infeasible":
            return done(
                "infeasible",
                f"no command meets the limits within {n_max * dt:.6g} s ({n_max} samples of "
                f"{dt:.6g} s; {limit}){overshoot}: {failure.message}",
            )
        return done("solver-error", failure.message)
    n, sol = best
    grid = np.clip(sol.x, -u_max, u_max)
    kw = {
        "grid_input": grid,
        "grid_final_time": n * dt,
        "final_time": n * dt,
        "u_final": model.u_final,
    }
    message = f"grid optimum: {n} samples of {dt:.6g} s"
    peak = float(np.max(np.abs(grid)))
    if n == n_min and peak < u_max * (1 - 1e-6):
        # Feasible at the fewest samples that can reach the goal at all, without saturating:
        # the sample grid, not u_max, sets this final time.
        message += (
            f" (the fewest that can reach the goal; the input peaks at {peak:.4g} < u_max, so "
            "the sample grid, not the actuator, sets the final time: a smaller sample_time "
            "moves faster)"
        )
    if refine and deflection_bound is None:
        refined, note = _refine_from_grid(model, grid, dt, n, u_max, fuel_bound)
        n_finer = memory_samples(model.basis.shape[1], False, fuel_bound is not None)
        if refined is None and n < n_max and 2 * n <= n_finer:
            # A chattering grid optimum (several vertices at nearly the same final time) can
            # hide the switching structure; a finer grid usually shows it.
            finer = replace(problem, model=lift(plant, d, r, dt / 2), sample_time=dt / 2)
            best2, _ = _shortest_grid(finer, n_min, 2 * n)
            if best2 is not None:
                grid2 = np.clip(best2[1].x, -u_max, u_max)
                refined, note2 = _refine_from_grid(
                    finer.model, grid2, dt / 2, best2[0], u_max, fuel_bound
                )
                note = f"{note}; from a grid of {dt / 2:.6g} s: {note2}"
        if refined is None:
            # Otherwise simplify the structure: fold away the shortest excursions.
            refined, note3 = _refine_from_grid(model, grid, dt, n, u_max, fuel_bound, folds=4)
            note = f"{note}; folding short stretches: {note3}"
        if refined is not None:
            lv, hv = refined
            kw.update(levels=lv, durations=hv, final_time=float(hv.sum()), refined=True)
            message = f"{message}; switch times refined ({note})"
        else:
            message = f"{message}; kept the grid command ({note})"
    result = done("optimal", message, **kw)
    if verify:
        check = verify_command(
            plant,
            result,
            d,
            deflection_bound,
            fuel_bound,
            verify_tolerance,
            nonlinear=verify_nonlinear,
        )
        result = done("optimal", message, verification=check, **kw)
    return result
