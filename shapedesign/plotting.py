"""Plots of shapers: sensitivity curves, sensitivity surfaces, shaped commands and responses.

matplotlib is imported inside each function, never at module import, so the core package
loads without it (design.md §4). Every function takes :class:`~shapedesign.shaper.Shaper`
objects or anything with a ``.shaper`` attribute (a design result), draws on the axes it is
given (or on a new figure) and returns the :class:`matplotlib.figure.Figure`. The vibration
numbers come from :mod:`shapedesign.sensitivity`; nothing here re-derives them.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .sensitivity import (
    check_damping_ratio,
    check_frequency,
    sensitivity_curve,
    sensitivity_surface,
)
from .shaper import Shaper

__all__ = ["plot_sensitivity", "plot_sensitivity_surface", "plot_shaped_response"]

SURFACE_KINDS = ("heatmap", "surface")


def _as_shaper(obj, name: str = "shaper") -> Shaper:
    if isinstance(obj, Shaper):
        return obj
    inner = getattr(obj, "shaper", None)
    if isinstance(inner, Shaper):
        return inner
    raise TypeError(f"{name} must be a Shaper or have a .shaper attribute, got {obj!r}")


def _as_shapers(shapers) -> list[Shaper]:
    if isinstance(shapers, Shaper) or hasattr(shapers, "shaper"):
        return [_as_shaper(shapers)]
    if not isinstance(shapers, Iterable):
        raise TypeError(f"shapers must be a Shaper or a sequence of them, got {shapers!r}")
    out = [_as_shaper(s, f"shapers[{i}]") for i, s in enumerate(shapers)]
    if not out:
        raise ValueError("shapers must not be empty")
    return out


def _labels(shapers, labels):
    if labels is None:
        return [s.name or f"shaper {i + 1}" for i, s in enumerate(shapers)]
    labels = list(labels)
    if len(labels) != len(shapers):
        raise ValueError(f"labels must have one entry per shaper, got {len(labels)}")
    return labels


def _axes(ax, **subplot_kw):
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(subplot_kw=subplot_kw or None)
        return fig, ax
    return ax.figure, ax


def _frequency_grid(frequencies, frequency_range, n_points):
    if (frequencies is None) == (frequency_range is None):
        raise ValueError("give exactly one of frequencies and frequency_range")
    if frequencies is not None:
        return check_frequency(frequencies, "frequencies").ravel()
    lo, hi = check_frequency(frequency_range, "frequency_range").ravel()
    if hi <= lo:
        raise ValueError(f"frequency_range must be (low, high) with low < high, got {lo, hi}")
    return np.linspace(lo, hi, int(n_points))


def plot_sensitivity(
    shapers,
    frequencies=None,
    damping_ratio: float = 0.0,
    tolerance: float | None = None,
    *,
    frequency_range=None,
    n_points: int = 1000,
    design_frequency: float | None = None,
    percent: bool = True,
    labels=None,
    ax=None,
):
    """Sensitivity curves of several shapers on one axes (seed Fig. 9.13).

    Parameters
    ----------
    shapers : Shaper, result with ``.shaper``, or sequence of them
    frequencies : array_like, shape (n,), optional
        Frequencies in Hz at which ``V`` is drawn.
    damping_ratio : float
        Damping ratio of the plant the curves are drawn for.
    tolerance : float, optional
        Draw the ``Vtol`` line at this vibration level.
    frequency_range : (float, float), optional
        ``(low, high)`` in Hz instead of ``frequencies``; ``n_points`` evenly spaced.
    design_frequency : float, optional
        Plot against the normalised frequency ``f / design_frequency`` instead of Hz.
    percent : bool
        Vibration axis in percent (as in Fig. 9.13) rather than as a fraction.
    labels : sequence of str, optional
        Legend entries; default the shapers' names.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
        One line per shaper, plus one for ``tolerance`` when given.
    """
    items = _as_shapers(shapers)
    names = _labels(items, labels)
    f = _frequency_grid(frequencies, frequency_range, n_points)
    scale = 100.0 if percent else 1.0
    if design_frequency is not None:
        f0 = float(check_frequency(design_frequency, "design_frequency"))
        x, xlabel = f / f0, "Normalised frequency f / f_m"
    else:
        x, xlabel = f, "Frequency (Hz)"
    fig, ax = _axes(ax)
    for shaper, name in zip(items, names, strict=True):
        _, v = sensitivity_curve(shaper, f, damping_ratio)
        ax.plot(x, scale * v, label=name)
    if tolerance is not None:
        ax.axhline(scale * float(tolerance), color="0.4", linestyle="--", label="Vtol")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Residual vibration (%)" if percent else "Residual vibration V (fraction)")
    ax.set_ylim(bottom=0.0)
    ax.legend()
    ax.grid(True, alpha=0.3)
    return fig


def plot_sensitivity_surface(
    shaper,
    frequencies,
    damping_ratios,
    *,
    kind: str = "heatmap",
    tolerance: float | None = None,
    percent: bool = False,
    ax=None,
):
    """Residual vibration over frequency and damping ratio (seed Fig. 9.14).

    Parameters
    ----------
    shaper : Shaper or result with ``.shaper``
    frequencies : array_like, shape (n_f,)
        Hz.
    damping_ratios : array_like, shape (n_z,)
        Ratios in ``[0, 1)``.
    kind : {"heatmap", "surface"}
        A colour map with a colour bar, or a 3-D surface (``ax`` must then be a 3-D axes).
    tolerance : float, optional
        Heat map only: draw the ``V = tolerance`` contour.
    percent : bool
        Vibration in percent rather than as a fraction.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if kind not in SURFACE_KINDS:
        raise ValueError(f"kind must be one of {SURFACE_KINDS}, got {kind!r}")
    s = _as_shaper(shaper)
    f, z, v = sensitivity_surface(s, frequencies, damping_ratios)
    scale = 100.0 if percent else 1.0
    vlabel = "Residual vibration (%)" if percent else "Residual vibration V"
    title = s.name or "shaper"
    if kind == "surface":
        fig, ax = _axes(ax, projection="3d")
        ff, zz = np.meshgrid(f, z)
        ax.plot_surface(ff, zz, scale * v, cmap="viridis", linewidth=0, antialiased=True)
        ax.set_zlabel(vlabel)
    else:
        fig, ax = _axes(ax)
        mesh = ax.pcolormesh(f, z, scale * v, shading="auto", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=vlabel)
        if tolerance is not None:
            level = scale * float(tolerance)
            contour = ax.contour(f, z, scale * v, levels=[level], colors="white")
            ax.clabel(contour, fmt={level: "Vtol"})
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel("Damping ratio ζ")
    ax.set_title(f"Sensitivity of {title}")
    return fig


def plot_shaped_response(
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
    axes=None,
):
    """Shaped commands and a damped second-order plant's responses (seed Fig. 9.11, 9.15).

    Parameters
    ----------
    shapers : Shaper, result with ``.shaper``, or sequence of them
    frequency : float
        Plant natural frequency in Hz (the model the shapers were designed for); sets the
        default sample time and duration.
    damping_ratio : float
        Plant damping ratio.
    plant_frequency, plant_damping_ratio : float, optional
        The real plant, when it differs from the model (Fig. 9.15 b: a 30 % frequency error).
    command : array_like, shape (n,), optional
        Baseline command sampled at ``sample_time``, held at its last value; default a unit
        step.
    sample_time : float, optional
        Seconds; default 1/500 of the plant period.
    duration : float, optional
        Length of the plot in seconds; default the command, the longest shaper and four plant
        periods.
    show_unshaped : bool
        Also draw the unshaped command and its response.
    plant : shapedesign.plants.Plant, optional
        A single-input plant to drive instead of the spring-mass
        :class:`~shapedesign.plants.SpringMass` of ``plant_frequency`` and
        ``plant_damping_ratio``; its first output is drawn.
    labels : sequence of str, optional
    axes : (Axes, Axes), optional
        Axes for the commands and for the responses.

    Returns
    -------
    matplotlib.figure.Figure
        Top axes: the commands; bottom axes: the plant positions. One line per shaper on each
        (plus the unshaped case when ``show_unshaped``).
    """
    import matplotlib.pyplot as plt

    from .plants import SpringMass, simulate

    items = _as_shapers(shapers)
    names = _labels(items, labels)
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
    if axes is None:
        fig, (ax_u, ax_y) = plt.subplots(2, 1, sharex=True)
    else:
        ax_u, ax_y = axes
        fig = ax_u.figure
    for shaped, name in cases:
        style = {"color": "0.5", "linestyle": ":"} if name == "unshaped" else {}
        ax_u.step(t, shaped, where="post", label=name, **style)
        # Exact zero-order-hold response of the linear plant to the sampled command.
        response = simulate(plant, shaped, t).outputs[:, 0]
        ax_y.plot(t, response, label=name, **style)
    ax_u.set_ylabel("Command")
    ax_u.legend()
    ax_y.set_ylabel("Position (command units)")
    ax_y.set_xlabel("Time (s)")
    ax_y.set_title(title, fontsize="medium")
    for ax in (ax_u, ax_y):
        ax.grid(True, alpha=0.3)
    return fig
