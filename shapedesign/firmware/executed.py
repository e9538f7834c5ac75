"""What the firmware runs against what was given: the residual vibration of the executed shaper.

A firmware's clock (RepRapFirmware 3.6's 750 kHz step clock, Marlin FT_MOTION's 1 kHz
trajectory clock) and its own formulas can leave a shaper that looks the same impulse by
impulse but vibrates differently. :func:`vibration_change` compares the residual vibration
``V`` (``shapedesign.sensitivity``) of the executed shaper and of the given one over 0.5-2x the
shaper's frequency; :meth:`.base.Target.emit` refuses when they differ by more than
:data:`VIBRATION_TOLERANCE` anywhere there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sensitivity import residual_vibration
from ..shaper import Shaper

__all__ = [
    "VIBRATION_TOLERANCE",
    "VibrationChange",
    "vibration_change",
    "vibration_reason",
    "shaper_frequency",
]

#: Largest absolute change of ``V`` (0.005 = 0.5 % of an unshaped step's vibration) between the
#: given and the executed shaper that an emit accepts, anywhere on 0.5-2x the frequency.
VIBRATION_TOLERANCE = 0.005
#: Frequencies (per band) the comparison evaluates, geometrically spaced.
_POINTS = 241


@dataclass(frozen=True)
class VibrationChange:
    """The largest change of ``V`` between a given and an executed shaper.

    Attributes
    ----------
    difference : float
        ``max |V_executed - V_given|`` over the band and damping ratios (dimensionless).
    frequency : float
        Where it is largest, Hz.
    damping_ratio : float
        At which damping ratio.
    executed, given : float
        ``V`` of each there.
    band : tuple of float
        The band compared, Hz (0.5-2x the shaper's frequency).
    """

    difference: float
    frequency: float
    damping_ratio: float
    executed: float
    given: float
    band: tuple[float, float]

    def message(self, tolerance: float = VIBRATION_TOLERANCE) -> str:
        """A refusal naming the executed ``V``, the given one and the difference.

        Parameters
        ----------
        tolerance : float
            The limit the difference broke (dimensionless).

        Returns
        -------
        str
        """
        return (
            f"as executed it leaves V = {100 * self.executed:.2f} % at {self.frequency:.4g} Hz "
            f"(damping {self.damping_ratio:g}) where the given shaper leaves "
            f"{100 * self.given:.2f} %: a difference of {100 * self.difference:.2f} % "
            f"(limit {100 * tolerance:g} % on {self.band[0]:.4g}-{self.band[1]:.4g} Hz)"
        )


def shaper_frequency(shaper: Shaper) -> float:
    """The frequency a shaper is made for: where its undamped ``V`` is least, Hz.

    Searched over ``0.2/duration`` to ``5/duration`` (every classic shaper lasts 0.5-2 of its
    periods), then refined on a finer grid around the best point.

    Parameters
    ----------
    shaper : Shaper
        At least two impulses.

    Returns
    -------
    float
    """
    d = shaper.duration
    grid = np.geomspace(0.2 / d, 5.0 / d, 801)
    v = residual_vibration(shaper, grid)
    k = int(np.argmin(v))
    fine = np.linspace(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)], 201)
    return float(fine[np.argmin(residual_vibration(shaper, fine))])


def vibration_change(
    executed: Shaper,
    given: Shaper,
    frequency: float | None = None,
    damping_ratios=(0.0,),
) -> VibrationChange | None:
    """The largest change of ``V`` from ``given`` to ``executed`` on 0.5-2x ``frequency``.

    Parameters
    ----------
    executed : Shaper
        What the firmware runs (its reader's result).
    given : Shaper
        The shaper asked for.
    frequency : float, optional
        The shaper's frequency, Hz (a named form's ``F``); default :func:`shaper_frequency`
        of ``given``.
    damping_ratios : sequence of float
        Damping ratios compared (0 and the form's damping ratio, say).

    Returns
    -------
    VibrationChange or None
        ``None`` for a shaper of one impulse (no frequency to compare around).
    """
    if given.n_impulses < 2:
        return None
    f0 = shaper_frequency(given) if frequency is None else float(frequency)
    band = (0.5 * f0, 2.0 * f0)
    freqs = np.geomspace(*band, _POINTS)
    best = None
    for z in sorted(set(float(z) for z in damping_ratios)):
        ve = residual_vibration(executed, freqs, z)
        vg = residual_vibration(given, freqs, z)
        k = int(np.argmax(np.abs(ve - vg)))
        change = VibrationChange(
            float(abs(ve[k] - vg[k])), float(freqs[k]), z, float(ve[k]), float(vg[k]), band
        )
        if best is None or change.difference > best.difference:
            best = change
    return best


def vibration_reason(executed: Shaper, shaper: Shaper, form=None) -> str | None:
    """Why ``executed`` vibrates unlike ``shaper`` (``None`` when within 0.5 %).

    The residual vibration of both on 0.5-2x the shaper's frequency (the named form's
    frequency, else where its undamped ``V`` is least), undamped and at the form's damping
    ratio, must not differ by more than :data:`VIBRATION_TOLERANCE`.

    Parameters
    ----------
    executed : Shaper
        The shaper the firmware runs (its reader's result).
    shaper : Shaper
        The shaper given to :meth:`emit`.
    form : NamedForm, optional
        The named form written, if any.

    Returns
    -------
    str or None
        The refusal's reason, naming the executed ``V`` and the difference.
    """
    dampings = (0.0,) if form is None else (0.0, form.damping_ratio)
    freq = None if form is None else form.frequency
    change = vibration_change(executed, shaper, freq, dampings)
    if change is not None and change.difference > VIBRATION_TOLERANCE:
        return change.message()
    return None
