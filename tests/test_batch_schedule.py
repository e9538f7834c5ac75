"""Gain schedules from sweep tables: built from the rows, checked between entries, and a C
table that a compiler turns into the same lookup as ShaperSchedule.impulses."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from shapedesign import library
from shapedesign.batch import run
from shapedesign.batch.schedule import check_schedule, schedule_from_table
from shapedesign.batch.sweeps import load_sweep, parse_sweep
from shapedesign.realtime import ShaperSchedule, generate_schedule_c

pytest.importorskip("pandas")

CRANE = Path(__file__).resolve().parent.parent / "problems" / "sweeps" / "crane_schedule.yaml"
CC = shutil.which("gcc") or shutil.which("cc") or shutil.which("clang")


def crane_hz(length):
    return np.sqrt(9.81 / np.asarray(length, dtype=float)) / (2 * np.pi)


@pytest.fixture(scope="module")
def crane():
    """The shipped crane schedule: its sweep and its table (17 designs, in this process)."""
    sweep = load_sweep(CRANE)
    table = run(sweep.specs(), workers=0, params=sweep.params())
    return sweep, table


def test_crane_table_schedules_impulse_wise_and_passes_between_entries(crane):
    sweep, table = crane
    assert table["success"].all() and set(table["n_impulses"]) == {9}
    schedule = schedule_from_table(table, "cable_length", frequency="hoist_frequency")
    assert schedule.interpolation == "impulse"
    np.testing.assert_allclose(schedule.parameters, np.linspace(2.0, 10.0, 17))
    # Entries are the designs themselves.
    for value, shaper in zip(table["cable_length"], table["shaper"], strict=True):
        np.testing.assert_allclose(schedule(value).times, shaper["times"], atol=1e-12)
    report = check_schedule(schedule, sweep, between=3)
    assert report.passed, report.failed_intervals
    assert len(report.points) == 17 + 16 * 3
    assert report.worst("between")["margin"] > 0


def test_between_check_fails_without_the_design_margin(crane):
    # Checked against the band the entries were designed for, the time-optimal entries touch
    # the tolerance and the interpolated shapers exceed it somewhere between them.
    sweep, table = crane
    schedule = schedule_from_table(table, "cable_length")
    report = check_schedule(schedule, sweep, between=4, require={})
    assert all(p["passed"] for p in report.points if p["where"] == "entry")
    assert not report.passed and report.failed_intervals


def test_sparse_table_fails_between_entries():
    # ZV shapers have no robustness to spare: scheduled every 4 m, the interpolated shaper
    # misses the band of the spec the sweep derives between entries.
    base = {"modes": [{"frequency": {"min": 0.2, "max": 0.21}, "tolerance": 0.05}]}
    section = {
        "constants": {"g": 9.81},
        "grid": {"length": [2.0, 6.0, 10.0]},
        "derived": {"f": "sqrt(g / length) / (2 * pi)"},
        "set": {"modes.0.frequency.min": "0.99 * f", "modes.0.frequency.max": "1.01 * f"},
        "schedule": {"parameter": "length", "frequency": "f"},
    }
    sweep = parse_sweep(section, base, path="sparse.yaml")
    table = run(sweep.specs(), workers=0, params=sweep.params())
    report = check_schedule(schedule_from_table(table, "length"), sweep, between=3)
    assert [p["passed"] for p in report.points if p["where"] == "entry"] == [True] * 3
    assert report.failed_intervals == [0, 1]


def test_schedule_from_table_refuses_holes_and_repeats(crane):
    _, table = crane
    broken = table.copy()
    broken.loc[3, "success"] = False
    with pytest.raises(ValueError, match=r"cable_length = 3\.5 failed"):
        schedule_from_table(broken, "cable_length")
    with pytest.raises(ValueError, match="repeats"):
        schedule_from_table(table.iloc[[0, 0, 1]], "cable_length")
    with pytest.raises(ValueError, match="not a column"):
        schedule_from_table(table, "length")


LOOKUP_MAIN = r"""
#include <stdio.h>
#include "crane.h"
int main(void)
{
    double p, a[CRANE_N_IMPULSES], t[CRANE_N_IMPULSES];
    size_t i;
    while (scanf("%lf", &p) == 1) {
        crane_lookup(p, a, t);
        for (i = 0; i < CRANE_N_IMPULSES; ++i) printf("%.17g %.17g ", a[i], t[i]);
        printf("%.17g\n", crane_frequency(p));
    }
    return 0;
}
"""


@pytest.mark.skipif(CC is None, reason="no C compiler found")
@pytest.mark.parametrize("interpolation", ["impulse", "blend", "nearest"])
def test_c_table_lookup_matches_the_schedule(tmp_path, interpolation):
    lengths = np.linspace(2.0, 8.0, 7)
    shapers = [library.ei(crane_hz(L)) if L < 5 else library.zv(crane_hz(L)) for L in lengths]
    if interpolation == "impulse":
        shapers = [library.ei(crane_hz(L)) for L in lengths]
    schedule = ShaperSchedule(lengths, shapers, interpolation, frequency=crane_hz(lengths))
    code = generate_schedule_c(schedule, "crane")
    code.write(tmp_path)
    (tmp_path / "main.c").write_text(LOOKUP_MAIN)
    flags = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2", "-ffp-contract=off"]
    subprocess.run(
        [CC, *flags, "-o", "lookup", "main.c", code.source_name],
        cwd=tmp_path,
        check=True,
        capture_output=True,
    )
    # Outside the table, on entries, midpoints and random values inside.
    p = np.concatenate(
        [
            [1.0, 2.0, 8.0, 9.5],
            lengths,
            lengths[:-1] + 0.5,
            np.random.default_rng(3).uniform(1.5, 8.5, 100),
        ]
    )
    out = subprocess.run(
        [str(tmp_path / "lookup")],
        input="\n".join(repr(float(v)) for v in p),
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    values = np.array([line.split() for line in out.strip().splitlines()], dtype=float)
    amps, times = schedule.impulses(p)
    m = amps.shape[1]
    np.testing.assert_array_equal(values[:, 0 : 2 * m : 2], amps)
    np.testing.assert_array_equal(values[:, 1 : 2 * m : 2], times)
    np.testing.assert_allclose(values[:, -1], schedule.frequency(p), rtol=1e-15)


def test_c_table_refuses_a_single_entry():
    with pytest.raises(ValueError, match="at least two entries"):
        generate_schedule_c(ShaperSchedule([1.0], [library.zv(1.0)]))


def test_c_table_without_frequencies_has_no_frequency_function():
    lengths = [2.0, 4.0]
    schedule = ShaperSchedule(lengths, [library.zv(crane_hz(L)) for L in lengths])
    code = generate_schedule_c(schedule, "plain", real="float")
    assert "frequency" not in code.header + code.source
    assert "static const float plain_times[PLAIN_N_ENTRIES][2]" in code.source
