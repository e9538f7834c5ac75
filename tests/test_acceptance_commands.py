"""Acceptance checks of issue 5 beyond tests/test_command_*.py: every baseline command shaped.

``shape(command, shaper)`` for the step, the pulse (button press), the trapezoid and the S-curve:
the shaped command keeps its end point and, for a positive shaper, every actuator limit (checked
here with our own finite differences as well as ``check_limits``); and on a linear spring-mass
the residual vibration it leaves is the unshaped one times the shaper's ``V`` at the plant's
actual mode — for every baseline, on and off the design frequency (shaping is a linear
time-invariant filter that commutes with the plant; seed §9.2.1, Eq. 9.1).
"""

from __future__ import annotations

import numpy as np
import pytest

from shapedesign import library
from shapedesign.command import check_limits, pulse, s_curve, shape, step, trapezoid
from shapedesign.plants import SpringMass, simulate
from shapedesign.sensitivity import residual_vibration

DT = 0.001
V_MAX, A_MAX, J_MAX = 0.5, 2.0, 20.0
BASELINES = {
    "step": lambda: step(1.0, duration=0.2, sample_time=DT),
    "pulse": lambda: pulse(0.5, 0.3, duration=0.4, sample_time=DT),
    "trapezoid": lambda: trapezoid(1.0, V_MAX, A_MAX, sample_time=DT),
    "s-curve": lambda: s_curve(1.0, V_MAX, A_MAX, J_MAX, sample_time=DT),
}
SHAPERS = {
    "zv": library.zv(2.0, 0.05),
    "zvd": library.zvd(2.0, 0.05),
    "ei": library.ei(2.0, 0.05),
}


@pytest.mark.parametrize("shaper_name", list(SHAPERS))
@pytest.mark.parametrize("profile", ["trapezoid", "s-curve"])
def test_shaped_moves_keep_end_point_and_limits(profile, shaper_name):
    cmd, shaper = BASELINES[profile](), SHAPERS[shaper_name]
    shaped = shape(cmd, shaper)
    assert shaped.values[-1] == pytest.approx(cmd.values[-1], abs=1e-12)
    assert shaped.values[0] == pytest.approx(cmd.values[0], abs=1e-12)
    limits = {"max_velocity": V_MAX, "max_acceleration": A_MAX}
    if profile == "s-curve":
        limits["max_jerk"] = J_MAX
    assert check_limits(cmd, **limits).passed  # the baseline itself is within its limits
    assert check_limits(shaped, **limits).passed
    # Our own backward differences: a positive shaper averages the derivatives, so each peak
    # is at most the baseline's.
    for k, limit in enumerate(limits.values(), start=1):
        ours = np.abs(np.diff(shaped.values, n=k, axis=0)).max() / DT**k
        base = np.abs(np.diff(cmd.values, n=k, axis=0)).max() / DT**k
        assert ours <= base * (1 + 1e-9) + 1e-9
        assert ours <= limit * (1 + 2e-3)
    # ... and a shaper with a negative impulse can push a short move past the limit.
    short = trapezoid(0.01, V_MAX, A_MAX, sample_time=DT)
    assert not check_limits(shape(short, library.um_zv(2.0)), max_acceleration=A_MAX).passed


def _residual(plant, cmd):
    settle = 3.0
    values = np.concatenate([cmd.values, np.repeat(cmd.values[-1:], round(settle / DT), axis=0)])
    t = np.arange(values.shape[0]) * DT
    return simulate(plant, values, t).residual_vibration


@pytest.mark.parametrize("profile", list(BASELINES))
@pytest.mark.parametrize("shaper_name", ["zvd", "ei"])
def test_shaped_residual_is_unshaped_times_v_at_the_actual_mode(profile, shaper_name):
    cmd, shaper = BASELINES[profile](), SHAPERS[shaper_name]
    shaped = shape(cmd, shaper)
    on_grid = shaper.discretize(DT, method="linear")  # what shape() applies on this grid
    for actual in (1.7, 2.0, 2.4):  # Hz: -15 %, design, +20 %
        plant = SpringMass(actual, 0.05)
        raw = _residual(plant, cmd)
        assert raw > 1e-3  # the unshaped move does ring
        ratio = _residual(plant, shaped) / raw
        expected = float(residual_vibration(on_grid, actual, 0.05))
        assert ratio == pytest.approx(expected, abs=1e-9), (actual, ratio, expected)
    # At the design mode a ZVD leaves (almost) nothing, an EI exactly its 5 %.
    at_design = _residual(SpringMass(2.0, 0.05), shaped) / _residual(SpringMass(2.0, 0.05), cmd)
    assert at_design < (2e-3 if shaper_name == "zvd" else 0.06)


# -- kind: command problems with the options of issue 5, through `shapedesign solve` ---------
def _solve_yaml(tmp_path, text):
    import json

    from typer.testing import CliRunner

    from shapedesign.cli import app

    path = tmp_path / "move.yaml"
    path.write_text(text)
    out = tmp_path / "move.json"
    result = CliRunner().invoke(app, ["solve", str(path), "--json", str(out)])
    return result, json.loads(out.read_text())


def _two_mass_end_state(levels, durations):
    """Our own ODE of the floating oscillator m1 = m2 = k = 1 (force on m1), from rest."""
    from scipy.integrate import solve_ivp

    def rhs(_t, s, u):
        x1, x2, v1, v2 = s
        spring = x1 - x2
        return [v1, v2, u - spring, spring]

    state = np.zeros(4)
    for u, h in zip(levels, durations, strict=True):
        sol = solve_ivp(rhs, (0.0, h), state, args=(u,), method="Radau", rtol=1e-11, atol=1e-13)
        state = sol.y[:, -1]
    return state


FLOATING = "kind: command\nplant: {type: two_mass, m1: 1, m2: 1, k: 1}\ndistance: 1\nu_max: 1\n"


def test_fuel_bound_from_yaml_gives_bang_off_bang_at_rest(tmp_path):
    plain, plain_data = _solve_yaml(tmp_path, FLOATING)
    result, data = _solve_yaml(tmp_path, FLOATING + "fuel_bound: 3.0\n")
    assert plain.exit_code == 0 and result.exit_code == 0, result.output
    levels, durations = np.array(data["levels"]), np.array(data["durations"])
    assert 0.0 in levels and set(np.abs(levels)) <= {0.0, 1.0}  # coasting stretches appear
    fuel = float(np.sum(np.abs(levels) * durations))
    assert fuel <= 3.0 * (1 + 1e-6) and data["verification"]["fuel"] == pytest.approx(fuel)
    assert plain_data["verification"]["fuel"] > 3.5  # bang-bang burns more than allowed here
    assert data["final_time"] > plain_data["final_time"]  # saving fuel costs time
    end = _two_mass_end_state(levels, durations)
    np.testing.assert_allclose(end, [1.0, 1.0, 0.0, 0.0], atol=1e-4)


def test_deflection_bound_from_yaml_holds_and_costs_time(tmp_path):
    plain, plain_data = _solve_yaml(tmp_path, FLOATING)
    result, data = _solve_yaml(tmp_path, FLOATING + "deflection_bound: 0.2\n")
    assert result.exit_code == 0, result.output
    assert plain_data["verification"]["peak_deflection"] > 0.3  # the bang-bang move stretches
    assert data["verification"]["peak_deflection"] <= 0.2 * (1 + 1e-6)
    assert data["final_time"] > plain_data["final_time"]
    # A bound no command can meet is a status (exit 1), not a crash.
    tight, tight_data = _solve_yaml(
        tmp_path, FLOATING + "deflection_bound: 1.0e-4\nmax_final_time: 15\n"
    )
    assert tight.exit_code == 1 and tight_data["status"] == "infeasible"
