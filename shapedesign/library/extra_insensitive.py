"""The extra-insensitive shapers EI, two-hump EI and three-hump EI, and their published fits.

Undamped each is exact; damped, each uses the published curve fit in ``zeta`` (the tables below,
also what firmware executes), valid up to :data:`~shapedesign.library.mode.FIT_MAX_DAMPING`.
"""

from __future__ import annotations

import numpy as np

from ..core import validation
from ..shaper import Shaper
from .mode import FIT_TOLERANCE, design_mode, polynomial

__all__ = ["EI_A1", "EI_A3", "EI_T2", "EI2_T", "EI2_A", "EI3_T", "EI3_A", "ei", "ei2", "ei3"]

# Damped fit of the EI shaper (Singhose, Seering & Singer 1994), rows A1, A3; columns are the
# coefficients of [1, zeta, zeta^2], each a pair (constant, multiplier of V).
EI_A1 = ((0.24968, 0.24961), (0.80008, 1.23328), (0.49599, 3.17316))
EI_A3 = ((0.25149, 0.21474), (-0.83249, 1.41498), (0.85181, -4.90094))
# t2 / T_d: columns [1, zeta, zeta^2, zeta^3]; rows: multipliers of 1, V, V^2.
EI_T2 = (
    (0.4999, 0.0, 0.0, 0.0),
    (0.0, 0.46159, 4.26169, 1.75601),
    (0.0, 8.57843, -108.644, 336.989),
)


def ei(frequency: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Extra-insensitive (EI) shaper (Singhose, Seering & Singer 1994).

    Undamped, exact: ``A = [(1+V)/4, (1-V)/2, (1+V)/4]`` at ``[0, T/2, T]`` with
    ``V = tolerance``; then ``V(f) = tolerance`` and ``dV/df = 0`` at the design frequency,
    with zeros on either side (``r = 0.859951, 1.140049`` at 5 %) and ``I(5%) = 0.399451``.

    Damped (``damping_ratio > 0``): the published quadratic / cubic curve fit in ``V`` and
    ``zeta``. It is accurate to about 1-2 % and slightly exceeds its own tolerance: at
    ``zeta = 0.1``, 5 % it gives a hump of 0.0506. The fit at ``zeta = 0`` differs from the exact
    undamped shaper by about 3e-4 in ``A_1``, so ``ei`` is marginally discontinuous at 0.

    Parameters
    ----------
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 0.3]`` (:data:`FIT_MAX_DAMPING`, the fit's range).
    tolerance : float
        Vibration limit ``Vtol`` in ``(0, 1)``, e.g. 0.05 for 5 %.

    Returns
    -------
    Shaper
        Three positive impulses over one damped period.
    """
    _, z, _, td = design_mode(frequency, damping_ratio, fitted=True)
    v = validation.tolerance(tolerance)
    if z == 0.0:
        amps = np.array([(1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0])
        return Shaper(amps, np.array([0.0, 0.5, 1.0]) * td, name="EI")
    zeta_pow = z ** np.arange(3)
    a1 = float(zeta_pow @ (np.array(EI_A1) @ [1.0, v]))
    a3 = float(zeta_pow @ (np.array(EI_A3) @ [1.0, v]))
    t2 = float(np.array([1.0, v, v * v]) @ np.array(EI_T2) @ z ** np.arange(4))
    return Shaper([a1, 1.0 - a1 - a3, a3], [0.0, t2 * td, td], name="EI")


# Damped cubic fits of the multi-hump EI shapers at 5 % (Singhose, Porter, Tuttle & Singer 1997):
# rows are t_2.. (in undamped periods) and A_1..; columns the coefficients of [1, z, z^2, z^3].
EI2_T = (
    (0.49890, 0.16270, -0.54262, 6.16180),
    (0.99748, 0.18382, -1.58270, 8.17120),
    (1.49920, -0.09297, -0.28338, 1.85710),
)
EI2_A = (
    (0.16054, 0.76699, 2.26560, -1.22750),
    (0.33911, 0.45081, -2.58080, 1.73650),
    (0.34089, -0.61533, -0.68765, 0.42261),
    (0.15997, -0.60246, 1.00280, -0.93145),
)
EI3_T = (
    (0.49974, 0.23834, 0.44559, 12.4720),
    (0.99849, 0.29808, -2.36460, 23.3990),
    (1.49870, 0.10306, -2.01390, 17.0320),
    (1.99960, -0.28231, 0.61536, 5.40450),
)
EI3_A = (
    (0.11275, 0.76632, 3.29160, -1.44380),
    (0.23698, 0.61164, -2.57850, 4.85220),
    (0.30008, -0.19062, -2.14560, 0.13744),
    (0.23775, -0.73297, 0.46885, -2.08650),
    (0.11244, -0.45439, 0.96382, -1.46000),
)


def _multi_hump(name, exact, t_fit, a_fit, frequency, damping_ratio, tolerance):
    f, z, _, td = design_mode(frequency, damping_ratio, fitted=True)
    v = validation.tolerance(tolerance)
    if z == 0.0:
        amps = exact(v)
        return Shaper(amps, 0.5 * td * np.arange(amps.size), name=name)
    if abs(v - FIT_TOLERANCE) > 1e-12:
        raise ValueError(
            f"tolerance must be {FIT_TOLERANCE} for a damped {name} shaper (the published "
            f"fit is for 5 % only), got {tolerance!r}; use damping_ratio=0 or sd.design"
        )
    times = np.concatenate([[0.0], polynomial(t_fit, z) / f])
    amps = polynomial(a_fit, z)
    # The fitted amplitudes sum to 1.0005, not 1: normalise for unity DC gain.
    return Shaper(amps / amps.sum(), times, name=name)


def _ei2_exact(v):
    x = (v * v * (np.sqrt(1.0 - v * v) + 1.0)) ** (1.0 / 3.0)
    a1 = (3.0 * x * x + 2.0 * x + 3.0 * v * v) / (16.0 * x)
    return np.array([a1, 0.5 - a1, 0.5 - a1, a1])


def _ei3_exact(v):
    a1 = (1.0 + 3.0 * v + 2.0 * np.sqrt(2.0 * v * (v + 1.0))) / 16.0
    a2 = (1.0 - v) / 4.0
    return np.array([a1, a2, 1.0 - 2.0 * (a1 + a2), a2, a1])


def ei2(frequency: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Two-hump EI shaper (Singhose, Porter, Tuttle & Singer 1997).

    Undamped, exact: ``X = (V^2 (sqrt(1-V^2) + 1))^{1/3}``, ``A_1 = (3X^2 + 2X + 3V^2) / (16X)``,
    ``A = [A_1, 1/2 - A_1, 1/2 - A_1, A_1]`` at ``[0, T/2, T, 3T/2]``: ``V = 0`` at the design
    frequency and two humps of exactly ``V = tolerance`` (``I(5%) = 0.72454``).

    Damped: the published cubic fits in ``zeta`` for 5 % (so ``tolerance`` must be 0.05),
    normalised to unity DC gain. The fits are not exact: ``V`` at the design mode is small but
    not 0, and the humps exceed 5 % by up to about 10 % (0.0537 for the fit at ``zeta = 0``).

    Parameters
    ----------
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 0.3]`` (:data:`FIT_MAX_DAMPING`, the fits' range).
    tolerance : float
        ``Vtol`` in ``(0, 1)``; 0.05 when damped.
    """
    return _multi_hump("EI2", _ei2_exact, EI2_T, EI2_A, frequency, damping_ratio, tolerance)


def ei3(frequency: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Three-hump EI shaper (Singhose, Porter, Tuttle & Singer 1997).

    Undamped, exact: ``A_1 = (1 + 3V + 2 sqrt(2V(V+1))) / 16``, ``A_2 = (1 - V) / 4``,
    ``A_3 = 1 - 2(A_1 + A_2)``, ``A = [A_1, A_2, A_3, A_2, A_1]`` at ``[0, T/2, T, 3T/2, 2T]``:
    three humps of exactly ``V = tolerance``, the middle one at the design frequency
    (``I(5%) = 0.96389``).

    Damped: the published cubic fits for 5 % (``tolerance`` must be 0.05), normalised to unity
    DC gain; their humps exceed 5 % by up to about 10 % (0.0551 at ``zeta = 0.1``).

    Parameters
    ----------
    frequency, damping_ratio, tolerance : float
        As for :func:`ei2`.
    """
    return _multi_hump("EI3", _ei3_exact, EI3_T, EI3_A, frequency, damping_ratio, tolerance)
