"""Grid solves and the time-optimal search over the grid length.

Feasibility of a spec on the grid ``t_j = j dt`` is monotone in the grid length ``N`` (a
feasible shaper stays feasible when the grid grows), so the shortest shaper is found by
bisection on ``N`` (design.md §2). The oracle is the *minimax* solve -- minimise ``v`` with every
band point ``V_k <= v Vtol_k``, feasible iff ``v* <= 1`` -- whose optimum is a vertex-like point
with few non-zero amplitudes; a pure feasibility solve would return an interior point with every
amplitude non-zero. Without band points the oracle minimises the time-weighted magnitude of the
amplitudes instead (see :func:`~shapedesign.design.formulation.build_program`).

The search brackets ``N`` on a coarse grid (a multiple of ``dt``, so still on any sample grid)
from a lower bound, then refines on the design grid inside the coarse bracket.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..sensitivity import residual_vibration, vibration_kernels
from ..solvers import ConeProgram, bisect
from .columns import columns_apply, generate_columns
from .formulation import MARGIN, Requirements, build_program

__all__ = [
    "GridSolver",
    "GridSolution",
    "SearchResult",
    "duration_lower_bound",
    "peak_points",
    "search",
    "shortest",
    "refine",
    "max_steps",
]

# Coarse grid: about this many steps per shortest period.
COARSE_STEPS_PER_PERIOD = 50


@dataclass
class GridSolution:
    """One solve on the grid ``j dt``, ``j = 0..n_steps``.

    ``level`` is the minimax ``v*`` (band problems), else 0 when feasible; ``inf`` when the
    solver found the program infeasible or failed.
    """

    n_steps: int
    dt: float
    program: ConeProgram
    status: str
    x: np.ndarray | None
    level: float
    objective: float
    columns: np.ndarray | None = None

    @property
    def feasible(self) -> bool:
        return self.status == "optimal" and self.level <= 1.0 - MARGIN

    @property
    def amplitudes(self) -> np.ndarray:
        """Amplitudes on the whole grid, shape (n_steps + 1,) (zero off the columns)."""
        a = self.program.amplitudes(self.x)
        if self.columns is None:
            return a
        full = np.zeros(self.n_steps + 1)
        full[self.columns] = a
        return full

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.n_steps + 1) * self.dt

    @property
    def duration(self) -> float:
        return self.n_steps * self.dt


# Above this many band points a grid solve generates its constraints: it starts from a subset
# and adds the points its solution violates until none is (the answer is the full program's).
GENERATION_THRESHOLD = 60


def initial_subset(req: Requirements) -> np.ndarray:
    """Every third frequency at the lowest, middle and highest damping ratio of each mode."""
    active = np.zeros(req.frequency.size, dtype=bool)
    for mode in np.unique(req.mode_index):
        own = req.mode_index == mode
        f = np.unique(req.frequency[own])
        z = np.unique(req.damping_ratio[own])
        f_keep = np.union1d(f[::3], f[-1:])
        z_keep = np.unique([z[0], z[z.size // 2], z[-1]])
        active |= own & np.isin(req.frequency, f_keep) & np.isin(req.damping_ratio, z_keep)
    return active


@dataclass
class GridSolver:
    """Builds and solves grid programs for one set of requirements, counting the work.

    With many band points (damping ranges) it generates constraints: the active subset of
    points is kept between solves, since neighbouring grid lengths share their worst points.
    """

    req: Requirements
    backend: object
    options: dict = field(default_factory=dict)
    solves: int = 0
    iterations: int = 0
    solver_time: float = 0.0
    errors: list = field(default_factory=list)
    active: np.ndarray | None = None

    hint: tuple | None = None

    def _run(self, program, n_steps, dt, columns=None):
        sol = self.backend(program, **self.options)
        self.solves += 1
        self.iterations += sol.iterations
        self.solver_time += sol.solve_time
        if sol.status == "error":
            self.errors.append(sol.message)
        level = math.inf
        if sol.ok:
            level = float(sol.x[program.index["v"]]) if "v" in program.index else 0.0
        out = GridSolution(n_steps, dt, program, sol.status, sol.x, level, sol.objective, columns)
        return out, sol

    def _once(self, req, n_steps, dt, kind, last_sign, zero_mask, exact=True):
        # The cvxpy callables address the amplitudes as x[:N + 1]: no change of variables then.
        custom = self.options.get("constraints") or self.options.get("objective")
        if not custom and columns_apply(req, n_steps, kind):
            got = generate_columns(self, req, n_steps, dt, kind, last_sign, zero_mask, exact)
            if got is not None:
                return got
        program = build_program(
            req, n_steps, dt, kind, last_sign=last_sign, zero_mask=zero_mask, cumulative=not custom
        )
        return self._run(program, n_steps, dt)[0]

    def solve(
        self,
        n_steps: int,
        dt: float,
        kind: str | None = None,
        last_sign: int = 0,
        zero_mask=None,
        exact: bool = True,
    ):
        """Build and solve the program of grid length ``n_steps``; returns :class:`GridSolution`.

        ``kind`` defaults to the time-optimal oracle (``"minimax"`` with band points, else
        ``"sparse"``); ``last_sign`` and ``zero_mask`` go to :func:`build_program`. With
        ``exact=False`` a generated solve stops as soon as a subset proves the length
        infeasible (its level is then only a lower bound): all a bisection needs to know.

        Parameters
        ----------
        n_steps : int
            Grid length N (times ``j dt``, ``j = 0..N``).
        dt : float
            Grid step in seconds.
        kind : str
            Which program: ``"minimax"``, ``"sparse"`` or ``"weighted"``.
        last_sign : int
            Sign the last grid amplitude is held to (0: free).
        zero_mask : ndarray of bool, optional
            Grid slots held at zero.
        exact : bool
            Solve all constraint points (not only the active set) before returning.
        """
        if kind is None:
            kind = "minimax" if self.req.has_band else "sparse"
        req = self.req
        n_points = req.frequency.size
        if kind == "sparse" or n_points <= GENERATION_THRESHOLD:
            return self._once(req, n_steps, dt, kind, last_sign, zero_mask, exact)
        if self.active is None:
            self.active = initial_subset(req)
        elif self.active.size < n_points:  # exchange points were added: keep them all
            self.active = np.r_[self.active, np.ones(n_points - self.active.size, dtype=bool)]
        check = np.ones(n_points, dtype=bool) if kind == "minimax" else req.hard
        times = np.arange(int(n_steps) + 1) * float(dt)
        scale = req.scale[check]
        while True:
            sub = req.subset(self.active)
            sol = self._once(sub, n_steps, dt, kind, last_sign, zero_mask, exact)
            if sol.status != "optimal":
                return sol
            if not exact and kind == "minimax" and not sol.feasible:
                return sol  # a relaxation is already infeasible
            # Only the impulses move V: the kernels of the support, not of the whole grid.
            a = sol.amplitudes
            on = np.flatnonzero(a)
            f, z = req.frequency[check], req.damping_ratio[check]
            c, s = vibration_kernels(times[on], f, z, end_time=float(times[-1]))
            ratio = np.hypot(c @ a[on], s @ a[on]) / scale
            bound = sol.level if kind == "minimax" else 1.0 - MARGIN
            over = np.zeros(n_points, dtype=bool)
            over[check] = ratio > bound * (1 + 1e-9) + 1e-12
            over &= ~self.active
            if not over.any():
                if kind == "minimax":
                    sol.level = max(sol.level, float(ratio.max()))
                return sol
            self.active |= over

    def infeasible(self, n_steps: int, dt: float, likely=None) -> bool:
        """Whether no shaper on the grid of ``n_steps`` steps of ``dt`` meets the requirements.

        The minimax program over a subset of the band points is a relaxation: its level is a
        lower bound of the full program's, so a subset already above 1 proves the length
        infeasible. The ``likely`` binding points are tried first -- a polished shaper's
        certificate on the fine grid is the costliest solve of a single-band design (42
        points at 239 steps: 5 ms over 7 at its peaks, 26 ms over all) -- and the program is
        solved as :meth:`solve` does only when that relaxation is feasible. The relaxation
        leaves the solver's state (active set, column hint) as it was.

        Parameters
        ----------
        n_steps : int
            Grid length N.
        dt : float
            Grid step in seconds.
        likely : ndarray of bool, shape (K,), optional
            The band points to try first (e.g. :func:`peak_points` of a slightly longer
            shaper); default :func:`initial_subset` for programs solved whole, none for those
            generated (their generation starts from a subset already).
        """
        req = self.req
        if likely is None and req.frequency.size <= GENERATION_THRESHOLD:
            likely = initial_subset(req)
        if req.has_band and likely is not None:
            subset = np.asarray(likely, dtype=bool)
            if subset.any() and not subset.all():
                hint = self.hint
                relaxed = self._once(req.subset(subset), n_steps, dt, "minimax", 0, None, False)
                self.hint = hint  # the relaxation's impulses are no start for the program's
                if relaxed.status == "infeasible" or (
                    relaxed.status == "optimal" and not relaxed.feasible
                ):
                    return True
        return not self.solve(n_steps, dt, exact=False).feasible


def peak_points(shaper, req: Requirements) -> np.ndarray:
    """The band points at and beside ``shaper``'s peaks of ``V / scale``, mask of shape (K,).

    Local maxima over frequency along each line of points (one mode, one damping ratio), and
    their neighbours on the line. For an equal-ripple optimum the peaks are its active
    constraints, the ones a slightly shorter shaper cannot meet together; its own peaks may
    sit a point away (three modes at 4463 steps: the peaks alone leave the relaxation
    feasible, with their neighbours it is not).

    Parameters
    ----------
    shaper : Shaper
        The shaper, e.g. a polished time-optimal one.
    req : Requirements
        The band points and their limits.
    """
    near = np.zeros(req.frequency.size, dtype=bool)
    if not near.size:
        return near
    ratio = np.asarray(residual_vibration(shaper, req.frequency, req.damping_ratio)) / req.scale
    lines = np.unique(np.column_stack([req.mode_index, req.damping_ratio]), axis=0)
    for mode, zeta in lines:
        line = np.flatnonzero((req.mode_index == mode) & (req.damping_ratio == zeta))
        line = line[np.argsort(req.frequency[line], kind="stable")]
        padded = np.r_[-np.inf, ratio[line], -np.inf]
        peak = np.r_[False, (padded[1:-1] >= padded[:-2]) & (padded[1:-1] >= padded[2:]), False]
        near[line] = peak[:-2] | peak[1:-1] | peak[2:]
    return near


def duration_lower_bound(req: Requirements) -> float:
    """A duration (s) that every feasible *positive* shaper exceeds; 0 for signed shapers.

    Positive impulses within ``T < pi / omega`` have vibration vectors inside a sector of
    angle ``omega T``, so ``V >= cos(omega T / 2)``: ``V <= Vtol`` at an undamped band point needs
    ``T >= 2 acos(Vtol) / omega``, and zero vibration at a mode needs ``T >= T_d / 2``.

    Parameters
    ----------
    req : Requirements
        The problem's numbers: constraint points, zero-vibration modes, bounds.
    """
    if not req.positive:
        return 0.0
    bound = 0.0
    for f0, z0, _ in req.zero_modes:
        bound = max(bound, 0.5 / (f0 * math.sqrt(1.0 - z0 * z0)))
    undamped = req.hard & (req.damping_ratio == 0.0)
    if undamped.any():
        f = req.frequency[undamped]
        tol = req.scale[undamped]
        bound = max(bound, float(np.max(2.0 * np.arccos(np.minimum(tol, 1.0)) / (2 * np.pi * f))))
    return bound


@dataclass
class SearchResult:
    """Outcome of :func:`search`: the shortest feasible grid solution, or why there is none."""

    best: GridSolution | None
    longest: GridSolution | None = None
    reason: str = ""


def _probe(solver, dt):
    """The minimax solve at ``n`` grid steps of ``dt``, as :func:`~shapedesign.solvers.bisect`
    probes it."""
    return lambda n: solver.solve(n, dt, exact=False)


def _bracket_up(solver, dt, n_lo, n_cap, growth=1.5):
    """Grow ``n`` from the infeasible ``n_lo`` until feasible or past ``n_cap``.

    Returns ``(lo, lo_level, hi, hi_solution)`` with ``hi_solution = None`` when nothing up to
    ``n_cap`` was feasible (then ``lo`` is the last infeasible ``n`` tried, ``n_cap`` itself);
    ``lo_level`` is the minimax level there (``None`` when ``lo`` was not solved).
    """
    lo, lo_level = n_lo, None
    n = max(n_lo + 1, int(math.ceil(n_lo * 1.25)))
    while True:
        n = min(n, n_cap)
        sol = solver.solve(n, dt, exact=False)
        if sol.feasible:
            return lo, lo_level, n, sol
        lo, lo_level = n, sol.level
        if n >= n_cap:
            return lo, lo_level, None, None
        n = max(n + 1, int(math.ceil(n * growth)))


def shortest(
    solver: GridSolver, dt: float, n_max: int, lower: float = 0.0, slack: int = 0
) -> SearchResult:
    """Smallest feasible grid length on the grid ``j dt``, ``j <= n_max``.

    Grows the length geometrically from the infeasible lower bound ``lower`` (s), then bisects
    (to within ``slack`` steps). When nothing up to ``n_max`` is feasible, ``longest`` is the
    solve at ``n_max``.

    Parameters
    ----------
    solver : GridSolver
        The grid solver of the problem (requirements, backend, statistics).
    dt : float
        Grid step in seconds.
    n_max : int
        Longest grid allowed, in steps.
    lower : float
        A duration known infeasible, s.
    slack : int
        Grid steps the bisection may stop short of exact.
    """
    n_max = max(1, int(n_max))
    n_lo = min(max(0, int(math.ceil(lower / dt - 1e-9)) - 1), n_max - 1)
    lo, lo_level, hi, hi_sol = _bracket_up(solver, dt, n_lo, n_max)
    if hi_sol is None:
        last = solver.solve(n_max, dt)
        return SearchResult(None, last, _why(last, n_max * dt))
    _, best = bisect(_probe(solver, dt), lo, hi, hi_sol, lo_level, slack)
    return SearchResult(best)


def refine(solver: GridSolver, dt: float, coarse: GridSolution, n_max: int) -> SearchResult:
    """Shortest feasible grid length on the fine grid ``j dt`` below a coarse solution.

    The coarse grid is a subset of the fine one, so the fine optimum is at most the coarse
    length; it lies just below, so probe two coarse steps down and widen while feasible.

    Parameters
    ----------
    solver : GridSolver
        The grid solver of the problem (requirements, backend, statistics).
    dt : float
        Grid step in seconds.
    coarse : GridSolution
        The coarse grid's shortest solution.
    n_max : int
        Longest grid allowed, in steps.
    """
    k = max(1, int(round(coarse.dt / dt)))
    hi = min(coarse.n_steps * k, n_max)
    hi_sol = lo_level = None
    lo = max(0, hi - 2 * k)
    while lo > 0:
        probe = solver.solve(lo, dt, exact=False)
        if not probe.feasible:
            lo_level = probe.level
            break
        hi, hi_sol = lo, probe
        lo = max(0, lo - 2 * k)
    if hi_sol is None:
        hi_sol = solver.solve(hi, dt)
    if not hi_sol.feasible:
        # Extra constraint points may have been added since the coarse solve.
        return shortest(solver, dt, n_max, lower=lo * dt)
    _, best = bisect(_probe(solver, dt), lo, hi, hi_sol, lo_level)
    return SearchResult(best)


def search(
    solver: GridSolver,
    dt: float,
    max_duration: float | None,
    cap_duration: float,
    coarse_factor: int = 1,
    coarse: SearchResult | None = None,
) -> SearchResult:
    """Shortest feasible grid solution on the grid ``j dt`` (coarse bracket, then fine).

    Parameters
    ----------
    solver : GridSolver
    dt : float
        Design-grid spacing, s.
    max_duration : float or None
        Longest shaper allowed, s; the search fails beyond it.
    cap_duration : float
        Give up beyond this duration when ``max_duration`` is not set, s.
    coarse_factor : int
        Bracket on the grid ``j (coarse_factor dt)`` first.
    coarse : SearchResult, optional
        That coarse search, when it has been run already.

    Returns
    -------
    SearchResult
        ``best`` is the minimal feasible grid solution; when none exists within the limit,
        ``longest`` is the solve at the longest allowed grid (what is achievable there).
    """
    n_max = max_steps(dt, max_duration, cap_duration)
    lower = duration_lower_bound(solver.req)
    k = max(1, int(coarse_factor))
    if coarse is None and k > 1 and n_max // k >= 2:
        coarse = shortest(solver, k * dt, n_max // k, lower)
    if coarse is not None:
        if coarse.best is not None:
            return refine(solver, dt, coarse.best, n_max)
        # Nothing on the coarse grid: only the longest fine grid can still be feasible.
        last = solver.solve(n_max, dt)
        if not last.feasible:
            return SearchResult(None, last, _why(last, n_max * dt))
    return shortest(solver, dt, n_max, lower)


def max_steps(dt: float, max_duration: float | None, cap_duration: float) -> int:
    """Longest grid allowed: ``max_duration`` (or ``cap_duration``) in steps of ``dt``.

    Parameters
    ----------
    dt : float
        Grid step in seconds.
    max_duration : float or None
        Longest shaper allowed, s.
    cap_duration : float
        Search cap when there is none, s.
    """
    limit = max_duration if max_duration is not None else cap_duration
    return max(1, int(math.floor(limit / dt + 1e-9)))


def _why(sol: GridSolution, duration: float) -> str:
    if sol.status == "optimal":
        return (
            f"within {duration:.6g} s the smallest reachable vibration is {sol.level:.4g} "
            "times each tolerance"
        )
    if sol.status == "infeasible":
        return f"no shaper within {duration:.6g} s meets the equality and bound constraints"
    return f"the solver failed at {duration:.6g} s ({sol.status})"
