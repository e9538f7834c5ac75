"""Klipper (mainline): the ``[input_shaper]`` named types, no custom impulse list.

Model of Klipper's ``klippy/extras/shaper_defs.py`` and ``input_shaper.py`` (v0.12 / 2024-2025
master): ``shaper_type_<axis>`` is one of ``zv mzv zvd ei 2hump_ei 3hump_ei``, with
``shaper_freq_<axis>`` (Hz) and ``damping_ratio_<axis>`` (default 0.1). Klipper builds the
impulses itself and divides the amplitudes by their sum (``kin_shaper.c``); times are doubles
in seconds, so there is no clock rounding. ``shaper_type_x: custom`` is rejected
("Unsupported shaper type"). The same three numbers are accepted at run time by
``SET_INPUT_SHAPER SHAPER_TYPE_X=... SHAPER_FREQ_X=... DAMPING_RATIO_X=...``.

The formulas below are written from the published shapers: ZV, ZVD (Singer & Seering 1990),
MZV (impulses 3/8 of a damped period apart with ``K' = exp(-0.75 ζπ/√(1-ζ²))``), EI (the damped
fit of Singhose, Seering & Singer 1994 at ``V = 1/20`` for every ζ, including 0) and the two- and
three-hump EI cubic fits of Singhose, Porter, Tuttle & Singer 1997 (times in undamped periods).
"""

from __future__ import annotations

import re
from types import MappingProxyType

import numpy as np

from ..library import EI2_A, EI2_T, EI3_A, EI3_T, EI_A1, EI_A3, EI_T2
from ..shaper import Shaper
from .base import FirmwareConfigError, NamedForm, NamedType, Target, number

__all__ = ["Klipper", "KLIPPER_TYPES", "DEFAULT_DAMPING_RATIO"]

#: ``damping_ratio_<axis>`` when the config does not set it.
DEFAULT_DAMPING_RATIO = 0.1
#: Klipper's EI tolerance, ``1 / SHAPER_VIBRATION_REDUCTION``.
_VTOL = 1.0 / 20.0


def _damped(frequency, damping_ratio):
    root = np.sqrt(1.0 - damping_ratio**2)
    return np.exp(-damping_ratio * np.pi / root), 1.0 / (frequency * root), root


def _normalised(amps, times):
    amps = np.asarray(amps, dtype=float)
    return amps / amps.sum(), np.asarray(times, dtype=float)


def _zv(f, z, clocked):
    k, td, _ = _damped(f, z)
    return _normalised([1.0, k], [0.0, 0.5 * td])


def _zvd(f, z, clocked):
    k, td, _ = _damped(f, z)
    return _normalised([1.0, 2.0 * k, k * k], [0.0, 0.5 * td, td])


def _mzv(f, z, clocked):
    _, td, root = _damped(f, z)
    k = np.exp(-0.75 * z * np.pi / root)
    a = 1.0 - 1.0 / np.sqrt(2.0)
    return _normalised([a, (np.sqrt(2.0) - 1.0) * k, a * k * k], [0.0, 0.375 * td, 0.75 * td])


def _ei(f, z, clocked):
    # The damped EI fit at Klipper's V = 1/20 for every zeta, 0 included (the library switches
    # to the exact undamped EI at zeta = 0).
    _, td, _ = _damped(f, z)
    zeta_pow, v = z ** np.arange(3), _VTOL
    a1 = float(zeta_pow @ (np.array(EI_A1) @ [1.0, v]))
    a3 = float(zeta_pow @ (np.array(EI_A3) @ [1.0, v]))
    t2 = float(np.array([1.0, v, v * v]) @ np.array(EI_T2) @ z ** np.arange(4))
    return _normalised([a1, 1.0 - a1 - a3, a3], [0.0, t2 * td, td])


def cubic_fit(rows, z):
    """``rows @ [1, z, z^2, z^3]``: the published cubic fits in the damping ratio."""
    return np.asarray(rows, dtype=float) @ (z ** np.arange(4))


def _ei2(f, z, clocked):
    # Singhose, Porter, Tuttle & Singer 1997, times in undamped periods 1 / f.
    return _normalised(cubic_fit(EI2_A, z), np.append(0.0, cubic_fit(EI2_T, z)) / f)


def _ei3(f, z, clocked):
    return _normalised(cubic_fit(EI3_A, z), np.append(0.0, cubic_fit(EI3_T, z)) / f)


def _types(max_damping):
    spec = (("zv", _zv, 2), ("mzv", _mzv, 3), ("zvd", _zvd, 3), ("ei", _ei, 3),
            ("2hump_ei", _ei2, 4), ("3hump_ei", _ei3, 5))  # fmt: skip
    return MappingProxyType(
        {
            name: NamedType(name, n, build, (1.0, 1000.0), (0.0, max_damping[name]))
            for name, build, n in spec
        }
    )


#: Klipper's own ``max_damping_ratio`` per type (``INPUT_SHAPERS`` in ``shaper_defs.py``); the
#: search stays inside it, the reader accepts what the config accepts (``[0, 1]``).
_MAX_DAMPING = {"zv": 0.99, "mzv": 0.99, "zvd": 0.99, "ei": 0.4, "2hump_ei": 0.3, "3hump_ei": 0.2}
KLIPPER_TYPES = _types(_MAX_DAMPING)


def config_entries(text: str) -> dict[str, str]:
    """Keys -> values from config lines (``key: value`` / ``key = value``) and G-code words."""
    out: dict[str, str] = {}
    key = None
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].split(";", 1)[0].rstrip()
        if not line.strip() or line.strip().startswith("["):
            key = None
            continue
        if raw[:1].isspace() and key is not None:  # continuation line of a list
            out[key] += "," + line.strip()
            continue
        m = re.match(r"\s*([A-Za-z_][\w]*)\s*[:=]\s*(.*)$", line)
        if m and not re.match(r"\s*SET_INPUT_SHAPER\b", line, re.I):
            key = m.group(1).lower()
            out[key] = m.group(2).strip()
            continue
        key = None
        if re.match(r"\s*SET_INPUT_SHAPER\b", line, re.I):
            for k, v in re.findall(r"\b([A-Za-z_]+)=(\S+)", line):
                out[k.lower()] = v
    return out


class Klipper(Target):
    """Mainline Klipper: named shapers only (see the module docstring for the release)."""

    name = "klipper"
    release = "Klipper mainline v0.12 (klippy/extras/shaper_defs.py, input_shaper.py)"
    suffix = ".cfg"
    axes = ("x", "y")
    named_types = KLIPPER_TYPES
    accepts_custom = False

    def write_named(self, form: NamedForm, axis: str) -> str:
        up = axis.upper()
        f, z = number(form.frequency), number(form.damping_ratio)
        return (
            f"# {self.release}: executes the firmware's own {form.type.name} shaper.\n"
            f"# At run time: SET_INPUT_SHAPER SHAPER_TYPE_{up}={form.type.name} "
            f"SHAPER_FREQ_{up}={f} DAMPING_RATIO_{up}={z}\n"
            "[input_shaper]\n"
            f"shaper_type_{axis}: {form.type.name}\n"
            f"shaper_freq_{axis}: {f}\n"
            f"damping_ratio_{axis}: {z}\n"
        )

    def _axis_of(self, entries: dict, axis: str | None, key: str) -> str:
        if axis is not None:
            return self.check_axis(axis)
        for a in self.axes:
            if f"{key}_{a}" in entries:
                return a
        if key in entries:  # ``shaper_type`` without an axis applies to both
            return self.axes[0]
        raise FirmwareConfigError(f"no {key}_x or {key}_y entry found (an [input_shaper] section)")

    def read(self, text: str, axis: str | None = None) -> Shaper:
        """The shaper Klipper executes for an ``[input_shaper]`` section or ``SET_INPUT_SHAPER``.

        Parameters
        ----------
        text : str
            Config lines ``shaper_type_<axis>: ...`` (or ``=``), or a ``SET_INPUT_SHAPER``
            command; ``#`` and ``;`` start comments. ``shaper_type`` defaults to ``mzv`` and
            ``damping_ratio_<axis>`` to 0.1, as in Klipper.
        axis : str, optional
            ``x`` or ``y``; ``None`` reads the first axis the text sets a type for.

        Returns
        -------
        Shaper
            Klipper's formula for the type (module docstring), ΣA = 1, first impulse at 0.

        Raises
        ------
        FirmwareConfigError
            No ``shaper_type`` entry while ``axis`` is ``None``, a type Klipper does not have
            (``custom`` included), no frequency, or a damping ratio outside [0, 1).
        """
        entries = config_entries(text)
        axis = self._axis_of(entries, axis, "shaper_type")
        kind = entries.get(f"shaper_type_{axis}", entries.get("shaper_type", "mzv")).lower()
        return self.read_entries(entries, axis, kind)

    def read_entries(self, entries: dict, axis: str, kind: str) -> Shaper:
        """The named shaper ``kind`` that Klipper builds from parsed config entries.

        Parameters
        ----------
        entries : dict of str to str
            Lower-case keys and their text values (:func:`config_entries`); the per-axis
            ``shaper_freq_<axis>`` / ``damping_ratio_<axis>`` win over the axis-less ones.
        axis : str
            ``x`` or ``y``, lower case.
        kind : str
            The type, lower case, as ``shaper_type_<axis>`` names it.

        Returns
        -------
        Shaper
            ΣA = 1, first impulse at 0.

        Raises
        ------
        FirmwareConfigError
            As :meth:`read`.
        """
        if kind not in self.named_types:
            raise FirmwareConfigError(f"Unsupported shaper type: {kind}")
        freq = _float(entries, f"shaper_freq_{axis}", entries.get("shaper_freq"))
        zeta = _float(entries, f"damping_ratio_{axis}", entries.get("damping_ratio"))
        zeta = DEFAULT_DAMPING_RATIO if zeta is None else zeta
        if freq is None or freq <= 0:
            raise FirmwareConfigError(f"shaper_freq_{axis} must be set > 0 (0 disables shaping)")
        if not 0.0 <= zeta < 1.0:
            raise FirmwareConfigError(f"damping_ratio_{axis} must be in [0, 1), got {zeta!r}")
        nt = self.named_types[kind]
        amps, times = nt.build(freq, zeta, True)
        return Shaper.from_impulses(amps, times, name=kind).normalized()


def _float(entries: dict, key: str, fallback: str | None = None) -> float | None:
    value = entries.get(key, fallback)
    if value is None:
        return None
    try:
        return float(value)
    except ValueError:
        raise FirmwareConfigError(f"{key} must be a number, got {value!r}") from None
