"""Plots of shapers: sensitivity curves, sensitivity surfaces, shaped commands and responses.

matplotlib is imported inside each function, never at module import, so the core package
loads without it (design.md §4). Every function takes :class:`~shapedesign.shaper.Shaper`
objects or anything with a ``.shaper`` attribute (a design result), draws on the axes it is
given (or on a new figure) and returns the :class:`matplotlib.figure.Figure`. The vibration
numbers come from :mod:`shapedesign.sensitivity`; nothing here re-derives them.
"""

from __future__ import annotations

import numpy as np

from ..core.validation import check_frequency
from ..sensitivity import sensitivity_curve, sensitivity_surface
from .responses import ShapedResponse, as_shaper, as_shapers, shaped_response, shaper_labels

__all__ = [
    "plot_sensitivity",
    "plot_sensitivity_surface",
    "plot_shaped_response",
    "plot_response",
    "plot_design",
    "plot_command",
    "plot_inputs",
    "plot_tune",
    "nearest_mode",
]

SURFACE_KINDS = ("heatmap", "surface")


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
    n_points : int
        Points of ``frequency_range``.

    Returns
    -------
    matplotlib.figure.Figure
        One line per shaper, plus one for ``tolerance`` when given.
    """
    items = as_shapers(shapers)
    names = shaper_labels(items, labels)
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
    s = as_shaper(shaper)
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
    shapers, frequency: float, damping_ratio: float = 0.0, *, axes=None, **options
):
    """Shaped commands and a damped second-order plant's responses (seed Fig. 9.11, 9.15).

    Computes :func:`shapedesign.plotting.responses.shaped_response` and draws it with
    :func:`plot_response`.

    Parameters
    ----------
    shapers : Shaper, result with ``.shaper``, or sequence of them
        The shapers to compare.
    frequency : float
        Plant natural frequency in Hz (the model the shapers were designed for).
    damping_ratio : float
        Plant damping ratio.
    axes : (Axes, Axes), optional
        Axes for the commands and for the responses.
    **options
        The keyword arguments of :func:`~shapedesign.plotting.responses.shaped_response`:
        ``plant_frequency``, ``plant_damping_ratio``, ``command``, ``sample_time``,
        ``duration``, ``show_unshaped``, ``plant``, ``labels``.

    Returns
    -------
    matplotlib.figure.Figure
        Top axes: the commands; bottom axes: the plant positions. One line per shaper on each
        (plus the unshaped case when ``show_unshaped``).
    """
    return plot_response(shaped_response(shapers, frequency, damping_ratio, **options), axes)


def plot_response(data: ShapedResponse, axes=None):
    """Draw shaped commands (top) and the plant's responses (bottom).

    Parameters
    ----------
    data : ShapedResponse
        From :func:`shapedesign.plotting.responses.shaped_response`.
    axes : (Axes, Axes), optional
        Axes for the commands and for the responses.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if axes is None:
        fig, (ax_u, ax_y) = plt.subplots(2, 1, sharex=True)
    else:
        ax_u, ax_y = axes
        fig = ax_u.figure
    # Each curve starts from rest a moment before the move, so the command axis shows the
    # whole step from 0 (the unshaped step's jump, the shaped command's first impulse).
    t = np.asarray(data.time, dtype=float)
    lead = 0.03 * (t[-1] - t[0]) if t.size > 1 else 1.0
    t = np.concatenate([[t[0] - lead], t])
    for shaped, response, name in zip(data.commands, data.outputs, data.labels, strict=True):
        style = {"color": "0.5", "linestyle": ":"} if name == "unshaped" else {}
        ax_u.step(t, np.concatenate([[0.0], shaped]), where="post", label=name, **style)
        ax_y.plot(t, np.concatenate([[0.0], response]), label=name, **style)
    ax_u.set_ylabel("Command")
    ax_u.legend()
    ax_y.set_ylabel("Position (command units)")
    ax_y.set_xlabel("Time (s)")
    ax_y.set_title(data.title, fontsize="medium")
    for ax in (ax_u, ax_y):
        ax.grid(True, alpha=0.3)
    return fig


def plot_design(shaper, spec, response: ShapedResponse, verdict: str | None = None):
    """Sensitivity over each mode's band (top) and the shaped step response (bottom).

    Each mode's curve is drawn at its highest damping ratio, its band shaded (a single
    frequency marked by a dotted line); a measured spectrum is drawn, scaled, behind the curves.
    Each tolerance level is one dashed line with one legend entry, and the legend sits beside
    the axes, never over the curves.

    Parameters
    ----------
    shaper : Shaper
        The designed shaper.
    spec : ShaperSpec
        The problem it was designed for (modes, bands, spectrum, name).
    response : ShapedResponse
        The step response to draw below, e.g.
        :func:`shapedesign.plotting.responses.design_response`.
    verdict : str, optional
        Why the design did not succeed (its status and message); drawn in red above the
        figure, so a failed design's figure says so.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(9, 9))
    grid = fig.add_gridspec(3, 1, height_ratios=[1.2, 1, 1])
    ax_v = fig.add_subplot(grid[0])
    lo, hi = spec.lowest_frequency, spec.highest_frequency
    f = np.linspace(0.5 * lo, 1.5 * hi, 1500)
    if spec.spectrum is not None and spec.spectrum.frequencies:
        sf = np.asarray(spec.spectrum.frequencies)
        w = np.asarray(spec.spectrum.weights)
        ax_v.fill_between(sf, 100.0 * w / w.max(), color="0.85", label="spectrum (scaled)")
    for i, mode in enumerate(spec.modes):
        z = mode.damping_range[1]
        label = f"mode {i} (ζ = {z:g})"
        plot_sensitivity(shaper, f, damping_ratio=z, labels=[label], ax=ax_v)
        ax_v.lines[-1].set_color(f"C{i}")
        f_lo, f_hi = mode.frequency_range
        if f_hi > f_lo:
            ax_v.axvspan(f_lo, f_hi, color=f"C{i}", alpha=0.12)
        else:
            ax_v.axvline(f_lo, color=f"C{i}", linestyle=":")
    _tolerance_lines(ax_v, [m.tolerance for m in spec.modes])
    if not spec.modes:
        plot_sensitivity(shaper, f, labels=["undamped"], ax=ax_v)
    shaded = " (shaded: each mode's band)" if spec.modes else " against the measured spectrum"
    ax_v.set_title(f"{spec.name or 'shaper'}: residual vibration{shaded}")
    ax_v.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax_u, ax_y = fig.add_subplot(grid[1]), fig.add_subplot(grid[2])
    plot_response(response, axes=(ax_u, ax_y))
    ax_u.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    _verdict(fig, verdict)
    return fig


def _tolerance_lines(ax, tolerances) -> None:
    """One dashed line, and one legend entry, per distinct tolerance (in percent)."""
    for level in sorted({float(t) for t in tolerances if t is not None}):
        ax.axhline(100.0 * level, color="0.4", linestyle="--", label=f"Vtol = {100 * level:g} %")


def _verdict(fig, verdict: str | None) -> None:
    """Lay the figure out, with a failed design's verdict in red above it."""
    if verdict:
        fig.suptitle(f"NOT A SUCCESS: {verdict}", color="red", fontsize="medium", wrap=True)
    fig.tight_layout()


def plot_command(time, command, outputs, output_names, *, target, input_name, title):
    """A command ``u(t)`` (top) and the simulated plant outputs (bottom).

    Parameters
    ----------
    time : ndarray, shape (n,)
        Seconds.
    command : ndarray, shape (n,)
        The input at those times (drawn held between them).
    outputs : ndarray, shape (n, n_outputs)
        The simulated outputs.
    output_names : sequence of str
        One legend entry per output.
    target : float
        The move's goal, drawn dashed.
    input_name : str
        The input's name, for the top axis.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, (ax_u, ax_y) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax_u.plot(time, command, drawstyle="steps-post")
    ax_u.set_ylabel(f"input {input_name}")
    ax_u.set_title(title)
    for k, name in enumerate(output_names):
        ax_y.plot(time, outputs[:, k], label=name)
    ax_y.axhline(target, color="0.5", linestyle="--", label="target")
    ax_y.set_xlabel("Time (s)")
    ax_y.legend()
    for ax in (ax_u, ax_y):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def plot_inputs(shapers, spec, frequencies, curves, verdict: str | None = None):
    """A multi-input design: each mode's joint vibration (top), each input's impulses (bottom).

    Each mode's band is shaded (a single frequency marked by a dotted line) and its joint
    vibration drawn solid only where that mode is the nearest one (in log frequency): a mode's
    ``V`` is its own requirement, so it is not drawn across another mode's band, where it
    would read as that band's vibration. The impulses of input ``j`` are drawn as stems,
    slightly offset so that shared times stay visible.

    Parameters
    ----------
    shapers : sequence of Shaper
        One per input.
    spec : ShaperSpec
        The problem (modes, bands, tolerances, name).
    frequencies : ndarray, shape (n,)
        Hz, from :func:`shapedesign.plotting.responses.input_curves`.
    curves : sequence of ndarray, shape (n,)
        Each mode's joint ``V`` at its highest damping ratio.
    verdict : str, optional
        Why the design did not succeed; drawn in red above the figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, (ax_v, ax_a) = plt.subplots(2, 1, figsize=(9, 7), height_ratios=[1.3, 1])
    frequencies = np.asarray(frequencies, dtype=float)
    nearest = nearest_mode([m.frequency_range for m in spec.modes], frequencies)
    for i, (mode, v) in enumerate(zip(spec.modes, curves, strict=True)):
        z = mode.damping_range[1]
        own = np.where(nearest == i, 100.0 * np.asarray(v), np.nan)
        ax_v.plot(frequencies, own, color=f"C{i}", label=f"mode {i} (ζ = {z:g})")
        f_lo, f_hi = mode.frequency_range
        if f_hi > f_lo:
            ax_v.axvspan(f_lo, f_hi, color=f"C{i}", alpha=0.12)
        else:
            ax_v.axvline(f_lo, color=f"C{i}", linestyle=":")
    _tolerance_lines(ax_v, [m.tolerance for m in spec.modes])
    ax_v.set(xlabel="Frequency (Hz)", ylabel="Residual vibration (%)", ylim=(0, None))
    ax_v.set_title(f"{spec.name or 'shapers'}: joint residual vibration of {len(shapers)} inputs")
    ax_v.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    span = max(max(s.duration for s in shapers), 1e-9)
    for j, s in enumerate(shapers):
        t = s.times + (j - (len(shapers) - 1) / 2) * 0.006 * span
        ax_a.stem(t, s.amplitudes, linefmt=f"C{j}-", markerfmt=f"C{j}o", label=f"input {j}")
    ax_a.axhline(0.0, color="0.5", linewidth=0.6)
    ax_a.set(xlabel="Time (s)", ylabel="Amplitude")
    ax_a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    _verdict(fig, verdict)
    return fig


def nearest_mode(bands, frequencies) -> np.ndarray:
    """Index of the band nearest to each frequency, by distance in log frequency (0 inside).

    Parameters
    ----------
    bands : sequence of (float, float)
        Each mode's ``(f_lo, f_hi)`` in Hz (equal for a single frequency).
    frequencies : ndarray, shape (n,)
        Hz, positive.

    Returns
    -------
    ndarray of int, shape (n,)
    """
    logf = np.log(np.maximum(frequencies, 1e-300))[:, None]
    lo = np.log([b[0] for b in bands])[None, :]
    hi = np.log([b[1] for b in bands])[None, :]
    distance = np.maximum(lo - logf, 0.0) + np.maximum(logf - hi, 0.0)
    return np.argmin(distance, axis=1)


def plot_tune(result, frequencies, curves):
    """A printer tune: the spectrum the calibration scores against, each candidate over it.

    Left axis: the calibration PSD (the measured PSD divided by ``f + 0.1``, f in Hz, and
    rolled off below 10 Hz), its threshold, and what the answer leaves of it; right axis: each
    shaper's residual vibration, worst over the test damping ratios, the answer (the shaper the
    tune returns, designed or a built-in) drawn bold — the layout of Klipper's
    ``calibrate_shaper.py`` graph.

    Parameters
    ----------
    result : shapedesign.tuning.TuneResult
        The tune (spectrum, candidates with their figures, firmware, bound, axis, source).
    frequencies : ndarray, shape (n,)
        Hz, from :func:`shapedesign.tuning.display.tune_curves`.
    curves : sequence of ndarray, shape (n,)
        Each candidate's vibration at ``frequencies``, in the order of ``result.candidates``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    sp = result.spectrum
    fig, ax = plt.subplots(figsize=(10, 5.5))
    ax.plot(sp.frequencies, sp.weights, color="black", lw=2, label=f"PSD ({result.axis})")
    ax.axhline(sp.threshold, color="grey", ls=":", lw=1, label="threshold (max / 20)")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD / (f + 0.1 Hz), (mm/s²)²/Hz²  (rolled off below 10 Hz)")
    ax.set_xlim(0, float(sp.frequencies.max()))
    right = ax.twinx()
    for c, v in zip(result.candidates, curves, strict=True):
        chosen = c is result.best
        right.plot(
            frequencies,
            v,
            lw=2.4 if chosen else 1.0,
            ls="-" if chosen else "--",
            zorder=3 if chosen else 2,
            label=f"{'> ' if chosen else ''}{c.name}: vibr {100 * c.vibrations:.2f} %, "
            f"sm {c.smoothing:.3f}, accel<={c.max_accel:.0f}",
        )
        if chosen:
            left = np.interp(sp.frequencies, frequencies, v) * sp.weights
            ax.fill_between(sp.frequencies, 0, left, color="C3", alpha=0.25, label="left by >")
    right.set_ylabel("shaper vibration (worst over damping)")
    right.set_ylim(0, 1.05)
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="upper right")
    name = result.source.rsplit("/", 1)[-1] or "spectrum"
    if result.max_vibrations is not None:
        bound = f"vibrations <= {100 * result.max_vibrations:.3g} %"
    else:
        bound = f"smoothing <= {result.max_smoothing:.3f} mm"
    ax.set_title(f"{name}: {result.firmware} shapers at {bound}")
    fig.tight_layout()
    return fig
