"""State-space realisations ``(A, B, C, D, dt)`` of the linear models :mod:`.interop` reads.

python-control's ``StateSpace`` / ``TransferFunction`` (only when python-control is already
loaded: a python-control model means it is), ``scipy.signal.lti`` / ``dlti`` and this library's
:class:`~shapedesign.plants.Plant` models; a transfer matrix is realised channel by channel.
"""

from __future__ import annotations

import sys
import warnings
from typing import Any

import numpy as np

from .base import Plant

__all__ = ["state_space_of", "sample_time_of"]


def _control_module():
    """python-control if it is loaded: a python-control model means it is (and importing it
    here would load matplotlib for nothing)."""
    return sys.modules.get("control")


def sample_time_of(value: Any, what: str) -> float | None:
    """Sample time of a model in seconds: ``None`` for continuous time.

    Parameters
    ----------
    value : float, bool or None
        The model's ``dt`` (python-control and scipy.signal spell continuous time ``None``,
        ``False`` or 0, and an unspecified sample time ``True``).
    what : str
        The model or argument named in an error message.

    Raises
    ------
    ValueError
        For ``dt=True`` or a sample time that is not a finite number of seconds > 0.
    """
    if value is None or value is False or value == 0:
        return None
    if value is True:
        raise ValueError(f"{what} is discrete with an unspecified sample time (dt=True); give dt")
    dt = float(value)
    if not np.isfinite(dt) or dt <= 0:
        raise ValueError(f"{what} has sample time dt={value!r}; expected a number of seconds > 0")
    return dt


def _tf_blocks(num, den):
    """State space of a transfer matrix ``num[i][j] / den[i][j]``, one block per channel."""
    from scipy.signal import BadCoefficients, tf2ss

    n_out, n_in = len(num), len(num[0])
    blocks = []
    for i in range(n_out):
        for j in range(n_in):
            with warnings.catch_warnings():
                # A model converted from state space carries ~1e-16 leading numerator terms;
                # scipy strips them and warns, the realisation is still exact.
                warnings.simplefilter("ignore", BadCoefficients)
                a, b, c, d = tf2ss(np.atleast_1d(num[i][j]), np.atleast_1d(den[i][j]))
            blocks.append((i, j, a, b, c, d))
    n = sum(a.shape[0] for *_, a, _b, _c, _d in blocks)
    A, B, C = np.zeros((n, n)), np.zeros((n, n_in)), np.zeros((n_out, n))
    D = np.zeros((n_out, n_in))
    k = 0
    for i, j, a, b, c, d in blocks:
        r = a.shape[0]
        A[k : k + r, k : k + r] = a
        B[k : k + r, j] = b[:, 0]
        C[i, k : k + r] = c[0]
        D[i, j] = d[0, 0]
        k += r
    return A, B, C, D


def state_space_of(
    system: Any,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]:
    """A state-space realisation ``(A, B, C, D, dt)`` of a linear model.

    Parameters
    ----------
    system : control.StateSpace, control.TransferFunction, scipy.signal.lti, scipy.signal.dlti \
or Plant
        ``dt`` is ``None`` for continuous time, else the sample time in seconds.

    Raises
    ------
    TypeError
        For any other object.
    ValueError
        For a discrete model without a numeric sample time, or a non-finite matrix.
    """
    from scipy import signal

    control = _control_module()
    name = type(system).__name__
    if isinstance(system, Plant):
        mats = (system.A, system.B, system.C, system.D)
        dt = getattr(system, "sample_time", None) if system.is_discrete else None
    elif control is not None and isinstance(system, control.StateSpace):
        mats, dt = (system.A, system.B, system.C, system.D), sample_time_of(system.dt, name)
    elif control is not None and isinstance(system, control.TransferFunction):
        mats, dt = _tf_blocks(system.num, system.den), sample_time_of(system.dt, name)
    elif isinstance(system, (signal.lti, signal.dlti)):
        ss = system.to_ss()
        mats = (ss.A, ss.B, ss.C, ss.D)
        dt = sample_time_of(system.dt, name) if isinstance(system, signal.dlti) else None
    else:
        raise TypeError(
            f"system must be a control.StateSpace/TransferFunction, a scipy.signal lti/dlti or "
            f"a shapedesign Plant, got {name}"
        )
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in mats)
    if not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise ValueError(f"{name} has non-finite entries in its state-space matrices")
    return A, B, C, D, dt
