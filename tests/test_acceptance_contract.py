"""Acceptance checks of design.md §3 (the public contract) and issue 2 (the foundation).

The §3 names are used exactly as written there; numbers are compared against the reference
tables in shared/reference/closed_forms.md (the damped curve fits are evaluated here from the
printed coefficients) or recomputed on dense grids with ``residual_vibration``.
"""

from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest

import shapedesign as sd

ROOT = Path(__file__).resolve().parent.parent

# The YAML example of design.md §3, verbatim.
SECTION_3_YAML = """\
name: crane-si                 # free text
modes:                         # one entry per vibration mode
  - frequency: {min: 0.45, max: 0.55}   # Hz; a number means one nominal frequency
    damping_ratio: {min: 0.0, max: 0.05} # a number or a range
    tolerance: 0.05                      # Vtol over the whole frequency x damping box
  - frequency: 2.0
    damping_ratio: 0.02
    zero_vibration: true                 # exact zero at the nominal mode...
    derivatives: 1                       # ...and n zero derivatives (1 = ZVD)
amplitudes: {min: 0.0, max: 1.0}         # min < 0 allows negative impulses
partial_sums: {min: 0.0, max: 1.0}       # optional actuator-range limit
sample_time: 0.001                       # optional: impulses on the controller grid
multimode: concurrent                    # or convolved
objective: min-duration                  # or min-vibration (needs max_duration),
                                         # or min-weighted-vibration (needs spectrum)
"""


# -- §3 Python names ----------------------------------------------------------------------
def test_shaper_value_type_as_in_section_3():
    s = sd.Shaper(amplitudes=[0.25, 0.5, 0.25], times=[0.0, 0.5, 1.0])
    assert isinstance(s.amplitudes, np.ndarray) and isinstance(s.times, np.ndarray)
    assert isinstance(s.duration, float) and s.duration == 1.0
    other = sd.library.zv(3.0)
    product = s.convolve(other)
    assert product == s * other
    # Impulse times are all sums t_i + t_j, amplitudes the products (6 distinct pairs here).
    assert product.n_impulses == 6 and product.duration == pytest.approx(1.0 + 1 / 6)
    f = np.array([0.7, 1.3, 2.9])
    np.testing.assert_allclose(
        sd.residual_vibration(product, f),
        sd.residual_vibration(s, f) * sd.residual_vibration(other, f),
        atol=1e-14,
    )
    with pytest.raises(AttributeError):
        s.times = np.zeros(3)  # frozen


def test_residual_vibration_broadcasts_over_frequency_and_damping():
    s = sd.library.zvd(1.0)  # undamped ZVD: V(r) = cos^2(pi r / 2) (closed_forms.md)
    f = np.linspace(0.5, 1.5, 11)
    zeta = np.array([0.0, 0.05, 0.1])
    v = sd.residual_vibration(s, f[:, None], zeta[None, :])
    assert v.shape == (11, 3)
    np.testing.assert_allclose(v[:, 0], np.cos(np.pi * f / 2) ** 2, atol=1e-12)
    for j, z in enumerate(zeta):  # each column is the scalar call
        np.testing.assert_allclose(
            v[:, j], [sd.residual_vibration(s, fi, damping_ratio=z) for fi in f], rtol=1e-13
        )
    assert isinstance(sd.residual_vibration(s, 1.0, damping_ratio=0.0), float)


def test_insensitivity_and_library_names_of_section_3():
    lib = sd.library
    assert sd.insensitivity(lib.zvd(1.0), 1.0, damping_ratio=0.0, tolerance=0.05) == (
        pytest.approx(0.28713, abs=1e-4)
    )
    assert sd.insensitivity(lib.ei(1.0, tolerance=0.05), 1.0) == pytest.approx(0.399451, abs=1e-4)
    durations = {  # in undamped periods at 1 Hz
        "zv": lib.zv(1.0, damping_ratio=0.0),
        "zvd": lib.zvd(1.0),
        "zvdd": lib.zvdd(1.0),
        "zvdn": lib.zvdn(3, 1.0),
        "mzv": lib.mzv(1.0),
        "ei": lib.ei(1.0, tolerance=0.05),
        "ei2": lib.ei2(1.0),
        "ei3": lib.ei3(1.0),
        "um_zv": lib.um_zv(1.0),
        "um_zvd": lib.um_zvd(1.0),
        "sna": lib.sna(1.0, negative=1.0),
    }
    expected = {"zv": 0.5, "zvd": 1.0, "zvdd": 1.5, "zvdn": 2.0, "mzv": 0.75, "ei": 1.0}
    expected |= {"ei2": 1.5, "ei3": 2.0, "um_zv": 1 / 3, "um_zvd": 0.73228, "sna": 1 / 3}
    for name, shaper in durations.items():
        assert shaper.duration == pytest.approx(expected[name], abs=1e-5), name


def test_section_3_yaml_example_loads_field_by_field(tmp_path):
    path = tmp_path / "crane-si.yaml"
    path.write_text(SECTION_3_YAML)
    spec = sd.load_problem(path)
    assert isinstance(spec, sd.ShaperSpec) and spec.name == "crane-si"
    box, zv = spec.modes
    assert box.frequency_range == (0.45, 0.55) and box.damping_range == (0.0, 0.05)
    assert box.tolerance == 0.05 and not box.zero_vibration
    assert zv.nominal == (2.0, 0.02) and zv.zero_vibration and zv.derivatives == 1
    assert (spec.amplitudes.min, spec.amplitudes.max) == (0.0, 1.0)
    assert (spec.partial_sums.min, spec.partial_sums.max) == (0.0, 1.0)
    assert spec.sample_time == 0.001
    assert spec.multimode == "concurrent" and spec.objective == "min-duration"


def test_section_3_example_designs_and_verifies(tmp_path):
    """The §3 problem without its sample grid (on the 1 ms grid it takes minutes to solve)."""
    path = tmp_path / "crane-si.yaml"
    path.write_text(re.sub(r"sample_time:.*\n", "", SECTION_3_YAML))
    spec = sd.load_problem(path)
    result = sd.design(spec)
    assert result.success is True and result.status == "optimal"
    assert result.solve_time > 0 and result.verification.passed
    s = result.shaper
    # Independent checks of the returned shaper, on a grid of our own.
    f = np.linspace(0.45, 0.55, 801)[:, None]
    zeta = np.linspace(0.0, 0.05, 51)[None, :]
    worst = float(np.max(sd.residual_vibration(s, f, zeta)))
    assert worst <= 0.05 * (1 + 1e-4)
    assert result.verification.worst_vibration == pytest.approx(worst, abs=2e-4)
    assert float(sd.residual_vibration(s, 2.0, 0.02)) < 1e-6  # the exact zero...
    assert abs(sd.vibration_derivative(s, 2.0, 0.02)) < 1e-4  # ...and its derivative
    assert np.all(s.amplitudes >= -1e-9) and np.all(s.amplitudes <= 1 + 1e-9)
    assert s.dc_gain == pytest.approx(1.0, abs=1e-9)
    # The convolution of two library answers also holds the spec, but is longer (2.5 s).
    convolved = sd.library.ei(0.5, 0.025) * sd.library.zvd(2.0, 0.02)
    assert sd.verify(convolved, spec).passed
    assert s.duration < 0.9 * convolved.duration
    # sd.verify: the same verdict, with named checks.
    report = sd.verify(s, spec)
    assert report.passed and report.worst_vibration == pytest.approx(worst, abs=2e-4)
    names = {c.name for c in report.checks}
    assert {"mode[0].vibration", "mode[1].zero_vibration", "mode[1].derivative_1"} <= names
    assert not sd.verify(sd.library.zv(0.5) * sd.library.zvd(2.0, 0.02), spec).passed


# -- issue 2: library shapers at zeta = 0.1 that the reference gives as curve fits -----------
def _cubic(c, z):
    return c[0] + c[1] * z + c[2] * z**2 + c[3] * z**3


# closed_forms.md, damped cubic fits (t_i and A_i in units of the undamped period).
EI2_FIT = {
    "t": [
        [0.49890, 0.16270, -0.54262, 6.16180],
        [0.99748, 0.18382, -1.58270, 8.17120],
        [1.49920, -0.09297, -0.28338, 1.85710],
    ],
    "A": [
        [0.16054, 0.76699, 2.26560, -1.22750],
        [0.33911, 0.45081, -2.58080, 1.73650],
        [0.34089, -0.61533, -0.68765, 0.42261],
        [0.15997, -0.60246, 1.00280, -0.93145],
    ],
}
EI3_FIT = {
    "t": [
        [0.49974, 0.23834, 0.44559, 12.4720],
        [0.99849, 0.29808, -2.36460, 23.3990],
        [1.49870, 0.10306, -2.01390, 17.0320],
        [1.99960, -0.28231, 0.61536, 5.40450],
    ],
    "A": [
        [0.11275, 0.76632, 3.29160, -1.44380],
        [0.23698, 0.61164, -2.57850, 4.85220],
        [0.30008, -0.19062, -2.14560, 0.13744],
        [0.23775, -0.73297, 0.46885, -2.08650],
        [0.11244, -0.45439, 0.96382, -1.46000],
    ],
}
UM_ZVD_FIT = [
    [0.08945, 0.28411, 0.23013, 0.16401],
    [0.36613, -0.08833, 0.24048, 0.17001],
    [0.64277, 0.29103, 0.23262, 0.43784],
    [0.73228, 0.00992, 0.49385, 0.38633],
]


@pytest.mark.parametrize("name, fit", [("ei2", EI2_FIT), ("ei3", EI3_FIT)])
@pytest.mark.parametrize("frequency", [1.0, 2.5])
def test_damped_multi_hump_ei_matches_the_published_fit(name, fit, frequency):
    z = 0.1
    amps = np.array([_cubic(c, z) for c in fit["A"]])
    times = np.array([0.0] + [_cubic(c, z) for c in fit["t"]]) / frequency
    s = getattr(sd.library, name)(frequency, damping_ratio=z)
    # The fitted amplitudes sum to 1 only to the fit's accuracy; the library rescales to
    # unity DC gain (design.md §1), so compare against the rescaled fit.
    assert abs(amps.sum() - 1.0) < 1e-3
    np.testing.assert_allclose(s.amplitudes, amps / amps.sum(), atol=1e-5)
    np.testing.assert_allclose(s.times, times, atol=1e-5)


def test_damped_um_zvd_and_zvddd_at_zeta_0_1():
    z = 0.1
    s = sd.library.um_zvd(1.0, damping_ratio=z)
    np.testing.assert_allclose(s.amplitudes, [1, -1, 1, -1, 1], atol=1e-12)
    np.testing.assert_allclose(s.times, [0.0] + [_cubic(c, z) for c in UM_ZVD_FIT], atol=1e-5)
    # ZVDDD: A_k proportional to C(4, k) K^k at multiples of half the damped period (ZVD^n,
    # Singer & Seering 1990), K = exp(-zeta pi / sqrt(1 - zeta^2)).
    k = math.exp(-z * math.pi / math.sqrt(1 - z * z))
    amps = np.array([math.comb(4, i) * k**i for i in range(5)])
    s = sd.library.zvdn(3, 1.0, damping_ratio=z)
    np.testing.assert_allclose(s.amplitudes, amps / amps.sum(), atol=1e-12)
    np.testing.assert_allclose(s.times, np.arange(5) * 0.5 / math.sqrt(1 - z * z), atol=1e-12)
    assert float(sd.residual_vibration(s, 1.0, z)) < 1e-12


# -- issue 2: the package, the README and the CI script --------------------------------------
def test_pyproject_declares_the_console_script_and_lower_bounds_only():
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11; the package itself needs 3.10
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    project = data["project"]
    assert project["requires-python"] == ">=3.10"
    assert project["scripts"]["shapedesign"] == "shapedesign.cli:main"
    needed = {"numpy", "scipy", "casadi", "cvxpy", "clarabel", "pydantic", "pyyaml"}
    needed |= {"matplotlib", "rich"}
    deps = {re.split(r"[<>=!~ \[]", d)[0].lower(): d for d in project["dependencies"]}
    assert needed <= set(deps) and ({"typer", "click"} & set(deps))
    dev = {re.split(r"[<>=!~ \[]", d)[0].lower() for d in project["optional-dependencies"]["dev"]}
    assert {"pytest", "hypothesis", "ruff", "nbmake"} <= dev
    for spec in [*project["dependencies"], *project["optional-dependencies"]["dev"]]:
        assert ">=" in spec and "==" not in spec, spec
    assert deps["pydantic"].replace(" ", "").startswith("pydantic>=2")


def test_readme_has_exactly_the_two_commands_and_ci_runs_the_second():
    readme = (ROOT / "README.md").read_text()
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = [
        ln.strip()
        for block in re.findall(r"```bash\n(.*?)```", quick, re.S)
        for ln in block.splitlines()
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    assert commands == [
        "pip install -e . && shapedesign solve problems/crane.yaml",
        'pip install -e ".[dev]" && python -m pytest -q --nbmake tests notebooks',
    ]
    ci = (ROOT / ".ci" / "run").read_text()
    assert commands[1] in ci.splitlines()
    assert "set -e" in ci  # a failing test fails the script
    assert (ROOT / "problems" / "crane.yaml").is_file()


def test_readme_python_example_runs_and_its_design_holds_the_box():
    readme = (ROOT / "README.md").read_text()
    example = re.findall(r"```python\n(.*?)```", readme, re.S)[0]
    names: dict = {}
    exec(compile(textwrap.dedent(example), "README.md", "exec"), names)  # noqa: S102
    result, zvd = names["result"], names["zvd"]
    assert result.success and result.verification.passed
    v = sd.residual_vibration(
        result.shaper, np.linspace(0.8, 1.2, 401)[:, None], np.linspace(0, 0.1, 41)[None, :]
    )
    assert float(v.max()) <= 0.05 * (1 + 1e-4)
    assert float(sd.residual_vibration(zvd, 2.0, 0.05)) < 1e-12
    shaped = names["shaped"]
    # Held at its last value for the shaper's delay (off-grid: ceil onto the 1 ms grid).
    assert shaped.size == 3 + math.ceil(result.shaper.duration / 0.001 - 1e-9)
    assert shaped[-1] == pytest.approx(1.0, abs=1e-12) and shaped[0] == 0.0
