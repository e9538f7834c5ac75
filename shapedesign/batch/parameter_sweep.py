"""The robustness-duration tradeoff: one design per value of one problem parameter.

A sweep takes a problem and varies one requirement of its first band mode — the band width
(insensitivity), the vibration tolerance, the width of the damping range — or the shaper's
length limit (``max_duration``, solved as minimum vibration at that duration), designs each
variant (on a local Dask cluster with ``jobs > 1``, :mod:`shapedesign.batch`) and collects
duration, worst vibration and measured insensitivity. For insensitivity sweeps the closed-form
ZVD, EI, two-hump and three-hump EI shapers are placed on the same axes (Singhose, Porter,
Tuttle & Singer 1997): an optimal design is never longer than a closed-form shaper with at
least its insensitivity.

Durations of time-optimal designs are monotone in the requirement (a wider band contains the
narrower one, so its optimum is feasible for the narrower problem); :meth:`SweepResult.monotone`
checks it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core.ranges import MAX_POINTS, parse_range
from ..plotting.sweep import plot_sweep

__all__ = [
    "PARAMETERS",
    "SweepError",
    "MAX_POINTS",
    "parse_range",
    "sweep_specs",
    "run_sweep",
    "SweepResult",
    "library_points",
    "plot_sweep",
]

#: Sweepable parameters and the direction the swept quantity must move as the value grows:
#: +1 non-decreasing, -1 non-increasing.
PARAMETERS = {"insensitivity": +1, "tolerance": -1, "damping_range": +1, "max_duration": -1}


class SweepError(ValueError):
    """A sweep that cannot be set up: unknown parameter, no band mode, a value out of range."""


def _target_mode(spec, parameter: str) -> int:
    for i, mode in enumerate(spec.modes):
        if mode.has_band or (parameter == "max_duration" and not mode.zero_vibration):
            return i
    raise SweepError(
        f"sweep over {parameter} needs a mode with a tolerance band; the problem has none"
    )


def _variant(data: dict, index: int, parameter: str, value: float) -> dict:
    mode = data["modes"][index]
    if parameter == "insensitivity":
        if not 0.0 < value < 2.0:
            raise SweepError(f"insensitivity must lie in (0, 2), got {value:g}")
        f = mode["frequency"]
        f0 = mode.get("nominal_frequency") or (
            0.5 * (f["min"] + f["max"]) if isinstance(f, dict) else f
        )
        mode["frequency"] = {"min": f0 * (1.0 - value / 2.0), "max": f0 * (1.0 + value / 2.0)}
        mode["nominal_frequency"] = None
    elif parameter == "tolerance":
        mode["tolerance"] = value
    elif parameter == "damping_range":
        z = mode["damping_ratio"]
        z_lo = z["min"] if isinstance(z, dict) else z
        mode["damping_ratio"] = z_lo if value == 0 else {"min": z_lo, "max": z_lo + value}
    elif parameter == "max_duration":
        mode["tolerance"] = None
        data["objective"] = "min-vibration"
        data["max_duration"] = value
    else:
        raise SweepError(f"parameter must be one of {', '.join(PARAMETERS)}, got {parameter!r}")
    return data


def sweep_specs(spec, parameter: str, values, source=None) -> list:
    """One validated :class:`~shapedesign.spec.ShaperSpec` per value.

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    parameter : str
        A name in :data:`PARAMETERS`.
    values : array_like
        The parameter's values.
    source : str or Path, optional
        The problem file, for messages.

    Raises
    ------
    SweepError
        For an unknown parameter, a problem without a band mode or a value out of range.
    ProblemError
        Naming the field when a variant does not validate, e.g. a tolerance of 1.5.
    """
    from ..spec import parse_problem

    if parameter not in PARAMETERS:
        raise SweepError(f"parameter must be one of {', '.join(PARAMETERS)}, got {parameter!r}")
    index = _target_mode(spec, parameter)
    out = []
    for value in np.asarray(values, dtype=float):
        data = _variant(spec.model_dump(mode="json", exclude_none=True), index, parameter, value)
        data = {k: v for k, v in data.items() if v is not None}
        data["modes"] = [{k: v for k, v in m.items() if v is not None} for m in data["modes"]]
        where = f"{source or 'problem'} ({parameter} = {value:g})"
        out.append(parse_problem(data, path=where))
    return out


def library_points(spec, index: int = 0) -> list[dict]:
    """Closed-form ZVD, EI, two- and three-hump EI at the mode's nominal point.

    Each entry: ``name``, ``duration`` (s), ``insensitivity`` ``I(Vtol)`` at the mode's
    tolerance (5 % when it has none) and nominal damping ratio.

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    index : int
        The mode whose nominal point is used.
    """
    from ..library import get_shaper
    from ..sensitivity import insensitivity

    mode = spec.modes[index]
    f0, z0 = mode.nominal
    tol = mode.tolerance or 0.05
    out = []
    for name in ("zvd", "ei", "ei2", "ei3"):
        params = {} if name == "zvd" else {"tolerance": tol}
        shaper = get_shaper(name, frequency=f0, damping_ratio=z0, **params)
        ins = insensitivity(shaper, f0, z0, tol)
        out.append({"name": name, "duration": shaper.duration, "insensitivity": ins})
    return out


@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    parameter : str
    values : list of float
    points : list of dict
        Per value: ``status``, ``success``, ``passed``, ``duration`` (s), ``worst_vibration``,
        ``insensitivity`` (measured ``I(Vtol)``), ``solve_time`` (s), ``message``, ``shaper``.
    library : list of dict
        Closed-form reference points (insensitivity sweeps only).
    problem : str
    wall_time : float
        Seconds for the whole sweep.
    jobs : int
    """

    parameter: str
    values: list[float]
    points: list[dict]
    library: list[dict] = field(default_factory=list)
    problem: str = ""
    wall_time: float = 0.0
    jobs: int = 1

    @property
    def quantity(self) -> str:
        """What the sweep trades against the parameter: ``duration`` or ``worst_vibration``."""
        return "worst_vibration" if self.parameter == "max_duration" else "duration"

    @property
    def all_success(self) -> bool:
        """Every design succeeded and verified."""
        return all(p["success"] and p["passed"] for p in self.points)

    def series(self) -> tuple[np.ndarray, np.ndarray]:
        """``(values, quantity)`` of the successful points, in value order."""
        pairs = [
            (v, p[self.quantity])
            for v, p in zip(self.values, self.points, strict=True)
            if p["success"] and p[self.quantity] is not None
        ]
        pairs.sort()
        if not pairs:
            return np.empty(0), np.empty(0)
        x, y = zip(*pairs, strict=True)
        return np.array(x), np.array(y)

    def monotone(self, rtol: float = 1e-3) -> bool:
        """True when the quantity moves only in :data:`PARAMETERS`' direction (to ``rtol``).

        Parameters
        ----------
        rtol : float
            Relative slack on each step.
        """
        _, y = self.series()
        if y.size < 2:
            return True
        step = np.diff(y) * PARAMETERS[self.parameter]
        return bool(np.all(step >= -rtol * np.maximum(np.abs(y[:-1]), 1e-12)))

    def table(self):
        """A rich table of the points."""
        from rich.table import Table

        title = (
            f"Sweep of {self.parameter} ({self.problem}), {self.wall_time:.2f} s, jobs {self.jobs}"
        )
        table = Table(title=title)
        for col in (self.parameter, "status", "duration (s)", "worst V", "I(Vtol)", "solve (s)"):
            table.add_column(col, justify="left" if col == "status" else "right")

        def num(x, fmt):
            return "-" if x is None else format(x, fmt)

        for value, p in zip(self.values, self.points, strict=True):
            status = p["status"] + ("" if p["passed"] or not p["success"] else " (unverified)")
            table.add_row(
                f"{value:.4g}",
                status,
                num(p["duration"], ".6g"),
                num(p["worst_vibration"], ".4g"),
                num(p["insensitivity"], ".4f"),
                num(p["solve_time"], ".3f"),
            )
        for lib in self.library:
            table.add_row(
                f"{lib['insensitivity']:.4g}",
                f"library {lib['name']}",
                f"{lib['duration']:.6g}",
                "-",
                f"{lib['insensitivity']:.4f}",
                "-",
            )
        return table

    def to_dict(self) -> dict:
        """Plain data for JSON."""
        return {
            "problem": self.problem,
            "parameter": self.parameter,
            "quantity": self.quantity,
            "monotone": self.monotone(),
            "wall_time": self.wall_time,
            "jobs": self.jobs,
            "points": [
                {"value": float(v), **p} for v, p in zip(self.values, self.points, strict=True)
            ],
            "library": self.library,
        }


def run_sweep(spec, parameter: str, values, jobs: int = 1, console=None, source=None, client=None):
    """Design the problem once per value of ``parameter``.

    Parameters
    ----------
    spec : ShaperSpec
    parameter : {"insensitivity", "tolerance", "damping_range", "max_duration"}
        ``insensitivity``: the first band mode's band becomes ``f0 (1 -+ I/2)`` around its
        nominal frequency; ``tolerance``: its ``Vtol``; ``damping_range``: its damping range
        becomes ``[z_low, z_low + value]``; ``max_duration`` (s): minimum worst vibration over
        its box within that duration.
    values : array_like, shape (n,)
    jobs : int
        1 designs in this process; ``n > 1`` on a local Dask cluster of ``n`` worker processes
        (:func:`shapedesign.batch.run`, needs the ``[batch]`` extra).
    console : rich.console.Console, optional
        Where the progress bar goes; ``None`` shows none.
    source : str or path, optional
        Problem file name, for messages.
    client : distributed.Client or str, optional
        Run on this Dask cluster (or the scheduler at this address) instead.

    Returns
    -------
    SweepResult
    """
    from . import design_rows

    if int(jobs) < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs!r}")
    values = [float(v) for v in np.asarray(values, dtype=float).ravel()]
    specs = sweep_specs(spec, parameter, values, source=source)
    index = _target_mode(spec, parameter)
    labels = [f"{source or 'problem'} ({parameter} = {v:g})" for v in values]
    start = time.perf_counter()
    rows, _, _ = design_rows(
        specs,
        client,
        workers=0 if int(jobs) == 1 else int(jobs),
        labels=labels,
        insensitivity=index,
        progress=console or False,
    )
    points = [_point(row, spec, index) for row in rows]
    library = library_points(spec, index) if parameter == "insensitivity" else []
    return SweepResult(
        parameter=parameter,
        values=values,
        points=points,
        library=library,
        problem=str(source or spec.name),
        wall_time=time.perf_counter() - start,
        jobs=int(jobs),
    )


def _point(row: dict, spec, index: int) -> dict:
    """A batch row as a sweep point (``insensitivity`` of the swept mode)."""
    point = {k: row[k] for k in ("status", "success", "passed", "duration", "worst_vibration")}
    point.update(solve_time=row["solve_time"] or 0.0, wall_time=row["wall_time"] or 0.0)
    point.update(message=row["message"] or row["error"] or "", shaper=row["shaper"])
    point["insensitivity"] = row["insensitivity"]
    return point
