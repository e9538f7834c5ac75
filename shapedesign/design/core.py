"""``design(spec)``: check the spec, then design it with or without the firmware's limits.

The design itself lives in :mod:`.unlimited` (search, extraction, polish, exchange and
verification, end to end); :mod:`.limits` fits it to a firmware or an impulse count.
"""

from __future__ import annotations

from ..spec import ShaperSpec, parse_problem
from . import resources
from .limits import design_within_limits
from .result import DesignResult
from .unlimited import design_unlimited

__all__ = ["design"]


def _as_spec(spec) -> ShaperSpec:
    if isinstance(spec, ShaperSpec):
        return spec
    if isinstance(spec, dict):
        return parse_problem(spec)
    raise ValueError(f"spec must be a ShaperSpec or a mapping, got {type(spec).__name__}")


def design(spec, backend: str | None = None, **options) -> DesignResult:
    """Design a shaper from a problem spec by convex optimisation, and verify it.

    Parameters
    ----------
    spec : ShaperSpec or dict
        The problem (:func:`shapedesign.load_problem` reads one from YAML).
    backend : str, optional
        Cone-program backend (``shapedesign.solvers.available()``); default
        ``spec.solver.backend`` (``"clarabel"``).
    **options
        ``polish`` (bool, default ``spec.solver.polish``): free the impulse times with
        CasADi + IPOPT when no ``sample_time`` is set. ``constraints``, ``objective``
        (backend ``"cvxpy"`` only): callables of the cvxpy amplitude variable adding
        constraints or objective terms on the design grid (then nothing is polished).
        ``solver``: the cvxpy solver name. ``progress``: a callable given a line of text at
        each stage of a search within ``max_impulses`` or a firmware's limits (the command
        line shows it). Anything else goes to the backend.

    Returns
    -------
    DesignResult
        For a multi-input spec (``inputs > 1``) one shaper per input in ``shapers``, designed
        together (:mod:`.multi_input`, Pao 1999). Always a result: ``status`` says whether the
        design is optimal and verified, infeasible (the message says what is achievable), failed
        verification or met a solver error; ``verification`` is the independent report.

    Raises
    ------
    ValueError
        For a spec that does not validate, an unknown backend or option, a linear-programming
        backend (``highs``) for a problem with cones, or
        ``multimode: convolved`` with several modes and an objective other than
        ``min-duration``.

    Examples
    --------
    >>> import shapedesign as sd
    >>> spec = sd.ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}])
    >>> result = sd.design(spec)
    >>> result.success, round(result.shaper.duration, 6)
    (True, 0.5)
    """
    spec = _as_spec(spec)
    if options.get("constraints") or options.get("objective"):
        from ..verify.optimality import uncertified, uncertified_reason

        if not uncertified_reason():  # the problem's optimality bound knows nothing of them
            with uncertified("the design adds cvxpy terms the problem does not state"):
                return design(spec, backend, **options)
    resources.check(spec)  # before any work: the numbers and what to change, or nothing
    progress = options.pop("progress", None)
    if spec.firmware is not None or spec.max_impulses is not None:
        # The firmware's limits (issue 13); a search that may take a while says how it goes.
        return design_within_limits(spec, backend, progress, **options)
    return design_unlimited(spec, backend, **options)
