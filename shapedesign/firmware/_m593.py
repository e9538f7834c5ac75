"""What RepRapFirmware 3.5 and 3.6 share: the ``M593`` line, its state, its named formulas.

Read from ``src/Movement/AxisShaper.cpp`` of Duet3D/RepRapFirmware (3.5 and 3.6 branches) and the
``M593`` documentation, restated in our words:

- ``M593 [P"type"] [Fhz] [Sdamping] [H..] [T..]`` changes the one shaper RRF applies to all
  axes; parameters not given keep their value (power-on: no shaping, F = 40 Hz, S = 0.1 on
  3.5.3 and 0.05 on 3.6). The type name is lower-cased and ``-``, ``_`` and spaces are removed
  (``P"ei-3"`` is ``ei3``); ``H`` and ``T`` are applied only on a line that also has ``F``,
  ``S`` or ``P``. A line
  with F or S but no P while the type is ``none`` selects ``zvd``. F must be in
  ``[StepClockRate / (2 * 65535), 1000]`` Hz and S in ``[0, 0.99]``.
- ``H`` and ``T`` are ``:``-separated lists of at most four values ("array too long" beyond);
  ``T`` given as a single value is repeated for every ``H`` on 3.5.3 and padded to all four
  slots on 3.6 (``H`` never is), and both must have the same count after that.
- The step clock of every Duet 3 board is 48 MHz / 64 = 750 kHz (``src/RepRapFirmware.h``:
  "All Duet 3 boards use a common step clock rate of 750kHz"); Duet 2 uses 937.5 kHz. The model
  follows Duet 3.
- The named types are computed with ``K = exp(-ζπ/√(1-ζ²))`` and the damped period of F. Two
  differ from the literature: ``mzv`` puts the *smallest* of Klipper's MZV amplitudes first
  (``[a3, a2, a1]`` instead of ``[a1, a2, a3]``, exact only at S = 0), and ``ei2``/``ei3``
  multiply the published fitted times (which are in *undamped* periods) by the *damped*
  period; their last amplitude is ``1 - sum`` of the fitted others (the fits sum to ≈ 1.0005).
"""

from __future__ import annotations

import re
from math import comb

import numpy as np

from ..library import EI2_A, EI2_T, EI3_A, EI3_T
from .base import FirmwareConfigError, NamedType, numbers, strip_comments

#: Step clock of every Duet 3 board, Hz (48 MHz / 64; ``src/RepRapFirmware.h``).
STEP_CLOCK_RATE = 750_000
#: Impulses a custom shaper may have: ``MaxExtraImpulses = 4`` values of H and T, plus one.
MAX_IMPULSES = 5
#: Accepted ``F`` (Hz): a 16-bit count of step clocks holds half the period; at most 1 kHz.
FREQUENCY_RANGE = (STEP_CLOCK_RATE / (2 * 65535), 1000.0)
#: Accepted ``S``.
DAMPING_RANGE = (0.0, 0.99)
#: Power-on ``F`` and ``S`` (``DefaultFrequency``, ``DefaultDamping``).
DEFAULT_FREQUENCY, DEFAULT_DAMPING = 40.0, 0.1
#: Named types of both releases and their impulse counts.
NAMED = {"zvd": 3, "zvdd": 4, "zvddd": 5, "mzv": 3, "ei2": 4, "ei3": 5}


def cubic_fit(rows, z):
    """``rows @ [1, z, z^2, z^3]``: the published cubic fits in the damping ratio."""
    return np.asarray(rows, dtype=float) @ (z ** np.arange(4))


def float_array(text: str, letter: str, pad: bool) -> np.ndarray:
    """RRF's reading of a ``:``-separated list: at most four values, one value padded if
    ``pad``, each rounded to a 32-bit float as the firmware stores it."""
    values = numbers(text, ":", letter)
    if values.size > MAX_IMPULSES - 1:
        raise FirmwareConfigError(
            f"array too long: {letter} has {values.size} values, RRF takes at most "
            f"{MAX_IMPULSES - 1} ({MAX_IMPULSES} impulses)"
        )
    if pad and values.size == 1:
        values = np.full(MAX_IMPULSES - 1, values[0])
    return values.astype(np.float32).astype(float)  # the firmware's 32-bit floats


def custom_t(
    state: dict, count: int, rejection: str, what: str, repeat: bool = False
) -> np.ndarray | None:
    """The ``T`` values of a custom line as RRF reads them (``None`` when the line has none).

    Parameters
    ----------
    state : dict
        The ``M593`` state (:func:`m593_state`).
    count : int
        How many ``H`` values the line has; ``T`` must have as many after padding.
    rejection : str
        The release's own message for a count mismatch.
    what : str
        What the values are in that release (``intervals``, ``delays``), for the messages.
    repeat : bool
        A single ``T`` value is repeated for every ``H`` (3.5.3) instead of padded to all
        four slots (3.6).

    Returns
    -------
    ndarray, shape (count,), or None
        Seconds, as written (the caller applies the release's meaning and rounding).

    Raises
    ------
    FirmwareConfigError
        More than four values, a count unlike ``H``'s after padding, or a negative value.
    """
    if state["T"] is None:
        return None
    values = float_array(state["T"], "T", pad=not repeat)
    if repeat and values.size == 1:
        values = np.full(count, values[0])
    if values.size != count:
        raise FirmwareConfigError(
            f"{rejection} (H has {count}, T has {values.size} after padding a single value)"
        )
    if np.any(values < 0):
        raise FirmwareConfigError(f"T {what} must not be negative")
    return values


def type_name(text: str) -> str:
    """A ``P"..."`` type as RRF matches it: lower-cased, ``-``, ``_`` and spaces removed."""
    return re.sub(r"[-_ ]", "", text).lower()


def m593_state(text: str, default_damping: float = DEFAULT_DAMPING) -> dict:
    """The shaping state after the ``M593`` lines of ``text`` run from power-on.

    Returns ``{"type", "F", "S", "H", "T"}`` (``H``/``T`` the raw strings of the last custom
    line, or ``None``). ``default_damping`` is the power-on ``S`` (0.1 on 3.5.3, 0.05 on 3.6).
    ``H`` and ``T`` are taken only from a line that also has ``F``, ``S`` or ``P``.

    Raises
    ------
    FirmwareConfigError
        No ``M593`` line, an unknown type, or F / S out of the firmware's range.
    """
    lines = [ln for ln in strip_comments(text, ";") if re.match(r"M593\b", ln, re.I)]
    if not lines:
        raise FirmwareConfigError("no M593 line found")
    state = {"type": "none", "F": DEFAULT_FREQUENCY, "S": default_damping, "H": None, "T": None}
    for line in lines:
        ptype = re.search(r"\bP\s*\"([^\"]*)\"", line, re.I)
        rest = re.sub(r"\"[^\"]*\"", "", line[4:])  # words outside the quoted type name
        words = dict((k.upper(), v) for k, v in re.findall(r"([A-Za-z])\s*([-+0-9.:eE]*)", rest))
        if ptype is None and "P" in words:
            raise FirmwareConfigError(f'M593 P takes the type in quotes (P"zvd"): {line!r}')
        seen = False
        for letter, (lo, hi) in (("F", FREQUENCY_RANGE), ("S", DAMPING_RANGE)):
            if letter in words:
                try:
                    value = float(words[letter])
                except ValueError:
                    raise FirmwareConfigError(f"M593 {letter} must be a number: {line!r}") from None
                if not lo <= value <= hi:
                    raise FirmwareConfigError(
                        f"M593 {letter}{words[letter]} is outside [{lo:.4g}, {hi:g}]"
                    )
                state[letter], seen = value, True
        if ptype is not None:
            kind = type_name(ptype.group(1))
            if kind not in (*NAMED, "none", "custom"):
                raise FirmwareConfigError(f"Unknown input shaper type '{ptype.group(1)}'")
            state["type"] = kind
        elif seen and state["type"] == "none":
            state["type"] = "zvd"
        if state["type"] == "custom" and (ptype is not None or seen):
            if "H" not in words:
                raise FirmwareConfigError('M593 P"custom" needs an H parameter')
            state["H"], state["T"] = words["H"], words.get("T")
    return state


def damped(frequency: float, damping_ratio: float):
    """``(K, damped period in step clocks)`` as RRF computes them (unrounded)."""
    root = np.sqrt(1.0 - damping_ratio**2)
    return np.exp(-damping_ratio * np.pi / root), STEP_CLOCK_RATE / (frequency * root)


def amplitudes(kind: str, damping_ratio: float) -> np.ndarray:
    """The amplitudes RRF applies for named ``kind`` (all of them; they sum to 1)."""
    k, _ = damped(1.0, damping_ratio)
    z = damping_ratio
    if kind in ("zvd", "zvdd", "zvddd"):
        n = {"zvd": 2, "zvdd": 3, "zvddd": 4}[kind]
        a = np.array([comb(n, i) * k**i for i in range(n + 1)]) / (1.0 + k) ** n
    elif kind == "mzv":
        km = np.exp(-0.75 * z * np.pi / np.sqrt(1.0 - z * z))
        a1 = 1.0 - 0.5 * np.sqrt(2.0)
        raw = np.array([a1 * km * km, (np.sqrt(2.0) - 1.0) * km, a1])  # smallest first
        a = raw / raw.sum()
    else:
        fit = cubic_fit(EI2_A if kind == "ei2" else EI3_A, z)
        a = fit.copy()
    a[-1] = 1.0 - a[:-1].sum()  # the firmware fills in the last so they sum to 1
    return a


def fitted_periods(kind: str, damping_ratio: float) -> np.ndarray:
    """Impulse delays of named ``kind`` in damped periods, as RRF scales them."""
    if kind in ("zvd", "zvdd", "zvddd"):
        return 0.5 * np.arange(NAMED[kind])
    if kind == "mzv":
        return np.array([0.0, 0.375, 0.75])
    return np.append(0.0, cubic_fit(EI2_T if kind == "ei2" else EI3_T, damping_ratio))


def named_types(build):
    """Both releases' named types, each built by ``build(kind)`` -> the type's build function."""
    return {
        kind: NamedType(kind, n, build(kind), FREQUENCY_RANGE, DAMPING_RANGE)
        for kind, n in NAMED.items()
    }


def impulses_from(amplitudes: np.ndarray, delays_clocks: np.ndarray):
    """``(amplitudes, times in seconds)`` from amplitudes and step-clock delays from the first."""
    return np.asarray(amplitudes, dtype=float), np.asarray(delays_clocks, float) / STEP_CLOCK_RATE
