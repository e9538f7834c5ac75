"""Rest-to-rest commands on a zero-order-hold grid as a linear program.

The plant model is lifted to carry the derivatives of its state with respect to the mode's
relative frequency ``eps`` (``omega = omega_0 (1 + eps)``): ``A`` and ``B`` are quadratic in
``omega`` (see :mod:`shapedesign.plants`), so ``A(eps) = A0 + A1 eps + A2 eps^2`` exactly and the
Taylor coefficients ``x^(k)`` of the state obey the block lower-triangular system

    dx^(k)/dt = sum_{i <= k} A_i x^(k-i) + B_k u

(Liu & Wie 1992 and Singh & Vadali 1993 impose the same "robust" terminal conditions). With a
piecewise-constant input the lifted state after ``N`` samples is linear in the samples, exactly
(Van Loan's augmented exponential, :func:`shapedesign.plants.zoh_matrices`); the terminal
conditions become linear equalities, and ``|u| <= u_max``, transient deflection and fuel bounds
linear inequalities: a linear program per final time.

The LP is a :class:`~shapedesign.solvers.ConeProgram` with no cones
(:func:`grid_program`), solved through the designer's backend registry (:func:`solve_program`):
``"highs"`` (dual simplex, vertex solutions) by default, any other registered backend on request.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..plants import Plant, zoh_matrices
from ..solvers import ConeProgram
from ..solvers.highs import linear_program
from ._vertex import DEFAULT_BACKEND, LPSolution, is_vertex, solve_program

__all__ = [
    "LiftedModel",
    "lift",
    "LPSolution",
    "DEFAULT_BACKEND",
    "is_vertex",
    "solve_program",
    "GridProblem",
    "terminal_conditions",
    "grid_program",
    "solve_grid",
    "reach_program",
    "solve_reach",
]

# Relative step of the frequency used to read off the quadratic coefficients of A(eps), B(eps).
_EPS_FIT = 0.25


@dataclass(frozen=True)
class LiftedModel:
    """A plant with its state's frequency derivatives up to order ``derivatives``.

    Attributes
    ----------
    A : ndarray, shape (n (r+1), n (r+1))
    B : ndarray, shape (n (r+1), 1)
    n : int
        States of the plant.
    derivatives : int
        ``r``.
    x0, target : ndarray, shape (n (r+1),)
        Start (rest at the origin) and goal (rest at the distance), derivative blocks zero.
    u_final : float
        Input that holds the plant at the goal.
    basis : ndarray, shape (n (r+1), rank)
        Orthonormal basis of the reachable subspace; the terminal conditions are imposed on
        these coordinates, which removes the conditions no input can influence (the
        frequency derivatives of the rigid-body states are identically zero).
    """

    A: np.ndarray
    B: np.ndarray
    n: int
    derivatives: int
    x0: np.ndarray
    target: np.ndarray
    u_final: float
    basis: np.ndarray


def _coefficients(plant: Plant):
    """Exact quadratic coefficients of ``A`` and ``B`` in the relative frequency ``eps``."""
    f0 = plant.frequency
    lo, hi = plant.with_frequency(f0 * (1 - _EPS_FIT)), plant.with_frequency(f0 * (1 + _EPS_FIT))
    out = []
    for name in ("A", "B"):
        m0, m_lo, m_hi = getattr(plant, name), getattr(lo, name), getattr(hi, name)
        m1 = (m_hi - m_lo) / (2 * _EPS_FIT)
        m2 = (m_hi + m_lo - 2 * m0) / (2 * _EPS_FIT**2)
        # Check the quadratic claim at a fourth point.
        probe = getattr(plant.with_frequency(f0 * (1 + 0.5 * _EPS_FIT)), name)
        fit = m0 + m1 * 0.5 * _EPS_FIT + m2 * (0.5 * _EPS_FIT) ** 2
        if not np.allclose(probe, fit, rtol=1e-9, atol=1e-9 * (1 + np.abs(m0).max())):
            raise ValueError(
                f"plant {type(plant).__name__}: {name} is not quadratic in the mode frequency; "
                "robust_derivatives needs it"
            )
        out.append((m0, m1, m2))
    return out


def lift(plant: Plant, distance: float, derivatives: int, dt: float) -> LiftedModel:
    """The lifted model of ``plant`` for a move of ``distance`` (see the module docstring).

    ``dt`` (the LP's sample time, s) no longer shapes the model: the reachable subspace is
    the continuous pair's (:func:`_reachable_basis`), the same on every grid.
    """
    x_goal, u_goal = plant.rest_state(distance)
    n = plant.n_states
    r = int(derivatives)
    if r == 0:
        a_l, b_l = plant.A.copy(), plant.B.copy()
    else:
        (a0, a1, a2), (b0, b1, b2) = _coefficients(plant)
        a_blocks, b_blocks = [a0, a1, a2], [b0, b1, b2]
        a_l = np.zeros((n * (r + 1), n * (r + 1)))
        b_l = np.zeros((n * (r + 1), 1))
        for k in range(r + 1):
            for i in range(min(k, 2) + 1):
                a_l[k * n : (k + 1) * n, (k - i) * n : (k - i + 1) * n] = a_blocks[i]
            if k <= 2:
                b_l[k * n : (k + 1) * n] = b_blocks[k]
    x0 = np.zeros(n * (r + 1))
    target = np.zeros(n * (r + 1))
    target[:n] = x_goal
    basis = _reachable_basis(a_l, b_l)
    return LiftedModel(a_l, b_l, n, r, x0, target, float(u_goal[0]), basis)


def _reachable_basis(a, b, tol=1e-9):
    """Orthonormal basis of the reachable subspace of ``x' = A x + B u``.

    Arnoldi's orthogonalised Krylov sequence ``B, A B, A^2 B, ...`` on the balanced pair
    (:func:`scipy.linalg.matrix_balance`: positions, velocities and frequency derivatives of
    very different sizes), stopped when ``A`` maps the span into itself to ``tol`` relative to
    ``||A||``. The subspace is that of the continuous pair, so it does not depend on the LP's
    sample time: a sampled Krylov sequence ``Phi^k Gamma`` is nearly parallel on a fine grid
    (it lost a reachable direction at 1e-4 s on the floating oscillator), and repeated
    products with ``Phi`` let rounding grow into the unreachable frequency derivatives of the
    rigid-body states (two spurious conditions with three robust derivatives, which no input
    meets: the grid optimum chattered and no switch-time refinement converged).
    """
    from scipy.linalg import matrix_balance

    a_b, (scaling, perm) = matrix_balance(a, permute=False, separate=True)
    b_b = b[:, 0] / scaling
    size = a.shape[0]
    norm_a = max(float(np.linalg.norm(a_b, 2)), 1e-300)
    basis = np.zeros((size, 0))
    v = b_b / max(np.linalg.norm(b_b), 1e-300)
    for _ in range(size):
        w = v - basis @ (basis.T @ v)
        w = w - basis @ (basis.T @ w)
        length = np.linalg.norm(w)
        if basis.shape[1] and length <= tol * norm_a:
            break
        basis = np.column_stack([basis, w / length])
        v = a_b @ basis[:, -1]
    # Back to the plant's coordinates: x = diag(scaling) x_b, orthonormalised again.
    q, _ = np.linalg.qr(scaling[:, None] * basis)
    return q


@dataclass(frozen=True)
class GridProblem:
    """Data of the rest-to-rest LP on a grid of ``sample_time``.

    ``deflection_bound`` limits ``|deflection_C x_k + deflection_D u_k|`` at every sample of the
    nominal plant; ``fuel_bound`` limits ``sum |u_k| sample_time``. ``backend`` (a name in
    :func:`shapedesign.solvers.available`) and ``backend_options`` choose the solver.
    """

    model: LiftedModel
    sample_time: float
    u_max: float
    deflection: tuple[np.ndarray, np.ndarray] | None = None
    deflection_bound: float | None = None
    fuel_bound: float | None = None
    backend: str = DEFAULT_BACKEND
    backend_options: dict = field(default_factory=dict)


def _propagation(model: LiftedModel, dt: float, n_samples: int):
    """``(Phi, Gamma, terminal)``: the ZOH pair and the columns ``Phi^(N-1-k) Gamma`` (size, N)
    that map the samples to the lifted terminal state."""
    phi, gamma = zoh_matrices(model.A, model.B, dt)
    size = model.A.shape[0]
    terminal = np.zeros((size, n_samples))
    col = gamma[:, 0]
    for k in range(n_samples - 1, -1, -1):
        terminal[:, k] = col
        col = phi @ col
    return phi, gamma, terminal


def terminal_conditions(model: LiftedModel, dt: float, n_samples: int):
    """Scaled terminal conditions ``a_eq u = rhs`` on the reachable coordinates.

    Returns
    -------
    phi, gamma : ndarray
        The ZOH pair of the lifted model.
    a_eq : ndarray, shape (rank, N)
    rhs : ndarray, shape (rank,)
    scale : ndarray, shape (rank,)
        Each row was divided by its largest entry (conditions of very different sizes: a
        position, a velocity, a frequency derivative).
    """
    phi, gamma, terminal = _propagation(model, dt, n_samples)
    q = model.basis
    rhs = q.T @ (model.target - np.linalg.matrix_power(phi, n_samples) @ model.x0)
    a_eq = q.T @ terminal
    scale = np.maximum(np.abs(a_eq).max(axis=1), 1e-300)
    return phi, gamma, a_eq / scale[:, None], rhs / scale, scale


def _deflection_rows(problem: GridProblem, phi, gamma, n):
    """``(rows, offset)`` with the sampled deflection ``= rows @ u + offset``."""
    m = problem.model
    c_d, d_d = problem.deflection
    nom = m.n
    # Deflection after sample k+1 (k = 0..n-1): C_d x_{k+1} + D_d u_{k+1}, u_n = u_final.
    xs = np.zeros((n, n))
    # Build the state rows recursively: S_{k+1} = Phi S_k + Gamma e_k (lifted, then cut).
    s_rows = np.zeros((m.A.shape[0], n))
    for k in range(n):
        s_rows = phi @ s_rows
        s_rows[:, k] += gamma[:, 0]
        xs[k] = c_d[0] @ s_rows[:nom]
        if k + 1 < n:
            xs[k, k + 1] += d_d[0, 0]
    offset = np.zeros(n)
    offset[-1] = d_d[0, 0] * m.u_final
    if d_d[0, 0] != 0.0:  # at t = 0+ the plant is at rest but the input already acts
        first = np.zeros((1, n))
        first[0, 0] = d_d[0, 0]
        xs, offset = np.vstack([first, xs]), np.concatenate([[0.0], offset])
    return xs, offset


def grid_program(problem: GridProblem, n_samples: int) -> ConeProgram:
    """The rest-to-rest LP on ``n_samples`` samples as a cone program without cones.

    Variables are the input samples ``u`` (``index["u"]``, on ``times = k * sample_time``,
    ``k = 0..N-1``) and, under a fuel bound, their magnitudes ``s >= |u|``
    (``index["fuel"]``). The objective is zero (a feasibility LP), or the fuel ``sum s dt``
    under a fuel bound so that ``s = |u|`` at the optimum.

    Returns
    -------
    ConeProgram
        ``kind = "lp"``; ``head``, ``offset`` and ``body`` empty, ``L`` is ``None``.
    """
    m = problem.model
    dt, n = problem.sample_time, int(n_samples)
    phi, gamma, a_eq, rhs, _ = terminal_conditions(m, dt, n)
    fuel = problem.fuel_bound is not None
    n_var = 2 * n if fuel else n
    rows, rhs_ub = [], []
    if problem.deflection_bound is not None:
        xs, offset = _deflection_rows(problem, phi, gamma, n)
        bound = problem.deflection_bound
        rows += [xs, -xs]
        rhs_ub += [bound - offset, bound + offset]
    index = {"u": slice(0, n)}
    q = np.zeros(n_var)
    if fuel:
        # s_k >= |u_k|, sum s_k dt <= fuel; minimise fuel so s = |u| at the solution.
        index["fuel"] = slice(n, 2 * n)
        eye = np.eye(n)
        rows = [np.hstack([r, np.zeros((r.shape[0], n))]) for r in rows]
        rows += [np.hstack([eye, -eye]), np.hstack([-eye, -eye])]
        rhs_ub += [np.zeros(n), np.zeros(n)]
        rows.append(np.hstack([np.zeros((1, n)), np.full((1, n), dt)]))
        rhs_ub.append(np.array([problem.fuel_bound]))
        a_eq = np.hstack([a_eq, np.zeros((a_eq.shape[0], n))])
        q[n:] = dt
    lower = np.full(n_var, -problem.u_max)
    lower[n:] = 0.0
    return linear_program(
        q,
        a_eq,
        rhs,
        np.vstack(rows) if rows else None,
        np.concatenate(rhs_ub) if rhs_ub else None,
        lower=lower,
        upper=problem.u_max,
        times=np.arange(n) * dt,
        index=index,
    )


def reach_program(problem: GridProblem, n_samples: int) -> ConeProgram:
    """The farthest rest-to-rest move in ``n_samples`` samples, as an LP.

    The terminal conditions of :func:`grid_program` with the goal scaled by a free factor
    ``s >= 0`` (the rest state at ``s`` times the distance: ``rhs`` is linear in it), and the
    objective ``max s``; every other row is kept. The minimum-time and the maximum-distance
    problems share their optimal inputs (Pontryagin: the time-optimal command of a move is the
    farthest move in its time), and unlike the feasibility LP, whose vertex at the shortest
    grid is any of many (the grid's final time is up to a sample longer than the optimum, so
    the feasible set has room, and its vertices chatter with spurious switches), this LP's
    optimum is the unique bang-bang input (bang-off-bang under a fuel bound) of the plant's
    switching function: the structure the switch-time refinement starts from. Its ``s`` is
    at least 1 when the grid is feasible.

    Parameters
    ----------
    problem : GridProblem
        The grid, its model and limits (no deflection bound).
    n_samples : int
        Samples of ``problem.sample_time``.

    Returns
    -------
    ConeProgram
        Variables as :func:`grid_program`'s, then ``s`` (``index["reach"]``).

    Raises
    ------
    ValueError
        Under a deflection bound, whose rows depend on the holding input of the goal.
    """
    if problem.deflection_bound is not None:
        raise ValueError("reach_program: no farthest-move LP under a deflection bound")
    base = grid_program(problem, n_samples)
    n_var = base.q.size
    a_ub = base.A_ub if base.A_ub.shape[0] else None
    return linear_program(
        np.append(np.zeros(n_var), -1.0),
        np.hstack([base.A_eq, -base.b_eq[:, None]]),
        np.zeros(base.b_eq.size),
        None if a_ub is None else np.hstack([a_ub, np.zeros((a_ub.shape[0], 1))]),
        None if a_ub is None else base.b_ub,
        lower=np.append(base.lower, 0.0),
        upper=np.append(base.upper, np.inf),
        times=base.times,
        index={**base.index, "reach": slice(n_var, n_var + 1)},
    )


def solve_reach(problem: GridProblem, n_samples: int) -> LPSolution:
    """Solve :func:`reach_program` with ``problem.backend``; ``x`` holds the input samples
    only, shape (N,), and ``objective`` is ``-s``.

    Parameters
    ----------
    problem : GridProblem
        The grid, its model and limits (no deflection bound).
    n_samples : int
        Samples of ``problem.sample_time``.
    """
    program = reach_program(problem, n_samples)
    sol = solve_program(program, problem.backend, **problem.backend_options)
    if sol.x is not None:
        return replace(sol, x=program.amplitudes(sol.x))
    return sol


def solve_grid(problem: GridProblem, n_samples: int) -> LPSolution:
    """Is there an input of ``n_samples`` samples that meets every condition? (LP oracle).

    Solves :func:`grid_program` with ``problem.backend``; ``x`` of the result holds the input
    samples only, shape (N,).
    """
    program = grid_program(problem, n_samples)
    sol = solve_program(program, problem.backend, **problem.backend_options)
    if sol.x is not None:
        return replace(sol, x=program.amplitudes(sol.x))
    return sol
