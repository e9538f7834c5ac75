"""Problem specs: validation errors that name the field, YAML files with lines, spectra, schema."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shapedesign as sd
from shapedesign.spec import (
    Mode,
    ProblemError,
    Resolution,
    ShaperSpec,
    load_problem,
    parse_problem,
    problem_schema,
)

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
BAND = {"frequency": {"min": 0.8, "max": 1.2}, "tolerance": 0.05}


def with_mode(**mode):
    return {"modes": [{**BAND, **mode}]}


BAD_SPECS = [
    # (id, data, field named, words in the message)
    ("unknown key", with_mode(tolerence=0.05), "modes.0.tolerence", "unknown key"),
    ("unknown top key", {**with_mode(), "objectve": "min-duration"}, "objectve", "unknown key"),
    (
        "min > max",
        with_mode(frequency={"min": 1.2, "max": 0.8}),
        "modes.0.frequency",
        "must not exceed",
    ),
    ("negative frequency", with_mode(frequency=-1.0), "modes.0.frequency", "greater than 0"),
    (
        "negative band",
        with_mode(frequency={"min": -0.1, "max": 1.0}),
        "modes.0.frequency",
        "> 0 Hz",
    ),
    ("zero frequency", with_mode(frequency=0.0), "modes.0.frequency", "greater than 0"),
    ("damping = 1", with_mode(damping_ratio=1.0), "modes.0.damping_ratio", "less than 1"),
    ("damping < 0", with_mode(damping_ratio=-0.1), "modes.0.damping_ratio", "0"),
    (
        "damping range >= 1",
        with_mode(damping_ratio={"min": 0.0, "max": 1.5}),
        "modes.0.damping_ratio",
        "[0, 1)",
    ),
    ("tolerance = 0", with_mode(tolerance=0.0), "modes.0.tolerance", "greater than 0"),
    ("tolerance < 0", with_mode(tolerance=-0.05), "modes.0.tolerance", "greater than 0"),
    ("missing frequency", {"modes": [{"tolerance": 0.05}]}, "modes.0.frequency", "missing"),
    ("no modes", {}, "modes", "at least one mode"),
    (
        "no requirement on a mode",
        {"modes": [{"frequency": 1.0}]},
        "modes.0",
        "tolerance or zero_vibration",
    ),
    (
        "derivatives without zero_vibration",
        with_mode(derivatives=1),
        "modes.0.derivatives",
        "zero_vibration",
    ),
    ("derivatives < 0", with_mode(zero_vibration=True, derivatives=-1), "modes.0.derivatives", ""),
    (
        "nominal outside band",
        with_mode(zero_vibration=True, nominal_frequency=2.0),
        "modes.0.nominal_frequency",
        "band",
    ),
    (
        "min-vibration without max_duration",
        {**with_mode(), "objective": "min-vibration"},
        "max_duration",
        "max_duration",
    ),
    (
        "weighted without spectrum",
        {**with_mode(), "objective": "min-weighted-vibration", "max_duration": 1.0},
        "spectrum",
        "spectrum",
    ),
    ("unknown objective", {**with_mode(), "objective": "fastest"}, "objective", "min-duration"),
    ("unknown multimode", {**with_mode(), "multimode": "mixed"}, "multimode", "concurrent"),
    ("amplitudes min > max", {**with_mode(), "amplitudes": {"min": 1, "max": 0}}, "amplitudes", ""),
    (
        "amplitudes max <= 0",
        {**with_mode(), "amplitudes": {"min": -1, "max": 0}},
        "amplitudes.max",
        "",
    ),
    (
        "partial sums exclude 1",
        {**with_mode(), "partial_sums": {"min": 0, "max": 0.5}},
        "partial_sums",
        "contain 1",
    ),
    ("sample_time <= 0", {**with_mode(), "sample_time": 0.0}, "sample_time", "greater than 0"),
    ("max_duration <= 0", {**with_mode(), "max_duration": -1.0}, "max_duration", "greater than 0"),
    (
        "verify_factor < 10",
        {**with_mode(), "resolution": {"verify_factor": 5}},
        "resolution.verify_factor",
        "10",
    ),
    (
        "spectrum lengths",
        {
            "objective": "min-weighted-vibration",
            "max_duration": 1.0,
            "spectrum": {"frequencies": [1.0, 2.0], "weights": [1.0]},
        },
        "spectrum",
        "equal lengths",
    ),
    (
        "spectrum zero weights",
        {
            "objective": "min-weighted-vibration",
            "max_duration": 1.0,
            "spectrum": {"frequencies": [1.0], "weights": [0.0]},
        },
        "spectrum",
        "zero",
    ),
    ("frequency not a number", with_mode(frequency="fast"), "modes.0.frequency", ""),
]


@pytest.mark.parametrize(
    ("data", "field", "words"), [c[1:] for c in BAD_SPECS], ids=[c[0] for c in BAD_SPECS]
)
def test_bad_specs_name_the_field(data, field, words):
    with pytest.raises(ProblemError) as info:
        parse_problem(data)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.field == field
    assert f": {field}: " in str(err)
    assert words in str(err)


def test_not_a_mapping():
    with pytest.raises(ProblemError, match="mapping"):
        parse_problem(["modes"])


# -- YAML files -----------------------------------------------------------------------------------
YAML_CASES = [
    # (text, line, field)
    ("modes:\n  - frequency: 1.0\n    tolerance: -0.05\n", 3, "modes.0.tolerance"),
    (
        "name: crane\nmodes:\n  - frequency: {min: 0.8, max: 1.2}\n    tolerance: 0.05\n"
        "  - frequency: {min: 2.0, max: 1.0}\n    tolerance: 0.05\n",
        5,
        "modes.1.frequency",
    ),
    ("modes:\n  - frequency: 1.0\n    tolerance: 0.05\n    damping: 0.1\n", 4, "modes.0.damping"),
    ("modes:\n  - frequency: 1.0\n    damping_ratio: 1.0\n    tolerance: 0.05\n", 3, None),
    ("modes:\n  - tolerance: 0.05\n", 2, "modes.0.frequency"),
    (
        "modes:\n  - frequency: 1.0\n    tolerance: 0.05\n    derivatives: 2\n",
        4,
        "modes.0.derivatives",
    ),
    (
        "modes:\n  - frequency: 1.0\n    tolerance: 0.05\nobjective: min-weighted-vibration\n"
        "max_duration: 1.0\n",
        1,
        "spectrum",
    ),
    ("modes:\n  - frequency: 1.0\n    tolerance: 0.05\nobjective: min-vibration\n", None, None),
]


@pytest.mark.parametrize(("text", "line", "field"), YAML_CASES)
def test_yaml_errors_name_file_line_and_field(tmp_path, text, line, field):
    path = tmp_path / "problem.yaml"
    path.write_text(text)
    with pytest.raises(ProblemError) as info:
        load_problem(path)
    err = info.value
    assert err.path == str(path)
    assert str(err).startswith(str(path))
    if line is not None:
        assert err.line == line
        assert f"{path}:{line}: " in str(err)
    if field is not None:
        assert err.field == field and f": {field}: " in str(err)


def test_damping_error_points_at_its_line(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("modes:\n  - frequency: 1.0\n    damping_ratio: 1.0\n    tolerance: 0.05\n")
    with pytest.raises(ProblemError, match=r"p\.yaml:3: modes\.0\.damping_ratio"):
        load_problem(path)


def test_malformed_yaml(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("modes:\n  - frequency: 1.0\n    tolerance: [0.05\n")
    with pytest.raises(ProblemError, match="malformed YAML") as info:
        load_problem(path)
    assert info.value.line is not None and info.value.line >= 3
    assert str(path) in str(info.value)


def test_missing_and_empty_files(tmp_path):
    with pytest.raises(ProblemError, match="cannot read problem file") as info:
        load_problem(tmp_path / "nowhere.yaml")
    assert "nowhere.yaml" in str(info.value)
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing here\n")
    with pytest.raises(ProblemError, match="empty"):
        load_problem(empty)
    listing = tmp_path / "list.yaml"
    listing.write_text("- frequency: 1.0\n")
    with pytest.raises(ProblemError, match="mapping"):
        load_problem(listing)


# -- spectrum CSV ---------------------------------------------------------------------------------
SPECTRUM_YAML = (
    "objective: min-weighted-vibration\nmax_duration: 0.05\n"
    "spectrum:\n  file: {file}\n  column: {column}\n"
)


def write_problem(tmp_path, file="spectrum.csv", column="psd_x"):
    path = tmp_path / "weighted.yaml"
    path.write_text(SPECTRUM_YAML.format(file=file, column=column))
    return path


def test_spectrum_csv_is_read_relative_to_the_problem(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "s.csv").write_text(
        "# measured\nfreq,psd_x,psd_y\n10.0,1.5,0.1\n20.0,3.0,0.2\n"
    )
    spec = load_problem(write_problem(tmp_path, file="data/s.csv"))
    assert spec.spectrum.frequencies == [10.0, 20.0]
    assert spec.spectrum.weights == [1.5, 3.0]
    assert spec.spectrum.file is None
    assert spec.lowest_frequency == 10.0 and spec.highest_frequency == 20.0


@pytest.mark.parametrize(
    ("content", "column", "words"),
    [
        ("freq,psd_x\n", "psd_x", "no data rows"),
        ("", "psd_x", "no data rows"),
        ("freq,psd_x\n10,one\n", "psd_x", "row 2"),
        ("freq,psd_x\n10,1\n20\n", "psd_x", "row 3"),
        ("freq,psd_x\n-10,1\n", "psd_x", "greater than 0"),
        ("freq,psd_x\n10,0\n20,0\n", "psd_x", "zero"),
    ],
    ids=["header only", "empty", "not a number", "short row", "bad freq", "zeros"],
)
def test_bad_spectrum_csv(tmp_path, content, column, words):
    (tmp_path / "spectrum.csv").write_text(content)
    path = write_problem(tmp_path, column=column)
    with pytest.raises(ProblemError) as info:
        load_problem(path)
    err = info.value
    assert err.field == "spectrum.file" and words in str(err)
    assert f"{path}:4: spectrum.file" in str(err)


def test_unreadable_spectrum_csv(tmp_path):
    path = write_problem(tmp_path, file="missing.csv")
    with pytest.raises(ProblemError, match="cannot read spectrum file"):
        load_problem(path)
    (tmp_path / "folder.csv").mkdir()
    with pytest.raises(ProblemError, match="cannot read spectrum file"):
        load_problem(write_problem(tmp_path, file="folder.csv"))


# -- good specs -----------------------------------------------------------------------------------
GOOD_SPECS = [
    with_mode(),
    {
        "name": "two modes",
        "modes": [
            {**BAND, "damping_ratio": {"min": 0.0, "max": 0.05}},
            {"frequency": 2.0, "damping_ratio": 0.02, "zero_vibration": True, "derivatives": 1},
        ],
        "amplitudes": {"min": -1.0, "max": 1.0},
        "partial_sums": {"min": 0.0, "max": 1.0},
        "sample_time": 0.001,
        "multimode": "convolved",
        "resolution": {"time_step": 0.005, "frequency_points": 30, "verify_factor": 10},
        "solver": {"backend": "cvxpy", "polish": False},
    },
    {
        "modes": [{"frequency": {"min": 0.5, "max": 1.5}}],
        "objective": "min-vibration",
        "max_duration": 1.5,
    },
    {
        "objective": "min-weighted-vibration",
        "max_duration": 0.1,
        "spectrum": {"frequencies": [40.0, 45.0, 50.0], "weights": [1.0, 4.0, 1.0]},
    },
]


@pytest.mark.parametrize("data", GOOD_SPECS)
def test_good_specs_round_trip(data):
    spec = parse_problem(data)
    again = ShaperSpec.model_validate(spec.model_dump())
    assert again == spec
    assert ShaperSpec.model_validate_json(spec.model_dump_json()) == spec


def test_defaults_and_derived_values():
    spec = parse_problem(
        {
            "modes": [
                {**BAND, "damping_ratio": {"min": 0.0, "max": 0.1}},
                {"frequency": 3.0, "zero_vibration": True},
            ]
        }
    )
    assert (spec.amplitudes.min, spec.amplitudes.max) == (0.0, 1.0)
    assert spec.partial_sums is None and spec.sample_time is None and spec.max_duration is None
    assert (spec.multimode, spec.objective, spec.resolution.verify_factor) == (
        "concurrent",
        "min-duration",
        20,
    )
    band, zv = spec.modes
    assert band.frequency_range == (0.8, 1.2) and band.damping_range == (0.0, 0.1)
    assert band.nominal == pytest.approx((1.0, 0.05))
    assert zv.nominal == (3.0, 0.0) and zv.frequency_range == (3.0, 3.0)
    assert [m.has_band for m in spec.modes] == [True, False]
    assert spec.band_modes == [band]
    assert (spec.lowest_frequency, spec.highest_frequency) == (0.8, 3.0)
    assert not spec.allows_negative
    # Default design grid: ceil(100 * 0.4 / 1.2) + 8 = 42 frequencies, 11 damping ratios.
    assert band.grid_counts() == (42, 11)
    assert zv.grid_counts() == (1, 1)
    assert band.grid_counts(Resolution(frequency_points=7, damping_points=2)) == (7, 2)


def test_problem_library_files_validate_and_round_trip():
    files = sorted(PROBLEMS.glob("*.yaml"))
    assert files, "problems/ holds the example problem files"
    for path in files:
        spec = load_problem(path)
        assert ShaperSpec.model_validate(spec.model_dump()) == spec, path.name


def test_top_level_names():
    assert sd.ShaperSpec is ShaperSpec and sd.load_problem is load_problem


def test_json_schema_mentions_the_fields():
    schema = problem_schema()
    json.dumps(schema)
    props = schema["properties"]
    for key in (
        "modes",
        "amplitudes",
        "partial_sums",
        "sample_time",
        "multimode",
        "objective",
        "max_duration",
        "spectrum",
        "resolution",
    ):
        assert key in props, key
    mode = schema["$defs"]["Mode"]
    assert {"frequency", "damping_ratio", "tolerance", "zero_vibration", "derivatives"} <= set(
        mode["properties"]
    )
    assert mode["required"] == ["frequency"]
    assert mode["additionalProperties"] is False
    text = json.dumps(schema)
    assert "min-weighted-vibration" in text and "Hz" in text


# -- properties -----------------------------------------------------------------------------------
positive = st.floats(0.01, 500.0, allow_nan=False)
ratio = st.floats(0.0, 0.95, allow_nan=False)


@st.composite
def frequencies(draw):
    lo = draw(positive)
    if draw(st.booleans()):
        return lo
    return {"min": lo, "max": lo * draw(st.floats(1.0, 3.0))}


@st.composite
def dampings(draw):
    lo = draw(ratio)
    if draw(st.booleans()):
        return lo
    return {"min": lo, "max": draw(st.floats(lo, 0.99))}


@st.composite
def modes(draw):
    mode = {"frequency": draw(frequencies()), "damping_ratio": draw(dampings())}
    kind = draw(st.sampled_from(["band", "zv", "both"]))
    if kind in ("band", "both"):
        mode["tolerance"] = draw(st.floats(1e-4, 0.5))
    if kind in ("zv", "both"):
        mode["zero_vibration"] = True
        mode["derivatives"] = draw(st.integers(0, 4))
    return mode


@settings(max_examples=60, deadline=None)
@given(
    mode_list=st.lists(modes(), min_size=1, max_size=3),
    amp_min=st.floats(-2.0, 0.0),
    sample_time=st.none() | st.floats(1e-4, 0.01),
    factor=st.integers(10, 40),
)
def test_random_valid_specs_validate(mode_list, amp_min, sample_time, factor):
    data = {
        "modes": mode_list,
        "amplitudes": {"min": amp_min, "max": 1.0},
        "resolution": {"verify_factor": factor},
    }
    if sample_time is not None:
        data["sample_time"] = sample_time
    spec = parse_problem(data)
    assert ShaperSpec.model_validate(spec.model_dump()) == spec
    for mode in spec.modes:
        n_f, n_z = mode.grid_counts(spec.resolution)
        (f_lo, f_hi), (z_lo, z_hi) = mode.frequency_range, mode.damping_range
        assert n_f >= 1 and n_z >= 1
        assert (n_f == 1) == (f_hi == f_lo) and (n_z == 1) == (z_hi == z_lo)
        if f_hi > f_lo:
            assert 12 <= n_f <= 200
        f0, z0 = mode.nominal
        assert f_lo <= f0 <= f_hi and z_lo <= z0 <= z_hi


@settings(max_examples=40, deadline=None)
@given(frequency=frequencies(), tolerance=st.floats(-1.0, 0.0) | st.floats(1.0, 5.0))
def test_out_of_range_tolerances_are_rejected(frequency, tolerance):
    with pytest.raises(ProblemError, match="modes.0.tolerance"):
        parse_problem({"modes": [{"frequency": frequency, "tolerance": tolerance}]})


def test_mode_model_directly():
    mode = Mode(frequency=2.0, zero_vibration=True, derivatives=2)
    assert mode.nominal == (2.0, 0.0) and not mode.has_band
    with pytest.raises(ValueError, match="derivatives"):
        Mode(frequency=2.0, derivatives=2)
