"""Lower bounds on the rest-to-rest time, the default final-time cap and the LP's memory cap.

The grid LP of :mod:`shapedesign.command._lp` is dense (the deflection rows are ``N x N``), so a
search that doubles the grid until something is feasible must know when to stop. Three
bounds, each from a plain argument on the plant's payload (its last output ``y``):

* **Rigid body.** With a velocity input (``y' -> h u``) ``t_f >= |d| / (h u_max)``. If ``y``
  has a rigid-body mode, ``y'' -> g u`` on average (``g`` the
  coefficient of ``1 / s^2`` in the transfer function, ``1 / (m1 + m2)`` for the floating
  oscillator, 1 for a crane driven by trolley acceleration). The centre of mass moves the
  distance ``d`` from rest to rest with ``|u| <= u_max``, so ``t_f >= 2 sqrt(|d| / (g u_max))``
  (the rigid-body bang-bang time), and with ``integral |u| dt <= F`` the peak velocity is at most
  ``g F / 2`` (half the impulse accelerates, half stops), so ``t_f >= 2 |d| / (g F)``.
* **Deflection.** When the payload is driven only through the flexible element
  (``C_y B = C_y A B = 0`` and ``[C_y A^2, C_y A B]`` proportional to the deflection's
  ``[C_d, D_d]``: undamped two-mass, crane, spring-mass), ``y'' = kappa * deflection``
  (``kappa = -k / m2`` for the floating oscillator, ``-g / L`` for the crane). A deflection bound
  ``D`` then caps the payload's acceleration at ``|kappa| D``, and a rest-to-rest move of ``d``
  takes at least ``2 sqrt(|d| / (|kappa| D))``: the spring must pull the payload the whole way.

The bounds are necessary conditions on the continuous-time problem; the grid LP only enforces
the deflection bound at the samples, so a search started from them keeps a margin
(:data:`SEARCH_MARGIN`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..plants import Plant

__all__ = [
    "TimeBounds",
    "time_bounds",
    "default_cap",
    "lp_bytes",
    "memory_samples",
    "CAP_RIGID_MULTIPLE",
    "CAP_PERIODS",
    "LP_MEMORY_BYTES",
    "SEARCH_MARGIN",
    "search_plan",
    "SampleCapError",
    "sample_cap_message",
]

#: The default final-time cap is this multiple of the rigid-body lower bound ...
CAP_RIGID_MULTIPLE = 4.0
#: ... plus this many periods of the slowest mode.
CAP_PERIODS = 10.0
#: Largest dense constraint matrix of one grid LP, bytes (float64): about 1,020 samples with
#: a deflection bound, 720 with a fuel bound. The search solves a dozen or more LPs, and one
#: deflection-bounded LP near its feasibility limit at 750 samples already takes HiGHS seconds
#: (growing about as N^3), so the budget bounds the time as well as the memory.
LP_MEMORY_BYTES = 16 * 2**20
#: The search for the shortest grid starts at this fraction of the continuous lower bound.
SEARCH_MARGIN = 0.9


@dataclass(frozen=True)
class TimeBounds:
    """Necessary lower bounds on the final time (seconds; 0 where a bound does not apply).

    Attributes
    ----------
    rigid : float
        Rigid-body bang-bang time ``2 sqrt(|d| / (g u_max))``.
    fuel : float
        ``2 |d| / (g F)`` under a fuel bound ``F``.
    deflection : float
        ``2 sqrt(|d| / (|kappa| D))`` under a deflection bound ``D``.
    rigid_gain : float
        ``g`` (0 without a rigid-body mode).
    payload_gain : float
        ``|kappa|`` (0 when the payload is not driven through the deflection alone).
    """

    rigid: float = 0.0
    fuel: float = 0.0
    deflection: float = 0.0
    rigid_gain: float = 0.0
    payload_gain: float = 0.0

    @property
    def lower(self) -> float:
        """The largest of the bounds, seconds."""
        return max(self.rigid, self.fuel, self.deflection)


def _rigid_gains(plant: Plant, c_y: np.ndarray) -> tuple[float, float]:
    """``(h, g)``: coefficients of ``1 / s`` and ``1 / s^2`` in ``C_y (sI - A)^-1 B`` (0 when
    the payload has no such integrator).

    ``s^k G(s)`` tends to the coefficient as ``s -> 0``; evaluated at two small ``s`` a decade
    apart it stays put when the payload has ``k`` integrators, and falls tenfold or more
    otherwise. A Richardson step removes the ``O(s^2)`` error of the evaluation.
    """
    w = 2 * np.pi * min(f for f, _ in plant.modes)
    eye = np.eye(plant.n_states)

    def g_of(s):
        return float(np.real(c_y @ np.linalg.solve(s * eye - plant.A, plant.B[:, 0])))

    s1, s2 = 1e-3 * w, 1e-4 * w
    g1, g2 = g_of(s1), g_of(s2)
    out = []
    for k in (1, 2):
        a, b = s1**k * g1, s2**k * g2
        out.append(b + (b - a) / 99 if b > 0 and b > 0.5 * a and b < 2 * a else 0.0)
    return out[0], out[1]


def _payload_gain(plant: Plant, c_y: np.ndarray) -> float:
    """``|kappa|`` with ``y'' = kappa * deflection`` exactly, or 0 when that does not hold."""
    a, b = plant.A, plant.B[:, 0]
    c_d, d_d = plant.deflection_C[0], float(plant.deflection_D[0, 0])
    scale = np.abs(a).max() ** 2 + 1.0
    if abs(c_y @ b) > 1e-12 * scale:
        return 0.0
    accel = np.append(c_y @ a @ a, c_y @ a @ b)  # y'' = accel @ [x, u]
    defl = np.append(c_d, d_d)
    kappa = float(accel @ defl / (defl @ defl))
    if kappa == 0 or np.abs(accel - kappa * defl).max() > 1e-9 * np.abs(accel).max():
        return 0.0
    return abs(kappa)


def time_bounds(plant: Plant, distance, u_max, deflection_bound=None, fuel_bound=None):
    """Lower bounds on the rest-to-rest time of ``plant`` (see the module docstring).

    Parameters
    ----------
    plant : Plant
        Single input; the payload is the last output.
    distance : float
        Move length (the plant's unit).
    u_max : float
        ``|u| <= u_max``.
    deflection_bound, fuel_bound : float, optional

    Returns
    -------
    TimeBounds
    """
    d = abs(float(distance))
    c_y = plant.C[-1]
    h, g = _rigid_gains(plant, c_y)
    kappa = _payload_gain(plant, c_y)
    rigid = 2 * np.sqrt(d / (g * u_max)) if g > 0 else (d / (h * u_max) if h > 0 else 0.0)
    fuel = 2 * d / (g * fuel_bound) if g > 0 and fuel_bound is not None else 0.0
    defl = 0.0
    if kappa > 0 and deflection_bound is not None:
        defl = 2 * np.sqrt(d / (kappa * deflection_bound))
    return TimeBounds(float(rigid), float(fuel), float(defl), g, kappa)


def default_cap(plant: Plant, bounds: TimeBounds) -> tuple[float, str]:
    """Final-time cap when none is given: ``CAP_RIGID_MULTIPLE`` times the actuator's own
    lower bound (rigid body, fuel) plus ``CAP_PERIODS`` periods of the slowest mode.

    A deflection bound is not in the cap: its lower bound is checked against it, so a bound
    that no move within the cap can meet is reported at once.

    Returns
    -------
    cap : float
        Seconds.
    how : str
        The formula with its numbers, for messages.
    """
    slowest = 1.0 / min(f for f, _ in plant.modes)
    base = max(bounds.rigid, bounds.fuel)
    cap = CAP_RIGID_MULTIPLE * base + CAP_PERIODS * slowest
    which = "fuel-limited" if bounds.fuel > bounds.rigid else "rigid-body"
    how = (
        f"{CAP_RIGID_MULTIPLE:g} x the {which} lower bound {base:.4g} s + "
        f"{CAP_PERIODS:g} periods of the slowest mode ({slowest:.4g} s)"
    )
    return float(cap), how


def lp_bytes(n_samples: int, rank: int, deflection: bool, fuel: bool) -> int:
    """Bytes of the dense constraint matrices of the grid LP on ``n_samples`` samples."""
    n = int(n_samples)
    n_var = 2 * n if fuel else n
    rows = rank + (2 * n + 1 if deflection else 0) + (2 * n + 1 if fuel else 0)
    return 8 * rows * n_var


def memory_samples(rank: int, deflection: bool, fuel: bool, budget: int = LP_MEMORY_BYTES):
    """Largest sample count whose LP stays within ``budget`` bytes."""
    lo, hi = 1, 1
    while lp_bytes(hi, rank, deflection, fuel) <= budget:
        lo, hi = hi, 2 * hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if lp_bytes(mid, rank, deflection, fuel) <= budget:
            lo = mid
        else:
            hi = mid
    return lo


def search_plan(
    plant, d, u_max, deflection_bound, fuel_bound, dt, n_min, max_final_time, max_samples
):
    """``(n_start, n_max, limit, by_samples)`` of the grid search, or the message of an
    infeasibility the lower bounds of :mod:`shapedesign.command._bounds` prove before any LP.

    ``limit`` says which cap ``n_max`` comes from (final time, ``max_samples`` or memory);
    ``by_samples`` is true when it is a sample cap, shorter than the final-time cap.

    Raises
    ------
    SampleCapError
        When the move's lower bound needs more samples than ``max_samples`` or the memory cap
        allow while the final-time cap is longer: the sample grid, not the plant, is the limit.
    """
    bounds = time_bounds(plant, d, u_max, deflection_bound, fuel_bound)
    if max_final_time is None:
        cap, how = default_cap(plant, bounds)
        cap_text = f"the default cap {cap:.4g} s ({how}; give max_final_time to search longer)"
    else:
        cap, cap_text = max_final_time, f"max_final_time {max_final_time:.6g} s"
    if bounds.deflection > cap:
        return (
            f"no command can meet deflection_bound {deflection_bound:.6g} within {cap_text}: "
            f"the payload is driven only through the deflection (payload acceleration = "
            f"{bounds.payload_gain:.6g} x deflection), so it accelerates at most at "
            f"{bounds.payload_gain * deflection_bound:.6g} and a rest-to-rest move of {abs(d):g} "
            f"takes at least 2 sqrt(distance / acceleration) = {bounds.deflection:.6g} s"
        )
    if bounds.lower > cap:
        what = "fuel_bound" if bounds.fuel > bounds.rigid else "u_max"
        return (
            f"no command can meet the limits within {cap_text}: with {what} the plant as a rigid "
            f"body needs at least {bounds.lower:.6g} s"
        )
    n_cap = int(np.floor(cap / dt + 1e-9))
    n_mem = memory_samples(n_min, deflection_bound is not None, fuel_bound is not None)
    limits = [
        (n_cap, cap_text),
        (int(max_samples), f"max_samples {int(max_samples)}"),
        (n_mem, f"the memory cap ({LP_MEMORY_BYTES // 2**20} MiB of dense LP matrix)"),
    ]
    n_max, limit = min(limits, key=lambda item: item[0])
    n_start = max(n_min, int(np.floor(SEARCH_MARGIN * bounds.lower / dt)))
    if n_max < n_start:
        if n_max == n_cap:
            return (
                f"no command meets the limits within {n_max * dt:.6g} s ({n_max} samples of "
                f"{dt:.6g} s; {limit}): a move takes at least {bounds.lower:.6g} s"
            )
        # Not a proof of infeasibility: the samples run out before the final time the move
        # needs, while a longer command within the final-time cap may exist.
        raise SampleCapError(
            sample_cap_message(dt, n_max, limit, f"a move takes at least {bounds.lower:.6g} s")
        )
    return n_start, n_max, limit, n_max < n_cap


class SampleCapError(ValueError):
    """The grid's sample cap (``max_samples`` or the LP memory cap), not the final-time cap,
    stops the search: a question of ``sample_time``, not an infeasible move."""


def sample_cap_message(dt: float, n_max: int, limit: str, why: str) -> str:
    """What stopped the search and what to change: ``sample_time ... is too fine ...``."""
    more = " or a larger max_samples" if limit.startswith("max_samples") else ""
    return (
        f"sample_time {dt:.6g} s is too fine for the sample cap: {why}, beyond the {n_max} "
        f"samples ({n_max * dt:.6g} s) that {limit} allows; give a larger sample_time (the "
        f"grid LP's time step; the switch times are refined off the grid afterwards){more}"
    )
