"""Problem specification: pydantic models of a shaper-design problem and the YAML loader.

Pure data. Nothing here imports a solver; the designer (:mod:`shapedesign.design`) turns a
:class:`ShaperSpec` into a cone program, the verifier (:mod:`shapedesign.verify`) checks a shaper
against it. Unknown keys are rejected everywhere so a misspelt field is an error, not a default.

Frequencies are in Hz, durations and sample times in seconds (design.md §1).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import (
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from .problem_file import (
    ProblemError,
    ProblemModel,
    node_line,
    problem_error,
    read_yaml,
)

__all__ = [
    "Range",
    "Mode",
    "Bounds",
    "Spectrum",
    "Resolution",
    "SolverOptions",
    "TransferFunctionModel",
    "StateSpaceModel",
    "PlantModel",
    "Resources",
    "ShaperSpec",
    "ProblemError",
    "load_problem",
    "read_problem_yaml",
    "parse_problem",
    "problem_schema",
    "referenced_files",
]


class _Model(ProblemModel):
    """Unknown keys refused, frozen, booleans never read as numbers."""


class _FieldError(ValueError):
    """A cross-field check's failure, naming the field to blame (relative to the model).

    pydantic reports a model validator's error at the model itself; :func:`parse_problem`
    appends ``field`` so the message and ``ProblemError.field`` name the key the user must fix.
    """

    def __init__(self, field: tuple, message: str):
        super().__init__(message)
        self.field = tuple(field)


class Range(_Model):
    """A closed interval ``[min, max]``."""

    min: float
    max: float

    @model_validator(mode="after")
    def _ordered(self):
        if not (math.isfinite(self.min) and math.isfinite(self.max)):
            raise ValueError("min and max must be finite")
        if self.min > self.max:
            raise ValueError(f"min ({self.min}) must not exceed max ({self.max})")
        return self

    @property
    def mid(self) -> float:
        return 0.5 * (self.min + self.max)


PositiveFinite = Annotated[float, Field(gt=0, allow_inf_nan=False)]


def _as_range(value) -> tuple[float, float]:
    return (value.min, value.max) if isinstance(value, Range) else (float(value), float(value))


class Mode(_Model):
    """One vibration mode and what the shaper must do to it.

    Either a vibration ``tolerance`` over the whole frequency x damping box (EI, multi-hump EI,
    specified insensitivity, damping ranges), or ``zero_vibration`` with ``derivatives`` zero
    derivatives at the nominal mode (ZV for 0, ZVD for 1, ...), or both.
    """

    frequency: PositiveFinite | Range = Field(
        description="Mode frequency in Hz: a number, or {min, max} for an uncertain band"
    )
    damping_ratio: Annotated[float, Field(ge=0, lt=1)] | Range = Field(
        default=0.0, description="Damping ratio in [0, 1): a number or {min, max}"
    )
    tolerance: Annotated[float, Field(gt=0, lt=1)] | None = Field(
        default=None, description="Largest residual vibration allowed over the box (0.05 = 5 %)"
    )
    zero_vibration: bool = Field(
        default=False, description="Exact zero residual vibration at the nominal mode"
    )
    derivatives: Annotated[int, Field(ge=0, le=8)] = Field(
        default=0, description="Number of zero derivatives at the nominal mode (1 = ZVD)"
    )
    nominal_frequency: PositiveFinite | None = Field(
        default=None, description="Nominal frequency in Hz for zero_vibration (default: mid-band)"
    )
    participation: list[Annotated[float, Field(allow_inf_nan=False)]] | None = Field(
        default=None,
        description="Modal input gains b_1..b_N, one per input (the mode's residue for each "
        "input; needed when inputs > 1)",
    )

    @field_validator("frequency")
    @classmethod
    def _positive_band(cls, value):
        if isinstance(value, Range) and value.min <= 0:
            raise ValueError(f"frequency min must be > 0 Hz, got {value.min}")
        return value

    @field_validator("damping_ratio")
    @classmethod
    def _damping_band(cls, value):
        if isinstance(value, Range) and not (0 <= value.min and value.max < 1):
            raise ValueError(
                f"damping_ratio range must lie in [0, 1), got [{value.min}, {value.max}]"
            )
        return value

    @model_validator(mode="after")
    def _consistent(self):
        if self.derivatives and not self.zero_vibration:
            raise _FieldError(("derivatives",), "derivatives needs zero_vibration: true")
        if self.nominal_frequency is not None:
            lo, hi = self.frequency_range
            if not lo <= self.nominal_frequency <= hi:
                raise _FieldError(
                    ("nominal_frequency",),
                    f"nominal_frequency must lie in the frequency band [{lo}, {hi}]",
                )
        return self

    @property
    def frequency_range(self) -> tuple[float, float]:
        """``(low, high)`` in Hz (equal for a single frequency)."""
        return _as_range(self.frequency)

    @property
    def damping_range(self) -> tuple[float, float]:
        """``(low, high)`` damping ratios (equal for a single value)."""
        return _as_range(self.damping_ratio)

    @property
    def nominal(self) -> tuple[float, float]:
        """Nominal ``(frequency in Hz, damping ratio)``: the given values or the box centre."""
        f = self.nominal_frequency
        if f is None:
            f = self.frequency.mid if isinstance(self.frequency, Range) else self.frequency
        z = self.damping_ratio.mid if isinstance(self.damping_ratio, Range) else self.damping_ratio
        return float(f), float(z)

    def grid_counts(self, resolution: Resolution | None = None) -> tuple[int, int]:
        """Constraint points ``(n_frequency, n_damping)`` of this mode's design grid.

        Defaults scale with the band's relative width (about 100 points per unit of
        ``(high - low) / high``, at least 12) and one point per 0.01 of damping range (3 to 11);
        the verifier checks ``resolution.verify_factor`` times more densely in each direction.

        Parameters
        ----------
        resolution : Resolution, optional
            Grid resolution; default ``Resolution()``.
        """
        resolution = resolution or Resolution()
        lo, hi = self.frequency_range
        z_lo, z_hi = self.damping_range
        n_f = resolution.frequency_points
        if n_f is None:
            n_f = 1 if hi == lo else int(min(200, max(12, math.ceil(100 * (hi - lo) / hi) + 8)))
        n_z = resolution.damping_points
        if n_z is None:
            n_z = 1 if z_hi == z_lo else int(min(11, max(3, math.ceil((z_hi - z_lo) / 0.01) + 1)))
        return (1 if hi == lo else n_f), (1 if z_hi == z_lo else n_z)

    @property
    def has_band(self) -> bool:
        """True when the mode carries a tolerance over its box."""
        return self.tolerance is not None


class Bounds(_Model):
    """Lower and upper bounds ``[min, max]`` (amplitudes or partial sums)."""

    min: float = Field(allow_inf_nan=False)
    max: float = Field(allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered(self):
        if self.min > self.max:
            raise ValueError(f"min ({self.min}) must not exceed max ({self.max})")
        return self


class Spectrum(_Model):
    """Weights for ``min-weighted-vibration``: a measured spectrum (e.g. a PSD).

    Give ``frequencies`` and ``weights`` inline, or a CSV ``file`` (resolved relative to the
    problem file) with a header row; ``frequency_column`` and ``column`` name the columns (the
    layout of a printer's resonance-measurement CSV: ``freq, psd_x, psd_y, psd_z, psd_xyz``).
    """

    frequencies: list[PositiveFinite] | None = None
    weights: list[Annotated[float, Field(ge=0, allow_inf_nan=False)]] | None = None
    file: str | None = None
    column: str = "psd_xyz"
    frequency_column: str = "freq"

    @model_validator(mode="after")
    def _one_source(self):
        inline = self.frequencies is not None or self.weights is not None
        if inline == (self.file is not None):
            raise ValueError("give either frequencies and weights, or file")
        if inline:
            if self.frequencies is None or self.weights is None:
                raise ValueError("frequencies and weights must be given together")
            if len(self.frequencies) != len(self.weights):
                raise ValueError(
                    f"frequencies ({len(self.frequencies)}) and weights ({len(self.weights)}) "
                    "must have equal lengths"
                )
            if len(self.frequencies) == 0:
                raise ValueError("frequencies must not be empty")
            if not any(w > 0 for w in self.weights):
                raise ValueError("weights must not all be zero")
        return self


class Resolution(_Model):
    """Design-grid resolution; ``None`` means choose automatically."""

    time_step: PositiveFinite | None = Field(
        default=None, description="Design grid spacing in s (default: shortest period / 200)"
    )
    frequency_points: Annotated[int, Field(ge=2, le=2000)] | None = Field(
        default=None, description="Constraint points across each frequency band"
    )
    damping_points: Annotated[int, Field(ge=1, le=200)] | None = Field(
        default=None, description="Constraint points across each damping range"
    )
    verify_factor: Annotated[int, Field(ge=10, le=1000)] = Field(
        default=20, description="Verifier grid density relative to the design grid (>= 10)"
    )


class Resources(_Model):
    """Resource budget of one design (the designer's resource model checks it before work)."""

    memory_limit: PositiveFinite | None = Field(
        default=None,
        description="Memory budget of one design in MB (default 3072: fits a 2-core, 8 GB "
        "machine); a spec estimated above it is refused before any work",
    )


class SolverOptions(_Model):
    """Which backend solves the cone program, and whether continuous times are polished."""

    backend: str = Field(default="clarabel", description="Backend name (see `shapedesign list`)")
    cvxpy_solver: str | None = Field(
        default=None, description="cvxpy solver name for backend 'cvxpy' (default CLARABEL)"
    )
    polish: bool = Field(
        default=True, description="Polish impulse times with CasADi + IPOPT (no sample_time)"
    )


Matrix = list[list[Annotated[float, Field(allow_inf_nan=False)]]]
Coefficients = list[Annotated[float, Field(allow_inf_nan=False)]]


class TransferFunctionModel(_Model):
    """A single-input single-output transfer function ``num(s) / den(s)`` (or of ``z``)."""

    num: Coefficients = Field(description="Numerator coefficients, highest power first")
    den: Coefficients = Field(description="Denominator coefficients, highest power first")

    @model_validator(mode="after")
    def _proper(self):
        den = list(self.den)
        while den and den[0] == 0:
            den.pop(0)
        if not den:
            raise _FieldError(("den",), "den must have a non-zero coefficient")
        num = list(self.num)
        while num and num[0] == 0:
            num.pop(0)
        if len(num) > len(den):
            raise _FieldError(("num",), "the transfer function must be proper (deg num <= deg den)")
        return self


class StateSpaceModel(_Model):
    """A state-space model ``x' = A x + B u``, ``y = C x + D u`` (matrices as lists of rows)."""

    A: Matrix = Field(description="State matrix, n x n")
    B: Matrix = Field(description="Input matrix, n x m")
    C: Matrix = Field(description="Output matrix, p x n")
    D: Matrix | None = Field(default=None, description="Feedthrough, p x m (default zeros)")

    @model_validator(mode="after")
    def _shapes(self):
        n = len(self.A)
        if n == 0 or any(len(row) != n for row in self.A):
            raise _FieldError(("A",), f"A must be a non-empty square matrix, got {n} rows")
        widths = {len(row) for row in self.B}
        if len(self.B) != n or len(widths) != 1 or 0 in widths:
            raise _FieldError(("B",), f"B must have {n} rows of equal, non-zero length")
        if not self.C or any(len(row) != n for row in self.C):
            raise _FieldError(("C",), f"C must have rows of length {n}")
        m, p = widths.pop(), len(self.C)
        if self.D is not None and (len(self.D) != p or any(len(row) != m for row in self.D)):
            raise _FieldError(("D",), f"D must be {p} x {m}")
        return self


class PlantModel(_Model):
    """A linear plant model; the problem's modes are derived from it (``modes_from``).

    Give ``tf`` or ``ss``; ``dt`` makes it a discrete model with that sample time. Each
    lightly damped, excited mode (the inclusion rule of :func:`shapedesign.modes_from`) becomes
    a mode with the ``tolerance`` over ``frequency * (1 -+ uncertainty)``; rigid-body modes and
    heavily damped poles are skipped.
    """

    tf: TransferFunctionModel | None = None
    ss: StateSpaceModel | None = None
    dt: PositiveFinite | None = Field(
        default=None, description="Sample time in s of a discrete model (default continuous)"
    )
    tolerance: Annotated[float, Field(gt=0, lt=1)] | None = Field(
        default=0.05, description="Residual vibration allowed over each derived mode's band"
    )
    uncertainty: Annotated[float, Field(ge=0, lt=1)] = Field(
        default=0.0, description="Relative half-width of each derived frequency band"
    )
    zero_vibration: bool = Field(default=False, description="Exact zeros at the derived modes")
    max_damping_ratio: Annotated[float, Field(ge=0, lt=1)] = Field(
        default=0.3, description="Largest damping ratio counted as lightly damped"
    )
    min_participation: Annotated[float, Field(ge=0, le=1)] = Field(
        default=0.01, description="Smallest relative step-response oscillation counted"
    )

    @model_validator(mode="after")
    def _one_model(self):
        if (self.tf is None) == (self.ss is None):
            raise ValueError("give exactly one of tf or ss")
        if self.tolerance is None and not self.zero_vibration:
            raise _FieldError(("tolerance",), "tolerance: null needs zero_vibration: true")
        return self

    def system(self):
        """The model as ``scipy.signal.lti`` (or ``dlti`` with ``dt``)."""
        from scipy import signal

        if self.tf is not None:
            # Leading zeros carry no information (and scipy warns about them).
            num = list(self.tf.num)
            while len(num) > 1 and num[0] == 0:
                num.pop(0)
            args = (num, self.tf.den)
        else:
            ss = self.ss
            m, p = len(ss.B[0]), len(ss.C)
            args = (ss.A, ss.B, ss.C, ss.D if ss.D is not None else [[0.0] * m] * p)
        return signal.lti(*args) if self.dt is None else signal.dlti(*args, dt=self.dt)

    def modes(self) -> list[Mode]:
        """The spec modes derived from the model (see :func:`shapedesign.modes_from`)."""
        from .plants.interop import modes_from

        return modes_from(
            self.system(),
            tolerance=self.tolerance,
            uncertainty=self.uncertainty,
            zero_vibration=self.zero_vibration,
            max_damping_ratio=self.max_damping_ratio,
            min_participation=self.min_participation,
        )


Objective = Literal["min-duration", "min-vibration", "min-weighted-vibration"]


class ShaperSpec(_Model):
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
            from .plants.participation import input_gains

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

    @field_validator("firmware")
    @classmethod
    def _known_firmware(cls, value):
        if value is None:
            return value
        from .firmware import get_target  # no solver: the firmware package is pure data

        return get_target(value).name

    @model_validator(mode="after")
    def _consistent(self):
        self._check_inputs()
        if not self.modes and self.objective != "min-weighted-vibration":
            raise _FieldError(("modes",), "modes must list at least one mode")
        if self.objective == "min-duration":
            for i, mode in enumerate(self.modes):
                if mode.tolerance is None and not mode.zero_vibration:
                    raise _FieldError(
                        ("modes", i),
                        f"modes[{i}] needs a tolerance or zero_vibration: true "
                        "for objective min-duration",
                    )
        if self.objective in ("min-vibration", "min-weighted-vibration"):
            if self.max_duration is None:
                raise _FieldError(
                    ("max_duration",), f"objective {self.objective} needs max_duration"
                )
        if self.objective == "min-vibration" and not any(
            not m.zero_vibration or m.tolerance is not None for m in self.modes
        ):
            raise _FieldError(
                ("modes",), "objective min-vibration needs a mode without zero_vibration"
            )
        if self.objective == "min-weighted-vibration" and self.spectrum is None:
            raise _FieldError(("spectrum",), "objective min-weighted-vibration needs spectrum")
        if self.amplitudes.max <= 0:
            raise _FieldError(("amplitudes", "max"), "amplitudes max must be > 0")
        if self.partial_sums is not None and not (
            self.partial_sums.min <= 1.0 <= self.partial_sums.max
        ):
            raise _FieldError(
                ("partial_sums",), "partial_sums must contain 1 (the shaper's final sum)"
            )
        return self

    def _check_inputs(self):
        """Participation and directions match ``inputs``; multi-input limits (Pao 1999)."""
        n = self.inputs
        if self.directions is not None:
            if len(self.directions) != n:
                raise _FieldError(
                    ("directions",),
                    f"directions must list {n} step(s), one per input, got {len(self.directions)}",
                )
            if not any(self.directions):
                raise _FieldError(("directions",), "directions must not all be zero")
        for i, mode in enumerate(self.modes):
            b = mode.participation
            if b is None:
                if n > 1:
                    raise _FieldError(
                        ("modes", i, "participation"),
                        f"modes[{i}] needs participation: a list of {n} modal input gains "
                        f"(inputs is {n})",
                    )
                continue
            if len(b) != n:
                raise _FieldError(
                    ("modes", i, "participation"),
                    f"participation must list {n} gain(s), one per input, got {len(b)}",
                )
            if not any(w != 0 for w in self.input_weights(i)):
                raise _FieldError(
                    ("modes", i, "participation"),
                    f"modes[{i}] is excited by no input of the move (participation x "
                    "directions is all zero): remove the mode or change the directions",
                )
        if n > 1 and self.objective == "min-weighted-vibration":
            raise _FieldError(
                ("objective",),
                "objective min-weighted-vibration is single-input only; with inputs > 1 use "
                "min-duration or min-vibration",
            )
        if n > 1 and (self.firmware is not None or self.max_impulses is not None):
            field = "firmware" if self.firmware is not None else "max_impulses"
            raise _FieldError(
                (field,),
                f"{field} is single-input only (one axis, one shaper); with inputs > 1 leave it "
                "out and check each input's shaper against the firmware afterwards",
            )
        if n > 1 and self.multimode == "convolved":
            raise _FieldError(
                ("multimode",),
                "multimode: convolved is single-input only; inputs > 1 designs all modes "
                "together (concurrent)",
            )

    def input_weights(self, mode_index: int) -> tuple[float, ...]:
        """Normalised weights ``w_j = b_j d_j / sum_j |b_j d_j|`` of one mode, one per input.

        ``b`` is the mode's ``participation`` (default 1), ``d`` the ``directions`` (default 1).
        The mode's residual vibration of the move is ``|sum_j w_j z_j|`` with ``z_j`` the
        vibration vector of input ``j``'s shaper measured from the last impulse over all inputs
        (Pao 1999); one input alone gives the single-input ``V``. All zero when the move does
        not excite the mode.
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


def parse_problem(data, path=None, node=None) -> ShaperSpec:
    """Validate plain data (a parsed YAML mapping) into a :class:`ShaperSpec`.

    Parameters
    ----------
    data : dict
        A parsed YAML mapping (or plain data).
    path : str or Path, optional
        The file, for messages.
    node : yaml.Node, optional
        The YAML node tree, for line numbers in messages.

    Raises
    ------
    ProblemError
        Naming ``path``, the first offending field (with its line when ``node`` is the YAML
        node tree) and what was expected.
    """
    if not isinstance(data, dict):
        raise ProblemError(
            f"expected a mapping of problem fields, got {type(data).__name__}", path=path
        )
    try:
        spec = ShaperSpec.model_validate(data)
    except ValidationError as exc:
        raise problem_error(exc, path, node) from None
    if spec.spectrum is not None and spec.spectrum.file is not None:
        spec = _resolve_spectrum(spec, path, node)
    return spec


def _resolve_spectrum(spec: ShaperSpec, path, node) -> ShaperSpec:
    """Read the spectrum CSV named by ``spectrum.file`` into inline frequencies and weights."""
    import csv

    spectrum = spec.spectrum
    base = Path(path).parent if path is not None else Path.cwd()
    csv_path = (base / spectrum.file).resolve()
    line = node_line(node, ("spectrum", "file"))

    def fail(message):
        return ProblemError(message, path=path, field="spectrum.file", line=line)

    try:
        # utf-8-sig: a spreadsheet's byte-order mark must not become part of the first header.
        with open(csv_path, newline="", encoding="utf-8-sig") as handle:
            rows = [r for r in csv.reader(handle) if r and not r[0].lstrip().startswith("#")]
    except OSError as exc:
        raise fail(f"cannot read spectrum file {csv_path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise fail(f"cannot read spectrum file {csv_path}: not UTF-8 text ({exc.reason})") from None
    if len(rows) < 2:
        raise fail(f"spectrum file {csv_path} has no data rows")
    header = [h.strip() for h in rows[0]]
    for col in (spectrum.frequency_column, spectrum.column):
        if col not in header:
            raise fail(f"spectrum file {csv_path} has no column {col!r} (columns: {header})")
    fi, wi = header.index(spectrum.frequency_column), header.index(spectrum.column)
    freqs, weights = [], []
    for n, row in enumerate(rows[1:], start=2):
        try:
            freq, weight = float(row[fi]), float(row[wi])
        except (ValueError, IndexError):
            raise fail(f"spectrum file {csv_path} row {n}: expected numbers, got {row}") from None
        if freq == 0.0 and not freqs:
            continue  # the 0 Hz (DC) bin of a measured PSD holds no vibration
        freqs.append(freq)
        weights.append(weight)
    try:
        inline = Spectrum(frequencies=freqs, weights=weights)
    except ValidationError as exc:
        error = exc.errors()[0]
        where = ".".join(map(str, error["loc"]))
        message = error["msg"].removeprefix("Value error, ")
        raise fail(f"spectrum file {csv_path}: {where + ': ' if where else ''}{message}") from None
    return spec.model_copy(update={"spectrum": inline})


#: Parse a YAML problem file: ``(data, node)`` (YAML 1.2, duplicate keys refused).
read_problem_yaml = read_yaml


def referenced_files(path) -> list[Path]:
    """Files a problem file reads besides itself (its spectrum CSV), as absolute paths.

    An output may replace none of them. A file that cannot be parsed names none (loading it
    reports the error).

    Parameters
    ----------
    path : str or Path
        The problem file.
    """
    try:
        data, _ = read_yaml(path)
    except ProblemError:
        return []
    spectrum = data.get("spectrum") if isinstance(data, dict) else None
    name = spectrum.get("file") if isinstance(spectrum, dict) else None
    if not isinstance(name, str):
        return []
    return [(Path(path).parent / name).resolve()]


def load_problem(path) -> ShaperSpec:
    """Load and validate a YAML problem file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    ShaperSpec
        With any spectrum file already read into inline frequencies and weights.

    Raises
    ------
    ProblemError
        For a missing or unreadable file, malformed YAML, an unknown key, a wrong type or an
        out-of-range value; the message names the file, the field and its line.
    """
    data, node = read_problem_yaml(path)
    if data is None:
        raise ProblemError("problem file is empty", path=path)
    return parse_problem(data, path=path, node=node)


def problem_schema() -> dict:
    """JSON Schema of a problem file, from the pydantic models (for editor completion)."""
    return ShaperSpec.model_json_schema()
