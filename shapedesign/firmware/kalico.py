"""Kalico (a Klipper fork): main (f2532ee3, 2026-07-19) and bleeding-edge-v2 (e0a57a0b).

Restated in our words from ``shared/reference/firmware.md`` (the releases' own numbers are in
the conformance data the tests load):

- **main** (``kalico``): Klipper's named types with the *old* EI closed forms, no parameters,
  no damping caps, a 25-pulse table, and **no custom type**; the config's type name is
  case-sensitive.
- **bleeding-edge-v2** (``kalico-bleeding-edge``, 2026-06-19): the new EI fits, but its
  ``3hump_ei`` keeps the missing-comma row (:mod:`.klipper_defs`); ``shaper_type`` is
  lower-cased; ``shaper_type_<axis>: custom`` (a3ff7f49) with ``shaper_a_<axis>: a1, a2, ...``
  and ``shaper_t_<axis>: t1, t2, ...`` (s), separated by commas or newlines. Its checks, in
  order: every ``|a| >= 0.001`` (negative allowed), ``sum(a) >= 0.001``, times non-decreasing,
  equal counts, duration ``>= 0.001`` s (more than one pulse) and ``<= 0.2`` s. Its pulse table
  holds **5** pulses: a sixth passes those checks and fails when the shaper is set up. The
  step generator divides the amplitudes by their sum; times are doubles.
"""

from __future__ import annotations

import numpy as np

from ..shaper import Shaper
from .base import FirmwareConfigError, numbers
from .klipper import Klipper, named_table
from .klipper_config import config_entries

__all__ = ["Kalico", "KalicoBleedingEdge"]


class Kalico(Klipper):
    """Kalico main f2532ee3 (2026-07-19): named types only, the old EI forms."""

    name = "kalico"
    release = "Kalico main f2532ee3 (2026-07-19)"
    forms = "old"
    damping_caps = None
    parameterised = False
    pulse_capacity = 25
    strictly_increasing = False
    named_types = named_table("old", None, v_tol=False)


class KalicoBleedingEdge(Klipper):
    """Kalico bleeding-edge-v2 e0a57a0b (2026-06-19): new EI forms, custom lists of ≤ 5."""

    name = "kalico-bleeding-edge"
    release = "Kalico bleeding-edge-v2 e0a57a0b (2026-06-19)"
    forms = "new-typo"
    damping_caps = None
    parameterised = False
    pulse_capacity = 5
    strictly_increasing = False
    config_lowercase = True
    named_types = named_table("new-typo", None, v_tol=False)
    accepts_custom = True
    max_impulses = 5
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
        """The shaper bleeding-edge-v2 executes for an ``[input_shaper]`` section or command.

        Parameters
        ----------
        text : str
            Klipper's named-type entries, or ``shaper_type_<axis>: custom`` with
            ``shaper_a_<axis>`` (amplitudes) and ``shaper_t_<axis>`` (times, s), separated by
            commas or newlines (a list may continue on indented lines).
        axis : str, optional
            ``x`` or ``y``; ``None`` reads the first axis the text configures.

        Returns
        -------
        Shaper
            For ``custom``: the amplitudes divided by their sum and the times shifted to the
            first, as the step generator applies them; otherwise the release's named type.

        Raises
        ------
        FirmwareConfigError
            A list the release rejects (module docstring), more than 5 pulses (its table),
            or as :meth:`Klipper.read`.
        """
        entries = config_entries(text)
        axis = self.axis_of(entries, axis, ("shaper_type", "shaper_a"))
        kind = self.type_value(entries, axis)
        if kind.strip() == "custom":
            return self._read_custom(entries, axis)
        return self.read_entries(entries, axis, kind)

    def _read_custom(self, entries: dict, axis: str) -> Shaper:
        if f"shaper_a_{axis}" not in entries or f"shaper_t_{axis}" not in entries:
            raise FirmwareConfigError(f"custom shaper needs shaper_a_{axis} and shaper_t_{axis}")
        a = numbers(entries[f"shaper_a_{axis}"], ",", f"shaper_a_{axis}")
        if np.min(np.abs(a)) < self.min_amplitude:
            raise FirmwareConfigError("All shaper A coefficients must be non-zero (|a| >= 0.001)")
        if a.sum() < 0.001:
            raise FirmwareConfigError("Shaper A parameter must sum up to a positive number")
        t = numbers(entries[f"shaper_t_{axis}"], ",", f"shaper_t_{axis}")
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
        self._check_table(t)
        return Shaper.from_impulses(a / a.sum(), t - t[0], name="custom")
