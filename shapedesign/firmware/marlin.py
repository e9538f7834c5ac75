"""Marlin ``FT_MOTION`` (fixed-time motion): ``M493`` named shapers only.

Model of Marlin bugfix-2.1.x (2025, "FTM V2": ``Marlin/src/gcode/feature/ft_motion/M493.cpp``,
``Marlin/src/module/ft_motion/shaping.cpp``), restated in our words:

- ``M493 [S1] [X] [Y] C<mode> A<Hz> I<zeta> Q<vtol>``: ``C`` the shaper type of **every**
  shaped axis whatever the X/Y flags on the line (FTM V2: X and Y cannot run different types):
  0 none, 1 ZV, 2 ZVD, 3 ZVDD, 4 ZVDDD, 5 EI, 6 2HEI, 7 3HEI, 8 MZV; ``A``, ``I`` and ``Q``
  apply to the flagged axes (X and Y when neither is flagged); ``A`` the frequency (Hz, from
  ``FTM_MIN_SHAPE_FREQ`` = 20 to ``FTM_FS / 2``); ``I`` the
  damping ratio (0.01 to 1); ``Q`` the vibration tolerance of the EI types (0 to 1). Power-on
  defaults: ``FTM_SHAPING_ZETA`` 0.1, ``FTM_SHAPING_V_TOL`` 0.05, ``FTM_SHAPING_DEFAULT_FREQ``
  37 Hz. There is no custom impulse list.
- Amplitudes use the ZV factor ``K = exp(-ζπ/√(1-ζ²))`` for every type: ZV..ZVDDD binomial,
  EI/2HEI/3HEI the *undamped* exact EI formulas at ``vtol`` with impulse ``i`` scaled by
  ``K^i`` (not the damped fits), and MZV ``[1, √2 K, K²]`` — MZV's own factor is
  ``K' = exp(-0.75 ζπ/√(1-ζ²))``, so Marlin's damped MZV leaves vibration at its own design
  frequency (2.5 % at ζ = 0.1 before the clock, below).
- Impulse ``i`` is ``i * N1`` samples of the trajectory clock ``FTM_FS`` = 1000 Hz after the
  first, with ``N1 = round(base * T_d * FTM_FS)``, ``base`` 0.5 (0.375 for MZV). The spacing is
  rounded once and multiplied, so the last impulse of a long shaper can be off by up to
  ``i / 2`` ms — which is what the machine runs. The amplitudes are 32-bit floats there.
"""

from __future__ import annotations

import re
from math import comb
from types import MappingProxyType

import numpy as np

from ..shaper import Shaper
from .base import FirmwareConfigError, NamedForm, NamedType, Target, number, strip_comments

__all__ = ["MarlinFT", "FTM_FS", "MODES"]

#: Trajectory-generation rate of FT_MOTION, Hz (``FTM_FS`` in Configuration_adv.h).
FTM_FS = 1000
#: Lowest shaping frequency, Hz (``FTM_MIN_SHAPE_FREQ``).
FTM_MIN_SHAPE_FREQ = 20.0
#: Power-on damping, vibration tolerance and frequency.
DEFAULT_ZETA, DEFAULT_VTOL, DEFAULT_FREQUENCY = 0.1, 0.05, 37.0
#: ``C`` mode number -> our name of the type.
MODES = {1: "zv", 2: "zvd", 3: "zvdd", 4: "zvddd", 5: "ei", 6: "2hei", 7: "3hei", 8: "mzv"}


def _amplitudes(kind: str, damping_ratio: float, vtol: float) -> np.ndarray:
    k = np.exp(-damping_ratio * np.pi / np.sqrt(1.0 - damping_ratio**2))
    if kind in ("zv", "zvd", "zvdd", "zvddd"):
        n = ("zv", "zvd", "zvdd", "zvddd").index(kind) + 1
        a = np.array([comb(n, i) for i in range(n + 1)], dtype=float)
    elif kind == "ei":
        a = np.array([0.25 * (1 + vtol), 0.5 * (1 - vtol), 0.25 * (1 + vtol)])
    elif kind == "2hei":
        v2 = vtol * vtol
        x = (v2 * (np.sqrt(1.0 - v2) + 1.0)) ** (1.0 / 3.0)
        a1 = (3.0 * x * x + 2.0 * x + 3.0 * v2) / (16.0 * x)
        a = np.array([a1, 0.5 - a1, 0.5 - a1, a1])
    elif kind == "3hei":
        a1 = 0.0625 * (1.0 + 3.0 * vtol + 2.0 * np.sqrt(2.0 * (vtol + 1.0) * vtol))
        a2 = 0.25 * (1.0 - vtol)
        a = np.array([a1, a2, 0.5 * (1.0 + vtol) - 2.0 * a1, a2, a1])
    else:  # mzv, with the ZV factor K
        a = np.array([1.0, np.sqrt(2.0), 1.0])
    a = a * k ** np.arange(a.size)
    return a / a.sum()


def _build(kind: str, fs: float):
    base = 0.375 if kind == "mzv" else 0.5

    def build(frequency, damping_ratio, clocked, **extra):
        a = _amplitudes(kind, damping_ratio, extra.get("vtol", DEFAULT_VTOL))
        spacing = base / (frequency * np.sqrt(1.0 - damping_ratio**2))
        if clocked:  # as the machine runs it: its clock, and its 32-bit float amplitudes
            spacing = np.rint(spacing * fs) / fs
            a = a.astype(np.float32).astype(float)
        return a, spacing * np.arange(a.size)

    return build


def _types(fs: float):
    out = {}
    for code, kind in MODES.items():
        # M493 Q takes 0..1; at 0 the 2HEI formula divides by zero, so the search starts above.
        extra = {"vtol": (1e-3, 1.0, DEFAULT_VTOL)} if kind.endswith("ei") else {}
        n = _amplitudes(kind, 0.1, DEFAULT_VTOL).size
        out[kind] = NamedType(
            kind, n, _build(kind, fs), (FTM_MIN_SHAPE_FREQ, fs / 2), (0.01, 0.99), extra, str(code)
        )
    return MappingProxyType(out)


class MarlinFT(Target):
    """Marlin FT_MOTION (``M493``): named shapers only, on a ``trajectory_rate`` Hz clock.

    Parameters
    ----------
    trajectory_rate : float
        ``FTM_FS`` of the build, Hz (1000 by default).
    """

    name = "marlin-ft"
    suffix = ".gcode"
    axes = ("x", "y")
    accepts_custom = False

    def __init__(self, trajectory_rate: float = FTM_FS):
        self.trajectory_rate = float(trajectory_rate)
        self.clock = 1.0 / self.trajectory_rate
        self.named_types = _types(self.trajectory_rate)
        self.release = (
            "Marlin FT_MOTION FTM V2 (bugfix-2.1.x 2025, M493.cpp, ft_motion/shaping.cpp), "
            f"FTM_FS = {self.trajectory_rate:g} Hz"
        )

    def write_named(self, form: NamedForm, axis: str) -> str:
        q = f" Q{number(form.extra['vtol'])}" if "vtol" in form.extra else ""
        return (
            f"M493 S1 {axis.upper()} C{form.type.code} A{number(form.frequency)} "
            f"I{number(form.damping_ratio)}{q} ; {self.name}: Marlin's own "
            f"{form.type.name.upper()} on {axis.upper()} (C sets the type of X and Y alike)\n"
        )

    def read(self, text: str, axis: str | None = None) -> Shaper:
        """The shaper Marlin executes on ``axis`` (default x) after the ``M493`` lines.

        Parameters
        ----------
        text : str
            G-code; the ``M493`` lines run in order from the power-on state (no shaper,
            ``A`` 37 Hz, ``I`` 0.1, ``Q`` 0.05), ``;`` starts a comment. ``C`` sets the
            type of every shaped axis; ``A``, ``I``, ``Q`` change only the flagged axes (``X``,
            ``Y``; both when none is flagged).
        axis : str, optional
            ``x`` or ``y`` (default ``x``).

        Returns
        -------
        Shaper
            The ``C`` mode's amplitudes (the ZV damping factor for every type) with impulse
            ``i`` at ``i`` whole periods of the ``FTM_FS`` clock; one impulse when no shaper
            is selected.

        Raises
        ------
        FirmwareConfigError
            No ``M493`` line, or a value ``M493.cpp`` rejects (a ``C`` outside 0..8, ``A``,
            ``I`` or ``Q`` out of range, or one given while the axis has no shaper).
        """
        axis = self.check_axis(axis or "x")
        lines = [ln for ln in strip_comments(text, ";") if re.match(r"M493\b", ln, re.I)]
        if not lines:
            raise FirmwareConfigError("no M493 line found")
        state = {"C": 0, "A": DEFAULT_FREQUENCY, "I": DEFAULT_ZETA, "Q": DEFAULT_VTOL}
        for line in lines:
            self._apply(line, axis, state)
        kind = MODES.get(state["C"])
        if kind is None:
            return Shaper([1.0], [0.0], name="none")
        nt = self.named_types[kind]
        extra = {"vtol": state["Q"]} if nt.extra else {}
        amps, times = nt.build(state["A"], state["I"], True, **extra)
        return Shaper.from_impulses(amps, times, name=kind).normalized()

    def _apply(self, line: str, axis: str, state: dict) -> None:
        words = dict((k.upper(), v) for k, v in re.findall(r"([A-Za-z])\s*([-+0-9.eE]*)", line[4:]))
        flagged = {a for a in "XYZE" if a in words}
        mine = not flagged or axis.upper() in flagged  # C applies to every shaped axis
        if "C" in words:
            code = _value(words, "C", line)
            if code not in (0, *MODES) or code != int(code):
                raise FirmwareConfigError(f"?Invalid (C)ompensator value {words['C']} (0-8)")
            state["C"] = int(code)
        checks = (("A", FTM_MIN_SHAPE_FREQ, self.trajectory_rate / 2, "Base Frequency"),
                  ("I", 0.01, 1.0, "Zeta"), ("Q", 0.0, 1.0, "Vibration Tolerance"))  # fmt: skip
        for letter, lo, hi, what in checks:
            if letter in words and mine:
                value = _value(words, letter, line)
                if not lo <= value <= hi:
                    raise FirmwareConfigError(
                        f"?Invalid ({letter}) {what} value {value:g} ({lo:g}-{hi:g})"
                    )
                if state["C"] == 0:
                    raise FirmwareConfigError(
                        f"?Wrong mode for ({letter}): no shaper (C) on this axis"
                    )
                state[letter] = value


def _value(words: dict, letter: str, line: str) -> float:
    try:
        return float(words[letter])
    except ValueError:
        raise FirmwareConfigError(f"M493 {letter} must be a number: {line!r}") from None
