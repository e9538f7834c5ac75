"""Firmware targets: every exported shaper loads on the real firmware and runs as designed.

One target per firmware release, each a small model of that release: the forms it loads (its
named types, built by its own formulas, Klipper master's parameterised types, a custom impulse
list with its limits), a writer, and a reader that rebuilds the shaper the release executes
(its formulas, normalisation, clock and float32 arithmetic):

- ``klipper``: Klipper master 84104bbb (2026-08-07), :mod:`.klipper`;
- ``klipper-0.13``: Klipper v0.13.0 61c0c8d2 (2025-04-11), :mod:`.klipper`;
- ``kalico``: Kalico main f2532ee3 (2026-07-19), named types only, :mod:`.kalico`;
- ``kalico-bleeding-edge``: Kalico bleeding-edge-v2 e0a57a0b (2026-06-19), custom of at most
  5 pulses, :mod:`.kalico`;
- ``rrf-3.5``: RepRapFirmware 3.5.3, :mod:`.rrf35`;
- ``rrf-3.6``: RepRapFirmware 3.6-dev 8875b7ec (2024-10-24), :mod:`.rrf36`;
- ``marlin-ft``: Marlin FT_MOTION, FTM V2 ``M493``, :mod:`.marlin`.

Facts and sources: ``shared/reference/firmware.md`` and the module docstrings; the Klipper and
Kalico releases' own numbers are checked in ``tests/test_firmware_conformance.py``.

>>> import shapedesign as sd
>>> line = sd.firmware.emit(sd.library.zvd(40.0, 0.1), "rrf-3.6")
>>> line.split(" ;")[0]
'M593 P"zvd" F40 S0.1'
>>> round(float(sd.residual_vibration(sd.firmware.named("rrf-3.6", "mzv", 40, 0.1), 40, 0.1)), 3)
0.162
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from ..shaper import Shaper
from .base import (
    AMPLITUDE_TOLERANCE,
    NAMED_TOLERANCE,
    FirmwareConfigError,
    FirmwareLimitError,
    NamedForm,
    NamedType,
    Target,
    mismatch,
)
from .kalico import Kalico, KalicoBleedingEdge
from .klipper import Klipper, Klipper013
from .marlin import MarlinFT
from .rrf35 import RRF35
from .rrf36 import RRF36

__all__ = [
    "emit",
    "emit_axes",
    "parse",
    "named",
    "carriers",
    "get_target",
    "TARGETS",
    "Target",
    "NamedType",
    "NamedForm",
    "FirmwareLimitError",
    "FirmwareConfigError",
    "AMPLITUDE_TOLERANCE",
    "NAMED_TOLERANCE",
]

#: Target name -> :class:`Target` (read-only), in the order users usually meet them.
TARGETS: Mapping[str, Target] = MappingProxyType(
    {
        t.name: t
        for t in (
            Klipper(),
            Klipper013(),
            Kalico(),
            KalicoBleedingEdge(),
            RRF35(),
            RRF36(),
            MarlinFT(),
        )
    }
)


def get_target(target: str | Target) -> Target:
    """The target named ``target`` (or ``target`` itself), or ``ValueError`` listing the names.

    Parameters
    ----------
    target : str or Target
        A key of :data:`TARGETS` (case-insensitive: ``klipper``, ``klipper-0.13``,
        ``kalico``, ``kalico-bleeding-edge``, ``rrf-3.5``, ``rrf-3.6``, ``marlin-ft``), or a
        :class:`Target`, returned as it is. The bare ``rrf``
        is refused: RepRapFirmware 3.5 and 3.6 read the same ``M593`` line as different
        shapers, so the release must be named.

    Returns
    -------
    Target
    """
    if isinstance(target, Target):
        return target
    key = str(target).strip().lower()
    if key == "rrf":
        raise ValueError(
            "target 'rrf' is ambiguous: RepRapFirmware 3.5 and 3.6 read the same M593 line as "
            "different shapers; choose rrf-3.5 or rrf-3.6"
        )
    if key not in TARGETS:
        raise ValueError(f"unknown firmware target {target!r}; valid: {', '.join(TARGETS)}")
    return TARGETS[key]


def carriers(shaper: Shaper, exclude: str | None = None) -> list[str]:
    """Names of the firmware targets that can load ``shaper`` (named form or custom list).

    Parameters
    ----------
    shaper : Shaper
        The intended shaper.
    exclude : str, optional
        A target name left out (the one that just refused ``shaper``).

    Returns
    -------
    list of str
        In :data:`TARGETS` order; each is a target whose :meth:`Target.emit` writes and
        verifies ``shaper``.
    """
    return [name for name, t in TARGETS.items() if name != exclude and t.can_load(shaper)]


def emit(shaper: Shaper, target: str | Target, axis: str = "x") -> str:
    """Config text that makes ``target`` execute ``shaper`` — verified before it is returned.

    The firmware's named form is written when one of its named types reproduces the shaper
    (amplitudes to :data:`NAMED_TOLERANCE`, found by a search over the type's parameters),
    the type of the shaper's own name first (the library's ``MZV`` goes to Marlin as ``C8``,
    though its ``C5`` EI executes the same impulses), then the others in the firmware's order;
    otherwise its custom impulse list when it has one and the shaper fits its limits. The text
    is then read back by the target's own reader (its formulas, its clock) and the executed
    shaper compared with ``shaper``: amplitudes to :data:`AMPLITUDE_TOLERANCE`, times to the
    firmware's clock.

    Parameters
    ----------
    shaper : Shaper
        The intended shaper (unity DC gain).
    target : str or Target
        A key of :data:`TARGETS` (:func:`get_target`).
    axis : str
        Axis the config addresses (``x``/``y``; RRF applies one shaper to all axes).

    Returns
    -------
    str
        The config text (``[input_shaper]`` section, ``M593`` or ``M493`` line).

    Raises
    ------
    FirmwareLimitError
        The target cannot carry the shaper; the message says why and which targets can.
    ValueError
        Unknown target or axis.
    """
    t = get_target(target)
    return t.emit(shaper, axis, carriers=lambda s: carriers(s, exclude=t.name))


def emit_axes(shapers: Mapping[str, Shaper], target: str | Target) -> str:
    """Config text for several axes at once, verified per axis as the firmware runs it all.

    Each axis's text is :func:`emit`'s; the joined text is then read back for every axis, and
    each executed shaper compared with its own (amplitudes, times and residual vibration as in
    :func:`emit`). Where the firmware runs one setting for several axes — RepRapFirmware's one
    shaper, Marlin FTM V2's ``C`` that sets the type of every shaped axis — different shapers
    are refused rather than written to run as something else.

    Parameters
    ----------
    shapers : mapping of str to Shaper
        Axis (``x``, ``y``) -> the shaper meant for it.
    target : str or Target
        The firmware (:func:`get_target`).

    Returns
    -------
    str
        The lines for every axis (one ``[input_shaper]`` section on Klipper and Kalico).

    Raises
    ------
    FirmwareLimitError
        An axis's shaper cannot be carried, or runs differently once the other axes' lines
        are read too (the message names the axis and what it would run).
    """
    t = get_target(target)
    texts = [
        t.emit(s, axis, carriers=lambda x: carriers(x, exclude=t.name))
        for axis, s in shapers.items()
    ]
    lines, seen = [], set()
    for line in "".join(texts).splitlines(keepends=True):
        if line.strip() == "[input_shaper]" and line in seen:
            continue
        seen.add(line)
        lines.append(line)
    text = "".join(lines)
    for axis, shaper in shapers.items():
        executed = t.read(text, axis)
        wrong = mismatch(executed, shaper, AMPLITUDE_TOLERANCE, t.time_tolerance(shaper))
        if wrong:
            raise FirmwareLimitError(
                t.name,
                [
                    f"axis {axis}: {wrong} once the lines for {', '.join(shapers)} are read "
                    f"together ({t.name} runs {executed.name or 'a'} shaper there: one setting "
                    "serves several axes)"
                ],
                [],
            )
    return text


def parse(text: str, target: str | Target, axis: str | None = None) -> Shaper:
    """The shaper ``target`` executes for config ``text`` (ΣA = 1, first impulse at t = 0).

    Parameters
    ----------
    text : str
        Config text in the target's syntax: a Klipper/Kalico ``[input_shaper]`` section or
        ``SET_INPUT_SHAPER`` command, RepRapFirmware ``M593`` lines, Marlin ``M493`` lines.
    target : str or Target
        Whose semantics to read it with (:func:`get_target`); the same ``M593`` text is a
        different shaper on ``rrf-3.5`` and ``rrf-3.6``.
    axis : str, optional
        The axis to read (``x``/``y``); ``None`` reads the one the text configures (x first
        for Marlin). RepRapFirmware applies one shaper to all axes.

    Returns
    -------
    Shaper
        Rebuilt by the target's own formulas for named types and its clock rounding.

    Raises
    ------
    FirmwareConfigError
        Text the firmware would reject (the message says what it objects to).
    """
    return get_target(target).read(text, axis)


def named(target: str | Target, name: str, frequency: float, damping_ratio: float, **extra):
    """What ``target`` executes for its named shaper ``name`` (ΣA = 1, first impulse at 0).

    The firmware's own formula, which need not be the published shaper of that name:
    RepRapFirmware's ``mzv`` puts the smallest amplitude first, Marlin's damps with the ZV
    factor (the target modules name the releases and the papers).

    Parameters
    ----------
    target : str or Target
        The firmware (:func:`get_target`).
    name : str
        One of the target's named types as its config spells it (``2hump_ei`` on Klipper,
        ``ei2`` on RepRapFirmware, ``2hei`` on Marlin), case-insensitive.
    frequency : float
        The frequency the config writes, Hz.
    damping_ratio : float
        The damping ratio the config writes (dimensionless).
    **extra : float
        Further parameters of the type: Marlin's ``vtol`` (``M493 Q``, 0 to 1) for its EI
        types; Klipper master's ``n``, ``t``, ``tau`` for ``mzv`` (``named("klipper", "mzv",
        50, 0.1, n=5, t=1.0)``) and ``v_tol`` for ``ei``, checked by master's own rules.

    Returns
    -------
    Shaper

    Raises
    ------
    ValueError
        An unknown type, or a parameter outside what the firmware accepts.
    """
    return get_target(target).named(name, frequency, damping_ratio, **extra)
