"""The ``optimality`` check of objective-only problems: the shaper's objective against the
lower bound of :mod:`shapedesign.verify.optimum`, within the problem's margin.
"""

from __future__ import annotations

import contextlib
import contextvars
import math

from ..spec import ShaperSpec
from .checks import RELATIVE_SLACK, Check
from .optimum import BoundError, NotCertified, objective_bound

__all__ = [
    "DEFAULT_MARGIN",
    "ABSOLUTE_ALLOWANCE",
    "optimality_check",
    "uncertified",
    "uncertified_reason",
]

#: How far above the lower bound the verifier accepts a shaper's objective, as a fraction of
#: the bound, when the problem gives no ``optimality_margin``.
DEFAULT_MARGIN = 0.05
#: Absolute allowance on top of the margin, in the objective's units (a fraction of an unshaped
#: step's vibration): 1e-4, i.e. 0.01 % vibration, which no measurement tells apart. Near a
#: bound of 0 (a problem a zero-vibration shaper fits, or levels of 1e-3 and below, where the
#: grid's discretisation is a few per cent of the level) the relative margin alone would
#: judge round-off.
ABSOLUTE_ALLOWANCE = 1e-4


def optimality_check(spec: ShaperSpec, value: float) -> Check:
    """The ``optimality`` check: the shaper's objective against the lower bound and margin.

    Passes when ``value <= (1 + margin) * bound + ABSOLUTE_ALLOWANCE`` (with the verifier's
    relative slack), ``margin`` the problem's ``optimality_margin`` or :data:`DEFAULT_MARGIN`.
    Fails, saying why, when the bound's program does not solve. Information only (no limit,
    the detail beginning "not certified") for signed amplitudes with continuous times, which
    no relaxation bounds, and inside :func:`uncertified` (a design with terms the problem
    does not state).

    Parameters
    ----------
    spec : ShaperSpec
        A single-input ``min-vibration`` or ``min-weighted-vibration`` problem.
    value : float
        The shaper's objective in the bound's units: its weighted RMS vibration, or its worst
        ``V / scale`` over the minimised modes' dense boxes.
    """
    margin = DEFAULT_MARGIN if spec.optimality_margin is None else float(spec.optimality_margin)
    skipped = _SKIPPED.get()
    if skipped:
        return Check("optimality", value, None, True, f"not certified: {skipped}")
    try:
        bound = objective_bound(spec)
    except NotCertified as exc:
        return Check("optimality", value, None, True, f"not certified: {exc}")
    except BoundError as exc:
        return Check("optimality", value, None, False, f"no lower bound to certify against: {exc}")
    limit = (1.0 + margin) * bound.lower + ABSOLUTE_ALLOWANCE
    gap = value / bound.lower - 1.0 if bound.lower > 0 else math.inf
    detail = (
        f"{bound.what} {value:.6g} against its lower bound {bound.lower:.6g}: "
        f"gap {100 * gap:+.2f} %, margin {100 * margin:g} % ({bound.describe()})"
    )
    return Check("optimality", value, limit, value <= limit * (1.0 + RELATIVE_SLACK), detail)


_SKIPPED: contextvars.ContextVar[str] = contextvars.ContextVar("optimality_skipped", default="")


@contextlib.contextmanager
def uncertified(reason: str):
    """Within the block, :func:`optimality_check` reports the objective without a bound.

    For a design that adds terms the problem does not state (custom cvxpy constraints or
    objective): the problem's bound does not describe it. Only that design's own checks are
    affected (a context variable: other threads and tasks keep the check).

    Parameters
    ----------
    reason : str
        Why, for the check's detail.
    """
    token = _SKIPPED.set(reason)
    try:
        yield
    finally:
        _SKIPPED.reset(token)


def uncertified_reason() -> str:
    """Why :func:`optimality_check` reports without a bound here (``""`` when it certifies)."""
    return _SKIPPED.get()
