"""Every shipped problem validates, solves and verifies; each result beats the closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from cli_helpers import PROBLEMS, run, solve_files

import shapedesign as sd
from shapedesign import library
from shapedesign.shaper import Shaper
from shapedesign.spec import load_problem
from shapedesign.verify.single import verify

FILES = sorted(PROBLEMS.glob("*.yaml"))


def test_at_least_eight_commented_problems():
    assert len(FILES) >= 8
    for path in FILES:
        text = path.read_text()
        comments = [ln for ln in text.splitlines() if ln.lstrip().startswith("#")]
        assert len(comments) >= 3, f"{path.name} needs comments saying where its numbers come from"
        spec = load_problem(path)
        assert spec.name and spec.description


def test_crane_band_is_the_pendulum_of_the_stated_cable_lengths():
    spec = load_problem(PROBLEMS / "crane.yaml")
    lo, hi = spec.modes[0].frequency_range
    # f = sqrt(g / L) / (2 pi) for L = 6 m and L = 3 m
    assert math.isclose(lo, math.sqrt(9.81 / 6.0) / (2 * math.pi), rel_tol=1e-3)
    assert math.isclose(hi, math.sqrt(9.81 / 3.0) / (2 * math.pi), rel_tol=1e-3)


def test_printer_spectrum_file_is_read_with_its_peak():
    spec = load_problem(PROBLEMS / "printer_axis_spectrum.yaml")
    f = np.array(spec.spectrum.frequencies)
    w = np.array(spec.spectrum.weights)
    assert f.size > 100 and np.all(np.diff(f) > 0)
    assert f[np.argmax(w)] == pytest.approx(45.0, abs=1.0)  # the X resonance


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """Solve every problem once through the CLI: {file name: (exit code, stdout, JSON, path)}."""
    return solve_files(FILES, tmp_path_factory.mktemp("solved"))


@pytest.mark.parametrize("name", [p.name for p in FILES])
def test_problem_solves_verifies_and_reverifies(solved, name):
    code, output, data, target = solved[name]
    assert code == 0, output
    assert data["status"] == "optimal" and data["success"] is True
    assert data["verification"]["passed"] is True
    for key in ("status", "success", "shaper", "duration", "verification", "solve_time"):
        assert key in data
    shaper = Shaper.from_dict(data["shaper"])
    assert math.isclose(data["duration"], shaper.duration)
    # The spec echoed back is the problem file's spec.
    assert data["problem"]["spec"] == load_problem(PROBLEMS / name).model_dump(mode="json")
    # The JSON's shaper re-verifies through the command line, against the file and alone.
    again = run("verify", target, PROBLEMS / name)
    assert again.exit_code == 0, again.output
    assert run("verify", target).exit_code == 0


def _shaper(solved, name) -> Shaper:
    return Shaper.from_dict(solved[name][2]["shaper"])


def test_crane_is_no_longer_than_ei_which_also_covers_the_band(solved):
    spec = load_problem(PROBLEMS / "crane.yaml")
    f0, _ = spec.modes[0].nominal
    ei = library.ei(f0)
    assert verify(ei, spec).passed  # EI's 40 % band holds the crane's 34 % band...
    assert _shaper(solved, "crane.yaml").duration <= ei.duration * (1 + 1e-6)  # ...but is longer


def test_on_off_actuator_gives_unity_magnitude_zv(solved):
    s = _shaper(solved, "on_off_actuator.yaml")
    reference = library.um_zv(0.5)  # 1, -1, 1 at 0, T/6, T/3 with T = 2 s
    assert s.n_impulses == 3
    np.testing.assert_allclose(s.amplitudes, reference.amplitudes, atol=1e-6)
    np.testing.assert_allclose(s.times, reference.times, atol=1e-5)
    assert set(np.round(s.partial_sums, 6)) <= {0.0, 1.0}


def test_discrete_time_servo_impulses_lie_on_the_1khz_grid(solved):
    s = _shaper(solved, "discrete_time_servo.yaml")
    assert s.is_aligned(0.001)
    # A continuous-time design rounded to the grid is what this avoids: it breaks the band.
    spec = load_problem(PROBLEMS / "discrete_time_servo.yaml")
    rounded = library.ei(37.0, 0.1, tolerance=0.03).discretize(0.001, method="round")
    assert not verify(rounded, spec).passed


def test_xy_robot_concurrent_shaper_beats_convolved_library_shapers(solved):
    spec = load_problem(PROBLEMS / "xy_painting_robot.yaml")
    convolved = library.ei(2.6, 0.02) * library.ei(3.8, 0.02)
    assert verify(convolved, spec).passed
    assert _shaper(solved, "xy_painting_robot.yaml").duration < convolved.duration


def test_long_reach_arm_cancels_the_second_mode(solved):
    s = _shaper(solved, "long_reach_arm.yaml")
    assert float(sd.residual_vibration(s, 4.8, 0.05)) < 1e-5
    report = solved["long_reach_arm.yaml"][2]["verification"]
    names = {c["name"] for c in report["checks"]}
    assert {"mode[1].zero_vibration", "mode[1].derivative_1"} <= names


def test_printer_weighted_vibration_beats_library_shapers_that_fit(solved):
    spec = load_problem(PROBLEMS / "printer_axis_spectrum.yaml")
    f = np.array(spec.spectrum.frequencies)
    w = np.array(spec.spectrum.weights)

    def weighted(s):
        return float(w @ np.asarray(sd.residual_vibration(s, f)) ** 2 / w.sum())

    ours = weighted(_shaper(solved, "printer_axis_spectrum.yaml"))
    for s in (library.zv(45.0), library.mzv(45.0), library.ei(45.0), library.zvd(45.0)):
        assert s.duration <= spec.max_duration
        assert ours < weighted(s)


def test_fixed_duration_head_tester_beats_library_shapers_that_fit(solved):
    spec = load_problem(PROBLEMS / "disk_drive_fixed_duration.yaml")
    ours = solved["disk_drive_fixed_duration.yaml"][2]["verification"]["worst_vibration"]
    f = np.linspace(88.0, 132.0, 2001)
    for s in (library.zvd(110.0, 0.02), library.ei(110.0, 0.02), library.mzv(110.0, 0.02)):
        assert s.duration <= spec.max_duration
        assert ours < float(np.max(sd.residual_vibration(s, f, 0.02)))


# -- kind: command problems (problems/commands/) ---------------------------------------------
COMMANDS = sorted((PROBLEMS / "commands").glob("*.yaml"))


@pytest.fixture(scope="module")
def commands(tmp_path_factory):
    return solve_files(COMMANDS, tmp_path_factory.mktemp("commands"))


def test_command_problems_solve_and_pass_the_simulation_check(commands):
    assert len(COMMANDS) >= 3
    for name, (code, output, data, _) in commands.items():
        assert code == 0, (name, output)
        assert data["kind"] == "command" and data["status"] == "optimal" and data["success"]
        assert data["verification"]["passed"] is True
        assert data["problem"]["spec"]["kind"] == "command"


def test_floating_oscillator_is_bang_bang_and_antisymmetric(commands):
    plain = commands["floating_oscillator.yaml"][2]
    robust = commands["robust_floating_oscillator.yaml"][2]
    assert len(plain["switch_times"]) == 3 and len(robust["switch_times"]) == 5
    assert robust["final_time"] > plain["final_time"]
    for data in (plain, robust):
        assert set(np.abs(data["levels"])) == {1.0}  # |u| = u_max throughout
        t_f, s = data["final_time"], np.array(data["switch_times"])
        # Rest-to-rest time-optimal commands of this plant are antisymmetric about t_f / 2.
        np.testing.assert_allclose(s + s[::-1], t_f, atol=1e-6)


def test_crane_command_is_checked_on_the_nonlinear_pendulum(commands):
    data = commands["crane_move.yaml"][2]
    assert data["levels"] and max(abs(u) for u in data["levels"]) == pytest.approx(0.5)
    assert data["verification"]["terminal_error"] < 2e-3  # the file's 2 mm placement tolerance
    assert data["verification"]["residual_vibration"] < 2e-3
