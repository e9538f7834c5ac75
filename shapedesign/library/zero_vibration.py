"""The zero-vibration family: ZV, ZVD, ZVDD, ZVD^n (one formula, :func:`zvdn`) and MZV.

Every one is exact for every damping ratio: ``V = 0`` at the design mode.
"""

from __future__ import annotations

from math import comb

import numpy as np

from ..shaper import Shaper
from .mode import design_mode

__all__ = ["MAX_ZVDN_DERIVATIVES", "zvdn", "zv", "zvd", "zvdd", "zvddd", "mzv"]

#: Most zero derivatives :func:`zvdn` builds: the first and last impulses are ``2^-(n+1)`` of
#: the total (undamped), which drops below the double-precision resolution of the unit sum
#: (2^-52) past n = 50; a longer shaper only adds delay that no arithmetic can resolve.
MAX_ZVDN_DERIVATIVES = 50


def zvdn(n: int, frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZV shaper with ``n`` zero derivatives, ZVD^n (Singer & Seering 1990; Singhose Eq. 9.22).

    ``A_i = C(n+1, i) K^i / (1+K)^{n+1}``, ``t_i = i T_d / 2``, ``i = 0..n+1``: the ZV
    shaper convolved with itself ``n + 1`` times. Exact for every damping ratio: ``V`` and its
    first ``n`` derivatives with respect to frequency vanish at the design mode. Undamped,
    ``V(r) = |cos(pi r / 2)|^{n+1}`` with ``r`` the frequency ratio.

    Parameters
    ----------
    n : int
        Number of zero derivatives (0 = ZV, 1 = ZVD, 2 = ZVDD, ...), at most
        :data:`MAX_ZVDN_DERIVATIVES`.
    frequency : float
        Design frequency in Hz.
    damping_ratio : float
        Design damping ratio in ``[0, 1)``.

    Returns
    -------
    Shaper
        ``n + 2`` positive impulses over ``(n + 1) T_d / 2`` seconds.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be an integer >= 0, got {n!r}")
    if n > MAX_ZVDN_DERIVATIVES:
        raise ValueError(
            f"n must be <= {MAX_ZVDN_DERIVATIVES}, got {n!r}: the outer impulses of ZVD^n are "
            "2^-(n+1) of the total, below double precision beyond that (and the shaper would "
            "last (n + 1) / 2 periods)"
        )
    n = int(n)
    _, _, k, td = design_mode(frequency, damping_ratio)
    i = np.arange(n + 2)
    amps = np.array([comb(n + 1, j) * k**j for j in i]) / (1.0 + k) ** (n + 1)
    names = {0: "ZV", 1: "ZVD", 2: "ZVDD", 3: "ZVDDD"}
    return Shaper(amps, i * td / 2.0, name=names.get(n, f"ZVD{n}"))


def zv(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration shaper (Smith 1957; Singhose Eq. 9.13-9.20), ``zvdn(0, ...)``.

    Two impulses ``[1, K] / (1 + K)`` at ``[0, T_d / 2]``; exact for every damping ratio.

    Parameters
    ----------
    frequency, damping_ratio : float
        The mode to cancel: its frequency in Hz and damping ratio in ``[0, 1)``.
    """
    return zvdn(0, frequency, damping_ratio)


def zvd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration-and-derivative shaper (Singer & Seering 1990; Singhose Eq. 9.22).

    Three impulses ``[1, 2K, K^2] / (1 + K)^2`` at ``[0, T_d / 2, T_d]``; exact.

    Parameters
    ----------
    frequency, damping_ratio : float
        The mode, as for :func:`zv`; ``dV/df`` vanishes there too.
    """
    return zvdn(1, frequency, damping_ratio)


def zvdd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZVDD: zero vibration and two zero derivatives (Singer & Seering 1990); exact.

    Parameters
    ----------
    frequency, damping_ratio : float
        The mode where ``V`` and its first two derivatives in frequency vanish (Hz, ratio).
    """
    return zvdn(2, frequency, damping_ratio)


def zvddd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """ZVDDD: zero vibration and three zero derivatives (``zvdn(3, ...)``); exact.

    Parameters
    ----------
    frequency, damping_ratio : float
        As for :func:`zv`.
    """
    return zvdn(3, frequency, damping_ratio)


def mzv(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """MZV shaper as defined in Klipper's ``klippy/extras/shaper_defs.py``.

    ``A ∝ [1 - 1/√2, (√2 - 1) K', (1 - 1/√2) K'^2]`` with
    ``K' = exp(-0.75 zeta pi / sqrt(1 - zeta^2))`` at ``[0, 0.375, 0.75] T_d``: impulses
    spaced 3/8 of a period, so undamped ``V`` vanishes at ``r = 1`` and ``r = 5/3``. Exact zero at
    the design mode for every damping ratio; shorter (0.75 T_d) but less robust than ZVD.

    Parameters
    ----------
    frequency, damping_ratio : float
        The mode in Hz and its damping ratio in ``[0, 1)``, as Klipper's formula takes them.
    """
    _, z, _, td = design_mode(frequency, damping_ratio)
    kp = np.exp(-0.75 * z * np.pi / np.sqrt(1.0 - z * z))
    a = 1.0 - 1.0 / np.sqrt(2.0)
    amps = np.array([a, (np.sqrt(2.0) - 1.0) * kp, a * kp**2])
    return Shaper(amps / amps.sum(), np.array([0.0, 0.375, 0.75]) * td, name="MZV")
