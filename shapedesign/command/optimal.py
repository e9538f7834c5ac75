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
2. **Grid search** on the number of samples: feasibility is monotone in the final time (a
   feasible input can wait at the goal), so the shortest feasible grid final time is found with
   a doubling search and the bisection of :func:`shapedesign.solvers.bisect` (:mod:`._search`).
3. **Refinement.** The farthest move in the shortest grid's time (an LP with the goal scaled
   by a free factor, maximised) is bang-bang (or bang-off-bang under a fuel bound) except at
   the samples a switch falls in; the switch times are read off and moved off the grid by IPOPT
   (CasADi) to the exact optimum, on an iteration budget (no CPU-time cap, so the outcome does
   not depend on the machine's load). Under a deflection bound the optimum has singular arcs,
   so the grid solution is returned as is (:mod:`._refinement`, :mod:`._switching`).
4. **Verification** (:mod:`.check`) by simulating the plant's own ODE with a stiff solver
   (Radau), integrated piecewise between the switches, independently of the LP's
   discretisation.

:func:`time_optimal` runs these steps in turn after validating its arguments (:mod:`._arguments`;
validate -> grid search -> refine -> verify). Every argument after the plant is a plain number,
so a YAML problem ``kind: command`` maps onto it field by field.
"""

from __future__ import annotations

import time

import numpy as np

from ..plants import Plant
from ..solvers.status import Status
from ._arguments import check_arguments
from ._lp import DEFAULT_BACKEND, lift
from ._refinement import refine_command
from ._search import grid_search
from .check import verify_command
from .result import STATUSES, TimeOptimalResult, TimeOptimalVerification

__all__ = [
    "time_optimal",
    "verify_command",
    "TimeOptimalResult",
    "TimeOptimalVerification",
    "STATUSES",
]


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
        5 and 7 switches; issue 24's two-mass plants with 2 and 3 refine to 9-11 switches in
        about 2 s of CPU. YAML ``robust_derivatives``.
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
        or limits no input can meet), ``"solver-error"`` or ``"verification-failed"`` (a
        command the simulation check rejects, kept with its check); ``success`` is true
        exactly when the status is ``"optimal"``. Failures never raise.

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
    >>> str(res.status), res.n_switches
    ('optimal', 3)
    """
    arguments = dict(locals())  # as given; step 1 checks them
    start = time.perf_counter()
    setup = check_arguments(arguments)
    dt = setup.sample_time

    def done(status, message, **kw):
        return TimeOptimalResult(
            status=status,
            message=message,
            sample_time=dt,
            robust_derivatives=setup.derivatives,
            solve_time=time.perf_counter() - start,
            backend=backend,
            **kw,
        )

    model = lift(plant, setup.distance, setup.derivatives, dt)
    if abs(model.u_final) > setup.u_max:
        return done(
            Status.INFEASIBLE,
            f"holding the goal needs |u| = {abs(model.u_final):.6g} > u_max = {setup.u_max:.6g}",
        )
    found = grid_search(setup, model)
    if isinstance(found, str):
        return done(Status.INFEASIBLE, found)
    if found.best is None:
        return done(found.status, found.message)
    n, sol = found.best
    # A short move may have been re-solved on a finer automatic grid.
    dt, model = found.problem.sample_time, found.problem.model
    grid = np.clip(sol.x, -setup.u_max, setup.u_max)
    kw = {
        "grid_input": grid,
        "grid_final_time": n * dt,
        "final_time": n * dt,
        "u_final": model.u_final,
    }
    message = _grid_message(n, dt, found.n_min, grid, setup.u_max)
    if refine and setup.deflection_bound is None:
        refined, note = refine_command(setup, model, found.problem, grid, n, found.n_max)
        if refined is not None:
            lv, hv = refined
            kw.update(levels=lv, durations=hv, final_time=float(hv.sum()), refined=True)
            message = f"{message}; switch times refined ({note})"
        else:
            message = f"{message}; kept the grid command ({note})"
    result = done(Status.OPTIMAL, message, **kw)
    if not verify:
        return result
    check = verify_command(
        plant,
        result,
        setup.distance,
        setup.deflection_bound,
        setup.fuel_bound,
        verify_tolerance,
        nonlinear=verify_nonlinear,
    )
    return done(*_verdict(check, message), verification=check, **kw)


def _verdict(check, message):
    """``(status, message)`` of a checked command: a command the simulation rejects is not
    optimal, so the status says what ``success`` says."""
    if check.passed:
        return Status.OPTIMAL, message
    failed = "; ".join(check.messages)
    return Status.VERIFICATION_FAILED, f"{message}; the simulation check failed: {failed}"


def _grid_message(n, dt, n_min, grid, u_max) -> str:
    """What the grid optimum of ``n`` samples of ``dt`` s says, ``n_min`` the fewest possible."""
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
    return message
