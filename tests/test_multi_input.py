"""Multi-input shaping (Pao 1999): joint designs against single-input optima, cancellation,
independent designs and the simulated modal model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import shapedesign as sd
from shapedesign import library
from shapedesign.design.multi_input import independent_specs
from shapedesign.shaper import Shaper
from shapedesign.spec import ProblemError, parse_problem
from shapedesign.verify.multi import (
    SIMULATION_LIMIT,
    input_vibration,
    simulated_vibration,
    verify_inputs,
)

IDENTITY = Shaper([1.0], [0.0])


def _spec(*modes, **extra):
    return sd.ShaperSpec(inputs=len(modes[0]["participation"]), modes=list(modes), **extra)


def _simulation_checks(result):
    checks = [c for c in result.verification.checks if c.name.endswith(".simulation")]
    assert len(checks) == len(result.verification.spec.modes)
    for c in checks:
        assert c.passed and c.value <= SIMULATION_LIMIT, c
    return checks


# -- a mode only one input excites: that input gets the single-input optimum ------------------
def test_zvd_mode_of_one_input_gives_it_zvd_and_leaves_the_other_unshaped():
    spec = _spec(
        {
            "frequency": 1.0,
            "damping_ratio": 0.1,
            "zero_vibration": True,
            "derivatives": 1,
            "participation": [0.0, 2.5],
        }
    )
    result = sd.design(spec)
    assert result.success, result.message
    first, second = result.shapers
    assert first.isclose(IDENTITY)
    zvd = library.zvd(1.0, 0.1)  # closed form (closed_forms.md)
    np.testing.assert_allclose(second.amplitudes, zvd.amplitudes, atol=1e-6)
    np.testing.assert_allclose(second.times, zvd.times, atol=1e-6)
    assert result.shaper is first and result.duration == pytest.approx(zvd.duration, abs=1e-6)
    _simulation_checks(result)


def test_band_mode_of_one_input_matches_the_single_input_design():
    mode = {"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}
    single = sd.design(sd.ShaperSpec(modes=[mode]))
    joint = sd.design(_spec({**mode, "participation": [1.0, 0.0]}))
    assert single.success and joint.success, joint.message
    assert joint.shapers[0].isclose(single.shaper, atol=1e-5)
    assert joint.shapers[1].isclose(IDENTITY)
    assert joint.duration == pytest.approx(single.duration, rel=1e-6)


def test_signed_bounds_give_the_excited_input_the_sna_shaper():
    # Specified negative amplitude P = 0.5 (Singhose, Singer & Seering 1997; closed_forms.md):
    # A = [a, -P, a], a = (1 + P) / 2, t2 = acos(P / (1 + P)) / omega, t3 = 2 t2.
    spec = _spec(
        {"frequency": 2.0, "zero_vibration": True, "participation": [1.0, 0.0]},
        amplitudes={"min": -0.5, "max": 1.0},
    )
    result = sd.design(spec)
    assert result.success, result.message
    t2 = np.arccos(0.5 / 1.5) / (2 * np.pi * 2.0)
    np.testing.assert_allclose(result.shapers[0].amplitudes, [0.75, -0.5, 0.75], atol=1e-6)
    np.testing.assert_allclose(result.shapers[0].times, [0.0, t2, 2 * t2], atol=1e-6)
    assert result.shapers[1].isclose(IDENTITY)
    # With a second mode both inputs excite, every impulse still keeps the bounds.
    both = sd.design(
        _spec(
            {"frequency": 2.0, "zero_vibration": True, "participation": [1.0, 0.4]},
            {"frequency": 5.0, "zero_vibration": True, "participation": [0.3, -1.0]},
            amplitudes={"min": -0.5, "max": 1.0},
        )
    )
    assert both.success, both.message
    for s in both.shapers:
        assert s.amplitudes.min() >= -0.5 - 1e-9 and s.amplitudes.max() <= 1.0 + 1e-9
    _simulation_checks(both)


def test_other_input_is_not_constrained_by_a_mode_it_does_not_excite():
    # Any shaper at all on input 1 leaves mode 0's vibration unchanged.
    spec = _spec({"frequency": 2.0, "zero_vibration": True, "participation": [1.0, 0.0]})
    zv = library.zv(2.0)
    for other in (IDENTITY, library.ei(0.3), Shaper([0.2, 0.8], [0.0, 7.0])):
        v = input_vibration([zv, other], spec.input_weights(0), 2.0, 0.0)
        assert float(v) < 1e-12
        assert verify_inputs([zv, other], spec).check("mode[0].zero_vibration").passed


# -- equal and opposite participation, moved together: nothing to shape ------------------------
def test_opposite_participation_moved_together_needs_no_shaping():
    racking = {
        "frequency": {"min": 11.0, "max": 13.0},
        "damping_ratio": {"min": 0, "max": 0.05},
        "tolerance": 0.01,
        "participation": [-0.5, 0.5],
    }
    result = sd.design(_spec(racking))
    assert result.success, result.message
    assert all(s.isclose(IDENTITY) for s in result.shapers)
    assert result.duration == 0.0 and "unshaped" in result.message
    assert result.verification.worst_vibration < 1e-12
    _simulation_checks(result)
    # Moved in opposite senses the same mode is excited fully and needs shaping.
    twisted = sd.design(_spec(racking, directions=[-1.0, 1.0]))
    assert twisted.success and twisted.duration > 0.05


def test_opposite_participation_with_a_common_mode_shapes_the_common_mode_only():
    common = {
        "frequency": 5.0,
        "damping_ratio": 0.02,
        "zero_vibration": True,
        "participation": [0.5, 0.5],
    }
    racking = {"frequency": 12.0, "zero_vibration": True, "participation": [-0.5, 0.5]}
    result = sd.design(_spec(common, racking))
    assert result.success, result.message
    zv = library.zv(5.0, 0.02)
    for s in result.shapers:  # both inputs: ZV of the common mode, the racking mode cancels
        np.testing.assert_allclose(s.amplitudes, zv.amplitudes, atol=1e-6)
        np.testing.assert_allclose(s.times, zv.times, atol=1e-6)


# -- joint against independent designs --------------------------------------------------------
def _independent_duration(spec):
    durations = []
    for sub in independent_specs(spec):
        if sub is not None:
            got = sd.design(sub)
            assert got.success, got.message
            durations.append(got.duration)
    return max(durations, default=0.0)


def test_gantry_joint_design_is_strictly_shorter_than_independent_shapers():
    """The documented example (problems/dual_drive_gantry.yaml, notebook 10)."""
    spec = sd.load_problem("problems/dual_drive_gantry.yaml")
    joint = sd.design(spec)
    assert joint.success, joint.message
    independent = _independent_duration(spec)
    assert joint.duration < 0.85 * independent  # 0.176 s against 0.214 s
    # The independent shapers meet the joint spec too: joint design can only be shorter.
    shapers = [sd.design(sub).shaper for sub in independent_specs(spec)]
    assert verify_inputs(shapers, spec).passed
    _simulation_checks(joint)
    # The impulses the two drives share are at one time exactly (the commands stay in step).
    np.testing.assert_array_equal(joint.shapers[0].times, joint.shapers[1].times)


@settings(max_examples=6)
@given(
    b=st.lists(st.floats(-2.0, 2.0).filter(lambda x: abs(x) > 0.05), min_size=2, max_size=2),
    f=st.floats(1.0, 3.0),
    derivatives=st.integers(0, 1),
)
def test_joint_is_never_longer_than_independent(b, f, derivatives):
    spec = _spec(
        {
            "frequency": f,
            "zero_vibration": True,
            "derivatives": derivatives,
            "participation": b,
        },
        {
            "frequency": 1.6 * f,
            "damping_ratio": 0.05,
            "zero_vibration": True,
            "participation": [1.0, -1.0],
        },
    )
    joint = sd.design(spec)
    assert joint.success, joint.message
    assert joint.duration <= _independent_duration(spec) * (1 + 1e-6) + 1e-9


# -- the formula against simulations of the state-space model ---------------------------------
def _simulate_mimo(shapers, modes, participation, directions, t_end):
    """Integrate the two-mode, two-input modal model with scipy between the impulse times."""
    omegas = [2 * np.pi * f for f, _ in modes]
    n = len(modes)
    a = np.zeros((2 * n, 2 * n))
    b = np.zeros((2 * n, len(shapers)))
    for i, (w, (_, z)) in enumerate(zip(omegas, modes, strict=True)):
        a[2 * i, 2 * i + 1] = 1.0
        a[2 * i + 1, 2 * i : 2 * i + 2] = [-w * w, -2 * z * w]
        b[2 * i + 1] = w * w * np.asarray(participation[i])
    events = np.unique(np.concatenate([s.times for s in shapers] + [[t_end]]))
    x = np.zeros(2 * n)
    for lo, hi in zip(events[:-1], events[1:], strict=True):
        u = np.array(
            [
                d * s.amplitudes[s.times <= lo].sum()
                for s, d in zip(shapers, directions, strict=True)
            ]
        )
        sol = solve_ivp(
            lambda _, y, u=u: a @ y + b @ u, (lo, hi), x, rtol=1e-12, atol=1e-14, method="DOP853"
        )
        x = sol.y[:, -1]
    out = []
    for i, (w, (_, z)) in enumerate(zip(omegas, modes, strict=True)):
        e = x[2 * i] - np.dot(participation[i], directions)
        wd = w * np.sqrt(1 - z * z)
        amp = np.hypot(e, (x[2 * i + 1] + z * w * e) / wd)
        out.append(
            amp * np.sqrt(1 - z * z) / np.abs(np.multiply(participation[i], directions)).sum()
        )
    return np.array(out)


@pytest.mark.parametrize("directions", [[1.0, 1.0], [1.0, -0.5]])
def test_formula_matches_an_ode_simulation_of_the_modal_model(directions):
    spec = sd.load_problem("problems/dual_drive_gantry.yaml").model_copy(
        update={"directions": directions}
    )
    shapers = [library.ei(5.0, 0.02), Shaper([0.3, 0.7], [0.0, 0.061])]
    modes = [(5.1, 0.02), (12.3, 0.04)]
    participation = [m.participation for m in spec.modes]
    end = max(s.duration for s in shapers)
    simulated = _simulate_mimo(shapers, modes, participation, directions, end)
    for i, (f, z) in enumerate(modes):
        formula = float(input_vibration(shapers, spec.input_weights(i), f, z))
        assert simulated[i] == pytest.approx(formula, abs=1e-6)
        assert simulated_vibration(shapers, spec, i, f, z) == pytest.approx(formula, abs=1e-12)


def test_gantry_design_simulated_on_the_physical_plant():
    from shapedesign.plants import DualDriveGantry, simulate

    plant = DualDriveGantry()
    spec = sd.load_problem("problems/dual_drive_gantry.yaml")
    assert [m.participation for m in spec.modes] == plant.participation
    shapers = sd.design(spec).shapers
    events = np.unique(np.concatenate([s.times for s in shapers]))
    t = np.r_[events, events[-1] + 0.01]
    u = np.array([[s.amplitudes[s.times <= tk].sum() for s in shapers] for tk in t])
    run = simulate(plant, u, t)
    at_end = run.vibration[events.size - 1]  # the sample at the last impulse
    for i, (f, z) in enumerate(plant.modes):
        formula = float(input_vibration(shapers, spec.input_weights(i), f, z))
        assert at_end[i] * np.sqrt(1 - z * z) == pytest.approx(formula, abs=1e-6)


# -- other objectives, sample grids, results and files ----------------------------------------
def test_sample_grid_design_is_aligned_and_verified():
    spec = _spec(
        {
            "frequency": {"min": 9.0, "max": 11.0},
            "damping_ratio": 0.05,
            "tolerance": 0.05,
            "participation": [1.0, 0.4],
        },
        sample_time=0.002,
    )
    result = sd.design(spec)
    assert result.success, result.message
    assert all(s.is_aligned(0.002) for s in result.shapers)
    assert "sample grid" in result.message
    _simulation_checks(result)


def test_min_vibration_at_a_fixed_duration():
    spec = _spec(
        {"frequency": {"min": 4.0, "max": 6.0}, "participation": [1.0, 1.0]},
        {"frequency": 12.0, "zero_vibration": True, "participation": [-0.5, 0.5]},
        objective="min-vibration",
        max_duration=0.12,
    )
    result = sd.design(spec)
    assert result.success, result.message
    assert result.duration <= 0.12 * (1 + 1e-6)
    # Better than ZV on both inputs, which fits in the duration.
    zv = library.zv(5.0)
    f = np.linspace(4.0, 6.0, 401)
    assert result.objective_value < float(np.max(input_vibration([zv, zv], [0.5, 0.5], f)))


def test_result_json_and_verify_round_trip():
    spec = _spec({"frequency": 2.0, "zero_vibration": True, "participation": [1.0, 0.0]})
    result = sd.design(spec)
    data = result.to_dict()
    assert len(data["shapers"]) == 2 and data["shaper"] == data["shapers"][0]
    assert sd.verify(data, spec).passed  # the result mapping, through sd.verify
    assert sd.verify(list(result.shapers), spec).passed
    with pytest.raises(ValueError, match="one shaper per input"):
        sd.verify(result.shaper, spec)
    single = sd.design(sd.ShaperSpec(modes=[{"frequency": 2.0, "zero_vibration": True}]))
    assert single.shapers == (single.shaper,)


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        (
            {"modes": [{"frequency": 1, "zero_vibration": True}]},
            "modes.0.participation",
            "needs participation",
        ),
        (
            {"modes": [{"frequency": 1, "zero_vibration": True, "participation": [1]}]},
            "modes.0.participation",
            "must list 2",
        ),
        (
            {
                "directions": [1],
                "modes": [{"frequency": 1, "zero_vibration": True, "participation": [1, 1]}],
            },
            "directions",
            "must list 2",
        ),
        (
            {
                "directions": [1, 0],
                "modes": [{"frequency": 1, "zero_vibration": True, "participation": [0, 1]}],
            },
            "modes.0.participation",
            "excited by no input",
        ),
        (
            {
                "directions": [0, 0],
                "modes": [{"frequency": 1, "zero_vibration": True, "participation": [1, 1]}],
            },
            "directions",
            "not all be zero",
        ),
        (
            {
                "max_impulses": 4,
                "modes": [{"frequency": 1, "zero_vibration": True, "participation": [1, 1]}],
            },
            "max_impulses",
            "single-input only",
        ),
        (
            {
                "multimode": "convolved",
                "modes": [{"frequency": 1, "zero_vibration": True, "participation": [1, 1]}],
            },
            "multimode",
            "single-input",
        ),
    ],
)
def test_bad_multi_input_specs_name_the_field(data, field, words):
    with pytest.raises(ProblemError) as info:
        parse_problem({"inputs": 2, **data}, path="p.yaml")
    assert info.value.field == field
    assert words in str(info.value) and "p.yaml" in str(info.value)


# -- participation from a state-space model (the residues of modes_from) ----------------------
def _gantry_ss():
    from shapedesign.plants import DualDriveGantry

    plant = DualDriveGantry()
    return plant, {"A": plant.A.tolist(), "B": plant.B.tolist(), "C": plant.C.tolist()}


def test_participation_from_the_plant_model_of_a_problem():
    plant, ss = _gantry_ss()
    spec = parse_problem(
        {"inputs": 2, "plant": {"ss": ss, "uncertainty": 0.1, "tolerance": 0.05}}, path="g.yaml"
    )
    (b_t, b_r) = [np.asarray(m.participation) for m in spec.modes]
    # Translation: both drives alike; racking: opposite senses (the plant's [1/2, 1/2] and
    # [-1/2, 1/2], up to a common sign, times the step oscillation 1 / sqrt(1 - zeta^2)).
    scale = 0.5 / np.sqrt(1 - 0.02**2)
    np.testing.assert_allclose(b_t, [scale, scale], rtol=1e-9)
    np.testing.assert_allclose(np.abs(b_r), [scale, scale], rtol=1e-9)
    assert b_r[0] * b_r[1] < 0
    result = sd.design(spec)
    assert result.success, result.message
    assert result.verification.check("mode[1].vibration").value < 1e-9  # racking cancels
    with pytest.raises(ProblemError, match="2 input"):
        parse_problem({"inputs": 3, "plant": {"ss": ss}}, path="g.yaml")


def test_input_modes_refuses_modes_the_inputs_excite_out_of_phase():
    from shapedesign.plants.participation import input_modes

    plant, _ = _gantry_ss()
    modes = input_modes(plant)
    assert [len(m.participation) for m in modes] == [2, 2]
    # Two masses on springs to ground and to each other, a damper on the first only: the modes
    # are complex (non-proportional damping), so no real gains describe them.
    import scipy.signal

    k, c = 400.0, 3.0
    a = [[0, 0, 1, 0], [0, 0, 0, 1], [-2 * k, k, -c, 0], [k, -2 * k, 0, 0]]
    system = scipy.signal.lti(a, [[0, 0], [0, 0], [1, 0], [0, 1]], [[1, 0, 0, 0]], [[0, 0]])
    with pytest.raises(ValueError, match="different phases"):
        input_modes(system)


def test_readme_multi_input_example_runs(monkeypatch):
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    (example,) = [
        b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "dual_drive_gantry" in b
    ]
    monkeypatch.chdir(root)
    names: dict = {"sd": sd}
    exec(compile(example, "README.md", "exec"), names)  # noqa: S102
    assert names["result"].success and len(names["result"].shapers) == 2
