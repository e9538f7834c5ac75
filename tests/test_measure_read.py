"""Reading measurements: every Klipper variant, raw dumps, plain spectra, ring-downs, bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shapedesign.library import zv
from shapedesign.measure import MeasurementError, PowerSpectrum, TimeResponse, read_measurement
from shapedesign.tuning.score import PrinterSpectrum, vibrations

DATA = Path(__file__).resolve().parents[1] / "problems" / "data"
ORIGINAL = DATA / "ender3_x.csv"


def _lines():
    return ORIGINAL.read_text().splitlines()


def test_klipper_file_and_hash_header_read_the_same(tmp_path):
    plain = read_measurement(ORIGINAL)
    hashed = tmp_path / "h.csv"
    hashed.write_text("#" + "\n".join(_lines()) + "\n")
    again = read_measurement(hashed)
    assert isinstance(plain, PowerSpectrum) and not plain.divided
    assert np.array_equal(plain.frequencies, again.frequencies)
    assert np.array_equal(plain.series("xyz"), again.series("xyz"))
    assert plain.series("xyz") == pytest.approx(
        plain.series("x") + plain.series("y") + plain.series("z"), rel=2e-3
    )


def _calibration_file(tmp_path, marker: bool):
    """A calibration_data file: the PSD divided as Klipper's calibration does, shaper columns."""
    m = read_measurement(ORIGINAL)
    f = m.frequencies
    divided = {k: PrinterSpectrum.from_psd(f, v).weights for k, v in m.psd.items()}
    keep = f <= 200
    head = "freq,psd_x,psd_y,psd_z,psd_xyz" + (",shapers:" if marker else "")
    head += ",zv(58.2),mzv(40.8)"
    rows = [head]
    for i in np.flatnonzero(keep):
        cells = [f"{f[i]:.1f}"] + [f"{divided[k][i]:.6e}" for k in ("x", "y", "z", "xyz")]
        rows.append(",".join(cells + ([""] if marker else []) + ["0.5", "0.25"]))
    path = tmp_path / f"calibration_data_x_{marker}.csv"
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("marker", [True, False])
def test_calibration_data_is_recognised_as_divided(tmp_path, marker):
    m = read_measurement(_calibration_file(tmp_path, marker))
    assert m.divided
    raw = read_measurement(ORIGINAL)
    s = zv(58.2, 0.1)
    a = vibrations(s, PrinterSpectrum.from_psd(m.frequencies, m.series("xyz"), m.divided))
    b = vibrations(s, PrinterSpectrum.from_psd(raw.frequencies, raw.series("xyz")))
    assert a == pytest.approx(b, rel=1e-4)


def test_extra_accel_per_hz_column_is_ignored(tmp_path):
    lines = _lines()
    out = [lines[0] + ",accel_per_hz"] + [row + ",75" for row in lines[1:]]
    path = tmp_path / "r.csv"
    path.write_text("\n".join(out) + "\n")
    assert np.array_equal(
        read_measurement(path).series("x"), read_measurement(ORIGINAL).series("x")
    )


def test_raw_dump_becomes_a_welch_psd_with_the_peak_in_place(tmp_path):
    rate, seconds = 3200.0, 4.0
    t = np.arange(int(rate * seconds)) / rate
    rng = np.random.default_rng(0)
    ax = 800 * np.sin(2 * np.pi * 47.0 * t) + rng.normal(0, 50, t.size)
    ay = rng.normal(0, 50, t.size)
    az = 100 * np.sin(2 * np.pi * 120.0 * t)
    rows = ["#time,accel_x,accel_y,accel_z"]
    rows += [f"{a:.6f},{b:.4f},{c:.4f},{d:.4f}" for a, b, c, d in zip(t, ax, ay, az, strict=True)]
    path = tmp_path / "raw_data_x.csv"
    path.write_text("\n".join(rows) + "\n")
    m = read_measurement(path)
    df = m.frequencies[1] - m.frequencies[0]
    assert df == pytest.approx(rate / 2048)  # 0.5 s at 3200 Hz -> 2048-sample windows
    assert m.frequencies[np.argmax(m.series("x"))] == pytest.approx(47.0, abs=df)
    assert m.series("xyz") == pytest.approx(m.series("x") + m.series("y") + m.series("z"))
    # Parseval: the mean power of the sine, 800^2 / 2, is the integral of its PSD.
    assert np.sum(m.series("x")) * df == pytest.approx(800**2 / 2 + 50**2, rel=0.05)


def test_two_column_spectrum_and_ring_down(tmp_path):
    spec = tmp_path / "s.csv"
    spec.write_text("frequency,psd\n1,1\n2,4\n3,2\n")
    m = read_measurement(spec)
    assert isinstance(m, PowerSpectrum) and list(m.series()) == [1, 4, 2]
    bare = tmp_path / "b.csv"
    bare.write_text("1,1\n2,4\n3,2\n")
    assert list(read_measurement(bare).series()) == [1, 4, 2]
    ring = tmp_path / "r.csv"
    ring.write_text("time,value\n0,1\n0.01,0.5\n0.02,0.1\n")
    r = read_measurement(ring)
    assert isinstance(r, TimeResponse) and r.sample_time == pytest.approx(0.01)


@pytest.mark.parametrize(
    "text,line,column,words",
    [
        ("freq,psd_x,psd_y,psd_z,psd_xyz\n0,1,1,1,3\n1.5,1,x,1,3\n3,1,1,1,3\n", 3, 3, "psd_y"),
        ("freq,psd_x,psd_y,psd_z,psd_xyz\n0,1,1,1,3\n1.5,1,1\n3,1,1,1,3\n", 3, None, "columns"),
        ("freq,psd_x,psd_y,psd_z,psd_xyz\n0,1,1,1,3\n0,1,1,1,3\n3,1,1,1,3\n", 3, 1, "increase"),
        ("freq,psd_x,psd_y,psd_z,psd_xyz\n0,1,1,1,3\n1,-1,1,1,3\n3,1,1,1,3\n", 3, 2, "negative"),
        ("freq,psd_x,psd_y,psd_z\n0,1,1,1\n", 1, None, "psd_xyz"),
        ("time,value\n0,1\n0.01,nan\n0.02,3\n", 3, 2, "finite"),
        ("volts,value\n0,1\n1,2\n2,3\n", 1, 1, "frequency"),
        ("", None, None, "no data"),
    ],
)
def test_malformed_files_name_file_line_and_column(tmp_path, text, line, column, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(MeasurementError) as info:
        read_measurement(path)
    err = info.value
    assert err.path == str(path) and err.line == line and err.column == column
    assert words in str(err) and str(path) in str(err)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(MeasurementError, match="cannot read"):
        read_measurement(tmp_path / "absent.csv")
