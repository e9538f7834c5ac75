"""Gain schedules from a sweep table, verified at and between the scheduled points.

A sweep over a scheduling parameter (cable length, payload mass) gives one design per value;
:func:`schedule_from_table` turns the table into a :class:`~shapedesign.ShaperSchedule`, the
real-time type the scheduled filter and the generated C table read. :func:`check_schedule`
says how far it can be trusted:

- **at the entries**: the entry's shaper passes the full verifier (:func:`shapedesign.verify`,
  the dense frequency x damping check) against the spec the sweep derives at that value;
- **between the entries**: at ``between`` evenly spaced interior values of every interval, the
  *interpolated* shaper ``schedule(p)`` passes the same verifier against the spec the sweep
  derives at ``p`` — its whole band, not only the nominal mode.

Both use the sweep's spec with the constants in ``require`` replaced (the sweep file's
``schedule.require``): time-optimal entries touch their tolerance, so an interpolated shaper
exceeds the designed band slightly; designing the table for a slightly wider band than the
requirement leaves the interpolation that room.

"Between" is a sampled guarantee, not a bound for every ``p``: ``V`` is smooth in ``p`` (the
interpolated impulses and the derived band move continuously), so a dense sample bounds it up
to the variation between samples, and the check reports the worst margin so the reader sees
how close it came. An interval that fails needs a denser table there (:attr:`ScheduleCheck.
failed_intervals`); a spec with ``zero_vibration`` modes can only hold at the entries, since
interpolation does not keep an exact zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["schedule_from_table", "check_schedule", "ScheduleCheck"]


def schedule_from_table(table, parameter: str, frequency=None, interpolation: str | None = None):
    """A :class:`~shapedesign.ShaperSchedule` from the rows of a sweep table.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`shapedesign.batch.run` (or :func:`~shapedesign.batch.read_table`), one row
        per value of ``parameter``; filter a multi-parameter table to one slice first, e.g.
        ``table[table.payload_ratio == 2.0]``.
    parameter : str
        Column of the scheduling parameter.
    frequency : str, array_like or callable, optional
        The mode's frequency in Hz for phase timing: a column name, one value per row, or a
        function of the parameter.
    interpolation : {"impulse", "blend", "nearest"}, optional
        Default ``"impulse"`` when every entry has the same impulse count, else ``"blend"``.

    Raises
    ------
    ValueError
        Naming ``parameter`` (missing column, repeated values) or the rows whose design failed
        (a table with holes is no schedule).
    """
    from ..realtime import ShaperSchedule
    from ..shaper import Shaper

    if parameter not in table.columns:
        raise ValueError(f"parameter {parameter!r} is not a column of the table")
    failed = table[~table["success"].astype(bool)]
    if len(failed):
        values = ", ".join(f"{v:g}" for v in failed[parameter])
        raise ValueError(f"the designs at {parameter} = {values} failed; fix or drop them first")
    rows = table.sort_values(parameter)
    p = rows[parameter].to_numpy(dtype=float)
    if np.any(np.diff(p) == 0):
        raise ValueError(
            f"{parameter} repeats in the table: select one value of the other swept variables"
        )
    shapers = [Shaper.from_dict(s) for s in rows["shaper"]]
    if isinstance(frequency, str):
        if frequency not in table.columns:
            raise ValueError(f"frequency {frequency!r} is not a column of the table")
        frequency = rows[frequency].to_numpy(dtype=float)
    if interpolation is None:
        same = len({s.n_impulses for s in shapers}) == 1
        interpolation = "impulse" if same else "blend"
    return ShaperSchedule(p, shapers, interpolation=interpolation, frequency=frequency)


@dataclass
class ScheduleCheck:
    """Outcome of :func:`check_schedule`.

    Attributes
    ----------
    points : list of dict
        Per checked value: ``parameter``, ``where`` (``"entry"`` or ``"between"``),
        ``interval`` (index ``j`` of ``[p_j, p_j+1]``), ``passed``, ``worst_vibration`` and
        ``margin`` (the largest band tolerance minus ``worst_vibration``; negative fails).
    """

    points: list[dict]

    @property
    def passed(self) -> bool:
        """Every entry and every sampled value between entries passed."""
        return all(p["passed"] for p in self.points)

    @property
    def failed_intervals(self) -> list[int]:
        """Indices ``j`` of the intervals ``[p_j, p_j+1]`` with a failing sample."""
        return sorted({p["interval"] for p in self.points if not p["passed"]})

    def worst(self, where: str) -> dict:
        """The checked point of smallest margin among ``"entry"`` or ``"between"`` points.

        Parameters
        ----------
        where : {"entry", "between"}
            Which checked points to search.

        Returns
        -------
        dict
            One of :attr:`points`.

        Raises
        ------
        ValueError
            When no point was checked there (``"between"`` after a check with ``between=0``).
        """
        return min((p for p in self.points if p["where"] == where), key=lambda p: p["margin"])


def _spec_at(sweep, parameter: str, value: float, fixed: dict):
    from ..spec import parse_problem

    values = sweep.values_at({**fixed, parameter: value})
    return parse_problem(sweep.spec_data(values), path=f"{sweep.source} ({parameter}={value:g})")


def _requirement(sweep, require: dict):
    """The sweep with some constants replaced: the requirement checked, not the one designed."""
    import dataclasses

    unknown = sorted(set(require) - set(sweep.constants))
    if unknown:
        raise ValueError(f"require: {unknown[0]!r} is not a constant of the sweep")
    constants = {**sweep.constants, **{k: float(v) for k, v in require.items()}}
    return dataclasses.replace(sweep, constants=constants)


def check_schedule(
    schedule, sweep, parameter: str | None = None, between: int = 8, fixed=None, require=None
):
    """Verify a schedule at its entries and at ``between`` values inside every interval.

    Parameters
    ----------
    schedule : ShaperSchedule
    sweep : shapedesign.batch.sweeps.Sweep
        The sweep that produced the table: it derives the spec at any parameter value.
    parameter : str, optional
        The swept variable scheduled on; default ``sweep.schedule["parameter"]``.
    between : int
        Interior values per interval, evenly spaced (``p_j + k (p_j+1 - p_j) / (between + 1)``).
    fixed : dict, optional
        Values of the sweep's other swept variables (for a multi-parameter sweep).
    require : dict, optional
        Constants of the sweep to replace for the check (default ``sweep.schedule["require"]``):
        design the table with a margin (a band of +-8 %) and check the requirement (+-7.5 %).
        Time-optimal entries touch their tolerance, so interpolating between them can exceed
        it slightly; the margin is what the interpolation may use.

    Returns
    -------
    ScheduleCheck

    Raises
    ------
    ValueError
        Without a parameter, for ``between < 0``, or when ``fixed`` misses a swept variable.
    """
    from ..verify.single import verify

    parameter = parameter or sweep.schedule.get("parameter")
    if not parameter:
        raise ValueError("parameter: the sweep has no schedule section; name the parameter")
    if int(between) != between or between < 0:
        raise ValueError(f"between must be an integer >= 0, got {between!r}")
    fixed = dict(fixed or {})
    require = sweep.schedule.get("require", {}) if require is None else require
    sweep = _requirement(sweep, require)
    missing = [v for v in sweep.swept if v != parameter and v not in fixed]
    if missing:
        raise ValueError(f"fixed: give values of the other swept variables {missing}")
    p = schedule.parameters
    checks = [(float(v), "entry", min(j, max(p.size - 2, 0))) for j, v in enumerate(p)]
    for j in range(p.size - 1):
        inner = p[j] + (p[j + 1] - p[j]) * np.arange(1, between + 1) / (between + 1)
        checks += [(float(v), "between", j) for v in inner]
    points = []
    for value, where, interval in checks:
        spec = _spec_at(sweep, parameter, value, fixed)
        report = verify(schedule(value), spec)
        tolerance = max(m.tolerance for m in spec.modes if m.tolerance is not None)
        points.append(
            {
                "parameter": value,
                "where": where,
                "interval": interval,
                "passed": bool(report.passed),
                "worst_vibration": float(report.worst_vibration),
                "margin": float(tolerance - report.worst_vibration),
            }
        )
    return ScheduleCheck(points)
