"""The designer's resource model: what a spec will cost, checked before any work.

From the spec alone it estimates the largest design grid the search may solve (slots of the
design time step up to ``max_duration``, or up to the search cap of 40 longest periods), the
non-zeros and bytes of each stage that grows with it, and the impulse count of a convolved
design. Over the memory budget, :func:`check` raises :class:`ResourceError` (a ``ValueError``:
the CLI exits 2) with the numbers and what to change, before anything is allocated.

Stages and their models (bytes; ``n`` grid slots, ``K`` band points, ``m`` equality rows):

* ``kernels`` -- column generation (non-negative amplitudes, no binding partial sums) prices
  the slots in blocks of :data:`~shapedesign.design.columns.BLOCK`: a few vectors over the
  grid, ``48 n``, and the kernels of one block, ``32 (K + m) BLOCK``; the restricted masters
  it solves hold a few hundred slots.
* ``grid program`` -- any other program is solved whole: the dense kernel block appears in
  the program, in Clarabel's stacked matrix and in its factorisation, about ``160 K n``; a
  weighted objective adds its spectrum kernels, ``32 (2 W) n`` for ``W`` spectrum lines.
  A fixed-duration objective's grid is also limited to :data:`MAX_WHOLE_SLOTS` slots (a
  bound on solve time).
* ``convolution`` -- ``multimode: convolved`` multiplies impulse counts: at least ``2^M`` for
  ``M`` modes, each verified on the dense grid.

The budget is :data:`DEFAULT_MEMORY_LIMIT_MB` unless the problem's ``resources.memory_limit``
(or the CLI's ``--memory-limit``) says otherwise. Everything else the designer allocates is
bounded by construction: the verifier evaluates kernels in blocks, and the polish stops at
:data:`MAX_POLISH_IMPULSES`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .columns import BLOCK
from .formulation import base_time_step, partial_sum_sides, requirements

__all__ = [
    "DEFAULT_MEMORY_LIMIT_MB",
    "MAX_POLISH_IMPULSES",
    "MAX_IMPULSES",
    "MAX_WHOLE_SLOTS",
    "CAP_PERIODS",
    "ResourceError",
    "Stage",
    "ResourceEstimate",
    "estimate",
    "check",
    "budget_bytes",
    "check_count",
    "slot_limit",
]

#: Default memory budget of one design, MB: fits a 2-core, 8 GB machine with room for the
#: operating system and a second job.
DEFAULT_MEMORY_LIMIT_MB = 3072
#: Largest impulse count the continuous polish is built for (its CasADi graph grows with the
#: square of the count); above it the grid shaper is finished without the polish.
MAX_POLISH_IMPULSES = 48
#: Largest impulse count of a designed (convolved) shaper.
MAX_IMPULSES = 100_000
#: Largest fixed-duration grid solved whole (programs that column generation does not apply
#: to: signed amplitudes, binding partial sums, a weighted objective): a bound on solve time.
MAX_WHOLE_SLOTS = 60_000
#: Without ``max_duration`` the time-optimal search gives up beyond this many longest periods.
CAP_PERIODS = 40.0

_MB = 1024.0 * 1024.0


class ResourceError(ValueError):
    """A spec whose design would exceed the resource budget (message: numbers, what to change)."""


@dataclass(frozen=True)
class Stage:
    """One stage of a design: its size and its estimated peak memory."""

    name: str
    bytes: float
    detail: str

    def __str__(self) -> str:
        return f"{self.name}: {self.detail}, about {self.bytes / _MB:,.0f} MB"


@dataclass(frozen=True)
class ResourceEstimate:
    """What a spec's design costs at most (see the module notes for the models)."""

    time_step: float
    grid_slots: int
    band_points: int
    stages: tuple
    budget: float
    advice: tuple = ()

    @property
    def peak(self) -> float:
        """Largest stage, bytes."""
        return max((s.bytes for s in self.stages), default=0.0)

    @property
    def within_budget(self) -> bool:
        return self.peak <= self.budget

    def summary(self) -> str:
        parts = "; ".join(str(s) for s in self.stages)
        return f"{parts} (budget {self.budget / _MB:,.0f} MB)"


def budget_bytes(spec) -> float:
    """The memory budget of ``spec``'s design, bytes.

    Parameters
    ----------
    spec : ShaperSpec
        The problem (its ``resources.memory_limit``, MB, if set).
    """
    resources = getattr(spec, "resources", None)
    limit = getattr(resources, "memory_limit", None)
    return float(limit if limit is not None else DEFAULT_MEMORY_LIMIT_MB) * _MB


def _longest(spec) -> tuple[float, str]:
    if spec.max_duration is not None:
        return float(spec.max_duration), f"max_duration {spec.max_duration:g} s"
    cap = CAP_PERIODS / spec.lowest_frequency
    return cap, f"the search cap of {CAP_PERIODS:g} periods of {spec.lowest_frequency:g} Hz"


def _step_text(spec, dt) -> tuple[str, str]:
    """How ``dt`` was chosen and which field changes it."""
    if spec.sample_time is not None:
        return f"sample_time {dt:g} s", "sample_time"
    if spec.resolution.time_step is not None:
        return f"resolution.time_step {dt:g} s", "resolution.time_step"
    return (
        f"time step {dt:.3g} s (1/200 of the period of the highest frequency, "
        f"{spec.highest_frequency:g} Hz)",
        "resolution.time_step",
    )


def estimate(spec) -> ResourceEstimate:
    """The resource estimate of ``spec``'s design (nothing is built).

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    """
    req = requirements(spec)
    dt = base_time_step(spec)
    longest, why = _longest(spec)
    if spec.objective != "min-duration":
        longest, why = float(spec.max_duration), f"max_duration {spec.max_duration:g} s"
    n = int(math.floor(longest / dt + 1e-9)) + 1
    k = int(req.frequency.size)
    m_eq = 1 + sum(2 * (nd + 1) for _, _, nd in req.zero_modes)
    step, field = _step_text(spec, dt)
    grid = f"{n:,} slots ({step} over {why}), {k} band points"
    stages = []
    if spec.amplitudes.min > 0:
        # Every slot carries at least amplitudes.min and they sum to 1 (see slot_limit).
        n = min(n, slot_limit(spec))
    columns = spec.objective != "min-weighted-vibration" and req.positive
    columns = columns and partial_sum_sides(req) == (False, False)
    if columns:
        nnz = (2 * k + m_eq) * n
        size = 8.0 * 6 * n + 8.0 * 4 * (k + m_eq) * min(n, BLOCK)
        stages.append(Stage("kernels", size, f"{grid}, {nnz:,} kernel numbers priced in blocks"))
    else:
        nnz = (3 * k + m_eq) * n + 4 * n
        size = 160.0 * k * n + 16.0 * m_eq * n + 64.0 * n
        detail = f"{grid}, {nnz:,} non-zeros"
        if req.weights is not None:
            w = int(req.weights.size)
            size += 32.0 * 2 * w * n
            detail += f" + {2 * w * n:,} spectrum-kernel numbers ({w} lines)"
        stages.append(Stage("grid program", size, detail))
    advice = [f"a longer {field}" if field == "sample_time" else f"a coarser {field}"]
    if spec.max_duration is None:
        advice.append("a max_duration")
    if spec.multimode == "convolved" and len(spec.modes) > 1:
        count = 2.0 ** len(spec.modes)
        stages.append(
            Stage(
                "convolution",
                count * 64.0,
                f"{len(spec.modes)} convolved modes, at least 2^{len(spec.modes)} = "
                f"{count:,.0f} impulses (limit {MAX_IMPULSES:,})",
            )
        )
        advice.append("multimode: concurrent")
    return ResourceEstimate(dt, n, k, tuple(stages), budget_bytes(spec), tuple(advice))


def check(spec) -> ResourceEstimate:
    """:func:`estimate`, raising :class:`ResourceError` when the design would not fit.

    Parameters
    ----------
    spec : ShaperSpec
        The problem.

    Raises
    ------
    ResourceError
        When a stage exceeds the memory budget or a convolved design would exceed
        :data:`MAX_IMPULSES` impulses; the message gives every stage's numbers, the budget
        and the fields to change.
    """
    est = estimate(spec)
    convolution = [s for s in est.stages if s.name == "convolution"]
    too_many = bool(convolution) and convolution[0].bytes / 64.0 > MAX_IMPULSES
    whole = [s for s in est.stages if s.name == "grid program"]
    # A fixed-duration objective solves that grid length whole; the time-optimal search
    # reaches its cap only for specs infeasible below it, and is bounded by memory.
    fixed = spec.objective != "min-duration"
    too_long = fixed and bool(whole) and est.grid_slots > MAX_WHOLE_SLOTS
    if est.within_budget and not too_many and not too_long:
        return est
    worst = max(est.stages, key=lambda s: s.bytes)
    if too_many:
        worst = convolution[0]
    elif too_long and est.within_budget:
        worst = whole[0]
        est = replace(
            est,
            stages=est.stages
            + (Stage("time", 0.0, f"{est.grid_slots:,} slots > {MAX_WHOLE_SLOTS:,} solved whole"),),
            advice=est.advice + ("fewer high spectrum lines",) if spec.spectrum else est.advice,
        )
    field = "sample_time" if spec.sample_time is not None else "resolution.time_step"
    if worst.name == "convolution":
        field = "multimode"
    advice = list(est.advice)
    if not est.within_budget or too_many:
        advice.append("a larger resources.memory_limit (--memory-limit)")
    raise ResourceError(
        f"field {field}: the design would exceed its resources -- {est.summary()}; to fit, "
        "use " + ", or ".join(advice)
    )


def slot_limit(spec) -> int:
    """Most grid slots a feasible grid can have: ``1 / amplitudes.min`` when that is > 0.

    On a grid every slot is an impulse within the amplitude bounds, and the amplitudes sum to
    one, so with ``amplitudes.min > 0`` no grid longer than ``floor(1 / min)`` slots is
    feasible: the search stops there instead of growing to its cap.

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    """
    a_min = float(spec.amplitudes.min)
    if a_min <= 0:
        return 2**62
    return max(1, int(math.floor(1.0 / a_min + 1e-9)))


def check_count(count, limit, what: str, advice: str) -> int:
    """``count`` as an int, or :class:`ResourceError` naming ``what`` when over ``limit``.

    Parameters
    ----------
    count : float
        The size to check (an infinite or NaN count is over any limit).
    limit : int
        The largest count allowed.
    what : str
        What is counted, for the message.
    advice : str
        What to change, for the message.
    """
    if not math.isfinite(count) or count > limit:
        raise ResourceError(f"{what}: {count:,.0f} exceeds the limit of {limit:,}; {advice}")
    return int(count)
