"""The outcome of a design: a status, the shaper, its verification and the work it took."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..shaper import Shaper
from ..solvers.status import Status

__all__ = ["DesignStatus", "DesignResult"]


#: The status of a design: :class:`shapedesign.solvers.Status`, shared with command results.
DesignStatus = Status


@dataclass(frozen=True)
class DesignResult:
    """What :func:`shapedesign.design` returns; never ``None``, never a solver exception.

    Attributes
    ----------
    status : DesignStatus
    shaper : Shaper or None
        The designed shaper; for an infeasible spec the best shaper within its limits when one
        exists (it fails verification), else ``None``.
    verification : VerificationReport or None
        The verifier's report on ``shaper`` against the spec (always attached with a shaper).
    solve_time : float
        Wall-clock seconds of the whole design (search, polish, verification).
    backend : str
        Name of the cone-program backend.
    message : str
        Human-readable summary; for an infeasible spec it says what was achievable.
    objective_value : float
        Duration (s) for ``min-duration``; worst vibration (or its ratio to the tolerance)
        for ``min-vibration``; the weighted mean square vibration for
        ``min-weighted-vibration``.
    above_limit : Shaper or None
        For a ``not-found`` impulse-count search: the shortest verified shaper it found with
        more impulses than ``max_impulses`` (the count just above the limit first), else
        ``None``.
    shapers : tuple of Shaper
        One shaper per input: for a multi-input spec (``inputs > 1``, Pao 1999) all of them,
        designed together, ``shaper`` being the first; for a single input ``(shaper,)``
        (empty without a shaper).
    statistics : dict
        ``grid_steps`` (N), ``time_step`` (s), ``solves``, ``iterations``, ``solver_time`` (s),
        ``polish_rounds``, ``polish_iterations``, ``polished`` and ``exchange_points``; for a
        time-optimal polish from the coarse grid, ``certified_steps``: the design-grid length
        (in ``resolution.time_step`` or its default) proven infeasible, so no shaper on that
        grid is more than a step shorter; ``per_impulse`` when the amplitude bounds were
        enforced on each polished impulse instead of each grid slot (:mod:`.runs`).
    """

    status: DesignStatus
    shaper: Shaper | None
    verification: object | None
    solve_time: float
    backend: str
    message: str = ""
    objective_value: float = float("nan")
    statistics: dict = field(default_factory=dict)
    shapers: tuple = ()
    above_limit: Shaper | None = None

    def __post_init__(self):
        if not self.shapers and self.shaper is not None:
            object.__setattr__(self, "shapers", (self.shaper,))
        object.__setattr__(self, "shapers", tuple(self.shapers))

    @property
    def success(self) -> bool:
        """True when the design is optimal and verified."""
        return self.status is DesignStatus.OPTIMAL

    @property
    def duration(self) -> float:
        """Duration in seconds: of the shaper, or the longest input's (``nan`` without one)."""
        if not self.shapers:
            return float("nan")
        return max(s.duration for s in self.shapers)

    def to_dict(self) -> dict:
        """The JSON form of a design result (design.md §3; ``solve --json`` writes it).

        Keys: ``status``, ``success``, ``message``, ``shaper`` ({amplitudes, times} or
        ``None``), ``shapers`` (one per input; ``[shaper]`` for a single input), ``duration``
        (s, the longest input's, or ``None``), ``objective_value``, ``verification`` ({passed,
        worst_vibration, checks, ...} without the shapers, or ``None``), ``solve_time`` (s),
        ``backend`` and ``statistics``; ``above_limit`` ({amplitudes, times}) when there is one.
        """
        ver = None if self.verification is None else self.verification.to_dict()
        if ver is not None:
            ver.pop("shaper", None)  # the result's own "shaper" entry holds it
            ver.pop("shapers", None)  # ... and its "shapers" entry (multi-input)
        out = {
            "status": self.status.value,
            "success": self.success,
            "message": self.message,
            "shaper": None if self.shaper is None else self.shaper.to_dict(),
            "shapers": [s.to_dict() for s in self.shapers],
            "duration": None if self.shaper is None else self.duration,
            "objective_value": float(self.objective_value),
            "verification": ver,
            "solve_time": float(self.solve_time),
            "backend": self.backend,
            "statistics": dict(self.statistics),
        }
        if self.above_limit is not None:
            out["above_limit"] = self.above_limit.to_dict()
        return out
