"""What every firmware target shares: named types, the named-form search, the emit check.

A :class:`Target` is a small model of one firmware release: the forms it loads (its named
shaper types, each a :class:`NamedType` built by *that firmware's* formulas, and optionally a
custom impulse list with its limits), a writer of config text, and a reader that rebuilds the
shaper the firmware will execute from such text (its own formulas, its own clock rounding).
:meth:`Target.emit` only returns text whose executed shaper it has read back and compared with
the intended one. No solver is imported here.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy.optimize import least_squares

from ..shaper import Shaper

__all__ = [
    "FirmwareLimitError",
    "FirmwareConfigError",
    "NamedType",
    "NamedForm",
    "Target",
    "AMPLITUDE_TOLERANCE",
    "NAMED_TOLERANCE",
]

#: Largest amplitude difference between the executed and the intended shaper an emit accepts.
AMPLITUDE_TOLERANCE = 1e-4
#: Largest amplitude difference for which a named type "reproduces" a shaper.
NAMED_TOLERANCE = 1e-6
#: Relative time slack (of the duration) on a firmware without a clock of its own.
TIME_RELATIVE_TOLERANCE = 1e-6


class FirmwareLimitError(Exception):
    """A shaper the target firmware cannot load, or would execute differently.

    Attributes
    ----------
    target : str
        The target that refused.
    reasons : list of str
        Why (impulse count, duration, named-only, amplitude, mismatch ...).
    carriers : list of str
        The firmware targets that can carry the shaper (may be empty).
    """

    def __init__(self, target: str, reasons: list[str], carriers: list[str]):
        self.target, self.reasons, self.carriers = target, list(reasons), list(carriers)
        where = (
            f"; targets that can load it: {', '.join(carriers)}"
            if carriers
            else "; no firmware target can load it as it is (design it with `firmware:` "
            "or `max_impulses:` in the problem)"
        )
        super().__init__(f"{target} cannot load this shaper: {'; '.join(reasons)}{where}")


class FirmwareConfigError(ValueError):
    """Config text the firmware would reject (the message says what the firmware objects to)."""


@dataclass(frozen=True)
class NamedType:
    """One of a firmware's own shaper types, as that firmware computes it.

    Attributes
    ----------
    name : str
        The name as the firmware's config spells it (``"2hump_ei"``, ``"ei2"``, ...).
    n_impulses : int
        Impulses it produces.
    build : callable
        ``build(frequency, damping_ratio, clocked, **extra) -> (amplitudes, times)``: the
        firmware's formula (amplitudes normalised as the firmware applies them, times in
        seconds from the first impulse); ``clocked=False`` leaves out the firmware's clock
        rounding (used by the parameter search, whose objective must be smooth).
    frequency_range : tuple of float
        Accepted ``frequency`` (Hz), inclusive.
    damping_range : tuple of float
        Accepted ``damping_ratio``, inclusive.
    extra : mapping
        Further parameters -> ``(minimum, maximum, default)`` (e.g. Marlin's ``vtol``).
    code : str
        What the config line writes for the type (Marlin's mode number); the name otherwise.
    """

    name: str
    n_impulses: int
    build: Callable[..., tuple[np.ndarray, np.ndarray]]
    frequency_range: tuple[float, float]
    damping_range: tuple[float, float]
    extra: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    code: str = ""

    def check(self, frequency: float, damping_ratio: float, **extra) -> list[str]:
        """Reasons the firmware rejects these parameters ([] when it accepts them)."""
        out = []
        for label, value, (lo, hi) in (
            ("frequency", frequency, self.frequency_range),
            ("damping_ratio", damping_ratio, self.damping_range),
            *((k, extra.get(k, v[2]), v[:2]) for k, v in self.extra.items()),
        ):
            if not (np.isfinite(value) and lo <= value <= hi):
                out.append(f"{self.name}: {label} must be in [{lo:g}, {hi:g}], got {value!r}")
        unknown = sorted(set(extra) - set(self.extra))
        if unknown:
            out.append(f"{self.name} takes no parameter {', '.join(unknown)}")
        return out

    def shaper(self, frequency: float, damping_ratio: float, clocked: bool = True, **extra):
        """The executed shaper for these parameters (raises ``ValueError`` if rejected)."""
        problems = self.check(frequency, damping_ratio, **extra)
        if problems:
            raise ValueError("; ".join(problems))
        values = {k: extra.get(k, v[2]) for k, v in self.extra.items()}
        amps, times = self.build(float(frequency), float(damping_ratio), clocked, **values)
        return Shaper.from_impulses(amps, times, name=self.name)


@dataclass(frozen=True)
class NamedForm:
    """A named type with the parameters that reproduce a shaper (what a named line writes)."""

    type: NamedType
    frequency: float
    damping_ratio: float
    extra: Mapping[str, float] = field(default_factory=dict)

    def shaper(self, clocked: bool = True) -> Shaper:
        """The shaper the firmware executes for this form."""
        return self.type.shaper(self.frequency, self.damping_ratio, clocked, **self.extra)


def number(x: float, digits: int = 9) -> str:
    """Fixed-point text without exponent (G-code and config parsers do not all read ``1e-5``)."""
    text = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def numbers(text: str, sep: str, what: str) -> np.ndarray:
    """The numbers of a ``sep``-separated list, or :class:`FirmwareConfigError` naming ``what``."""
    parts = [p.strip() for p in text.replace("\n", sep).split(sep)]
    parts = [p for p in parts if p]
    try:
        values = np.array([float(p) for p in parts], dtype=float)
    except ValueError:
        raise FirmwareConfigError(
            f"{what} must be numbers separated by {sep!r}, got {text.strip()!r}"
        ) from None
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise FirmwareConfigError(f"{what} must be a non-empty list of finite numbers")
    return values


def mismatch(
    executed: Shaper, intended: Shaper, amplitude_tolerance: float, time_tolerance: float
) -> str | None:
    """Why ``executed`` is not ``intended`` within the tolerances (``None`` when it is)."""
    if executed.n_impulses != intended.n_impulses:
        return (
            f"the firmware would execute {executed.n_impulses} impulses, "
            f"not the {intended.n_impulses} intended"
        )
    da = float(np.max(np.abs(executed.amplitudes - intended.amplitudes)))
    dt = float(np.max(np.abs(executed.times - intended.times)))
    if da > amplitude_tolerance:
        return f"an executed amplitude differs by {da:.3g} (limit {amplitude_tolerance:g})"
    if dt > time_tolerance:
        return f"an executed impulse time differs by {dt:.3g} s (limit {time_tolerance:.3g} s)"
    return None


def _fit_named(nt: NamedType, shaper: Shaper) -> tuple[np.ndarray, float] | None:
    """Parameters ``[frequency, damping_ratio, *extra]`` of ``nt`` closest to ``shaper``.

    Least squares over the type's parameters on its unclocked formula (amplitude errors and
    time errors relative to the duration), started from several damping ratios with the
    frequency that gives the right duration (every formula's times scale as 1 / frequency).
    """
    if nt.n_impulses != shaper.n_impulses or shaper.duration <= 0:
        return None
    keys = list(nt.extra)
    lo = np.array([nt.frequency_range[0], nt.damping_range[0], *(nt.extra[k][0] for k in keys)])
    hi = np.array([nt.frequency_range[1], nt.damping_range[1], *(nt.extra[k][1] for k in keys)])
    defaults = [nt.extra[k][2] for k in keys]
    duration = shaper.duration

    def impulses(p):
        return nt.build(p[0], p[1], False, **dict(zip(keys, p[2:], strict=True)))

    def residual(p):
        a, t = impulses(p)
        r = np.concatenate([a - shaper.amplitudes, (t - shaper.times) / duration])
        return np.where(np.isfinite(r), r, 1e3)

    starts = np.linspace(lo[1], min(hi[1], 0.5), 6)
    if not keys:
        # Amplitudes depend on the damping ratio only: screen a grid of it, start from the best.
        grid = np.linspace(lo[1], hi[1], 41)
        errors = np.array([np.max(np.abs(impulses([1.0, z])[0] - shaper.amplitudes)) for z in grid])
        if not np.nanmin(errors) < 0.1:
            return None
        starts = grid[np.argsort(errors)[:2]]
    best = None
    for z0 in starts:
        x0 = np.array([1.0, z0, *defaults])
        unit_duration = impulses(x0)[1][-1]
        x0[0] = np.clip(unit_duration / duration, lo[0], hi[0])
        fit = least_squares(residual, x0, bounds=(lo, hi + 1e-300), xtol=1e-15, ftol=1e-15)
        cost = float(np.max(np.abs(fit.fun)))
        if best is None or cost < best[1]:
            best = (fit.x, cost)
        if cost < 1e-12:
            break
    return best


class Target:
    """A model of one firmware release (subclasses fill in the class attributes and methods).

    Attributes
    ----------
    name : str
        Registry key (``"rrf-3.6"``).
    release : str
        The firmware release the model follows.
    suffix : str
        Usual file suffix of the config text.
    axes : tuple of str
        Axes the config can address.
    named_types : mapping
        Name -> :class:`NamedType`, the firmware's own shapers.
    accepts_custom : bool
        Whether the firmware loads a custom impulse list.
    max_impulses, max_duration, min_duration, min_amplitude : float or None
        Limits of the custom list (``None``: no limit, or no custom list).
    clock : float or None
        Time resolution of the executed shaper in seconds (``None``: continuous).
    """

    name = ""
    release = ""
    suffix = ".cfg"
    axes: tuple[str, ...] = ("x", "y")
    named_types: Mapping[str, NamedType] = MappingProxyType({})
    accepts_custom = False
    max_impulses: int | None = None
    max_duration: float | None = None
    min_duration: float | None = None
    min_amplitude: float | None = None
    clock: float | None = None

    def __repr__(self) -> str:
        return f"<firmware target {self.name!r}: {self.release}>"

    # -- the firmware's own shapers -----------------------------------------------------------
    def named(self, name: str, frequency: float, damping_ratio: float, **extra) -> Shaper:
        """What this firmware executes for its named type ``name`` (ΣA = 1, first at 0)."""
        return self.named_type(name).shaper(frequency, damping_ratio, **extra).normalized()

    def named_type(self, name: str) -> NamedType:
        """The named type ``name`` (case-insensitive), or ``ValueError`` listing the valid ones."""
        key = str(name).strip().lower()
        if key not in self.named_types:
            raise ValueError(
                f"{self.name} has no named shaper {name!r}; it has {', '.join(self.named_types)}"
            )
        return self.named_types[key]

    def time_tolerance(self, shaper: Shaper) -> float:
        """Time difference (s) within which an executed impulse counts as the intended one."""
        floor = TIME_RELATIVE_TOLERANCE * max(shaper.duration, 1e-3)
        return max(self.clock or 0.0, floor) * (1.0 + 1e-9)

    def match_named(self, shaper: Shaper, tolerance: float = NAMED_TOLERANCE) -> NamedForm | None:
        """The named form that reproduces ``shaper`` (amplitudes to ``tolerance``), if any."""
        for nt in self.named_types.values():
            fit = _fit_named(nt, shaper)
            if fit is None or fit[1] > 100 * tolerance:
                continue
            p = [float(number(v)) for v in fit[0]]  # the digits the writer prints
            extra = dict(zip(nt.extra, p[2:], strict=True))
            if nt.check(p[0], p[1], **extra):
                continue
            form = NamedForm(nt, p[0], p[1], extra)
            try:
                executed = form.shaper()
            except ValueError:  # parameters where the formula degenerates
                continue
            if mismatch(executed, shaper, tolerance, self.time_tolerance(shaper)) is None:
                return form
        return None

    # -- the custom impulse list --------------------------------------------------------------
    def check(self, shaper: Shaper) -> list[str]:
        """Reasons this firmware cannot load ``shaper`` as a custom list ([] when it can)."""
        if not self.accepts_custom:
            names = ", ".join(self.named_types)
            return [f"{self.name} loads only its named shapers ({names}), no custom impulse list"]
        out = []
        if abs(shaper.dc_gain - 1.0) > AMPLITUDE_TOLERANCE:
            out.append(
                f"amplitudes sum to {shaper.dc_gain:.6g}; the firmware runs them summing to 1"
            )
        if self.max_impulses is not None and shaper.n_impulses > self.max_impulses:
            out.append(
                f"{shaper.n_impulses} impulses, at most {self.max_impulses} load on {self.name}"
            )
        if self.max_duration is not None and shaper.duration > self.max_duration:
            out.append(
                f"lasts {shaper.duration:.6g} s, {self.name} takes at most {self.max_duration} s"
            )
        if (
            self.min_duration is not None
            and shaper.n_impulses > 1
            and shaper.duration < self.min_duration
        ):
            out.append(
                f"lasts {shaper.duration:.6g} s, {self.name} needs at least {self.min_duration} s"
            )
        if self.min_amplitude is not None:
            small = float(np.min(np.abs(shaper.amplitudes)))
            if small < self.min_amplitude:
                out.append(
                    f"an amplitude of {small:.3g}; {self.name} needs |a| >= {self.min_amplitude}"
                )
        return out + self.check_custom(shaper)

    def check_custom(self, shaper: Shaper) -> list[str]:
        """Firmware-specific reasons beyond the common limits (subclasses extend)."""
        return []

    def can_load(self, shaper: Shaper) -> bool:
        """True when :meth:`emit` would write ``shaper`` (named form or custom list)."""
        try:
            self.emit(shaper)
        except FirmwareLimitError:
            return False
        return True

    # -- text ---------------------------------------------------------------------------------
    def check_axis(self, axis: str) -> str:
        """``axis`` lower-cased, or ``ValueError`` naming the axes this firmware configures."""
        key = str(axis).strip().lower()
        if key not in self.axes:
            raise ValueError(
                f"axis must be one of {', '.join(self.axes)} for {self.name}, got {axis!r}"
            )
        return key

    def write_named(self, form: NamedForm, axis: str) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    def write_custom(self, shaper: Shaper, axis: str) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    def read(self, text: str, axis: str | None = None) -> Shaper:  # pragma: no cover
        """The shaper the firmware executes for config ``text`` (ΣA = 1, first impulse at 0)."""
        raise NotImplementedError

    def emit(self, shaper: Shaper, axis: str = "x", carriers: Callable | None = None) -> str:
        """Config text that makes the firmware execute ``shaper``, verified by :meth:`read`.

        The named form is preferred when a named type reproduces the shaper; otherwise the
        custom list when the firmware has one and the shaper fits its limits.

        Raises
        ------
        FirmwareLimitError
            When neither form carries the shaper, or the text read back executes a different
            shaper (amplitudes beyond :data:`AMPLITUDE_TOLERANCE`, times beyond the clock).
        """
        axis = self.check_axis(axis)
        form = self.match_named(shaper)
        if form is not None:
            text = self.write_named(form, axis)
        else:
            reasons = self.check(shaper)
            if reasons:
                raise FirmwareLimitError(self.name, reasons, carriers(shaper) if carriers else [])
            text = self.write_custom(shaper, axis)
        try:
            executed = self.read(text, axis)
        except FirmwareConfigError as exc:
            raise FirmwareLimitError(
                self.name, [f"the firmware would reject it: {exc}"], []
            ) from exc
        wrong = mismatch(executed, shaper, AMPLITUDE_TOLERANCE, self.time_tolerance(shaper))
        if wrong:
            raise FirmwareLimitError(self.name, [wrong], carriers(shaper) if carriers else [])
        return text


def strip_comments(text: str, marker: str) -> list[str]:
    """The lines of ``text`` with everything after ``marker`` removed, blank lines dropped."""
    lines = (ln.split(marker, 1)[0].strip() for ln in text.splitlines())
    return [ln for ln in lines if ln]


def word(line: str, letter: str) -> str | None:
    """The value of G-code parameter ``letter`` on ``line`` (``None`` when absent)."""
    m = re.search(rf"(?<![A-Za-z\"]){letter}(\"[^\"]*\"|[^\s]*)", line, re.I)
    return None if m is None else m.group(1)
