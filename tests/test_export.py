"""Exports: every format round-trips the impulses; firmware forms match the firmware's own maths."""

from __future__ import annotations

import math
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import shapers

from shapedesign import export, library
from shapedesign.core.atomic import atomic_path, write_text
from shapedesign.shaper import Shaper

LIBRARY = [
    library.zv(40.0, 0.1),
    library.zvd(2.0),
    library.ei(37.5, 0.05),
    library.ei2(1.0),
    library.ei3(0.3, 0.02),
    library.um_zv(0.5),
]


@pytest.mark.parametrize("fmt", sorted(export.FORMATS))
@pytest.mark.parametrize("shaper", LIBRARY, ids=lambda s: s.name)
def test_round_trip_library_shapers(fmt, shaper):
    text = export.export_shaper(shaper, fmt)
    back = export.parse_shaper(text, fmt)
    # JSON, CSV and C write repr() floats: exact.
    assert back.n_impulses == shaper.n_impulses
    np.testing.assert_allclose(back.amplitudes, shaper.amplitudes, rtol=1e-15, atol=0)
    np.testing.assert_allclose(back.times, shaper.times, rtol=1e-15, atol=0)


@given(
    shapers(max_impulses=6, max_duration=2.0, positive=True),
    st.sampled_from(sorted(export.FORMATS)),
)
def test_round_trip_random_positive_shapers(shaper, fmt):
    back = export.parse_shaper(export.export_shaper(shaper, fmt), fmt)
    assert back.isclose(shaper, atol=1e-10 * max(1.0, shaper.duration) * 10)


@given(shapers(max_impulses=6, max_duration=2.0))
def test_round_trip_signed_shapers_exact_formats(shaper):
    for fmt in ("json", "csv", "c"):
        assert export.parse_shaper(export.export_shaper(shaper, fmt), fmt) == shaper


def test_csv_sample_index_column():
    s = Shaper([0.25, 0.5, 0.25], [0.0, 0.012, 0.024])
    text = export.export_shaper(s, "csv", sample_time=0.001)
    rows = [r for r in text.splitlines() if r and not r.startswith("#")]
    assert rows[0] == "index,time_s,amplitude,sample_index"
    assert [int(r.split(",")[3]) for r in rows[1:]] == [0, 12, 24]
    assert export.parse_csv(text) == s
    with pytest.raises(ValueError, match="not multiples of sample_time"):
        export.to_csv(library.zv(37.0, 0.1), sample_time=0.001)
    # Through export_shaper an off-grid shaper is discretised first and stays a unit-gain shaper.
    moved = export.parse_csv(export.export_shaper(library.zv(37.0, 0.1), "csv", sample_time=0.001))
    assert moved.is_aligned(0.001) and math.isclose(moved.dc_gain, 1.0, abs_tol=1e-12)


def test_csv_errors():
    with pytest.raises(ValueError, match="no column amplitude"):
        export.parse_csv("index,time_s\n0,0\n")
    with pytest.raises(ValueError, match="row 3"):
        export.parse_csv("time_s,amplitude\n0,0.5\nx,0.5\n")
    with pytest.raises(ValueError, match="no data rows"):
        export.parse_csv("# only a comment\n")


def test_c_header_taps_are_the_discretised_shaper():
    s = library.zv(37.0, 0.1)
    text = export.to_c_header(s, sample_time=0.001, prefix="zv 37")
    assert "#define ZV_37_N_TAPS" in text and "ZV_37_H" in text
    assert export.parse_c_header(text) == s
    taps = export.parse_c_header(text, taps=True)
    assert taps.isclose(s.discretize(0.001, method="linear"), atol=1e-15)
    phase = export.to_c_header(s, sample_time=0.001, method="round")
    assert export.parse_c_header(phase, taps=True).isclose(s.discretize(0.001, "round"))
    with pytest.raises(ValueError, match="no sample-index form"):
        export.parse_c_header(export.to_c_header(s), taps=True)
    with pytest.raises(ValueError, match="method must be one of"):
        export.to_c_header(s, sample_time=0.001, method="cubic")


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_c_header_compiles_and_holds_the_numbers(tmp_path):
    s = library.ei(37.5, 0.05)
    (tmp_path / "shaper.h").write_text(export.to_c_header(s, sample_time=0.0005))
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "shaper.h"\nint main(void) {\n'
        "  for (int i = 0; i < SHAPER_N_IMPULSES; ++i)\n"
        '    printf("%.17g %.17g\\n", SHAPER_AMPLITUDES[i], SHAPER_TIMES_S[i]);\n'
        "  for (int i = 0; i < SHAPER_N_TAPS; ++i)\n"
        '    printf("%.17g %u\\n", SHAPER_TAP_AMPLITUDES[i], SHAPER_TAP_INDICES[i]);\n'
        "  return 0;\n}\n"
    )
    exe = tmp_path / "main"
    subprocess.run(
        ["cc", "-std=c99", "-Wall", "-Werror", "-o", str(exe), str(tmp_path / "main.c")],
        check=True,
        capture_output=True,
    )
    lines = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split(
        "\n"
    )
    values = np.array([[float(x) for x in ln.split()] for ln in lines if ln.strip()])
    n = s.n_impulses
    np.testing.assert_array_equal(values[:n, 0], s.amplitudes)
    np.testing.assert_array_equal(values[:n, 1], s.times)
    taps = s.discretize(0.0005, method="linear")
    np.testing.assert_array_equal(values[n:, 0], taps.amplitudes)
    np.testing.assert_array_equal(values[n:, 1], taps.sample_indices(0.0005))


def test_export_shaper_argument_errors():
    s = library.zvd(1.0)
    with pytest.raises(ValueError, match="format must be one of"):
        export.export_shaper(s, "yaml")
    with pytest.raises(ValueError, match="sample_time is not used by format 'json'"):
        export.export_shaper(s, "json", sample_time=0.001)
    with pytest.raises(ValueError, match="shaper JSON is not valid"):
        export.parse_json("{")


def test_atomic_write_replaces_and_failure_leaves_old_file(tmp_path):
    target = tmp_path / "out.json"
    write_text(target, "old\n")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("partial")
        raise RuntimeError("crash while writing")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
    write_text(target, "new\n")
    assert target.read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
    fresh = tmp_path / "never.png"
    with pytest.raises(ValueError), atomic_path(fresh) as tmp:
        assert tmp.suffix == ".png"  # savefig picks the format from the suffix
        raise ValueError("plot failed")
    assert not fresh.exists()
