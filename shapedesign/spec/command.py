"""``kind: command`` problem files: a plant, a move and actuator limits for a time-optimal command.

Pure data, like :mod:`shapedesign.spec`: pydantic models with unknown keys rejected, and a YAML
loader whose errors name the file, the field and its line (a
:class:`~shapedesign.spec.ProblemError`). :func:`shapedesign.command.problem.solve_command`
maps the fields one by one onto :func:`shapedesign.command.time_optimal`.

Example::

    kind: command
    name: floating-oscillator
    plant: {type: two_mass, m1: 1.0, m2: 1.0, k: 1.0}
    distance: 1.0          # m
    u_max: 1.0             # N, |u| <= u_max
    robust_derivatives: 1  # robust to the mode frequency
    solver: {backend: highs}  # optional; any name in shapedesign.solvers.available()

Units: SI throughout (m, kg, N/m, s); ``u_max`` in the plant input's unit (N for ``two_mass``,
m/s^2 for a crane driven by trolley acceleration, m for ``spring_mass``'s setpoint).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, ValidationError

from .reader import ProblemError, ProblemModel, node_line, problem_error, read_yaml

__all__ = [
    "TwoMassPlant",
    "SpringMassPlant",
    "CranePlant",
    "CommandSolver",
    "CommandSpec",
    "parse_command_problem",
    "load_command_problem",
]

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class _Model(ProblemModel):
    """Unknown keys refused, frozen, booleans never read as numbers."""


class TwoMassPlant(_Model):
    """Floating oscillator: force on ``m1`` (kg), spring ``k`` (N/m), damper ``c`` (N s/m)."""

    type: Literal["two_mass"]
    m1: Positive
    m2: Positive
    k: Positive
    c: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0


class SpringMassPlant(_Model):
    """A mode driven through its base; the input is the position setpoint."""

    type: Literal["spring_mass"]
    frequency: Positive = Field(description="Natural frequency in Hz")
    damping_ratio: Annotated[float, Field(ge=0, lt=1)] = 0.0


class CranePlant(_Model):
    """Gantry crane, trolley acceleration (m/s^2) as the input; cable length in m."""

    type: Literal["crane"]
    cable_length: Positive
    g: Positive = 9.81


Plant = Annotated[TwoMassPlant | SpringMassPlant | CranePlant, Field(discriminator="type")]


class CommandSolver(_Model):
    """Which backend solves the grid LPs (the ``solver`` section, as in shaper problems)."""

    backend: str = Field(
        default="highs",
        description="Backend name: 'highs' (dual simplex, default) or an interior-point one "
        "such as 'clarabel' (its solution is moved to a vertex before the switch extraction)",
    )


class CommandSpec(_Model):
    """A time-optimal rest-to-rest command problem (issue 5; ``time_optimal``'s arguments)."""

    kind: Literal["command"]
    name: str = ""
    description: str = ""
    plant: Plant
    distance: float = Field(allow_inf_nan=False, description="Move length, m")
    u_max: Positive = Field(description="Actuator limit |u| <= u_max, the input's unit")
    robust_derivatives: Annotated[int, Field(ge=0, le=4)] = 0
    deflection_bound: Positive | None = Field(default=None, description="|deflection| bound, m")
    fuel_bound: Positive | None = Field(default=None, description="integral |u| dt bound")
    sample_time: Positive | None = Field(default=None, description="LP grid, s")
    samples_per_period: Annotated[int, Field(ge=8, le=1000)] = 60
    max_final_time: Positive | None = Field(default=None, description="Give up beyond, s")
    refine: bool = True
    verify_nonlinear: bool = Field(
        default=True, description="Check on the plant's nonlinear ODE (the crane's pendulum)"
    )
    verify_tolerance: Annotated[float, Field(gt=0, lt=1)] = Field(
        default=1e-6, description="Terminal error allowed, relative to max(1, |distance|)"
    )
    solver: CommandSolver = CommandSolver()


def parse_command_problem(data, path=None, node=None) -> CommandSpec:
    """Validate a parsed YAML mapping; :class:`ProblemError` names the field and line.

    Parameters
    ----------
    data : dict
        The parsed YAML mapping.
    path : str or Path, optional
        The file, for messages.
    node : yaml.Node, optional
        The YAML node tree, for line numbers in messages.
    """
    if not isinstance(data, dict):
        raise ProblemError(f"expected a mapping, got {type(data).__name__}", path=path)
    try:
        return CommandSpec.model_validate(data)
    except ValidationError as exc:
        if exc.errors()[0]["type"] == "union_tag_invalid":
            message = "expected plant type two_mass, spring_mass or crane"
            line = node_line(node, ("plant",))
            raise ProblemError(message, path=path, field="plant", line=line) from None
        # pydantic puts the plant's tag into the location (plant.two_mass.m1); the file has not.
        tags = {"plant": ("two_mass", "spring_mass", "crane")}
        raise problem_error(exc, path, node, drop_after=tags, model=CommandSpec) from None


def load_command_problem(path) -> CommandSpec:
    """Load a ``kind: command`` YAML file (errors as in :func:`shapedesign.spec.load_problem`).

    Parameters
    ----------
    path : str or Path
        The YAML file.
    """
    data, node = read_yaml(path)
    if data is None:
        raise ProblemError("problem file is empty", path=path)
    return parse_command_problem(data, path=path, node=node)
