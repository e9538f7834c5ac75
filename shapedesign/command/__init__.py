"""Motion commands: baseline profiles, shaped trajectories and time-optimal commands.

- :mod:`.profiles`: step, pulse (crane button press), trapezoidal and S-curve moves, paths.
- :mod:`.shaping`: ``shape(command, shaper)``, actuator-limit checks, path deviation.
- :mod:`.optimal`: time-optimal (and robust) rest-to-rest commands with actuator limits,
  by a linear program on a zero-order-hold grid, bisection on the final time and a CasADi
  refinement of the switch times.

CasADi (the switch-time refinement) is imported only when a refinement runs.
"""

from __future__ import annotations

from .optimal import time_optimal
from .profiles import (
    QUANTITIES,
    Command,
    polyline_path,
    pulse,
    s_curve,
    s_curve_segments,
    square_path,
    step,
    trapezoid,
    trapezoid_segments,
)
from .result import TimeOptimalResult, TimeOptimalVerification
from .shaping import LimitCheck, check_limits, corner_overshoot, path_deviation, shape

__all__ = [
    "QUANTITIES",
    "Command",
    "step",
    "pulse",
    "trapezoid",
    "trapezoid_segments",
    "s_curve",
    "s_curve_segments",
    "polyline_path",
    "square_path",
    "shape",
    "LimitCheck",
    "check_limits",
    "path_deviation",
    "corner_overshoot",
    "time_optimal",
    "TimeOptimalResult",
    "TimeOptimalVerification",
]
