"""What every firmware target shares: the limits, the config-text helpers, the emit check.

A :class:`Target` is a small model of one firmware release: the forms it loads (its named
shaper types, each a :class:`~.named_types.NamedType` built by *that firmware's* formulas, and
optionally a custom impulse list with its limits), a writer of config text, and a reader that
rebuilds the shaper the firmware will execute from such text (its own formulas, its own clock
rounding).
:meth:`Target.emit` only returns text whose executed shaper it has read back and compared with
the intended one. No solver is imported here.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from types import MappingProxyType

import numpy as np

from ..shaper import Shaper
from .executed import vibration_reason
from .named_types import NamedForm, NamedType, fit_named, mismatch, number, printed_form

__all__ = [
    "FirmwareLimitError",
    "FirmwareConfigError",
    "NamedType",
    "NamedForm",
    "Target",
    "AMPLITUDE_TOLERANCE",
    "NAMED_TOLERANCE",
    "number",
    "mismatch",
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
        """What this firmware executes for its named type ``name`` (ΣA = 1, first at 0).

        Parameters
        ----------
        name : str
            One of :attr:`named_types`, case-insensitive (``"mzv"``, ``"2hump_ei"``, ...).
        frequency : float
            The type's frequency parameter as the config writes it, Hz.
        damping_ratio : float
            The type's damping parameter as the config writes it (dimensionless).
        **extra : float
            Further parameters of the type (Marlin's ``vtol`` for its EI types).

        Returns
        -------
        Shaper
            Built by the firmware's own formula and clock rounding, which need not be the
            published shaper of that name (see the target's module docstring).

        Raises
        ------
        ValueError
            An unknown name, or a parameter the firmware rejects.
        """
        return self.named_type(name).shaper(frequency, damping_ratio, **extra).normalized()

    def named_type(self, name: str) -> NamedType:
        """The named type ``name`` (case-insensitive), or ``ValueError`` listing the valid ones.

        Parameters
        ----------
        name : str
            A type name as this firmware's config spells it; surrounding blanks are ignored.

        Returns
        -------
        NamedType
        """
        key = str(name).strip().lower()
        if key not in self.named_types:
            raise ValueError(
                f"{self.name} has no named shaper {name!r}; it has {', '.join(self.named_types)}"
            )
        return self.named_types[key]

    def time_tolerance(self, shaper: Shaper) -> float:
        """Time difference (s) within which an executed impulse counts as the intended one.

        The larger of one period of the firmware's :attr:`clock` and
        ``TIME_RELATIVE_TOLERANCE`` times the duration (counted as at least 1 ms), the slack
        of a firmware that computes times in doubles.

        Parameters
        ----------
        shaper : Shaper
            The intended shaper; its duration (s) sets the slack.

        Returns
        -------
        float
            Seconds.
        """
        floor = TIME_RELATIVE_TOLERANCE * max(shaper.duration, 1e-3)
        return max(self.clock or 0.0, floor) * (1.0 + 1e-9)

    def match_named(self, shaper: Shaper, tolerance: float = NAMED_TOLERANCE) -> NamedForm | None:
        """The named form that reproduces ``shaper`` (amplitudes to ``tolerance``), if any.

        Each named type with as many impulses as ``shaper`` is fitted by least squares over
        its parameters (frequency, damping ratio and any extra ones) on its unclocked formula;
        the fit's parameters, rounded to the digits the writer prints, must be accepted by the
        firmware and reproduce ``shaper`` after the firmware's clock rounding (times to
        :meth:`time_tolerance`). A type of another name counts: a shaper is written in
        whichever of the firmware's forms executes it. The type of the shaper's own name
        (``shaper.name``, case-insensitive: the library's ``"MZV"``) is tried first, so a user
        who asked for MZV reads MZV in the config even where another type executes the same
        impulses (Marlin's EI at vtol = 3 - 2√2 does).

        Parameters
        ----------
        shaper : Shaper
            The intended shaper (ΣA = 1, first impulse at 0).
        tolerance : float
            Largest amplitude difference accepted, dimensionless (default
            :data:`NAMED_TOLERANCE`).

        Returns
        -------
        NamedForm or None
            The type of the shaper's name when it reproduces ``shaper``, else the first in
            :attr:`named_types` order that does; ``None`` when none does.
        """
        own = str(shaper.name).strip().lower()
        # A stable sort: the type of the shaper's name first, the others in the firmware's order.
        for nt in sorted(self.candidate_types(), key=lambda t: t.name != own):
            fit = fit_named(nt, shaper)
            if fit is None or fit[1] > 100 * tolerance:
                continue
            form = printed_form(nt, fit[0], shaper, tolerance, self.time_tolerance(shaper))
            if form is not None:
                return form
        return None

    def candidate_types(self):
        """The types :meth:`match_named` tries, in order (the named types; Klipper master adds
        its parameterised family)."""
        return tuple(self.named_types.values())

    # -- the custom impulse list --------------------------------------------------------------
    def check(self, shaper: Shaper) -> list[str]:
        """Reasons this firmware cannot load ``shaper`` as a custom list ([] when it can).

        The common limits (a custom list at all, ΣA = 1, :attr:`max_impulses`,
        :attr:`max_duration`, :attr:`min_duration`, :attr:`min_amplitude`), then
        :meth:`check_custom`.

        Parameters
        ----------
        shaper : Shaper
            The intended shaper.

        Returns
        -------
        list of str
            One message per limit broken, with the shaper's value and the firmware's limit.
        """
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
        """Firmware-specific reasons beyond the common limits (subclasses extend).

        Parameters
        ----------
        shaper : Shaper
            The intended shaper; :meth:`check` adds these reasons to those of the common
            limits.

        Returns
        -------
        list of str
            Messages saying what the firmware would reject or misread (none in the base).
        """
        return []

    def can_load(self, shaper: Shaper) -> bool:
        """True when :meth:`emit` would write ``shaper`` (named form or custom list).

        Parameters
        ----------
        shaper : Shaper
            The intended shaper, tried as :meth:`emit` writes it for the ``x`` axis (the
            forms and limits are the same on every axis).

        Returns
        -------
        bool
        """
        try:
            self.emit(shaper)
        except FirmwareLimitError:
            return False
        return True

    # -- text ---------------------------------------------------------------------------------
    def check_axis(self, axis: str) -> str:
        """``axis`` lower-cased, or ``ValueError`` naming the axes this firmware configures.

        Parameters
        ----------
        axis : str
            Axis name as a user types it (``"X"``, ``" y"``); must be one of :attr:`axes`.

        Returns
        -------
        str
        """
        key = str(axis).strip().lower()
        if key not in self.axes:
            raise ValueError(
                f"axis must be one of {', '.join(self.axes)} for {self.name}, got {axis!r}"
            )
        return key

    def write_named(self, form: NamedForm, axis: str) -> str:  # pragma: no cover - abstract
        """Config text selecting the firmware's named type ``form`` on ``axis``.

        The syntax is the target's (its module docstring); :meth:`emit` reads it back.

        Parameters
        ----------
        form : NamedForm
            The type and the parameter values to write (printed with :func:`number`).
        axis : str
            An axis of :attr:`axes`, lower case (:meth:`check_axis`); RepRapFirmware's one
            shaper serves every axis, so its line does not name one.

        Returns
        -------
        str
            One or more lines ending in a newline; a comment names the target and the type.
        """
        raise NotImplementedError

    def write_custom(self, shaper: Shaper, axis: str) -> str:  # pragma: no cover - abstract
        """Config text loading ``shaper`` as the firmware's custom impulse list on ``axis``.

        The syntax is the target's (its module docstring); :meth:`emit` reads it back.

        Parameters
        ----------
        shaper : Shaper
            The intended shaper, within the limits of :meth:`check` (ΣA = 1, times in
            seconds from 0). A form the firmware's parser rejects is rewritten into one it
            accepts that executes the same (RepRapFirmware's two-impulse lines).
        axis : str
            As for :meth:`write_named`.

        Returns
        -------
        str
            Lines ending in a newline; a comment says how the firmware reads the lists.
        """
        raise NotImplementedError

    def read(self, text: str, axis: str | None = None) -> Shaper:  # pragma: no cover
        """The shaper the firmware executes for config ``text`` (ΣA = 1, first impulse at 0).

        Parameters
        ----------
        text : str
            Config text in the firmware's own syntax (a config section or G-code lines).
        axis : str, optional
            The axis to read; ``None`` reads the one the text configures.

        Returns
        -------
        Shaper

        Raises
        ------
        FirmwareConfigError
            Text the firmware would reject.
        """
        raise NotImplementedError

    def emit(self, shaper: Shaper, axis: str = "x", carriers: Callable | None = None) -> str:
        """Config text that makes the firmware execute ``shaper``, verified by :meth:`read`.

        The named form is preferred when a named type reproduces the shaper (the type of the
        shaper's own name first, :meth:`match_named`); otherwise the custom list when the
        firmware has one and the shaper fits its limits.

        Parameters
        ----------
        shaper : Shaper
            The intended shaper (ΣA = 1, first impulse at 0, times in seconds).
        axis : str
            The axis the text configures, one of :attr:`axes` (case-insensitive).
        carriers : callable, optional
            ``carriers(shaper) -> list of str``: the other targets that can load ``shaper``,
            named in a refusal (:func:`shapedesign.firmware.carriers`); ``None`` names none.

        Returns
        -------
        str
            Config text that the firmware's reader turns back into ``shaper``.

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
        if wrong is None:
            wrong = vibration_reason(executed, shaper, form)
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
