"""What the closed-form shapers share: the validated design mode and the published fits' range.

A shaper built from a published curve fit (EI when damped, the multi-hump EI and
unity-magnitude shapers) is valid for ``damping_ratio`` up to :data:`FIT_MAX_DAMPING`; the
multi-hump fits are for the one tolerance :data:`FIT_TOLERANCE`.
"""

from __future__ import annotations

import numpy as np

from ..core.validation import check_damping_ratio, check_frequency

__all__ = ["FIT_TOLERANCE", "FIT_MAX_DAMPING", "design_mode", "polynomial"]

#: Tolerance the published damped fits of the multi-hump EI shapers were made for.
FIT_TOLERANCE = 0.05
#: Largest damping ratio accepted by the shapers built from published curve fits. Checked here
#: on [0, 0.3]: amplitudes stay positive and the humps within 15 % of the tolerance; beyond it
#: the fits degrade fast (negative EI amplitudes from zeta = 0.31 to 0.58).
FIT_MAX_DAMPING = 0.3


def design_mode(frequency, damping_ratio, fitted: bool = False):
    """Validated ``(f, zeta, K, T_d)``: Hz, ratio, ``exp(-zeta pi / sqrt(1-zeta^2))``, seconds.

    Parameters
    ----------
    frequency : float
        Design frequency in Hz (a scalar).
    damping_ratio : float
        Design damping ratio in ``[0, 1)`` (a scalar).
    fitted : bool
        The shaper uses a published curve fit when damped, valid up to
        :data:`FIT_MAX_DAMPING`: a heavier damping ratio is refused.

    Raises
    ------
    ValueError
        Naming the argument that is not a valid scalar mode (or beyond the fits' range).
    """
    f = check_frequency(frequency)
    z = check_damping_ratio(damping_ratio)
    if f.ndim or z.ndim:
        raise ValueError(
            "frequency and damping_ratio must be scalars for a library shaper, "
            f"got shapes {f.shape} and {z.shape}"
        )
    f, z = float(f), float(z)
    if fitted and z > FIT_MAX_DAMPING:
        raise ValueError(
            f"damping_ratio must be <= {FIT_MAX_DAMPING} for a shaper built from a published "
            f"curve fit, got {z!r}; design one for heavier damping with sd.design"
        )
    root = np.sqrt(1.0 - z * z)
    return f, z, float(np.exp(-z * np.pi / root)), 1.0 / (f * root)


def polynomial(coefficients, x):
    """``c0 + c1 x + c2 x^2 + ...`` for each row of ``coefficients``.

    Parameters
    ----------
    coefficients : array_like, shape (rows, degree + 1)
        One polynomial per row, lowest power first (the layout of the published fit tables).
    x : float
        Where to evaluate them (the damping ratio, for the fits).
    """
    c = np.asarray(coefficients, dtype=float)
    return c @ x ** np.arange(c.shape[-1])
