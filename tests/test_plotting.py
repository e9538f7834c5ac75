"""Plotting helpers: figures with labelled axes, the right lines, data from sensitivity.py."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from shapedesign import library
from shapedesign.sensitivity import residual_vibration

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from shapedesign import plotting  # noqa: E402

pytestmark = pytest.mark.usefixtures("close_figures")


def test_import_does_not_load_matplotlib(modules_loaded_by):
    code = (
        "import shapedesign, shapedesign.library, shapedesign.plotting; "
        "shapedesign.residual_vibration(shapedesign.library.zvd(1.0), 1.1)"
    )
    assert modules_loaded_by(code, ["matplotlib"]) == []


def test_sensitivity_curves_fig_9_13():
    shapers = [library.zv(2.0), library.zvd(2.0), library.ei(2.0)]
    f = np.linspace(1.0, 3.0, 301)
    fig = plotting.plot_sensitivity(shapers, f, tolerance=0.05, design_frequency=2.0)
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert len(lines) == 4  # three shapers and the Vtol line
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["ZV", "ZVD", "EI", "Vtol"]
    assert "Normalised frequency" in ax.get_xlabel()
    assert "%" in ax.get_ylabel()
    np.testing.assert_allclose(lines[0].get_xdata(), f / 2.0)
    np.testing.assert_allclose(lines[2].get_ydata(), 100 * residual_vibration(shapers[2], f))
    np.testing.assert_allclose(lines[3].get_ydata(), [5.0, 5.0])


def test_sensitivity_range_fraction_and_given_axes():
    import matplotlib.pyplot as plt

    fig0, ax0 = plt.subplots()
    fig = plotting.plot_sensitivity(
        library.zvd(1.0),
        frequency_range=(0.5, 1.5),
        n_points=50,
        percent=False,
        ax=ax0,
        labels=["robust"],
        damping_ratio=0.1,
    )
    assert fig is fig0
    (line,) = ax0.get_lines()
    assert len(line.get_xdata()) == 50
    assert ax0.get_xlabel() == "Frequency (Hz)"
    np.testing.assert_allclose(
        line.get_ydata(), residual_vibration(library.zvd(1.0), np.linspace(0.5, 1.5, 50), 0.1)
    )


def test_accepts_results_with_a_shaper_attribute():
    result = SimpleNamespace(shaper=library.ei2(1.0), status="optimal")
    fig = plotting.plot_sensitivity([result, library.zv(1.0)], np.linspace(0.5, 1.5, 20))
    assert len(fig.axes[0].get_lines()) == 2
    fig = plotting.plot_shaped_response(result, 1.0, show_unshaped=False)
    assert len(fig.axes[0].get_lines()) == 1


def test_bad_arguments():
    f = np.linspace(0.5, 1.5, 5)
    with pytest.raises(ValueError, match="exactly one of frequencies and frequency_range"):
        plotting.plot_sensitivity(library.zv(1.0))
    with pytest.raises(ValueError, match="exactly one"):
        plotting.plot_sensitivity(library.zv(1.0), f, frequency_range=(0.5, 1.5))
    with pytest.raises(ValueError, match="frequency_range"):
        plotting.plot_sensitivity(library.zv(1.0), frequency_range=(1.5, 0.5))
    with pytest.raises(ValueError, match="frequencies"):
        plotting.plot_sensitivity(library.zv(1.0), [-1.0, 1.0])
    with pytest.raises(ValueError, match="labels"):
        plotting.plot_sensitivity([library.zv(1.0)], f, labels=["a", "b"])
    with pytest.raises(ValueError, match="shapers must not be empty"):
        plotting.plot_sensitivity([], f)
    with pytest.raises(TypeError, match="shapers\\[1\\]"):
        plotting.plot_sensitivity([library.zv(1.0), "zv"], f)
    with pytest.raises(ValueError, match="kind"):
        plotting.plot_sensitivity_surface(library.zv(1.0), f, [0.0, 0.1], kind="contour")
    with pytest.raises(ValueError, match="damping_ratio"):
        plotting.plot_sensitivity_surface(library.zv(1.0), f, [0.0, 1.2])
    with pytest.raises(ValueError, match="sample_time"):
        plotting.plot_shaped_response(library.zv(1.0), 1.0, sample_time=-1.0)
    with pytest.raises(ValueError, match="frequency"):
        plotting.plot_shaped_response(library.zv(1.0), 0.0)


def test_sensitivity_heat_map_fig_9_14():
    s = library.ei3(1.0)
    f = np.linspace(0.5, 1.5, 40)
    z = np.linspace(0.0, 0.2, 11)
    fig = plotting.plot_sensitivity_surface(s, f, z, tolerance=0.05)
    ax, colorbar = fig.axes
    assert ax.get_xlabel() == "Frequency (Hz)"
    assert "Damping ratio" in ax.get_ylabel()
    assert "Residual vibration" in colorbar.get_ylabel()
    mesh = ax.collections[0]
    values = np.asarray(mesh.get_array()).reshape(11, 40)
    np.testing.assert_allclose(values, residual_vibration(s, f[None, :], z[:, None]))
    assert len(ax.collections) >= 2  # the mesh and the Vtol contour


def test_sensitivity_surface_3d():
    fig = plotting.plot_sensitivity_surface(
        library.zvd(1.0),
        np.linspace(0.5, 1.5, 20),
        np.linspace(0, 0.2, 5),
        kind="surface",
        percent=True,
    )
    (ax,) = fig.axes
    assert ax.name == "3d"
    assert "%" in ax.get_zlabel()
    assert ax.get_xlabel() == "Frequency (Hz)"


def test_shaped_response_fig_9_15():
    shapers = [library.zv(1.0), library.zvd(1.0), library.ei(1.0)]
    fig = plotting.plot_shaped_response(shapers, 1.0, plant_frequency=1.3, duration=6.0)
    ax_u, ax_y = fig.axes
    assert len(ax_u.get_lines()) == len(ax_y.get_lines()) == 4  # unshaped + three shapers
    assert ax_y.get_xlabel() == "Time (s)"
    assert ax_u.get_ylabel() and ax_y.get_ylabel()
    legend = [t.get_text() for t in ax_u.get_legend().get_texts()]
    assert legend == ["unshaped", "ZV", "ZVD", "EI"]
    # Each command starts from rest, ends at the setpoint; its first level is the first impulse.
    for line, s in zip(ax_u.get_lines()[1:], shapers, strict=True):
        y = line.get_ydata()
        assert y[0] == 0.0 and y[1] == pytest.approx(s.amplitudes[0])
        assert y[-1] == pytest.approx(1.0)
    # Residual swing after the shapers end, relative to the unshaped one, is the V of each
    # shaper at 30 % frequency error (Fig. 9.15 b).
    t = ax_y.get_lines()[0].get_xdata()
    tail = t > 2.0
    swing = [np.ptp(line.get_ydata()[tail]) for line in ax_y.get_lines()]
    for k, s in enumerate(shapers, start=1):
        assert swing[k] / swing[0] == pytest.approx(residual_vibration(s, 1.3), rel=1e-3)


def test_shaped_response_on_a_given_plant():
    from shapedesign.plants import SpringMass

    fig = plotting.plot_shaped_response(
        library.zvd(1.0), 1.0, plant=SpringMass(1.2, 0.05), duration=5.0, show_unshaped=False
    )
    ax_u, ax_y = fig.axes
    assert ax_y.get_title() == "SpringMass"
    (line,) = ax_y.get_lines()
    assert line.get_ydata()[-1] == pytest.approx(1.0, abs=0.05)  # settles at the setpoint


def test_shaped_pulse_fig_9_11():
    dt = 1e-3
    pulse = np.r_[np.ones(200), np.zeros(1)]  # a 0.2 s pulse, then rest
    fig = plotting.plot_shaped_response(
        library.zv(2.0), 2.0, command=pulse, sample_time=dt, show_unshaped=False
    )
    ax_u, ax_y = fig.axes
    (cmd,) = ax_u.get_lines()
    # Two half-height pulses, 0.5 on [0, 0.2) s and [0.25, 0.45) s (seed Fig. 9.11).
    assert np.max(cmd.get_ydata()) == pytest.approx(0.5)
    assert cmd.get_ydata()[-1] == pytest.approx(0.0)
    (resp,) = ax_y.get_lines()
    assert np.max(np.abs(resp.get_ydata()[-200:])) < 1e-9  # ZV at its design mode: at rest
