"""python-control and scipy.signal interop: modes of an LTI model, and LTI models as plants.

:func:`modes_from` reads the lightly damped modes of a linear model, a ``control.StateSpace`` /
``control.TransferFunction`` (python-control, the optional extra ``shapedesign[control]``), a
``scipy.signal.lti`` / ``dlti`` or one of this library's :class:`~shapedesign.plants.Plant`
models, and returns them as spec :class:`~shapedesign.spec.Mode` entries ready for
:class:`~shapedesign.ShaperSpec` (:mod:`.participation` adds a multi-input model's modal input
gains). :func:`as_plant` wraps a model as an :class:`LTIPlant`, so
:func:`~shapedesign.plants.simulate` runs commands through it (the exact zero-order-hold
recurrence, or a discrete model's own steps) and measures each mode's residual vibration.

The rooms behind it: :mod:`.realisation` (a model's state-space matrices), :mod:`.modal` (its
poles, residues and step amplitudes: every :class:`SystemMode`), :mod:`.lti` (:class:`LTIPlant`).
Frequencies are in Hz (``|p| / 2 pi``), damping ratios are ``-Re p / |p|``. The spec calls
:func:`modes_from` for a problem file's ``plant``; the modes are built with the spec's mode
room alone (:mod:`shapedesign.spec.modes`, which imports no plant), so no import circle forms.
"""

from __future__ import annotations

from typing import Any

from ..spec.modes import Mode
from .lti import LTIPlant, as_plant
from .modal import SystemMode, system_modes
from .realisation import state_space_of

__all__ = [
    "SystemMode",
    "ModeList",
    "LTIPlant",
    "modes_from",
    "system_modes",
    "as_plant",
    "state_space_of",
]


class ModeList(list):
    """The spec modes :func:`modes_from` found: a list of :class:`~shapedesign.spec.Mode`.

    Use it wherever a list of modes goes (``ShaperSpec(modes=...)``). Besides the modes it
    carries ``system_modes``: every :class:`SystemMode` of the model, included or not, in order of
    frequency; ``notes``: one line for each mode left out, saying why.

    Parameters
    ----------
    modes : iterable of Mode
        The spec modes, one per included system mode, lowest frequency first.
    system_modes : tuple of SystemMode
        Every pole (pair) of the model, included or not, lowest frequency first.
    """

    system_modes: tuple[SystemMode, ...]

    def __init__(self, modes=(), system_modes: tuple[SystemMode, ...] = ()):
        super().__init__(modes)
        self.system_modes = tuple(system_modes)

    @property
    def included(self) -> tuple[SystemMode, ...]:
        """The :class:`SystemMode` behind each returned spec mode, in the same order."""
        return tuple(m for m in self.system_modes if m.included)

    @property
    def notes(self) -> tuple[str, ...]:
        """Why each left-out mode was left out, one line per mode (its frequency first)."""
        return tuple(m.note for m in self.system_modes if not m.included)


def modes_from(
    system: Any,
    *,
    tolerance: float | None = 0.05,
    uncertainty: float = 0.0,
    zero_vibration: bool = False,
    max_damping_ratio: float = 0.3,
    min_participation: float = 0.01,
) -> ModeList:
    """The lightly damped modes of a linear model, as spec modes.

    A pole pair ``p, conj(p)`` becomes a mode of frequency ``|p| / 2 pi`` Hz and damping ratio
    ``-Re p / |p|`` when all of these hold (the inclusion rule):

    - it is not a rigid-body mode: ``|p| > 1e-6 max |p_k|`` (a free mass or an integrator moves
      the machine, it does not vibrate; such modes are skipped with a note);
    - it is stable, oscillatory (``Im p > 0``) and below the Nyquist frequency of a discrete
      model;
    - it is lightly damped: ``damping_ratio <= max_damping_ratio``;
    - it is excited: its step-response oscillation ``2 max_ij |R_ij / p|`` is at least
      ``min_participation`` times the largest among the oscillatory modes (a mode the inputs do
      not reach, or the outputs do not see, needs no shaping).

    Parameters
    ----------
    system : control.StateSpace, control.TransferFunction, scipy.signal.lti, scipy.signal.dlti \
or Plant
        The model, continuous or discrete (discrete poles ``z`` map to ``s = log(z) / dt``).
    tolerance : float or None
        Residual vibration each mode must stay below over its band (0.05 = 5 %); ``None`` with
        ``zero_vibration`` for exact zeros only.
    uncertainty : float
        Relative half-width of each mode's frequency band: ``f (1 -+ uncertainty)``; 0 gives a
        single frequency. In ``[0, 1)``.
    zero_vibration : bool
        Also ask for exact zero vibration at each nominal mode.
    max_damping_ratio : float
        Largest damping ratio that counts as lightly damped, in ``[0, 1)``.
    min_participation : float
        Smallest participation (step-response oscillation relative to the strongest mode) that
        counts as excited, in ``[0, 1]``.

    Returns
    -------
    ModeList
        A list of :class:`~shapedesign.spec.Mode`, lowest frequency first (for a model with
        several inputs, :func:`shapedesign.plants.participation.input_modes` adds each mode's
        ``participation``), with
        ``.system_modes`` (every pole pair with its residue, amplitude and participation) and
        ``.notes`` (why each left-out mode was left out).

    Raises
    ------
    TypeError
        If ``system`` is not a supported model.
    ValueError
        For an argument out of range, or a discrete model without a numeric sample time.

    Examples
    --------
    >>> import scipy.signal
    >>> w = 2 * 3.141592653589793 * 2.0
    >>> modes = modes_from(scipy.signal.lti([w * w], [1, 0.1 * w, w * w]))
    >>> round(modes[0].frequency, 9), round(modes[0].damping_ratio, 9)
    (2.0, 0.05)
    """
    if not 0.0 <= float(uncertainty) < 1.0:
        raise ValueError(f"uncertainty must lie in [0, 1), got {uncertainty!r}")
    if tolerance is None and not zero_vibration:
        raise ValueError("give a tolerance, or zero_vibration=True")
    found = system_modes(system, max_damping_ratio, min_participation)
    modes = [
        Mode(**_mode_fields(m, tolerance, uncertainty, zero_vibration)) for m in found if m.included
    ]
    return ModeList(modes, found)


def _mode_fields(
    mode: SystemMode, tolerance: float | None, uncertainty: float, zero_vibration: bool
) -> dict:
    """The fields of the spec mode for one included :class:`SystemMode` (plain data).

    Parameters
    ----------
    mode : SystemMode
        Its ``frequency`` (Hz) and ``damping_ratio``.
    tolerance, uncertainty, zero_vibration
        As in :func:`modes_from`.

    Returns
    -------
    dict
        ``frequency`` (Hz, or ``{"min", "max"}`` over ``f (1 -+ uncertainty)``),
        ``damping_ratio`` and, where they apply, ``nominal_frequency``, ``tolerance`` and
        ``zero_vibration``.
    """
    f = mode.frequency
    band: float | dict = (
        f if uncertainty == 0 else {"min": f * (1 - uncertainty), "max": f * (1 + uncertainty)}
    )
    fields: dict = {"frequency": band, "damping_ratio": mode.damping_ratio}
    if uncertainty:
        fields["nominal_frequency"] = f
    if tolerance is not None:
        fields["tolerance"] = tolerance
    if zero_vibration:
        fields["zero_vibration"] = True
    return fields
