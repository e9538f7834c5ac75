"""Figures a newcomer reads without a guide: one legend entry per tolerance, beside the curves;
commands drawn from rest; each mode's joint vibration only around its own band; a failed
design's figure says so.

The first test draws through ``shapedesign solve --plot`` (an SVG whose text stays text); the
others draw the same figures in-process to measure where things are.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.cli.kinds import KINDS
from shapedesign.design import DesignResult, DesignStatus
from shapedesign.plotting.figures import plot_inputs
from shapedesign.plotting.responses import input_curves
from shapedesign.problems import FOLDER
from shapedesign.verify.single import verify

pytestmark = pytest.mark.usefixtures("close_figures")

THREE_MODES = [
    {"frequency": {"min": 1.9, "max": 2.1}, "damping_ratio": 0.02, "tolerance": 0.05},
    {"frequency": {"min": 4.8, "max": 5.2}, "damping_ratio": 0.02, "tolerance": 0.05},
    {"frequency": {"min": 8.6, "max": 9.4}, "damping_ratio": 0.02, "tolerance": 0.05},
]


def test_three_mode_figure_from_the_command_line_names_vtol_once(tmp_path):
    problem = tmp_path / "three.yaml"
    problem.write_text(
        textwrap.dedent(
            """\
            name: three-modes
            modes:
              - {frequency: {min: 1.9, max: 2.1}, damping_ratio: 0.02, tolerance: 0.05}
              - {frequency: {min: 4.8, max: 5.2}, damping_ratio: 0.02, tolerance: 0.05}
              - {frequency: {min: 8.6, max: 9.4}, damping_ratio: 0.02, tolerance: 0.05}
            """
        )
    )
    (tmp_path / "matplotlibrc").write_text("svg.fonttype: none\n")  # text stays text
    env = {**os.environ, "MATPLOTLIBRC": str(tmp_path / "matplotlibrc"), "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "shapedesign", "solve", "three.yaml", "--plot", "three.svg"]
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    svg = (tmp_path / "three.svg").read_text()
    assert svg.count("Vtol") == 1 and "Vtol = 5 %" in svg
    for i in range(3):
        assert svg.count(f"mode {i} (ζ = 0.02)") == 1
    assert "NOT A SUCCESS" not in svg


def three_mode_figure(status=DesignStatus.OPTIMAL, message=""):
    spec = sd.ShaperSpec(modes=THREE_MODES)
    shaper = sd.library.ei(2.0, 0.02).convolve(sd.library.ei(5.0, 0.02))
    shaper = shaper.convolve(sd.library.ei(9.0, 0.02))
    report = verify(shaper, spec)
    result = DesignResult(status, shaper, report, 0.1, "clarabel", message)
    return KINDS["shaper"].figure(result, spec), report


def test_legend_sits_beside_the_curves_and_commands_start_from_rest():
    fig, _ = three_mode_figure()
    fig.canvas.draw()
    ax_v, ax_u, _ = fig.axes
    for ax in (ax_v, ax_u):
        legend = ax.get_legend().get_window_extent()
        assert legend.x0 >= ax.get_window_extent().x1  # never over the curves
    labels = [t.get_text() for t in ax_v.get_legend().get_texts()]
    assert labels.count("Vtol = 5 %") == 1 and len(labels) == 4
    assert ax_u.get_ylim()[0] <= 0.0
    for line in ax_u.get_lines():  # unshaped step and shaped command, each from 0 before t = 0
        x, y = line.get_data()
        assert y[0] == 0.0 and x[0] < 0.0
    unshaped = ax_u.get_lines()[0].get_ydata()
    assert unshaped.max() == pytest.approx(1.0)


def test_failed_design_figure_says_it_failed():
    fig, report = three_mode_figure(DesignStatus.VERIFICATION_FAILED, "worst V 6 % > 5 %")
    title = fig._suptitle.get_text()
    assert title.startswith("NOT A SUCCESS: verification-failed: worst V 6 % > 5 %")
    assert fig._suptitle.get_color() == "red"
    ok, _ = three_mode_figure()
    assert ok._suptitle is None


def test_multi_input_curve_of_a_mode_stays_out_of_the_other_bands():
    spec = sd.load_problem(FOLDER / "dual_drive_gantry.yaml")
    shapers = [sd.library.zvd(5.0), sd.library.zvd(12.0)]
    frequencies, curves = input_curves(shapers, spec)
    fig = plot_inputs(shapers, spec, frequencies, curves)
    drawn = [line.get_ydata() for line in fig.axes[0].get_lines()[:2]]
    for i, mode in enumerate(spec.modes):
        own = (frequencies >= mode.frequency_range[0]) & (frequencies <= mode.frequency_range[1])
        other = spec.modes[1 - i].frequency_range
        theirs = (frequencies >= other[0]) & (frequencies <= other[1])
        assert np.isfinite(drawn[i][own]).all()
        assert np.allclose(drawn[i][own], 100.0 * curves[i][own])
        assert np.isnan(drawn[i][theirs]).all()
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels.count("Vtol = 5 %") == 1


def test_nearest_mode_splits_at_the_log_midpoint():
    from shapedesign.plotting.figures import nearest_mode

    bands = [(1.0, 2.0), (8.0, 8.0)]
    f = np.array([0.5, 1.5, 3.9, 4.1, 8.0, 20.0])
    assert nearest_mode(bands, f).tolist() == [0, 0, 0, 1, 1, 1]  # sqrt(2 * 8) = 4
