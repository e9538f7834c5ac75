"""Data for the response figures: shaped commands and what a plant does with them.

Compute here, draw in :mod:`shapedesign.plotting` (the split of python-control's
``timeresp``/``timeplot``): :func:`shaped_response` returns a :class:`ShapedResponse` of plain
arrays that :func:`shapedesign.plotting.plot_response` draws, or that a notebook or test reads.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..core.validation import check_damping_ratio, check_frequency
from ..shaper import Shaper

__all__ = [
    "ShapedResponse",
    "shaped_response",
    "design_response",
    "input_curves",
    "as_shapers",
    "shaper_labels",
]


@dataclass(frozen=True)
class ShapedResponse:
    """Commands and plant responses on one time grid, one row per case.

    Attributes
    ----------
    time : ndarray, shape (n,)
        Seconds.
    commands : ndarray, shape (k, n)
        Each case's command, held between samples.
    outputs : ndarray, shape (k, n)
        The plant's first output driven by that command.
    labels : tuple of str, length k
        ``"unshaped"`` for the baseline case, else the shapers' labels.
    title : str
        What the plant is.
    """

    time: np.ndarray
    commands: np.ndarray
    outputs: np.ndarray
    labels: tuple
    title: str


def as_shaper(obj, name: str = "shaper") -> Shaper:
    """``obj`` itself when it is a :class:`Shaper`, else its ``.shaper`` (a design result).

    Parameters
    ----------
    obj : Shaper or object with a ``shaper`` attribute
        What to read.
    name : str
        Argument name used in the error message.
    """
    if isinstance(obj, Shaper):
        return obj
    inner = getattr(obj, "shaper", None)
    if isinstance(inner, Shaper):
        return inner
    raise TypeError(f"{name} must be a Shaper or have a .shaper attribute, got {obj!r}")


def as_shapers(shapers) -> list[Shaper]:
    """A list of shapers from one shaper, one result or a sequence of them.

    Parameters
    ----------
    shapers : Shaper, result with ``.shaper``, or sequence of them
        What to read.
    """
    if isinstance(shapers, Shaper) or hasattr(shapers, "shaper"):
        return [as_shaper(shapers)]
    if not isinstance(shapers, Iterable):
        raise TypeError(f"shapers must be a Shaper or a sequence of them, got {shapers!r}")
    out = [as_shaper(s, f"shapers[{i}]") for i, s in enumerate(shapers)]
    if not out:
        raise ValueError("shapers must not be empty")
    return out


def shaper_labels(shapers, labels) -> list[str]:
    """``labels`` checked against ``shapers``, or the shapers' names.

    Parameters
    ----------
    shapers : list of Shaper
        The shapers.
    labels : sequence of str or None
        One label per shaper; default each shaper's name (or ``"shaper i"``).
    """
    if labels is None:
        return [s.name or f"shaper {i + 1}" for i, s in enumerate(shapers)]
    labels = list(labels)
    if len(labels) != len(shapers):
        raise ValueError(f"labels must have one entry per shaper, got {len(labels)}")
    return labels


def shaped_response(
    shapers,
    frequency: float,
    damping_ratio: float = 0.0,
    *,
    plant_frequency: float | None = None,
    plant_damping_ratio: float | None = None,
    command=None,
    sample_time: float | None = None,
    duration: float | None = None,
    show_unshaped: bool = True,
    plant=None,
    labels=None,
) -> ShapedResponse:
    """Shaped commands and a damped second-order plant's responses (seed Fig. 9.11, 9.15).

    Parameters
    ----------
    shapers : Shaper, result with ``.shaper``, or sequence of them
        The shapers to compare.
    frequency : float
        Plant natural frequency in Hz (the model the shapers were designed for); sets the
        default sample time and duration.
    damping_ratio : float
        Plant damping ratio.
    plant_frequency : float, optional
        The real plant's frequency in Hz, when it differs from the model (Fig. 9.15 b: a 30 %
        frequency error).
    plant_damping_ratio : float, optional
        The real plant's damping ratio.
    command : array_like, shape (n,), optional
        Baseline command sampled at ``sample_time``, held at its last value; default a unit
        step.
    sample_time : float, optional
        Seconds; default 1/500 of the plant period.
    duration : float, optional
        Length in seconds; default the command, the longest shaper and four plant periods.
    show_unshaped : bool
        Also include the unshaped command and its response (first row).
    plant : shapedesign.plants.Plant, optional
        A single-input plant to drive instead of the spring-mass
        :class:`~shapedesign.plants.SpringMass` of ``plant_frequency`` and
        ``plant_damping_ratio``; its first output is returned.
    labels : sequence of str, optional
        One per shaper.

    Returns
    -------
    ShapedResponse
    """
    from ..plants import SpringMass, simulate

    items = as_shapers(shapers)
    names = shaper_labels(items, labels)
    f_plant = float(check_frequency(frequency if plant_frequency is None else plant_frequency))
    z_plant = float(
        check_damping_ratio(damping_ratio if plant_damping_ratio is None else plant_damping_ratio)
    )
    check_frequency(frequency)
    check_damping_ratio(damping_ratio)
    if plant is None:
        plant = SpringMass(f_plant, z_plant)
        title = f"Spring-mass plant {f_plant:g} Hz, ζ = {z_plant:g}"
    else:
        title = type(plant).__name__
    dt = 1.0 / (500.0 * f_plant) if sample_time is None else float(sample_time)
    if not np.isfinite(dt) or dt <= 0:
        raise ValueError(f"sample_time must be finite and > 0 s, got {sample_time!r}")
    u = np.ones(1) if command is None else np.asarray(command, dtype=float).ravel()
    if u.size == 0:
        raise ValueError("command must not be empty")
    if duration is None:
        duration = u.size * dt + max(s.duration for s in items) + 4.0 / f_plant
    n = int(np.ceil(float(duration) / dt)) + 1
    t = np.arange(n) * dt

    def padded(x):
        x = x[:n]
        return np.concatenate([x, np.full(n - x.size, x[-1])])

    cases = [(padded(s.shape(u, dt)), name) for s, name in zip(items, names, strict=True)]
    if show_unshaped:
        cases.insert(0, (padded(u), "unshaped"))
    # Exact zero-order-hold response of the linear plant to each sampled command.
    outputs = [simulate(plant, shaped, t).outputs[:, 0] for shaped, _ in cases]
    return ShapedResponse(
        time=t,
        commands=np.array([c for c, _ in cases]),
        outputs=np.array(outputs),
        labels=tuple(name for _, name in cases),
        title=title,
    )


def design_response(shaper: Shaper, spec) -> ShapedResponse:
    """The shaped unit step on the plant a shaper problem describes.

    The plant is the first mode's nominal spring-mass (or, for a spectrum-only problem, one at
    the spectrum's peak), sampled at the problem's ``sample_time`` when it has one.

    Parameters
    ----------
    shaper : Shaper
        The designed shaper.
    spec : ShaperSpec
        The problem it was designed for.
    """
    f0, z0 = spec.modes[0].nominal if spec.modes else (spec.lowest_frequency, 0.0)
    if not spec.modes and spec.spectrum is not None and spec.spectrum.frequencies:
        f0 = float(np.asarray(spec.spectrum.frequencies)[np.argmax(spec.spectrum.weights)])
    return shaped_response(shaper, f0, z0, sample_time=spec.sample_time, labels=["shaped"])


def input_curves(shapers, spec, n_points: int = 1500):
    """Each mode's joint residual vibration of a multi-input design, over its frequency band.

    The joint ``V`` of :func:`shapedesign.verify.multi.input_vibration` at each mode's highest
    damping ratio, on a grid from half the lowest to 1.5 times the highest mode frequency.

    Parameters
    ----------
    shapers : sequence of Shaper
        One per input.
    spec : ShaperSpec
        The multi-input problem (``inputs > 1``).
    n_points : int
        Frequencies on the grid.

    Returns
    -------
    frequencies : ndarray, shape (n_points,)
        Hz.
    curves : list of ndarray, shape (n_points,)
        One per mode of ``spec``.
    """
    from ..verify.multi import input_vibration

    f = np.linspace(0.5 * spec.lowest_frequency, 1.5 * spec.highest_frequency, n_points)
    curves = [
        input_vibration(shapers, spec.input_weights(i), f, mode.damping_range[1])
        for i, mode in enumerate(spec.modes)
    ]
    return f, curves
