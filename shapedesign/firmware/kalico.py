"""Kalico (a Klipper fork): Klipper's named types plus ``shaper_type_<axis>: custom``.

Model of Kalico's ``klippy/extras/input_shaper.py`` (2025 main): a custom shaper is
``shaper_a_<axis>: a1, a2, ...`` and ``shaper_t_<axis>: t1, t2, ...`` (seconds) on x or y.
The config is rejected unless both lists have the same length, the times are sorted, every
``|a| >= 0.001``, ``sum(a) >= 0.001``, the duration ``t_N - t_1`` is at least 0.001 s (with more
than one impulse) and at most 0.2 s, and there are at most 25 impulses. Negative amplitudes
are allowed. The step generator divides the amplitudes by their sum and shifts the times to
the first; times are doubles (no clock rounding).
"""

from __future__ import annotations

import numpy as np

from ..shaper import Shaper
from .base import FirmwareConfigError, numbers
from .klipper import Klipper, config_entries

__all__ = ["Kalico"]


class Kalico(Klipper):
    """Kalico: Klipper's named shapers and a custom impulse list of up to 25 impulses."""

    name = "kalico"
    release = "Kalico main 2025 (klippy/extras/input_shaper.py, shaper_type custom)"
    accepts_custom = True
    max_impulses = 25
    max_duration = 0.2
    min_duration = 0.001
    min_amplitude = 0.001

    def write_custom(self, shaper: Shaper, axis: str) -> str:
        a = [repr(float(x)) for x in shaper.amplitudes]
        t = [repr(float(x)) for x in shaper.times]
        up = axis.upper()
        return (
            f"# {self.release}: custom shaper {shaper.name or '(unnamed)'}, "
            f"{shaper.n_impulses} impulses over {shaper.duration:.6g} s; times in seconds.\n"
            f"# At run time: SET_INPUT_SHAPER SHAPER_TYPE_{up}=custom "
            f"SHAPER_A_{up}={','.join(a)} SHAPER_T_{up}={','.join(t)}\n"
            "[input_shaper]\n"
            f"shaper_type_{axis}: custom\n"
            f"shaper_a_{axis}: {', '.join(a)}\n"
            f"shaper_t_{axis}: {', '.join(t)}\n"
        )

    def read(self, text: str, axis: str | None = None) -> Shaper:
        """The shaper Kalico executes for an ``[input_shaper]`` section or ``SET_INPUT_SHAPER``.

        Parameters
        ----------
        text : str
            Klipper's named-type entries, or ``shaper_type_<axis>: custom`` with
            ``shaper_a_<axis>`` (amplitudes) and ``shaper_t_<axis>`` (times, s), comma
            separated; a list may continue on indented lines.
        axis : str, optional
            ``x`` or ``y``; ``None`` reads the first axis the text configures.

        Returns
        -------
        Shaper
            For ``custom``: the amplitudes divided by their sum and the times shifted to the
            first, as Kalico's step generator applies them; otherwise Klipper's named type.

        Raises
        ------
        FirmwareConfigError
            A list Kalico rejects (module docstring: counts, order, ``|a| >= 0.001``,
            ``sum(a) >= 0.001``, 1 ms to 0.2 s, at most 25 impulses), or as
            :meth:`Klipper.read`.
        """
        entries = config_entries(text)
        if axis is None:
            found = [
                a for a in self.axes if f"shaper_type_{a}" in entries or f"shaper_a_{a}" in entries
            ]
            axis = found[0] if found else self._axis_of(entries, None, "shaper_type")
        axis = self.check_axis(axis)
        kind = entries.get(f"shaper_type_{axis}", entries.get("shaper_type", "mzv")).lower()
        if kind == "custom":
            return self._read_custom(entries, axis)
        return self.read_entries(entries, axis, kind)

    def _read_custom(self, entries: dict, axis: str) -> Shaper:
        if f"shaper_a_{axis}" not in entries or f"shaper_t_{axis}" not in entries:
            raise FirmwareConfigError(f"custom shaper needs shaper_a_{axis} and shaper_t_{axis}")
        a = numbers(entries[f"shaper_a_{axis}"], ",", f"shaper_a_{axis}")
        t = numbers(entries[f"shaper_t_{axis}"], ",", f"shaper_t_{axis}")
        if np.min(np.abs(a)) < self.min_amplitude:
            raise FirmwareConfigError("All shaper A coefficients must be non-zero (|a| >= 0.001)")
        if a.sum() < 0.001:
            raise FirmwareConfigError("Shaper A parameter must sum up to a positive number")
        if np.any(np.diff(t) < 0):
            raise FirmwareConfigError(f"Shaper T parameter is not ordered: {t.tolist()}")
        if a.size != t.size:
            raise FirmwareConfigError(
                f"Shaper A and T parameters must have the same length: {a.size} vs {t.size}"
            )
        duration = float(t[-1] - t[0])
        if t.size > 1 and duration < self.min_duration:
            raise FirmwareConfigError(f"Shaper duration is too small ({duration:.6f} sec)")
        if duration > self.max_duration:
            raise FirmwareConfigError(f"Shaper duration is too large ({duration:.6f} sec)")
        if a.size > self.max_impulses:
            raise FirmwareConfigError(f"Too many shaper impulses ({a.size} > {self.max_impulses})")
        return Shaper.from_impulses(a / a.sum(), t - t[0], name="custom")
