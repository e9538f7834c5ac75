"""What the tuning page computes: the command line's own tune, its JSON and the figure's data.

Every number the page shows comes from :func:`tune_payload`, which runs a tune exactly as
``shapedesign tune DATA --firmware F --json out.json`` does (the ``kind: tune`` handler of the
command line: :meth:`~shapedesign.cli.kinds.TuneKind.from_options`, then ``solve``) and returns
the same JSON document, with the curves :func:`shapedesign.tuning.display.tune_curves` computes
for the command's ``--plot``. :func:`tradeoff_payload` repeats that tune at a handful of
smoothing bounds. Nothing here is a second implementation of the tune.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = [
    "TRADEOFF_FACTORS",
    "PageInputError",
    "measurement_choices",
    "firmware_choices",
    "tune_payload",
    "tradeoff_bounds",
    "tradeoff_payload",
]

#: Multiples of the calibration pick's smoothing at which the trade-off curve is tuned (1.0,
#: the page's own tune, is reused, not recomputed).
TRADEOFF_FACTORS = (0.5, 0.625, 0.75, 0.875, 1.0, 1.25)


class PageInputError(ValueError):
    """Bad input from the page; the message is the command line's ``error: ...`` line."""


def measurement_choices() -> dict[str, Path]:
    """The shipped printer measurements (``problems/data/*.csv``) by file name.

    Returns
    -------
    dict of str to Path
        E.g. ``{"ender3_x.csv": Path(".../problems/data/ender3_x.csv"), ...}``, sorted.
    """
    from ..problems import FOLDER

    return {p.name: p for p in sorted((FOLDER / "data").glob("*.csv"))}


def firmware_choices() -> list[dict]:
    """The firmware targets the page offers, read from :data:`shapedesign.firmware.TARGETS`.

    Read at each call, so a release added to the registry appears without a change here.

    Returns
    -------
    list of dict
        ``{"name": ..., "custom": bool}`` per target, in the registry's order (``custom``:
        the target loads a designed impulse list, not only its named types).
    """
    from ..firmware import TARGETS

    return [{"name": name, "custom": bool(t.accepts_custom)} for name, t in TARGETS.items()]


def _figure_data(result) -> dict:
    """The tune's figure as plain data: the calibration PSD, its threshold, each curve."""
    from ..tuning.display import tune_curves

    sp = result.spectrum
    freqs, curves = tune_curves(result)
    return {
        "frequencies": np.asarray(sp.frequencies, dtype=float).tolist(),
        "psd": np.asarray(sp.weights, dtype=float).tolist(),
        "threshold": float(sp.threshold),
        "curve_frequencies": freqs.tolist(),
        "curves": [
            {"name": c.name, "kind": c.kind, "vibration": np.asarray(v).tolist()}
            for c, v in zip(result.candidates, curves, strict=True)
        ],
    }


def tune_payload(
    path,
    firmware: str,
    axis: str = "xyz",
    max_smoothing=None,
    scv=5.0,
    progress=None,
    display_name: str | None = None,
) -> dict:
    """One tune as the command line runs it: its ``--json`` document and the figure's data.

    Parameters
    ----------
    path : str or Path
        The measurement file (an upload keeps its own file name, which picks the config's axis
        as it does on the command line).
    firmware : str
        A key of :data:`shapedesign.firmware.TARGETS`.
    axis : {"xyz", "x", "y", "z"}
        Spectrum series.
    max_smoothing : float, optional
        Smoothing bound, mm (``None``: that of the calibration's pick).
    scv : float
        Square-corner velocity, mm/s.
    progress : callable, optional
        Called with a short text at each stage of the tune.
    display_name : str, optional
        What messages call the file instead of its path (an upload's own name).

    Returns
    -------
    dict
        ``{"result": ..., "figure": ..., "succeeded": bool}``: ``result`` is the document
        ``shapedesign tune --json`` writes (NaN as ``null``), ``figure`` the PSD, threshold
        and curves the command's ``--plot`` draws.

    Raises
    ------
    PageInputError
        For bad input, with the command line's message.
    """
    from ..cli.errors import InputError
    from ..cli.kinds import KINDS
    from ..cli.output import plain_json

    kind = KINDS["tune"]
    try:
        spec = kind.from_options(str(path), firmware, max_smoothing, scv, axis)
        result = kind.solve(spec, progress=progress)
    except InputError as exc:
        text = f"error: {exc}"
        if display_name is not None:
            text = text.replace(str(path), display_name)
        raise PageInputError(text) from None
    document = plain_json(kind.to_dict(result, spec, None))
    if display_name is not None:
        # The document of ``shapedesign tune NAME`` run in the file's folder, not the temp path.
        document["source"] = display_name
        document["problem"]["spec"]["measurement"] = display_name
    return {
        "result": document,
        "figure": plain_json(_figure_data(result)),
        "succeeded": bool(kind.succeeded(result)),
    }


def tradeoff_bounds(bound: float, factors=TRADEOFF_FACTORS) -> list[float]:
    """The smoothing bounds of the trade-off curve around ``bound``, mm, ascending.

    Parameters
    ----------
    bound : float
        The tune's bound (the calibration pick's smoothing by default), mm (> 0).
    factors : sequence of float
        Multiples of ``bound``: increasing, > 0, 1 among them, at most 12.
    """
    if not (np.isfinite(bound) and bound > 0):
        raise PageInputError(f"error: max_smoothing: expected a smoothing > 0 mm, got {bound!r}")
    f = np.asarray(factors, dtype=float)
    if not (
        f.ndim == 1
        and 1 <= f.size <= 12
        and np.all(np.isfinite(f))
        and np.all(f > 0)
        and np.all(np.diff(f) > 0)
        and 1.0 in f
    ):
        raise PageInputError(
            f"error: factors: expected 1 to 12 increasing multiples > 0 of the bound, 1 among "
            f"them, got {list(factors)!r}"
        )
    return [float(bound) * float(x) for x in f]


def tradeoff_payload(base: dict, inputs: dict, progress=None, factors=TRADEOFF_FACTORS) -> dict:
    """The best loadable shaper's vibrations against its smoothing bound, tuned at each bound.

    Parameters
    ----------
    base : dict
        The :func:`tune_payload` of ``inputs``; its bound is the curve's centre and its result
        the point at factor 1.
    inputs : dict
        The keyword arguments of :func:`tune_payload` but ``max_smoothing`` and ``progress``
        (``path``, ``firmware``, ``axis``, ``scv``, ``display_name``).
    progress : callable, optional
        Called as ``progress(text, done, total)`` before each bound and at each stage.
    factors : sequence of float
        The bounds as multiples of the base tune's (:func:`tradeoff_bounds`).

    Returns
    -------
    dict
        ``{"points": [...]}``, one per bound in ascending order: ``factor`` (of ``factors``),
        ``bound`` (mm), the best
        shaper's ``vibrations``, ``smoothing`` and ``success``, and the bound's whole
        :func:`tune_payload` under ``payload``.
    """
    centre = float(base["result"]["max_smoothing"])
    bounds = tradeoff_bounds(centre, factors)
    points = []
    for i, (factor, bound) in enumerate(zip(factors, bounds, strict=True)):
        head = f"bound {i + 1}/{len(bounds)}: smoothing <= {bound:.4f} mm"
        say = None
        if progress is not None:
            say = lambda text, h=head, i=i: progress(f"{h}: {text}", i, len(bounds))  # noqa: E731
            say("tuning")
        if factor == 1.0:
            payload = base
        else:
            payload = tune_payload(**inputs, max_smoothing=bound, progress=say)
        res = payload["result"]
        points.append(
            {
                "factor": factor,
                "bound": bound,
                "vibrations": res["vibrations"],
                "smoothing": res["smoothing"],
                "success": res["success"],
                "payload": payload,
            }
        )
    if progress:
        progress("done", len(bounds), len(bounds))
    return {"points": points}
