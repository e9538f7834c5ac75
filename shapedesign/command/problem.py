"""Solving a ``kind: command`` problem (:class:`shapedesign.spec.command.CommandSpec`): the
plant it describes and the time-optimal command for it.

The spec stays pure data (:mod:`shapedesign.spec` imports no solver); this module maps its
fields one by one onto the plant models and :func:`~shapedesign.command.time_optimal`.
"""

from __future__ import annotations

from ..spec.command import CommandSpec, SpringMassPlant, TwoMassPlant

__all__ = ["build_plant", "solve_command"]


def build_plant(spec: CommandSpec):
    """The :mod:`shapedesign.plants` model the spec describes.

    Parameters
    ----------
    spec : CommandSpec
        The problem.
    """
    from ..plants import Crane, SpringMass, TwoMass

    p = spec.plant
    if isinstance(p, TwoMassPlant):
        return TwoMass(p.m1, p.m2, p.k, p.c)
    if isinstance(p, SpringMassPlant):
        return SpringMass(p.frequency, p.damping_ratio)
    return Crane(p.cable_length, g=p.g)


def solve_command(spec: CommandSpec):
    """Run :func:`shapedesign.command.time_optimal` on the spec; returns its result.

    Parameters
    ----------
    spec : CommandSpec
        The problem.

    Raises
    ------
    ValueError
        An unknown ``solver.backend`` (the message names ``backend``).
    """
    from .optimal import time_optimal

    options = spec.model_dump(
        include={
            "robust_derivatives",
            "deflection_bound",
            "fuel_bound",
            "sample_time",
            "samples_per_period",
            "max_final_time",
            "refine",
            "verify_nonlinear",
            "verify_tolerance",
        }
    )
    options["backend"] = spec.solver.backend
    return time_optimal(build_plant(spec), spec.distance, spec.u_max, **options)
