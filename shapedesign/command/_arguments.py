"""Step 1 of :func:`~shapedesign.command.optimal.time_optimal`: its arguments, checked.

Every argument is checked before any LP is built, and a bad one raises a ``ValueError`` that
names it; the default LP grid (the shortest mode period over ``samples_per_period``) is set here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import solvers
from ..core import validation
from ..plants import Plant

__all__ = ["Setup", "check_arguments"]


@dataclass(frozen=True)
class Setup:
    """The checked arguments of :func:`~shapedesign.command.optimal.time_optimal`."""

    plant: Plant
    distance: float
    u_max: float
    derivatives: int
    deflection_bound: float | None
    fuel_bound: float | None
    sample_time: float
    max_final_time: float | None
    max_samples: int
    backend: str
    backend_options: dict
    samples_per_period: int = 60
    automatic_grid: bool = True


def check_arguments(arguments: dict) -> Setup:
    """Step 1: check every argument of ``time_optimal`` (``ValueError`` naming it).

    ``arguments`` are its ``locals()`` as given.
    """
    plant, distance, u_max = arguments["plant"], arguments["distance"], arguments["u_max"]
    robust_derivatives = arguments["robust_derivatives"]
    deflection_bound, fuel_bound = arguments["deflection_bound"], arguments["fuel_bound"]
    sample_time, samples_per_period = arguments["sample_time"], arguments["samples_per_period"]
    max_final_time, max_samples = arguments["max_final_time"], arguments["max_samples"]
    backend, backend_options = arguments["backend"], arguments["backend_options"]
    if not isinstance(plant, Plant):
        raise ValueError(f"plant must be a Plant, got {type(plant).__name__}")
    if plant.n_inputs != 1:
        raise ValueError(f"plant must have one input, {type(plant).__name__} has {plant.n_inputs}")
    try:
        d = float(distance)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"distance must be a number, got {distance!r}") from exc
    if not np.isfinite(d) or d == 0:
        raise ValueError(f"distance must be finite and non-zero, got {distance!r}")
    u_max = _check_positive("u_max", u_max)
    if int(robust_derivatives) != robust_derivatives or not 0 <= robust_derivatives <= 4:
        raise ValueError(f"robust_derivatives must be an integer 0..4, got {robust_derivatives!r}")
    solvers.get(backend)  # ValueError naming ``backend`` when unknown
    if backend_options is not None and not isinstance(backend_options, dict):
        raise ValueError(f"backend_options must be a dict, got {type(backend_options).__name__}")
    deflection_bound = _check_positive("deflection_bound", deflection_bound, allow_none=True)
    fuel_bound = _check_positive("fuel_bound", fuel_bound, allow_none=True)
    if int(samples_per_period) != samples_per_period or samples_per_period < 4:
        raise ValueError(f"samples_per_period must be an integer >= 4, got {samples_per_period!r}")
    if int(max_samples) != max_samples or max_samples < 8:
        raise ValueError(f"max_samples must be an integer >= 8, got {max_samples!r}")
    period = 1.0 / max(f for f, _ in plant.modes)
    dt = period / samples_per_period if sample_time is None else None
    dt = _check_positive("sample_time", sample_time) if dt is None else dt
    if max_final_time is not None:
        max_final_time = _check_positive("max_final_time", max_final_time)
    return Setup(
        plant,
        d,
        u_max,
        int(robust_derivatives),
        deflection_bound,
        fuel_bound,
        dt,
        max_final_time,
        int(max_samples),
        backend,
        dict(backend_options or {}),
        int(samples_per_period),
        sample_time is None,
    )


def _check_positive(name, value, allow_none=False):
    return None if value is None and allow_none else validation.positive(name, value)
