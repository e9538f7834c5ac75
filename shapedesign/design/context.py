"""What one design carries and how its shapers are checked.

:class:`Context` holds the spec, the backend and whether to polish, and counts the polish and
exchange work (:class:`PolishWork`, which the multi-input designer counts too);
:func:`verify_shaper` is the independent verification, :func:`violations` the worst points an
exchange loop adds, :func:`tidy` the last clean-up of a finished shaper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spec import ShaperSpec
from .extract import grid_shaper

__all__ = [
    "PolishWork",
    "Context",
    "verify_shaper",
    "violations",
    "tidy",
    "EXCHANGE_ROUNDS",
    "TIDY_ZERO",
]

# Exchange rounds (worst points added, re-solved) before giving up on verification.
EXCHANGE_ROUNDS = 10
# Impulses below this fraction of the largest are dropped from a finished shaper when that
# costs nothing in verification (tidy).
TIDY_ZERO = 1e-5


def verify_shaper(shaper, spec):
    """The independent verification (:func:`shapedesign.verify.verify`), loaded on use.

    Parameters
    ----------
    shaper : Shaper
        The shaper to check.
    spec : ShaperSpec
        The problem.
    """
    from ..verify.single import verify

    return verify(shaper, spec)


@dataclass(kw_only=True)
class PolishWork:
    """The polish and exchange work of one design, counted for its statistics."""

    polish_rounds: int = 0
    polish_iterations: int = 0
    exchange_points: int = 0

    def counts(self) -> dict:
        """The counters as ``DesignResult.statistics`` entries."""
        return {
            "polish_rounds": self.polish_rounds,
            "polish_iterations": self.polish_iterations,
            "exchange_points": self.exchange_points,
        }


@dataclass
class Context(PolishWork):
    """What one design needs and counts: the spec, the backend, whether to polish."""

    spec: ShaperSpec
    backend: object
    backend_options: dict
    polish: bool


def violations(report):
    """Worst points above their tolerance, as ``(mode_index, frequency, damping_ratio)``.

    Parameters
    ----------
    report : VerificationReport
        The verifier's report on a shaper.
    """
    out = []
    for p in report.worst_points:
        tol = p.tolerance
        if tol is not None and p.vibration > tol * (1.0 - 1e-7):
            out.append((p.mode_index, p.frequency, p.damping_ratio))
    return out


def tidy(shaper, report, spec, zero=TIDY_ZERO):
    """Drop impulses below ``zero`` times the largest, if the verification does not suffer.

    The dropped amplitude goes to the largest impulse (``sum A`` kept). The clean shaper is
    kept when it passes (a passing shaper must stay passing), or, for a shaper that fails
    anyway (a best effort), when its worst vibration grows by less than ``1e-4`` relative.
    Returns ``(shaper, report)``.

    Parameters
    ----------
    shaper : Shaper
        The impulses (amplitudes, times in seconds).
    report : VerificationReport
        The verifier's report on the shaper.
    spec : ShaperSpec
        The problem.
    zero : float
        Impulses of smaller magnitude are dropped.
    """
    a = shaper.amplitudes
    if shaper.n_impulses < 2 or not np.any(np.abs(a) < zero * np.abs(a).max()):
        return shaper, report
    clean = grid_shaper(a, shaper.times, name=shaper.name, zero=zero)
    new = verify_shaper(clean, spec)
    if new.passed:
        return clean, new
    if report.passed:
        return shaper, report
    if new.worst_vibration <= report.worst_vibration * (1 + 1e-4) + 1e-12:
        return clean, new
    return shaper, report
