"""Generated C99 shaper: compiled with the system compiler and checked against process()."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest

from shapedesign import library
from shapedesign.realtime import MultiAxisShaperFilter, ShaperFilter, generate_c
from shapedesign.shaper import Shaper

CC = shutil.which("gcc") or shutil.which("cc") or shutil.which("clang")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler found")

# Reads "n reset_value" then n samples; shapes the first half with _step, saves the state by a
# struct copy, runs other data through the filter, restores the copy and shapes the second half
# with _process. Prints one output per line.
HARNESS = r"""
#include <stdio.h>
#include "NAME.h"

static REAL input[20000], output[20000], junk[64];

int main(void)
{
    size_t n, k, half;
    double value, x;
    NAME_state state, saved;
    if (scanf("%zu %lf", &n, &value) != 2 || n > 20000) return 2;
    for (k = 0; k < n; ++k) {
        if (scanf("%lf", &x) != 1) return 3;
        input[k] = (REAL)x;
    }
    NAME_reset(&state, (REAL)value);
    half = n / 2;
    for (k = 0; k < half; ++k) output[k] = NAME_step(&state, input[k]);
    saved = state;
    for (k = 0; k < 64; ++k) junk[k] = (REAL)k;
    NAME_process(&state, junk, junk, 64);
    state = saved;
    NAME_process(&state, input + half, output + half, n - half);
    for (k = 0; k < n; ++k) printf("%.17g\n", (double)output[k]);
    return 0;
}
"""


def _compile_and_run(code, real, tmp_path, u, reset_value=0.0):
    code.write(tmp_path)
    harness = HARNESS.replace("NAME", code.name).replace("REAL", real)
    (tmp_path / "main.c").write_text(harness)
    exe = tmp_path / "shaper_test"
    flags = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2"]
    subprocess.run(
        [CC, *flags, "-o", str(exe), "main.c", code.source_name],
        cwd=tmp_path,
        check=True,
        capture_output=True,
        text=True,
    )
    text = f"{u.size} {reset_value!r}\n" + "\n".join(repr(float(v)) for v in u)
    run = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True)
    return np.array(run.stdout.split(), dtype=float)


@needs_cc
@pytest.mark.parametrize(
    "shaper, sample_time",
    [
        (library.zvd(2.0, 0.05), 1e-3),  # off-grid, linear split: 5 impulses
        (Shaper([1.0, -1.0, 1.0], [0.0, 0.004, 0.009]), 1e-3),  # negative, aligned
        (library.zvdn(18, 10.0), 1e-3),  # 20 impulses
    ],
)
def test_generated_c_matches_process(shaper, sample_time, tmp_path):
    u = np.random.default_rng(0).normal(size=10_000)
    filt = ShaperFilter(shaper, sample_time)
    expected = filt.process(u)
    got = _compile_and_run(generate_c(filt, name="axis_x"), "double", tmp_path, u)
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


@needs_cc
def test_generated_c_reset_value_and_float(tmp_path):
    rng = np.random.default_rng(1)
    u = 2.0 + 0.1 * rng.normal(size=3000)
    filt = ShaperFilter(library.zv(7.0), 1e-3)
    filt.reset(2.0)
    expected = filt.process(u)
    code = generate_c(library.zv(7.0), 1e-3, name="zv7")
    got = _compile_and_run(code, "double", tmp_path / "d", u, reset_value=2.0)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    single = generate_c(library.zv(7.0), 1e-3, name="zv7f", real="float")
    got32 = _compile_and_run(single, "float", tmp_path / "f", u, reset_value=2.0)
    np.testing.assert_allclose(got32, expected, rtol=0, atol=1e-5)
    assert not np.array_equal(got32, expected)  # really single precision


TWO_AXES = r"""
#include <stdio.h>
#include "axis_x.h"
#include "axis_y.h"

int main(void)
{
    size_t k, n;
    double x, y;
    axis_x_state sx;
    axis_y_state sy;
    if (scanf("%zu", &n) != 1) return 2;
    axis_x_reset(&sx, 0.0);
    axis_y_reset(&sy, 0.0);
    for (k = 0; k < n; ++k) {
        if (scanf("%lf %lf", &x, &y) != 2) return 3;
        printf("%.17g %.17g\n", axis_x_step(&sx, x), axis_y_step(&sy, y));
    }
    return 0;
}
"""


@needs_cc
def test_two_generated_axes_link_together_and_match_multi_axis(tmp_path):
    """One program with a filter per axis (no symbol clash), against MultiAxisShaperFilter."""
    shapers = [library.zvd(4.0, 0.02), library.ei(7.5, 0.05)]
    dt = 1e-3
    for shaper, name in zip(shapers, ("axis_x", "axis_y"), strict=True):
        generate_c(shaper, dt, name=name).write(tmp_path)
    (tmp_path / "main.c").write_text(TWO_AXES)
    flags = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2"]
    sources = ["main.c", "axis_x.c", "axis_y.c"]
    subprocess.run(
        [CC, *flags, "-o", "xy", *sources], cwd=tmp_path, check=True, capture_output=True
    )
    u = np.random.default_rng(2).normal(size=(4000, 2))
    text = f"{len(u)}\n" + "\n".join(f"{a!r} {b!r}" for a, b in u.tolist())
    run = subprocess.run(
        [str(tmp_path / "xy")], input=text, capture_output=True, text=True, check=True
    )
    got = np.array(run.stdout.split(), dtype=float).reshape(-1, 2)
    expected = MultiAxisShaperFilter(shapers, dt).process(u)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


def test_generated_code_is_static_and_self_contained():
    code = generate_c(library.zvd(2.0), 1e-3, name="hoist")
    both = code.header + code.source
    assert not re.search(r"\b(malloc|calloc|realloc|free)\b", both)
    assert re.findall(r"#include <([^>]+)>", both) == ["stddef.h"]
    assert "#define HOIST_BUFFER_LENGTH 501u" in code.header
    assert "static const double hoist_amplitudes[HOIST_N_IMPULSES]" in code.source
    # Literals read back as exactly the filter's amplitudes.
    table = re.search(r"hoist_amplitudes\[[^]]*\] = \{([^}]*)\}", code.source).group(1)
    filt = ShaperFilter(library.zvd(2.0), 1e-3)
    assert [float(x) for x in table.split(",")] == filt.amplitudes.tolist()


def test_generate_c_bad_input():
    s = library.zv(1.0)
    with pytest.raises(ValueError, match="name"):
        generate_c(s, 0.01, name="2axis")
    with pytest.raises(ValueError, match="name"):
        generate_c(s, 0.01, name="double")
    with pytest.raises(ValueError, match="real"):
        generate_c(s, 0.01, real="long double")
    with pytest.raises(ValueError, match="sample_time"):
        generate_c(s)
    with pytest.raises(ValueError, match="sample_time"):
        generate_c(ShaperFilter(s, 0.01), 0.01)
