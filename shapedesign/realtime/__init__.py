"""Real-time shaping for controllers: streaming filters, schedules and C99 code.

* :mod:`.filter` — the circular-buffer filter of Singhose's Fig. 9.17, one axis or several;
* :mod:`.schedule` — a table of shapers over a measured parameter, interpolated;
* :mod:`.scheduled` — the streaming filter that follows a schedule;
* :mod:`.codegen` — self-contained C99 source of the filter, and the C table and lookup of a
  schedule.

Everything here loads only numpy (and :mod:`shapedesign.sensitivity` for the schedule's
vibration check).
"""

from __future__ import annotations

from .codegen import C_REAL_TYPES, CFilterSource, generate_c, generate_schedule_c
from .filter import DEFAULT_DISCRETIZE_METHOD, FilterState, MultiAxisShaperFilter, ShaperFilter
from .schedule import SCHEDULE_INTERPOLATIONS, SCHEDULE_TIMINGS, ShaperSchedule
from .scheduled import ScheduledFilterState, ScheduledShaperFilter

__all__ = [
    "ShaperFilter",
    "MultiAxisShaperFilter",
    "FilterState",
    "DEFAULT_DISCRETIZE_METHOD",
    "ShaperSchedule",
    "ScheduledShaperFilter",
    "ScheduledFilterState",
    "SCHEDULE_INTERPOLATIONS",
    "SCHEDULE_TIMINGS",
    "generate_c",
    "generate_schedule_c",
    "CFilterSource",
    "C_REAL_TYPES",
]
