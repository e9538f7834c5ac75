"""How a search within limits (``max_impulses``, a firmware) ends: found, proven, or not found.

:func:`limited_result` turns the verified candidates of :mod:`.limits` into a
:class:`~.result.DesignResult`: the best one that passes (``optimal``); else ``infeasible``
only when :func:`proof` proves that nothing within the limits can meet the problem; else
``not-found`` -- a search found nothing, which proves nothing -- with the best shaper found
within the limits and the shortest verified one found just above them (``above_limit``).
"""

from __future__ import annotations

import math

from .result import DesignResult, DesignStatus

__all__ = ["limited_result", "proof"]


def _score(report, spec) -> tuple:
    """Sort key of a verified candidate: passing first, then the objective, then duration."""
    value = _objective_value(report, spec)
    return (
        not report.passed,
        value if report.passed else _worst_ratio(report),
        report.shaper.duration,
    )


def _worst_ratio(report) -> float:
    ratios = [
        c.value / c.limit for c in report.checks if c.limit and c.limit > 0 and "mode" in c.name
    ]
    return max(ratios, default=math.inf)


def _objective_value(report, spec) -> float:
    if spec.objective == "min-duration":
        return report.shaper.duration
    if spec.objective == "min-weighted-vibration":
        return next((c.value for c in report.checks if c.name == "weighted_vibration"), math.inf)
    return _worst_ratio(report)


def proof(spec, base, limit: int | None) -> str | None:
    """Why no shaper meets ``spec`` within ``limit`` impulses, when that is proven, else None.

    Zero vibration with ``n`` derivatives at a mode ``s`` asks ``sum_i A_i t_i^k e^{s t_i} = 0``
    for ``k = 0..n``: with ``m <= n + 1`` distinct times the matrix ``[t_i^k e^{s t_i}]`` (a
    Vandermonde matrix times a diagonal one) has full column rank, so only ``A = 0`` solves
    it, which ``sum A = 1`` excludes: at least ``n + 2`` impulses are needed (ZV 2, ZVD 3,
    Singer & Seering 1990). One impulse (``A = 1``) leaves ``V = 1`` at every mode.

    Parameters
    ----------
    spec : ShaperSpec
        The problem without its limits.
    base : DesignResult
        Its design; a proven infeasible one (status ``infeasible``) stays infeasible.
    limit : int or None
        The impulse limit.
    """
    if base.status is DesignStatus.INFEASIBLE:
        return f"the problem is infeasible without the limit ({base.message})"
    if limit is None:
        return None
    needs = [mode.derivatives + 2 for mode in spec.modes if mode.zero_vibration]
    if needs and limit < max(needs):
        return (
            f"zero vibration with {max(needs) - 2} derivatives needs at least {max(needs)} "
            "impulses (the Vandermonde rank of its equalities)"
        )
    if limit == 1 and (
        needs or any(m.tolerance is not None and m.tolerance < 1 for m in spec.modes)
    ):
        return "one impulse leaves all the vibration (V = 1) at every mode"
    return None


def limited_result(reports, spec, base, outcome, elapsed, stats) -> DesignResult:
    """The result of the limited search: the best verified candidate (``optimal``), else
    ``infeasible`` when :func:`proof` proves it, else ``not-found`` with the best candidate
    within the limits and ``above`` (the shortest verified shaper found just above them).

    Parameters
    ----------
    reports : list of VerificationReport
        The verified candidates within the limits.
    spec : ShaperSpec
        The problem without its limits.
    base : DesignResult
        Its (unlimited) design.
    outcome : tuple
        ``(limits, proof, above, searched)``: the limits in words, :func:`proof`'s text or
        ``None``, the shortest verified shaper found above the limit or ``None``, and what
        the search tried, in words.
    elapsed : float
        Seconds of the whole design.
    stats : dict
        The result's statistics.
    """
    limits, proof, above, searched = outcome
    failed = DesignStatus.INFEASIBLE if proof else DesignStatus.NOT_FOUND
    why = f" by the search ({searched}); a local search, so not a proof that none exists"
    if proof:
        why = f": proven, {proof}"
    if above is not None:
        cost = ""
        if base.success and base.shaper is not None:
            cost = (
                f", +{100.0 * (above.duration / base.shaper.duration - 1.0):.3g} % of the optimum"
            )
        why += (
            f"; the shortest found above the limit: {above.n_impulses} impulses, "
            f"{above.duration:.6g} s (verified{cost})"
        )
    if not reports:
        return DesignResult(
            failed, None, None, elapsed, base.backend,
            f"no shaper {limits} was found{why} (the unlimited design: {base.message})",
            statistics=stats, above_limit=above,
        )  # fmt: skip
    best = min(reports, key=lambda r: _score(r, spec))
    shaper = best.shaper
    value = _objective_value(best, spec)
    if best.passed:
        message = (
            f"best shaper found {limits}: {shaper.n_impulses} impulses, duration "
            f"{shaper.duration:.6g} s, verified (a local search, not a certificate)"
        )
        return DesignResult(
            DesignStatus.OPTIMAL, shaper, best, elapsed, base.backend, message, value, stats
        )
    failing = "; ".join(
        f"{c.name} {c.value:.4g} (limit {c.limit:.4g})" for c in best.checks if not c.passed
    )
    message = (
        f"no shaper {limits} that meets the problem was found{why}; the best one found "
        f"within the limit ({shaper.n_impulses} impulses, {shaper.duration:.6g} s) fails "
        f"{failing}"
    )
    return DesignResult(
        failed, shaper, best, elapsed, base.backend, message, value, stats, above_limit=above
    )
