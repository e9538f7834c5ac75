"""Designs for a firmware as it runs them: the executed shaper is what must meet the spec.

:mod:`.limits` collects candidates for a problem with ``firmware:``; this module adds what that
firmware's own arithmetic asks for:

- :func:`verified_as_executed`: every candidate is written by
  :func:`shapedesign.firmware.emit`, read back by the release's reader (its formulas, its clock,
  its float32), and the *executed* shaper is verified against the spec — a design at its
  tolerance that the clock pushes over it has not met it.
- :func:`on_clock_result`: for a target with a clock and a custom list (RepRapFirmware 3.6
  rounds every delay to its 750 kHz step clock), when the unlimited design fails once rounded,
  it is re-solved with its tolerances tightened by a margin (and ``max_duration`` by one clock
  period), the margin growing fourfold from 0.01 % until the executed form passes. The
  measured cost on three at-tolerance RRF 3.6 problems is in ``benchmarks/firmware_releases.py``.
- :func:`search_spec`: the fewer-impulse search on such a target solves the problem 0.1 %
  inside its tolerances, for the same reason.
- :func:`family_candidates`: Klipper master's parameterised types, ``mzv(n, t)`` for every
  ``n`` its table holds and ``ei(v_tol)``, searched over (type, n, t or v_tol, frequency,
  damping ratio) for the best member on the design points (the shortest that meets the spec,
  for ``min-duration``): a grid, then Nelder-Mead from the best points.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

from ..shaper import Shaper

__all__ = [
    "executed",
    "verified_as_executed",
    "passes_as_executed",
    "on_clock_result",
    "family_candidates",
    "tightened",
    "search_spec",
]

#: First relative margin on the tolerances of the on-clock re-solve, its growth, its tries.
MARGIN_START, MARGIN_GROWTH, MARGIN_TRIES = 1e-4, 4.0, 6
#: Relative margin of the fewer-impulse search on a clocked custom target (its candidates are
#: polished to the tolerance and have no re-solve of their own).
SEARCH_MARGIN = 1e-3
#: The family search's grid: frequency factors of the reference, damping ratios, spans.
_FACTORS = np.geomspace(0.6, 1.8, 25)
_ZETAS = 4
_SPANS = 4


def executed(shaper: Shaper, target) -> Shaper | None:
    """The shaper ``target`` runs for ``shaper``'s exported text (``None`` when it refuses).

    Parameters
    ----------
    shaper : Shaper
        The design.
    target : shapedesign.firmware.Target
        The release.

    Returns
    -------
    Shaper or None
        ``target.read(target.emit(shaper))``.
    """
    from ..firmware import FirmwareConfigError, FirmwareLimitError

    try:
        return target.read(target.emit(shaper))
    except (FirmwareLimitError, FirmwareConfigError):
        return None


def verified_as_executed(candidates, spec, target, fits) -> list:
    """Verification reports of the candidates that fit, each of the shaper the firmware runs.

    Parameters
    ----------
    candidates : list of Shaper
        Designs.
    spec : ShaperSpec
        The problem without its limits.
    target : shapedesign.firmware.Target or None
        The release; ``None`` verifies the designs themselves.
    fits : callable
        ``fits(shaper) -> bool``: within the problem's limits and loadable.

    Returns
    -------
    list of VerificationReport
        One per fitting candidate; its ``shaper`` is the executed one.
    """
    from ..verify.single import verify

    out = []
    for shaper in candidates:
        if not fits(shaper):
            continue
        run = shaper if target is None else executed(shaper, target)
        if run is not None:
            out.append(verify(run, spec))
    return out


def passes_as_executed(shaper: Shaper | None, spec, target) -> bool:
    """True when the shaper ``target`` runs for ``shaper`` passes ``spec`` (no target: True).

    Parameters
    ----------
    shaper : Shaper or None
        The design (``None``: False).
    spec : ShaperSpec
        The problem without its limits.
    target : shapedesign.firmware.Target or None
        The release.

    Returns
    -------
    bool
    """
    from ..verify.single import verify

    if target is None or shaper is None:
        return shaper is not None
    run = executed(shaper, target)
    return run is not None and verify(run, spec).passed


def tightened(spec, margin: float, clock: float | None):
    """``spec`` with every mode tolerance scaled by ``1 - margin`` and ``max_duration`` less
    one ``clock`` period, so that a design at the tightened limits meets the original ones
    after the firmware's rounding.

    Parameters
    ----------
    spec : ShaperSpec
        The problem.
    margin : float
        Relative margin on the tolerances (dimensionless).
    clock : float or None
        The firmware's clock period, s.

    Returns
    -------
    ShaperSpec
    """
    modes = [
        m.model_copy(update={"tolerance": m.tolerance * (1.0 - margin)})
        if m.tolerance is not None
        else m
        for m in spec.modes
    ]
    update = {"modes": modes}
    if spec.max_duration is not None and clock:
        update["max_duration"] = spec.max_duration - clock
    return spec.model_copy(update=update)


def search_spec(spec, target):
    """The spec the fewer-impulse search solves for ``target``: ``spec`` itself, or, on a
    target with a clock and a custom list, :func:`tightened` by :data:`SEARCH_MARGIN` and one
    clock period, so that its candidates still pass once the firmware has rounded them.

    Parameters
    ----------
    spec : ShaperSpec
        The problem without its limits.
    target : shapedesign.firmware.Target or None
        The release.

    Returns
    -------
    ShaperSpec
    """
    if target is None or not target.clock or not target.accepts_custom:
        return spec
    return tightened(spec, SEARCH_MARGIN, target.clock)


def on_clock_result(spec, base, target, backend, options, say=None):
    """``base`` when it passes as ``target`` runs it, else a re-solve on the firmware's clock.

    For a target with a clock and a custom list, a design that loads but fails once the
    firmware has rounded it is re-solved with its tolerances tightened by a margin (module
    docstring: the margin's schedule) until the executed form passes.

    Parameters
    ----------
    spec : ShaperSpec
        The problem without its limits.
    base : DesignResult
        Its unlimited design (successful, and loadable on ``target``).
    target : shapedesign.firmware.Target or None
        The release.
    backend : str or None
        Cone-program backend for the re-solve.
    options : dict
        Options of :func:`shapedesign.design`.
    say : callable, optional
        Progress lines.

    Returns
    -------
    DesignResult or None
        ``base`` itself when its executed form passes (or there is no target); the re-solved
        result with the *executed* shaper and its verification against ``spec`` when a margin
        made it pass; ``None`` when nothing did.
    """
    from ..verify.single import verify
    from .unlimited import design_unlimited

    if target is None or passes_as_executed(base.shaper, spec, target):
        return base
    if not target.clock or not target.accepts_custom:
        return None
    margin = MARGIN_START
    for _ in range(MARGIN_TRIES):
        (say or (lambda text: None))(
            f"on the {1 / target.clock:g} Hz clock: re-solving with a {100 * margin:g} % margin"
        )
        again = design_unlimited(tightened(spec, margin, target.clock), backend, **dict(options))
        run = executed(again.shaper, target) if again.shaper is not None else None
        report = verify(run, spec) if run is not None else None
        if report is not None and report.passed:
            note = (
                f"; re-solved with the tolerances {100 * margin:g} % inside so that it passes "
                f"as {target.name} executes it ({1 / target.clock:g} Hz clock): "
                f"{run.duration:.6g} s, {100 * (run.duration / base.shaper.duration - 1):+.3g} %"
            )
            return replace(again, shaper=run, verification=report, message=again.message + note)
        margin *= MARGIN_GROWTH
    return None


def _search(cost, lows, highs, grid) -> tuple[float, np.ndarray] | None:
    """The best of ``grid`` (rows of parameters) refined by Nelder-Mead, within the bounds."""
    lows, highs = np.asarray(lows, float), np.asarray(highs, float)
    values = np.array([cost(p) for p in grid])
    best = None
    for k in np.argsort(values)[:2]:
        if values[k] >= 1e6:
            continue
        scale = np.maximum(np.abs(grid[k]), 1e-3)

        def scaled(x, s=scale):
            p = x * s
            return cost(p) if np.all(p >= lows) and np.all(p <= highs) else 1e6

        fit = minimize(scaled, grid[k] / scale, method="Nelder-Mead",
                       options={"xatol": 1e-7, "fatol": 1e-10, "maxiter": 200})  # fmt: skip
        c, p = (fit.fun, fit.x * scale) if fit.fun <= values[k] else (values[k], grid[k])
        if best is None or c < best[0]:
            best = (float(c), np.asarray(p, dtype=float))
    return best


def family_candidates(spec, target, value, f_ref: float) -> list:
    """The best member of each of Klipper master's parameterised families for ``spec``.

    Parameters
    ----------
    spec : ShaperSpec
        The problem without its limits.
    target : shapedesign.firmware.Target
        The release; only one with parameterised types (``klipper``) gives candidates.
    value : callable
        ``value(shaper) -> float``: the objective on the design points, infeasibility
        penalised (smaller is better).
    f_ref : float
        Reference frequency, Hz (the grid spans 0.6-1.8 of it).

    Returns
    -------
    list of Shaper
        ``mzv(n, t)`` for ``n`` = 3..10 and ``ei(v_tol)``, each at its best parameters, as
        :func:`shapedesign.firmware.named` builds them (what master executes).
    """
    if not getattr(target, "parameterised", False):
        return []
    caps = target.damping_caps or {}
    out = []
    for nt in target.candidate_types():
        if not nt.extra:
            continue
        ((key, (lo, hi, default)),) = nt.extra.items()
        z_hi = min(caps.get(nt.name, 0.99), 0.5)
        fixed = {"n": nt.n_impulses} if nt.name == "mzv" else {}

        def cost(p, nt=nt, key=key, fixed=fixed):
            try:
                return value(target.named(nt.name, p[0], p[1], **fixed, **{key: p[2]}))
            except ValueError:
                return 1e6

        grid = np.array([(f_ref * k, z, x) for k in _FACTORS
                         for z in np.linspace(0.0, z_hi, _ZETAS)
                         for x in {*np.linspace(lo, hi, _SPANS), default}])  # fmt: skip
        best = _search(cost, (0.0, 0.0, lo), (np.inf, z_hi, hi), grid)
        if best is not None and best[0] < 1e6:
            f, z, x = best[1]
            out.append(target.named(nt.name, f, z, **fixed, **{key: float(x)}))
    return out
