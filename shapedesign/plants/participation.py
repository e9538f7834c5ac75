"""Modal input gains of a multi-input linear model: the ``participation`` of a multi-input spec.

:func:`shapedesign.modes_from` finds a model's lightly damped modes and the residue ``R`` of
each (``G(s) = D + sum_i R_i / (s - p_i)``, :mod:`.interop`). For a simple pole the residue has
rank one, ``R = (C v)(w^H B) / (w^H v)``: every output sees the inputs in the same proportions
``w^H B``. A step on input ``j`` makes the mode oscillate in output ``o`` with the phasor
``2 R_oj / p``; when the inputs' phasors share one phase (up to sign: real mode shapes, e.g.
proportional damping), the mode's modal input gains are real numbers ``b_j`` with those signs --
what the multi-input residual vibration of :mod:`shapedesign.verify.multi` needs (Pao 1999).
"""

from __future__ import annotations

import numpy as np

__all__ = ["input_gains", "input_modes"]

# Largest imaginary part (relative to the largest gain) of a real participation vector.
_PHASE_TOLERANCE = 1e-6


def input_gains(system_mode, n_inputs: int) -> list[float]:
    """Real modal input gains ``b_j`` of one mode of a model, one per input.

    Parameters
    ----------
    system_mode : SystemMode
        A mode of :func:`shapedesign.plants.interop.system_modes` (its ``residue``, shape
        (n_outputs, n_inputs), and ``amplitude``).
    n_inputs : int
        Inputs the spec shapes; must equal the model's.

    Returns
    -------
    list of float
        Signed gains scaled so that the largest magnitude is the mode's step-response
        oscillation amplitude (the output's unit per unit input), read at the output that sees
        the mode most.

    Raises
    ------
    ValueError
        If the model has another number of inputs, or its inputs excite the mode with phases
        that differ by other than 0 or 180 degrees (non-proportional damping): no real gains
        describe it then.
    """
    residue = np.asarray(system_mode.residue)
    if residue.shape[1] != n_inputs:
        raise ValueError(f"the plant model has {residue.shape[1]} input(s), inputs is {n_inputs}")
    row = residue[int(np.argmax(np.abs(residue).max(axis=1)))]
    largest = float(np.abs(row).max())
    if largest == 0.0:
        return [0.0] * n_inputs
    rotated = row * np.exp(-1j * np.angle(row[int(np.argmax(np.abs(row)))]))
    if float(np.abs(rotated.imag).max()) > _PHASE_TOLERANCE * largest:
        raise ValueError(
            f"the inputs excite the {system_mode.frequency:.6g} Hz mode with different phases "
            "(not a real mode shape, e.g. non-proportional damping); give each mode's "
            "participation explicitly"
        )
    return [float(x) for x in rotated.real / largest * system_mode.amplitude]


def input_modes(system, n_inputs: int | None = None, **options):
    """:func:`shapedesign.modes_from` with each mode's ``participation`` filled in.

    Parameters
    ----------
    system
        A multi-input model :func:`shapedesign.modes_from` accepts (python-control, scipy.signal
        or a :class:`~shapedesign.plants.Plant`).
    n_inputs : int, optional
        The spec's ``inputs``; default the model's input count.
    **options
        Passed to :func:`shapedesign.modes_from` (``tolerance``, ``uncertainty``, ...).

    Returns
    -------
    list of Mode
        Ready for ``ShaperSpec(inputs=n_inputs, modes=...)``.
    """
    from .interop import modes_from

    modes = modes_from(system, **options)
    included = modes.included
    if n_inputs is None:
        n_inputs = int(np.asarray(included[0].residue).shape[1]) if included else 1
    return [
        m.model_copy(update={"participation": input_gains(s, n_inputs)})
        for m, s in zip(modes, included, strict=True)
    ]
