"""Sweeps: variants built right, durations monotone, optimal curve below the closed forms."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from shapedesign.batch.parameter_sweep import (
    SweepError,
    SweepResult,
    parse_range,
    run_sweep,
    sweep_specs,
)
from shapedesign.cli import app
from shapedesign.spec import ProblemError, ShaperSpec

BAND = ShaperSpec(name="band", modes=[{"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}])
# Insensitivities of EI, two-hump and three-hump EI at 5 % (closed_forms.md).
I_EI, I_EI2 = 0.399451, 0.72454


def test_parse_range():
    np.testing.assert_allclose(parse_range("0.05:1.0:20"), np.linspace(0.05, 1.0, 20))
    np.testing.assert_allclose(parse_range("0.1, 0.2,0.4"), [0.1, 0.2, 0.4])
    np.testing.assert_allclose(parse_range("0.3"), [0.3])
    for bad in ("0.1:0.5", "0.1:0.5:0", "a:b:3", "", "nan", "0.1:0.5:2.5"):
        with pytest.raises(ValueError, match="START:STOP:COUNT|finite"):
            parse_range(bad)


def test_variants_change_only_the_swept_requirement():
    damped = ShaperSpec(
        modes=[{"frequency": {"min": 0.9, "max": 1.1}, "damping_ratio": 0.02, "tolerance": 0.05}]
    )
    (wide,) = sweep_specs(damped, "insensitivity", [0.4])
    assert wide.modes[0].frequency_range == pytest.approx((0.8, 1.2))
    assert wide.modes[0].damping_range == (0.02, 0.02) and wide.modes[0].tolerance == 0.05
    (tight,) = sweep_specs(damped, "tolerance", [0.01])
    assert tight.modes[0].tolerance == 0.01 and tight.modes[0].frequency_range == (0.9, 1.1)
    (box,) = sweep_specs(damped, "damping_range", [0.1])
    assert box.modes[0].damping_range == pytest.approx((0.02, 0.12))
    (short,) = sweep_specs(damped, "max_duration", [0.7])
    assert short.objective == "min-vibration" and short.max_duration == 0.7
    assert short.modes[0].tolerance is None


def test_variant_errors_name_the_problem():
    with pytest.raises(ProblemError, match=r"tolerance = 1\.5.*modes\.0\.tolerance"):
        sweep_specs(BAND, "tolerance", [0.05, 1.5], source="band.yaml")
    with pytest.raises(SweepError, match=r"insensitivity must lie in \(0, 2\)"):
        sweep_specs(BAND, "insensitivity", [2.5])
    zv_only = ShaperSpec(modes=[{"frequency": 1.0, "zero_vibration": True}])
    with pytest.raises(SweepError, match="needs a mode with a tolerance band"):
        sweep_specs(zv_only, "insensitivity", [0.2])
    with pytest.raises(SweepError, match="parameter must be one of"):
        sweep_specs(BAND, "stiffness", [1.0])


@pytest.fixture(scope="module")
def insensitivity_sweep(dask_client):
    # On the suite's Dask cluster (jobs > 1 starts its own; tests/test_batch.py covers that).
    return run_sweep(BAND, "insensitivity", [0.2, I_EI, 0.6, I_EI2], client=dask_client)


def test_insensitivity_sweep_is_monotone_and_hits_the_ei_family(insensitivity_sweep):
    result = insensitivity_sweep
    assert result.all_success and result.monotone()
    durations = {v: p["duration"] for v, p in zip(result.values, result.points, strict=True)}
    # The time-optimal shapers for these bands are EI (1 s) and two-hump EI (1.5 s) at 1 Hz.
    assert durations[I_EI] == pytest.approx(1.0, rel=1e-3)
    assert durations[I_EI2] == pytest.approx(1.5, rel=1e-3)
    for v, p in zip(result.values, result.points, strict=True):
        assert p["insensitivity"] >= v * (1 - 1e-4)  # the band asked for is covered


def test_optimal_curve_lies_below_the_closed_forms(insensitivity_sweep):
    result = insensitivity_sweep
    names = {lib["name"] for lib in result.library}
    assert names == {"zvd", "ei", "ei2", "ei3"}
    for lib in result.library:
        for v, p in zip(result.values, result.points, strict=True):
            if v <= lib["insensitivity"]:
                assert p["duration"] <= lib["duration"] * (1 + 1e-3), (lib, v, p["duration"])


def test_parallel_and_serial_sweeps_agree(insensitivity_sweep):
    serial = run_sweep(BAND, "insensitivity", [0.2, 0.6], jobs=1)
    sweep = insensitivity_sweep
    parallel = dict(zip(sweep.values, sweep.points, strict=True))
    for v, p in zip(serial.values, serial.points, strict=True):
        assert p["duration"] == pytest.approx(parallel[v]["duration"], rel=1e-9)


def test_tolerance_and_duration_sweeps_move_the_right_way():
    tol = run_sweep(BAND, "tolerance", [0.02, 0.05, 0.1], jobs=1)
    assert tol.all_success and tol.monotone()
    d = [p["duration"] for p in tol.points]
    assert d[0] > d[1] > d[2]  # tighter tolerance costs time
    dur = run_sweep(BAND, "max_duration", [0.5, 0.75, 1.0], jobs=1)
    assert dur.quantity == "worst_vibration" and dur.monotone()
    v = [p["worst_vibration"] for p in dur.points]
    assert v[0] > v[1] > v[2]


def test_monotone_check_can_fail():
    fake = SweepResult(
        parameter="insensitivity",
        values=[0.1, 0.2, 0.3],
        points=[{"success": True, "passed": True, "duration": d} for d in (1.0, 0.9, 1.2)],
    )
    assert not fake.monotone()
    fake.points[1]["duration"] = 1.0
    assert fake.monotone()


def test_sweep_command_writes_table_json_and_plot(tmp_path):
    problem = tmp_path / "band.yaml"
    problem.write_text("modes:\n  - frequency: {min: 0.8, max: 1.2}\n    tolerance: 0.05\n")
    out, png = tmp_path / "sweep.json", tmp_path / "sweep.png"
    args = ["sweep", str(problem), "--insensitivity", "0.2:0.4:2", "--json", str(out)]
    result = CliRunner().invoke(app, [*args, "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert "library ei" in result.stdout
    data = json.loads(out.read_text())
    assert data["monotone"] is True and data["parameter"] == "insensitivity"
    assert [p["value"] for p in data["points"]] == pytest.approx([0.2, 0.4])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_damping_range_sweep_costs_duration():
    result = run_sweep(BAND, "damping_range", [0.0, 0.1], jobs=1)
    assert result.all_success and result.monotone()
    undamped, damped = (p["duration"] for p in result.points)
    assert undamped == pytest.approx(1.0, rel=2e-3)  # the 0.8-1.2 Hz band at zeta = 0: EI-like
    assert damped > undamped  # covering zeta in [0, 0.1] as well takes longer
