"""A firmware's own shaper types, and the search for the parameters that reproduce a shaper.

A :class:`NamedType` is one shaper type as a firmware computes it (its formula, its parameter
ranges, its clock rounding); a :class:`NamedForm` is a type with parameter values, what a named
config line writes. :func:`fit_named` finds the values of a type that come closest to a given
shaper, which is how :meth:`.base.Target.match_named` decides whether a named line can carry it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..shaper import Shaper

__all__ = ["NamedType", "NamedForm", "fit_named", "printed_form", "mismatch", "number"]


def number(x: float, digits: int = 9) -> str:
    """Fixed-point text without exponent (G-code and config parsers do not all read ``1e-5``).

    Parameters
    ----------
    x : float
        The value.
    digits : int
        Decimals at most; trailing zeros are dropped.

    Returns
    -------
    str
    """
    text = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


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
        """Reasons the firmware rejects these parameters ([] when it accepts them).

        Parameters
        ----------
        frequency : float
            The type's frequency parameter, Hz, checked against :attr:`frequency_range`.
        damping_ratio : float
            The type's damping parameter (dimensionless), checked against
            :attr:`damping_range`.
        **extra : float
            Further parameters by name, each checked against its range in :attr:`extra`; a
            missing one takes its default, an unknown name is a reason too.

        Returns
        -------
        list of str
            One message per rejected parameter, naming it, its range and the value given.
        """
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
        """The shaper the firmware executes for these parameters, built by its own formula.

        Parameters
        ----------
        frequency : float
            Frequency parameter, Hz, within :attr:`frequency_range`.
        damping_ratio : float
            Damping parameter (dimensionless), within :attr:`damping_range`.
        clocked : bool
            Round the impulse times to the firmware's clock as it does (``False``: the exact
            formula, smooth in the parameters, for the parameter search).
        **extra : float
            Further parameters of the type (Marlin's ``vtol``); omitted ones take their
            defaults.

        Returns
        -------
        Shaper
            The amplitudes as the firmware applies them, times in seconds from the first
            impulse, named after the type.

        Raises
        ------
        ValueError
            When the firmware rejects a parameter (the reasons of :meth:`check`).
        """
        problems = self.check(frequency, damping_ratio, **extra)
        if problems:
            raise ValueError("; ".join(problems))
        values = {k: extra.get(k, v[2]) for k, v in self.extra.items()}
        amps, times = self.build(float(frequency), float(damping_ratio), clocked, **values)
        amps, times = np.asarray(amps, dtype=float), np.asarray(times, dtype=float)
        if np.all(np.diff(times) > 0):  # as the firmware holds it, a zero amplitude included
            return Shaper(amps, times - times[0], name=self.name)
        return Shaper.from_impulses(amps, times, name=self.name)


@dataclass(frozen=True)
class NamedForm:
    """A named type with the parameters that reproduce a shaper (what a named line writes)."""

    type: NamedType
    frequency: float
    damping_ratio: float
    extra: Mapping[str, float] = field(default_factory=dict)

    def shaper(self, clocked: bool = True) -> Shaper:
        """The shaper the firmware executes for this form.

        Parameters
        ----------
        clocked : bool
            Round the impulse times to the firmware's clock, as the machine does (``False``:
            the exact formula).

        Returns
        -------
        Shaper
            See :meth:`NamedType.shaper`.
        """
        return self.type.shaper(self.frequency, self.damping_ratio, clocked, **self.extra)


def fit_named(nt: NamedType, shaper: Shaper) -> tuple[np.ndarray, float] | None:
    """Parameters ``[frequency, damping_ratio, *extra]`` of ``nt`` closest to ``shaper``.

    Least squares over the type's parameters on its unclocked formula (amplitude errors and
    time errors relative to the duration), started from several damping ratios with the
    frequency that gives the right duration (every formula's times scale as 1 / frequency).

    Parameters
    ----------
    nt : NamedType
        The type whose parameters are searched, within its ranges.
    shaper : Shaper
        The shaper to reproduce (ΣA = 1, first impulse at 0).

    Returns
    -------
    tuple of (ndarray, float) or None
        The parameters (frequency in Hz, damping ratio, then the extra ones in the order of
        ``nt.extra``) and the largest residual (amplitude, or time as a fraction of the
        duration) at them; ``None`` when the impulse counts differ, the shaper has no
        duration, or (for a type without extra parameters) no damping ratio brings the
        amplitudes within 0.1.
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
        fit = least_squares(
            residual, x0, bounds=(lo, hi + 1e-300), xtol=1e-15, ftol=1e-15, method="dogbox"
        )
        cost = float(np.max(np.abs(fit.fun)))
        if best is None or cost < best[1]:
            best = (fit.x, cost)
        if cost < 1e-12:
            break
    return best


def _distance(a: Shaper, b: Shaper) -> float:
    """Largest amplitude or time (s) difference of two shapers of equal impulse count."""
    if a.n_impulses != b.n_impulses:
        return float("inf")
    return float(
        max(np.max(np.abs(a.amplitudes - b.amplitudes)), np.max(np.abs(a.times - b.times)))
    )


def mismatch(
    executed: Shaper, intended: Shaper, amplitude_tolerance: float, time_tolerance: float
) -> str | None:
    """Why ``executed`` is not ``intended`` within the tolerances (``None`` when it is).

    Parameters
    ----------
    executed, intended : Shaper
        What the firmware runs, and what was asked for.
    amplitude_tolerance : float
        Largest amplitude difference accepted.
    time_tolerance : float
        Largest impulse-time difference accepted, s.

    Returns
    -------
    str or None
    """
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


def printed_form(nt: NamedType, params, shaper: Shaper, tolerance: float, time_tolerance: float):
    """The form of ``nt`` at ``params`` as the writer prints it, if it reproduces ``shaper``.

    The parameters are rounded to 4, 6, 8 then 9 decimals: the first rounding whose
    executed shaper equals the one at the 9-decimal print (to 1e-12) is written, so a
    shaper built at ``damping_ratio=0.1`` is written with ``0.1``, not ``0.100000001``.

    Parameters
    ----------
    nt : NamedType
        The type.
    params : sequence of float
        Fitted ``[frequency, damping_ratio, *extra]``.
    shaper : Shaper
        The shaper to reproduce.
    tolerance : float
        Largest amplitude difference accepted.
    time_tolerance : float
        Largest time difference accepted, s (the target's :meth:`~.base.Target.time_tolerance`).

    Returns
    -------
    NamedForm or None
        ``None`` when the firmware refuses the printed parameters or they do not
        reproduce ``shaper`` (amplitudes to ``tolerance``, times to :meth:`time_tolerance`).
    """
    forms = []
    for digits in (9, 8, 6, 4):
        p = [float(number(v, digits)) for v in params]  # the digits the writer prints
        extra = dict(zip(nt.extra, p[2:], strict=True))
        if nt.check(p[0], p[1], **extra):
            continue
        form = NamedForm(nt, p[0], p[1], extra)
        try:
            executed = form.shaper()
        except ValueError:  # parameters where the formula degenerates
            continue
        if mismatch(executed, shaper, tolerance, time_tolerance) is None:
            # Compared before the clock: the clock's rounding would hide the digits' effect.
            forms.append((_distance(form.shaper(clocked=False), shaper), -digits, form))
    if not forms:
        return None
    floor = max(min(f[0] for f in forms), 1e-12)
    return min((-d, form) for err, d, form in forms if err <= floor)[1]
