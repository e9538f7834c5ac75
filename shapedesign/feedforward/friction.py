"""Feedforward with Coulomb-friction compensation (seed §9.3.2, Fig. 9.30-9.38).

Plant (seed Fig. 9.30): a base of mass ``m_A`` sliding with Coulomb friction carries a flexible
appendage, a mass ``m_B`` on a spring ``k`` and damper ``c``. Proportional feedback on the base
position ``u = K (r - x_A)`` plus, optionally, the inverse-dynamics feedforward of Fig. 9.31
computed from a model (hats):

    u_ff = m_A^ r'' + m_B^ x_B^'' + F_c^ sign(r'),

where ``x_B^`` is the model appendage driven by the desired base motion ``r`` (so
``m_B^ x_B^'' = k^ (r - x_B^) + c^ (r' - x_B^')``). With a perfect model this is the exact
inverse for the base: it tracks ``r`` and friction never sticks it.

Friction model: **event-based stick-slip** (no regularisation). While sliding the friction is
``-F_c sign(v_A)``; when ``v_A`` reaches zero the base sticks if the net non-friction force
``|F_net| <= F_s`` (static limit ``F_s = static_ratio F_c``) and stays exactly at rest, the
static friction balancing ``F_net``, until ``|F_net|`` reaches ``F_s``; then it breaks away in
the direction of ``F_net``. Each phase is integrated with a smooth right-hand side and its end
located as an event (``scipy.integrate.solve_ivp``), and the feedforward's ``sign(r')`` jumps are
phase boundaries too. Why not a regularised ``tanh(v / v_eps)`` model: it cannot hold the base at
rest (it creeps at ``v ~ v_eps F_net / F_c``), it makes the equations stiff as ``v_eps -> 0``, and
the stick intervals — the seed's "the system does not move" at ``K = 1`` — would be approximate.
Here the velocity during stick is exactly 0.0.

Normal force: the seed gives only "coefficient of friction 0.3". Read as ``F_c = mu m_A g``
(``2.94`` N), ``K = 1`` with a 0-2 cosine path can never exceed it (max effort 2), which is the
seed's Fig. 9.32 observation, and the efforts stay inside the axes of Fig. 9.34 (+-6) and
Fig. 9.36 (-4 to 6); counting mass B's weight as well (4.41 N) would leave both. The
``normal_force`` parameter overrides the choice.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import solve_ivp

from ..core import validation
from .trajectory import Trajectory

__all__ = ["FrictionSystem", "FrictionResponse", "simulate_friction_system"]

STANDARD_GRAVITY = 9.81
_PHASE = {0: "stick", 1: "slip+", -1: "slip-"}


@dataclass(frozen=True)
class FrictionSystem:
    """Base with Coulomb friction carrying a flexible appendage, under P control.

    Parameters
    ----------
    base_mass : float
        ``m_A > 0`` (mass A).
    appendage_mass : float
        ``m_B > 0`` (mass B).
    stiffness, damping : float
        Appendage spring ``k > 0`` and damper ``c >= 0``.
    friction_coefficient : float
        ``mu >= 0``; the Coulomb force is ``mu * normal_force``.
    gain : float
        Proportional gain ``K >= 0`` on the base position.
    normal_force : float, optional
        Defaults to ``base_mass * gravity`` (see the module notes).
    static_ratio : float
        Static over kinetic friction, ``>= 1`` (1: plain Coulomb).
    gravity : float
        m/s^2.

    Notes
    -----
    Defaults are the seed's baseline (mass A 1, mass B 0.5, spring 15, damping 0.3,
    friction 0.3).
    """

    base_mass: float = 1.0
    appendage_mass: float = 0.5
    stiffness: float = 15.0
    damping: float = 0.3
    friction_coefficient: float = 0.3
    gain: float = 1.0
    normal_force: float | None = None
    static_ratio: float = 1.0
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self):
        for name in ("base_mass", "appendage_mass", "stiffness", "gravity"):
            object.__setattr__(self, name, validation.positive(name, getattr(self, name)))
        for name in ("damping", "friction_coefficient", "gain"):
            object.__setattr__(self, name, validation.nonnegative(name, getattr(self, name)))
        if self.normal_force is not None:
            object.__setattr__(
                self, "normal_force", validation.nonnegative("normal_force", self.normal_force)
            )
        object.__setattr__(
            self, "static_ratio", validation.real("static_ratio", self.static_ratio, minimum=1.0)
        )

    @property
    def coulomb_force(self) -> float:
        """Kinetic friction level ``F_c`` (force)."""
        n = self.base_mass * self.gravity if self.normal_force is None else self.normal_force
        return self.friction_coefficient * n

    @property
    def static_force(self) -> float:
        """Breakaway limit ``F_s = static_ratio F_c``."""
        return self.static_ratio * self.coulomb_force

    @property
    def appendage_frequency(self) -> float:
        """Natural frequency of the appendage on a fixed base, Hz."""
        return float(np.sqrt(self.stiffness / self.appendage_mass) / (2.0 * np.pi))

    def with_model_error(self, error: float) -> FrictionSystem:
        """The same system with every physical parameter scaled by ``1 + error``.

        Masses, stiffness, damping, friction coefficient (and an explicit normal force) are
        scaled; the gain is the controller's and is kept. Used as a wrong model (seed Fig. 9.37).

        Parameters
        ----------
        error : float
            Relative model error (``> -1``).
        """
        e = validation.real("error", error, minimum=-1.0, strict=True)
        s = 1.0 + e
        return replace(
            self,
            base_mass=self.base_mass * s,
            appendage_mass=self.appendage_mass * s,
            stiffness=self.stiffness * s,
            damping=self.damping * s,
            friction_coefficient=self.friction_coefficient * s,
            normal_force=None if self.normal_force is None else self.normal_force * s,
        )


@dataclass(frozen=True)
class FrictionResponse:
    """Simulation of :class:`FrictionSystem`; arrays have shape (n,) on ``time``.

    Attributes
    ----------
    time, desired : ndarray
        Seconds; the desired base path ``r``.
    base_position, base_velocity, appendage_position : ndarray
        ``x_A``, ``v_A`` (exactly 0 while stuck), ``x_B``.
    effort, feedforward_effort : ndarray
        Applied force ``u`` and its feedforward part.
    net_force : ndarray
        Force on the base other than friction, ``u - k (x_A - x_B) - c (v_A - v_B)``.
    friction_force : ndarray
        Friction on the base (kinetic ``-F_c sign v_A`` or the static reaction ``-F_net``).
    stuck : ndarray of bool
        True during stick phases.
    events : list of (float, str)
        Phase changes: ``"stick"``, ``"slip+"``, ``"slip-"`` with their times.
    status : str
        ``"ok"`` or ``"event-limit"`` (too many phase changes: the run stopped early).
    """

    time: np.ndarray
    desired: np.ndarray
    base_position: np.ndarray
    base_velocity: np.ndarray
    appendage_position: np.ndarray
    effort: np.ndarray
    feedforward_effort: np.ndarray
    net_force: np.ndarray
    friction_force: np.ndarray
    stuck: np.ndarray
    static_force: float
    events: list = field(default_factory=list)
    status: str = "ok"

    @property
    def success(self) -> bool:
        return self.status == "ok"

    @property
    def base_error(self) -> np.ndarray:
        return self.desired - self.base_position

    @property
    def appendage_error(self) -> np.ndarray:
        return self.desired - self.appendage_position

    @property
    def base_rms_error(self) -> float:
        return float(np.sqrt(np.mean(self.base_error**2)))

    @property
    def appendage_rms_error(self) -> float:
        return float(np.sqrt(np.mean(self.appendage_error**2)))

    @property
    def base_max_error(self) -> float:
        return float(np.max(np.abs(self.base_error)))

    @property
    def appendage_max_error(self) -> float:
        return float(np.max(np.abs(self.appendage_error)))

    @property
    def max_effort(self) -> float:
        return float(np.max(np.abs(self.effort)))

    @property
    def stick_fraction(self) -> float:
        """Fraction of the output samples spent stuck."""
        return float(np.mean(self.stuck))


class _Model:
    """Right-hand sides and forces for one system / model / trajectory combination."""

    def __init__(self, system, model, trajectory, feedforward):
        self.s, self.m, self.tr, self.ff = system, model, trajectory, feedforward

    def forces(self, t, x, sigma):
        """``(u, u_ff, F_net, spring)`` at time ``t`` (scalar or array) and state ``x``."""
        s, m, tr = self.s, self.m, self.tr
        r, rd, rdd = tr.position(t), tr.velocity(t), tr.acceleration(t)
        xa, va, xb, vb, mxb, mvb = x
        if self.ff:
            model_spring = m.stiffness * (r - mxb) + m.damping * (rd - mvb)
            u_ff = m.base_mass * rdd + model_spring + m.coulomb_force * sigma
        else:
            u_ff = 0.0 * r
        u = s.gain * (r - xa) + u_ff
        spring = s.stiffness * (xa - xb) + s.damping * (va - vb)
        return u, u_ff, u - spring, spring

    def rhs(self, t, x, mode, sigma):
        s, m, tr = self.s, self.m, self.tr
        _, _, f_net, spring = self.forces(t, x, sigma)
        if mode == 0:
            dxa = dva = 0.0
        else:
            dxa, dva = x[1], (f_net - s.coulomb_force * mode) / s.base_mass
        r, rd = tr.position(t), tr.velocity(t)
        model_acc = (m.stiffness * (r - x[4]) + m.damping * (rd - x[5])) / m.appendage_mass
        return [dxa, dva, x[3], spring / s.appendage_mass, x[5], model_acc]


def simulate_friction_system(
    system: FrictionSystem,
    trajectory: Trajectory,
    duration: float,
    *,
    feedforward: bool = True,
    model: FrictionSystem | None = None,
    output_step: float = 0.01,
    rtol: float = 1e-9,
    max_events: int = 5000,
) -> FrictionResponse:
    """Simulate the friction system of seed Fig. 9.31 with event-based stick-slip.

    Parameters
    ----------
    system : FrictionSystem
        True plant and gain.
    trajectory : Trajectory
        Desired base path; everything starts at rest at ``r(0)``.
    duration : float
        Seconds.
    feedforward : bool
        Add the inverse-dynamics + friction feedforward (seed Fig. 9.35) or not (Fig. 9.32).
    model : FrictionSystem, optional
        The model the feedforward is computed from (default: ``system``, a perfect model);
        e.g. ``system.with_model_error(0.1)``.
    output_step : float
        Spacing of the output grid, seconds.
    rtol : float
        Relative tolerance of the integrator (absolute tolerance is ``rtol * 1e-3``).
    max_events : int
        Cap on phase changes; beyond it the result has status ``"event-limit"``.

    Returns
    -------
    FrictionResponse
    """
    if not isinstance(system, FrictionSystem):
        raise ValueError(f"system must be a FrictionSystem, got {type(system).__name__}")
    if model is not None and not isinstance(model, FrictionSystem):
        raise ValueError(f"model must be a FrictionSystem, got {type(model).__name__}")
    if not isinstance(trajectory, Trajectory):
        raise ValueError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    duration = validation.positive("duration", duration)
    dt = validation.positive("output_step", output_step)
    rtol = validation.positive("rtol", rtol)
    max_events = validation.count("max_events", max_events, minimum=1)
    model = system if model is None else model
    plant = _Model(system, model, trajectory, bool(feedforward))
    fs, fc = system.static_force, system.coulomb_force

    r0 = float(trajectory.position(0.0))
    x = np.array([r0, 0.0, r0, 0.0, r0, 0.0])
    segments, events, status = _integrate(plant, trajectory, x, duration, rtol, max_events)
    t_out = np.arange(0.0, duration + 0.5 * dt, dt)
    t_out = t_out[t_out <= (segments[-1][1] if segments else 0.0) + 1e-12]
    X, modes, sigmas = _sample(segments, t_out)
    stuck = modes == 0
    u, u_ff, f_net, _ = plant.forces(t_out, X, sigmas)
    friction = np.where(stuck, -f_net, -fc * np.sign(modes))
    return FrictionResponse(
        time=t_out,
        desired=np.asarray(trajectory.position(t_out), dtype=float),
        base_position=X[0],
        base_velocity=X[1],
        appendage_position=X[2],
        effort=np.broadcast_to(u, t_out.shape).astype(float),
        feedforward_effort=np.broadcast_to(u_ff, t_out.shape).astype(float),
        net_force=np.broadcast_to(f_net, t_out.shape).astype(float),
        friction_force=friction,
        stuck=stuck,
        static_force=fs,
        events=events,
        status=status,
    )


def _stick_slip_events(plant, mode: int, fs: float) -> list:
    """``solve_ivp`` events that end a phase: breakaway when stuck, stopping when sliding."""
    if mode == 0:

        def hi(tt, xx, _mode, sg):
            return plant.forces(tt, xx, sg)[2] - fs

        def lo(tt, xx, _mode, sg):
            return plant.forces(tt, xx, sg)[2] + fs

        hi.terminal, hi.direction = True, 1.0
        lo.terminal, lo.direction = True, -1.0
        return [hi, lo]

    def stop(tt, xx, *_):
        return xx[1]

    stop.terminal, stop.direction = True, -float(mode)
    return [stop]


def _integrate(plant, trajectory, x, duration, rtol, max_events):
    """Integrate phase by phase: ``(segments, events, status)``.

    ``segments`` are ``(t_start, t_end, OdeSolution, mode, sigma)``; feedforward segments
    keep ``sign(r')`` constant between velocity reversals, phases end at stick-slip events.
    """
    fs = plant.s.static_force
    cuts = [0.0, *trajectory.velocity_reversals(duration), duration]
    segments = []
    events: list[tuple[float, str]] = []
    status = "ok"
    max_step = min(0.05, duration / 50.0)

    def decide(t, x, sigma):
        if x[1] != 0.0:
            return int(np.sign(x[1]))
        f_net = plant.forces(t, x, sigma)[2]
        return 0 if abs(f_net) <= fs else int(np.sign(f_net))

    mode = None
    for seg_start, seg_end in zip(cuts[:-1], cuts[1:], strict=True):
        mid = 0.5 * (seg_start + seg_end)
        sigma = float(np.sign(trajectory.velocity(mid)))
        t = seg_start
        # Also at a feedforward jump: the new force may break a stuck base free.
        mode, previous = decide(t, x, sigma), mode
        if previous is not None and mode != previous:
            events.append((float(t), _PHASE[mode]))
        while t < seg_end:
            if len(events) >= max_events:
                status = "event-limit"
                break
            sol = solve_ivp(
                plant.rhs,
                (t, seg_end),
                x,
                method="DOP853",
                args=(mode, sigma),
                events=_stick_slip_events(plant, mode, fs),
                dense_output=True,
                rtol=rtol,
                atol=rtol * 1e-3,
                max_step=max_step,
            )
            t_new = float(sol.t[-1])
            segments.append((t, t_new, sol.sol, mode, sigma))
            x = sol.y[:, -1].copy()
            t = t_new
            if sol.status != 1:  # reached seg_end
                break
            if mode == 0:
                # Broke away: slide in the direction of the net force.
                f_net = plant.forces(t, x, sigma)[2]
                mode = int(np.sign(f_net))
            else:
                x[1] = 0.0
                if seg_end - t <= 1e-9 * max(1.0, seg_end):
                    # The base stops right at a path reversal: let the next segment, with the
                    # feedforward's new sign, decide (no zero-length stick phase).
                    t = seg_end
                    break
                f_net = plant.forces(t, x, sigma)[2]
                # Within round-off of the limit counts as breaking away (no zero-length sticks).
                mode = 0 if abs(f_net) < fs * (1.0 - 1e-12) else int(np.sign(f_net))
            events.append((float(t), _PHASE[mode]))
        if status != "ok":
            break
    return segments, events, status


def _sample(segments, t_out):
    """States, phase modes and feedforward signs of the integrated segments at ``t_out``."""
    X = np.zeros((6, t_out.size))
    modes = np.zeros(t_out.size, dtype=int)
    sigmas = np.zeros(t_out.size)
    for i, (ta, tb, sol, mode_i, sg) in enumerate(segments):
        last = i == len(segments) - 1
        sel = (t_out >= ta) & ((t_out < tb) | (last & (t_out <= tb + 1e-12)))
        if not np.any(sel) or tb <= ta:
            continue
        X[:, sel] = sol(np.clip(t_out[sel], ta, tb))
        modes[sel] = mode_i
        sigmas[sel] = sg
    return X, modes, sigmas
