"""The whole shaper-design problem, :class:`ShaperSpec`: its sections and the checks across them
(objectives, several inputs, firmware).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from .base import FieldError, PositiveFinite, fraction
from .modes import Mode
from .plant import PlantModel
from .reader import ProblemModel, problem_error
from .sections import Bounds, Resolution, Resources, SolverOptions, Spectrum

__all__ = ["Objective", "ShaperSpec"]


Objective = Literal["min-duration", "min-vibration", "min-weighted-vibration"]


if TYPE_CHECKING:  # type checkers see pydantic's own metaclass, and its typed __init__
    from pydantic._internal._model_construction import ModelMetaclass as _ReadableErrors
else:

    class _ReadableErrors(type(ProblemModel)):
        """Built in Python (``ShaperSpec(...)``), a bad field reads as a problem file's error
        would (the field and what was expected), not as pydantic's union members
        (``function-after[_ordered(), Range]``). Only the direct call: validation of plain data
        (:func:`~shapedesign.spec.parse_problem`) reports with the file's lines itself."""

        def __call__(cls, *args, **kwargs):
            try:
                return super().__call__(*args, **kwargs)
            except ValidationError as exc:
                raise problem_error(exc, model=cls) from None


class ShaperSpec(ProblemModel, metaclass=_ReadableErrors):
    """A shaper-design problem (the YAML problem file, design.md §3).

    ``amplitudes`` bounds every *impulse* of the shaper. With a ``sample_time`` (or the polish
    off) impulses are design-grid slots, so the bounds hold per sample. With continuous times,
    an impulse is a maximal run of adjacent grid slots of one sign: when the grid optimum's runs
    add up past the bounds (signed bounds without ``partial_sums``, or ``amplitudes.max < 1``),
    the designer returns the polished shaper with one impulse per run (or an alternating
    ``+ - + ... +`` sequence) and every impulse within the bounds, optimal for its impulse count
    and sign pattern; e.g. zero vibration with amplitudes in ``[-P, 1]`` gives the SNA shaper
    (Singhose, Singer & Seering 1997). ``partial_sums`` bounds the running sums (the shaped step
    command, i.e. the actuator range).

    ``multimode: convolved`` designs each mode time-optimally on its own and convolves the
    shapers (seed §9.2.5); it applies to ``objective: min-duration`` only, and the designer
    rejects it for the other objectives with several modes (they need one problem over all
    modes: ``concurrent``).

    Examples
    --------
    >>> spec = ShaperSpec(modes=[{"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}])
    >>> spec.modes[0].frequency_range
    (0.8, 1.2)
    """

    kind: Literal["shaper"] = "shaper"
    name: str = ""
    description: str = ""
    plant: PlantModel | None = Field(
        default=None, description="A linear model (tf or ss) the modes are derived from"
    )
    inputs: Annotated[int, Field(ge=1, le=16)] = Field(
        default=1, description="Number of actuator inputs, each shaped by its own shaper"
    )
    directions: list[Annotated[float, Field(allow_inf_nan=False)]] | None = Field(
        default=None,
        description="Step of each input in the commanded move (default: 1 on every input)",
    )
    modes: list[Mode] = Field(default_factory=list, validate_default=True)
    amplitudes: Bounds = Field(default_factory=lambda: Bounds(min=0.0, max=1.0))
    partial_sums: Bounds | None = None
    sample_time: PositiveFinite | None = Field(
        default=None, description="Controller sample period in s: impulses on its grid"
    )
    multimode: Literal["concurrent", "convolved"] = "concurrent"
    objective: Objective = "min-duration"
    max_duration: PositiveFinite | None = Field(
        default=None, description="Longest shaper allowed, s (required by min-vibration)"
    )
    spectrum: Spectrum | None = None
    resolution: Resolution = Field(default_factory=Resolution)
    solver: SolverOptions = Field(default_factory=SolverOptions)
    resources: Resources = Field(default_factory=Resources)

    @field_validator("modes")
    @classmethod
    def _derive_modes(cls, modes, info):
        # Modes listed in the file win; with none, the plant model (validated first) gives them.
        plant = info.data.get("plant")
        if modes or plant is None:
            return modes
        derived = plant.modes()
        if not derived:
            notes = "; ".join(derived.notes) or "the model has no poles"
            raise ValueError(f"the plant model has no lightly damped, excited mode ({notes})")
        inputs = info.data.get("inputs", 1)
        if inputs > 1:
            # Each mode's modal input gains from its residue (declared before modes: known here).
            from ..plants.participation import input_gains

            return [
                m.model_copy(update={"participation": input_gains(sm, inputs)})
                for m, sm in zip(derived, derived.included, strict=True)
            ]
        return list(derived)

    firmware: str | None = Field(
        default=None,
        description="Firmware target the shaper must load on (klipper, kalico, rrf-3.5, "
        "rrf-3.6, marlin-ft): design returns only shapers it can load",
    )
    max_impulses: Annotated[int, Field(ge=1)] | None = Field(
        default=None, description="Most impulses the shaper may have"
    )
    optimality_margin: float | None = Field(
        default=None,
        description="How far above the convex lower bound on the objective the verifier "
        "accepts a shaper, as a fraction (default 0.05 = 5 %; min-vibration and "
        "min-weighted-vibration only)",
    )
    max_weighted_vibration: float | None = Field(
        default=None,
        description="Largest weighted RMS vibration over the spectrum the verifier accepts, "
        "as a fraction of an unshaped step's (0.1 = 10 %)",
    )

    @field_validator("optimality_margin", "max_weighted_vibration", mode="before")
    @classmethod
    def _fraction(cls, value, info):
        margin = info.field_name == "optimality_margin"
        return fraction(value, info.field_name, zero=margin, one=margin)

    @field_validator("firmware")
    @classmethod
    def _known_firmware(cls, value):
        if value is None:
            return value
        from ..firmware import get_target  # no solver: the firmware package is pure data

        return get_target(value).name

    @model_validator(mode="after")
    def _consistent(self):
        self._check_inputs()
        if not self.modes and self.objective != "min-weighted-vibration":
            raise FieldError(("modes",), "modes must list at least one mode")
        if self.objective == "min-duration":
            for i, mode in enumerate(self.modes):
                if mode.tolerance is None and not mode.zero_vibration:
                    raise FieldError(
                        ("modes", i),
                        f"modes[{i}] needs a tolerance or zero_vibration: true "
                        "for objective min-duration",
                    )
        if self.objective in ("min-vibration", "min-weighted-vibration"):
            if self.max_duration is None:
                raise FieldError(
                    ("max_duration",), f"objective {self.objective} needs max_duration"
                )
        if self.objective == "min-vibration" and not any(
            not m.zero_vibration or m.tolerance is not None for m in self.modes
        ):
            raise FieldError(
                ("modes",), "objective min-vibration needs a mode without zero_vibration"
            )
        if self.objective == "min-weighted-vibration" and self.spectrum is None:
            raise FieldError(("spectrum",), "objective min-weighted-vibration needs spectrum")
        self._check_verifier_limits()
        if self.amplitudes.max <= 0:
            raise FieldError(("amplitudes", "max"), "amplitudes max must be > 0")
        if self.partial_sums is not None and not (
            self.partial_sums.min <= 1.0 <= self.partial_sums.max
        ):
            raise FieldError(
                ("partial_sums",), "partial_sums must contain 1 (the shaper's final sum)"
            )
        return self

    def _check_verifier_limits(self):
        """``optimality_margin`` and ``max_weighted_vibration`` only where they are read."""
        if self.optimality_margin is not None and self.objective == "min-duration":
            raise FieldError(
                ("optimality_margin",),
                "optimality_margin applies to objectives min-vibration and "
                "min-weighted-vibration (a min-duration shaper meets limits, it has no "
                "objective value to bound)",
            )
        if self.max_weighted_vibration is not None and self.spectrum is None:
            raise FieldError(
                ("max_weighted_vibration",),
                "max_weighted_vibration needs a spectrum (objective min-weighted-vibration)",
            )

    def _check_inputs(self):
        """Participation and directions match ``inputs``; multi-input limits (Pao 1999)."""
        n = self.inputs
        if self.directions is not None:
            if len(self.directions) != n:
                raise FieldError(
                    ("directions",),
                    f"directions must list {n} step(s), one per input, got {len(self.directions)}",
                )
            if not any(self.directions):
                raise FieldError(("directions",), "directions must not all be zero")
        for i, mode in enumerate(self.modes):
            b = mode.participation
            if b is None:
                if n > 1:
                    raise FieldError(
                        ("modes", i, "participation"),
                        f"modes[{i}] needs participation: a list of {n} modal input gains "
                        f"(inputs is {n})",
                    )
                continue
            if len(b) != n:
                raise FieldError(
                    ("modes", i, "participation"),
                    f"participation must list {n} gain(s), one per input, got {len(b)}",
                )
            if not any(w != 0 for w in self.input_weights(i)):
                raise FieldError(
                    ("modes", i, "participation"),
                    f"modes[{i}] is excited by no input of the move (participation x "
                    "directions is all zero): remove the mode or change the directions",
                )
        if n > 1:
            self._check_single_input_options()

    def _check_single_input_options(self):
        """Refuse the options that need one axis with one shaper (``inputs > 1`` is set)."""
        one_axis = (
            "is single-input only (one axis, one shaper); with inputs > 1 leave it out and check "
            "each input's shaper against the firmware afterwards"
        )
        # (field, whether it asks for one input, the message); the first one found is named.
        refused = (
            (
                "objective",
                self.objective == "min-weighted-vibration",
                "objective min-weighted-vibration is single-input only; with inputs > 1 use "
                "min-duration or min-vibration",
            ),
            ("firmware", self.firmware is not None, f"firmware {one_axis}"),
            ("max_impulses", self.max_impulses is not None, f"max_impulses {one_axis}"),
            (
                "multimode",
                self.multimode == "convolved",
                "multimode: convolved is single-input only; inputs > 1 designs all modes "
                "together (concurrent)",
            ),
        )
        for field, single_input, message in refused:
            if single_input:
                raise FieldError((field,), message)

    def input_weights(self, mode_index: int) -> tuple[float, ...]:
        """Normalised weights ``w_j = b_j d_j / sum_j |b_j d_j|`` of one mode, one per input.

        ``b`` is the mode's ``participation`` (default 1), ``d`` the ``directions`` (default 1).
        The mode's residual vibration of the move is ``|sum_j w_j z_j|`` with ``z_j`` the
        vibration vector of input ``j``'s shaper measured from the last impulse over all inputs
        (Pao 1999); one input alone gives the single-input ``V``. All zero when the move does
        not excite the mode.

        Parameters
        ----------
        mode_index : int
            Position of the mode in :attr:`modes` (0 for the first).

        Returns
        -------
        tuple of float
            One weight per input (``inputs`` of them); their magnitudes sum to 1, or all are 0.
        """
        mode = self.modes[mode_index]
        b = mode.participation or [1.0] * self.inputs
        d = self.directions or [1.0] * self.inputs
        raw = [float(bj) * float(dj) for bj, dj in zip(b, d, strict=False)]
        total = sum(abs(r) for r in raw)
        return tuple(r / total for r in raw) if total > 0 else tuple(0.0 for _ in raw)

    @property
    def band_modes(self) -> list[Mode]:
        """Modes that carry a tolerance box."""
        return [m for m in self.modes if m.has_band]

    @property
    def highest_frequency(self) -> float:
        """Largest frequency in Hz over all modes and the spectrum."""
        highs = [m.frequency_range[1] for m in self.modes]
        if self.spectrum is not None and self.spectrum.frequencies:
            highs.append(max(self.spectrum.frequencies))
        return max(highs)

    @property
    def lowest_frequency(self) -> float:
        """Smallest frequency in Hz over all modes and the spectrum."""
        lows = [m.frequency_range[0] for m in self.modes]
        if self.spectrum is not None and self.spectrum.frequencies:
            lows.append(min(w for w in self.spectrum.frequencies))
        return min(lows)

    @property
    def allows_negative(self) -> bool:
        """True when the amplitude bounds admit negative impulses."""
        return self.amplitudes.min < 0
