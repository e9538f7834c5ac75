"""The best named shaper a firmware loads: type, every parameter it takes, frequency and damping.

For a firmware without a custom impulse list the best loadable shaper is one of its named
types with the parameters it accepts: frequency and ``damping_ratio`` for every type, plus
Klipper master's parameterised ``mzv(n, t)`` (``n`` pulses spanning ``t`` damped periods) and
``ei(v_tol)``, and Marlin's ``vtol`` of its EI types (:meth:`Target.candidate_types` and
:attr:`NamedType.extra`). Two stages:

1. a coarse search: for each type, a few values of each parameter and of ``damping_ratio``, and
   every frequency from 10 to 150 Hz in 1 Hz steps, scored in one vectorised evaluation per
   shape (:func:`.score.scaled_vibrations`; the type's formula, before any clock);
2. Nelder-Mead from the best few coarse points over frequency, damping and the parameters,
   each point scored as the firmware executes it (its own formula and clock), only points
   within the bound counting.

Two questions: the least vibrations at ``smoothing <= max_smoothing`` (``objective=
"vibrations"``), or the least smoothing at ``vibrations <= max_vibrations`` — the highest
max_accel at that quality (``objective="smoothing"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
from scipy.optimize import minimize

from ..firmware import get_target
from .score import PrinterSpectrum, scaled_smoothing, scaled_vibrations, smoothing, vibrations

__all__ = ["NamedPoint", "best_form", "search_space"]

#: Coarse frequency grid (Hz) and damping values (within each type's range).
FREQUENCIES = np.arange(10.0, 150.0 + 1e-9, 1.0)
DAMPINGS = (0.05, 0.1, 0.15, 0.2)
#: Values per extra parameter in the coarse stage (its default is added).
PARAMETER_STEPS = 4
#: Highest pulse count of Klipper master's mzv(n, t) searched (its table holds 10).
MAX_MZV_PULSES = 7
#: Upper end of an EI tolerance searched (Marlin accepts up to 1).
MAX_TOLERANCE = 0.3
#: Coarse points refined.
REFINED = 3


@dataclass(frozen=True)
class NamedPoint:
    """A named type with its parameter values and the figures of what the firmware executes."""

    name: str
    frequency: float
    damping_ratio: float
    params: tuple
    shaper: object
    vibrations: float
    smoothing: float

    @property
    def label(self) -> str:
        """``mzv(n=5, t=1.1)``-style text of the type and its parameters."""
        if not self.params:
            return self.name
        inner = ", ".join(f"{k}={v:.4g}" for k, v in self.params)
        return f"{self.name}({inner})"


def search_space(target):
    """``[(type, fixed params, {param: values})]``: each type and its coarse parameter grid.

    Parameters
    ----------
    target : str or shapedesign.firmware.Target

    Returns
    -------
    list of (NamedType, dict, dict)
        ``fixed`` holds master's ``n`` of an ``mzv(n, t)`` type (the pulse count).
    """
    t = get_target(target)
    types = t.candidate_types() if hasattr(t, "candidate_types") else t.named_types.values()
    out = []
    for nt in types:
        fixed = {}
        if "t" in nt.extra:
            if nt.n_impulses > MAX_MZV_PULSES:
                continue
            fixed = {"n": nt.n_impulses}
        elif nt.name == "mzv" and any("t" in other.extra for other in types):
            continue  # plain mzv is mzv(n=3, t=0.75), searched with the family
        grids = {}
        for key, (lo, hi, default) in nt.extra.items():
            hi = min(hi, MAX_TOLERANCE) if key != "t" else hi
            grids[key] = np.unique(np.r_[np.linspace(lo, hi, PARAMETER_STEPS), default])
        out.append((nt, fixed, grids))
    return out


def _shape(nt, frequency, damping, params, clocked):
    return nt.shaper(frequency, damping, clocked=clocked, **params).normalized()


def _coarse(nt, fixed, grids, spectrum, bound, scv, objective):
    """The coarse grid's points of ``nt`` as ``(cost, frequency, damping, params)``."""
    z_lo, z_hi = nt.damping_range
    f_lo, f_hi = nt.frequency_range
    freqs = FREQUENCIES[(FREQUENCIES >= f_lo) & (FREQUENCIES <= f_hi)]
    found = []
    keys = list(grids)
    if freqs.size == 0:
        return found
    for z in sorted({min(max(z, z_lo), z_hi) for z in DAMPINGS}):
        for values in product(*(grids[k] for k in keys)):
            params = dict(zip(keys, (float(v) for v in values), strict=True))
            f0 = float(freqs[0])
            try:
                shape = _shape(nt, f0, z, params, clocked=False)
            except ValueError:
                continue
            scales = f0 / freqs
            s = scaled_smoothing(shape, scales, scv)
            keep = s <= bound if objective == "vibrations" else np.ones(s.size, bool)
            if not keep.any():
                continue
            v = scaled_vibrations(shape, scales[keep], spectrum)
            if objective == "vibrations":
                i = int(np.argmin(v))
                cost = float(v[i])
            else:
                ok = np.where(v <= bound, s[keep], np.inf)
                i = int(np.argmin(ok))
                cost = float(ok[i])
            if np.isfinite(cost):
                found.append((cost, float(freqs[keep][i]), float(z), {**fixed, **params}))
    return found


def _point(target, nt, x, keys, fixed, spectrum, scv) -> NamedPoint | None:
    """The executed shaper at ``x = (frequency, damping, *params)``, or None if refused."""
    f, z = float(x[0]), float(x[1])
    own = {k: float(v) for k, v in zip(keys, x[2:], strict=True)}
    if nt.check(f, z, **own):
        return None
    try:
        shaper = _shape(nt, f, z, own, clocked=True)
    except ValueError:
        return None
    return NamedPoint(
        nt.name,
        f,
        z,
        tuple(sorted({**fixed, **own}.items())),
        shaper,
        vibrations(shaper, spectrum),
        smoothing(shaper, scv=scv),
    )


def _feasible(point, bound, objective):
    if point is None:
        return False
    return point.smoothing <= bound if objective == "vibrations" else point.vibrations <= bound


def _cost(point, bound, objective):
    if objective == "vibrations":
        return point.vibrations + 10.0 * max(point.smoothing - bound, 0.0) / bound
    return point.smoothing * (1.0 + 10.0 * max(point.vibrations - bound, 0.0) / max(bound, 1e-3))


def _refine(target, nt, start, spectrum, bound, scv, objective):
    """Nelder-Mead from a coarse point; the best executed point within the bound, or None."""
    _, f, z, params = start
    fixed = {k: v for k, v in params.items() if k not in nt.extra}
    keys = [k for k in params if k in nt.extra]
    best = _point(target, nt, [f, z, *(params[k] for k in keys)], keys, fixed, spectrum, scv)
    if not _feasible(best, bound, objective):
        best = None

    def cost(x):
        nonlocal best
        point = _point(target, nt, x, keys, fixed, spectrum, scv)
        if point is None:
            return 1e3
        if _feasible(point, bound, objective) and (
            best is None or _cost(point, bound, objective) < _cost(best, bound, objective)
        ):
            best = point
        return _cost(point, bound, objective)

    x0 = np.array([f, z, *(params[k] for k in keys)])
    simplex = [x0] + [x0 + np.eye(x0.size)[i] * step for i, step in enumerate(_steps(x0))]
    minimize(
        cost,
        x0,
        method="Nelder-Mead",
        options={"initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-8, "maxiter": 90},
    )
    return best


def _steps(x0):
    """Initial simplex steps: 0.4 Hz, 0.02 damping, a tenth of each parameter (at least 0.02)."""
    return [0.4, 0.02, *(max(0.1 * abs(v), 0.02) for v in x0[2:])]


def best_form(
    target,
    spectrum: PrinterSpectrum,
    bound: float,
    scv: float = 5.0,
    objective: str = "vibrations",
    starts=(),
) -> NamedPoint | None:
    """The named shaper of ``target`` that is best at ``bound`` (module notes).

    Parameters
    ----------
    target : str or shapedesign.firmware.Target
        The firmware; its named types (and their parameters) are searched.
    spectrum : PrinterSpectrum
        The measured spectrum the shapers are scored against.
    bound : float
        ``objective="vibrations"``: the smoothing bound, mm; ``"smoothing"``: the vibrations
        bound (a fraction).
    scv : float
        Square-corner velocity, mm/s.
    objective : {"vibrations", "smoothing"}
        What is least at the bound.
    starts : sequence of Fit
        Named shapers to refine from as well (the calibration's fits: the best of those within
        the bound is refined too, so the answer is never worse than it).

    Returns
    -------
    NamedPoint or None
        ``None`` when no named shaper of the target meets the bound.
    """
    if objective not in ("vibrations", "smoothing"):
        raise ValueError(f"objective: expected 'vibrations' or 'smoothing', got {objective!r}")
    t = get_target(target)
    found = []
    for nt, fixed, grids in search_space(t):
        for item in _coarse(nt, fixed, grids, spectrum, bound, scv, objective):
            found.append((item, nt))
    found.sort(key=lambda item: item[0][0])
    chosen, tried = [], set()
    for item, nt in found:
        if (nt.name, nt.n_impulses) not in tried and len(tried) < REFINED:
            tried.add((nt.name, nt.n_impulses))
            chosen.append((item, nt))
    best = None
    for item, nt in _own_start(t, starts, bound, objective) + chosen:
        point = _refine(t, nt, item, spectrum, bound, scv, objective)
        if point is not None and (
            best is None or _cost(point, bound, objective) < _cost(best, bound, objective)
        ):
            best = point
    return best


def _own_start(target, fits, bound, objective):
    """The best fit within the bound as a start ``[((cost, f, z, params), NamedType)]``."""
    within = [
        f
        for f in fits
        if f.name in target.named_types
        and (f.smoothing if objective == "vibrations" else f.vibrations) <= bound
    ]
    if not within:
        return []
    key = (lambda f: f.vibrations) if objective == "vibrations" else (lambda f: f.smoothing)
    fit = min(within, key=key)
    nt = target.named_types[fit.name]
    params = {k: v[2] for k, v in nt.extra.items()}
    return [((key(fit), fit.frequency, fit.damping_ratio, params), nt)]
