"""shapedesign verify --firmware: the shaper a firmware config executes, against a problem."""

import pytest

from shapedesign import Shaper, firmware, residual_vibration
from tests.cli_helpers import assert_bad_input, run, write

PROBLEM = """\
name: printer-x
modes:
  - frequency: {f}
    damping_ratio: 0.1
    tolerance: 0.05
"""


def test_rrf_named_mzv_fails_at_its_own_frequency(tmp_path):
    line = write(tmp_path / "config.g", 'M593 P"mzv" F40 S0.1 ; from the RRF documentation\n')
    problem = write(tmp_path / "p.yaml", PROBLEM.format(f=40))
    result = run("verify", "--firmware", "rrf-3.6", line, problem)
    assert result.exit_code == 1, result.output
    assert "verification FAILED" in result.stdout
    assert "0.16" in result.stdout  # the worst vibration, ~16 %
    executed = firmware.parse(line.read_text(), "rrf-3.6")
    assert float(residual_vibration(executed, 40, 0.1)) == pytest.approx(0.1623, abs=2e-4)


def test_klipper_section_and_marlin_line_verify(tmp_path):
    cfg = write(tmp_path / "printer.cfg", "[input_shaper]\nshaper_type_y: zvd\nshaper_freq_y: 40\n")
    problem = write(tmp_path / "p.yaml", PROBLEM.format(f=40))
    ok = run("verify", "--firmware", "klipper", "--axis", "y", cfg, problem)
    assert ok.exit_code == 0, ok.output
    m493 = write(tmp_path / "start.gcode", "M493 S1 X C8 A40 I0.1\n")
    strict = write(tmp_path / "s.yaml", PROBLEM.format(f=40).replace("0.05", "0.02"))
    marlin = run("verify", "--firmware", "marlin-ft", m493, strict)
    assert marlin.exit_code == 1 and "0.04679" in marlin.stdout  # Marlin's MZV on its 1 ms clock


def test_export_refuses_a_library_mzv_that_marlins_clock_changes(tmp_path):
    shaper = tmp_path / "mzv.json"
    assert run("shaper", "mzv", "-f", 40, "--damping-ratio", 0.1, "--json", shaper).exit_code == 0
    exported = run("export", shaper, "--format", "marlin-ft")
    assert exported.exit_code == 1 and exported.stdout == ""
    assert "as executed it leaves V" in exported.output
    # Marlin's own MZV on its clock is written as itself.
    own = tmp_path / "own.json"
    own.write_text(firmware.named("marlin-ft", "mzv", 37.5, 0.1).to_json())
    exported = run("export", own, "--format", "marlin-ft")
    assert exported.exit_code == 0, exported.output
    assert exported.stdout.startswith("M493 S1 X C8 A")
    assert firmware.parse(exported.stdout, "marlin-ft").isclose(
        firmware.named("marlin-ft", "mzv", 37.5, 0.1), atol=1e-6
    )


def test_verify_firmware_bad_input(tmp_path):
    problem = write(tmp_path / "p.yaml", PROBLEM.format(f=40))
    line = write(tmp_path / "config.g", 'M593 P"custom" H0.5 T0.0125\n')
    assert_bad_input(run("verify", "--firmware", "rrf", line, problem), "rrf-3.5 or rrf-3.6")
    assert_bad_input(
        run("verify", "--firmware", "rrf-3.6", line, problem), "rrf-3.6 would not load", "delays"
    )
    assert_bad_input(run("verify", line, problem), "needs --format (or --firmware)")
    assert_bad_input(run("verify", "--firmware", "json", line, problem), "--firmware json")


def test_verify_firmware_reads_every_release_and_names_only_firmware_on_error(tmp_path):
    problem = write(tmp_path / "p.yaml", PROBLEM.format(f=40).replace("0.05", "0.2"))
    for name, target in firmware.TARGETS.items():
        kind = next(iter(target.named_types))
        text = firmware.emit(firmware.named(name, kind, 40.0, 0.1), name)
        config = write(tmp_path / f"{name}{target.suffix}", text)
        result = run("verify", "--firmware", name, config, problem)
        assert result.exit_code in (0, 1), (name, result.output)
        assert "verification" in result.stdout
    bad = run("verify", "--firmware", "klipperr", config, problem)
    assert_bad_input(bad, "expected a firmware target", "kalico-bleeding-edge")
    assert "json" not in bad.output and "csv" not in bad.output
    help_text = run("export", "--help").stdout
    assert "Klipper master 84104bbb (2026-08-07)" in " ".join(help_text.replace("│", " ").split())


def test_custom_pulse_limits_on_the_command_line(tmp_path):
    five = tmp_path / "five.json"
    five.write_text(Shaper([0.1, 0.3, 0.2, 0.3, 0.1], [0, 0.004, 0.009, 0.013, 0.02]).to_json())
    ok = run("export", five, "--format", "kalico-bleeding-edge")
    assert ok.exit_code == 0 and "shaper_type_x: custom" in ok.stdout
    back = firmware.parse(ok.stdout, "kalico-bleeding-edge")
    assert back.isclose(Shaper.from_json(five.read_text()), atol=1e-15)  # A / sum(A) in doubles
    six = tmp_path / "six.json"
    six.write_text(
        Shaper([0.1, 0.2, 0.1, 0.3, 0.2, 0.1], [0, 0.004, 0.008, 0.012, 0.016, 0.02]).to_json()
    )
    for target in ("kalico-bleeding-edge", "kalico", "klipper"):
        out = tmp_path / f"{target}.cfg"
        refused = run("export", six, "--format", target, "-o", out)
        assert refused.exit_code == 1 and refused.stdout == "" and not out.exists(), target


def test_an_rrf36_design_verifies_after_export_and_verify_firmware(tmp_path):
    # The free optimum of this band sits at its tolerance and fails on RRF 3.6's step clock;
    # the design with firmware: rrf-3.6 is made for the clock, so the exported line verifies.
    problem = write(
        tmp_path / "p.yaml",
        "modes:\n  - frequency: {min: 35, max: 45}\n    damping_ratio: 0.1\n"
        "    tolerance: 0.05\nfirmware: rrf-3.6\n",
    )
    solved = tmp_path / "s.json"
    assert run("solve", problem, "--json", solved).exit_code == 0
    line = tmp_path / "shaper.g"
    assert run("export", solved, "--format", "rrf-3.6", "-o", line).exit_code == 0
    checked = run("verify", "--firmware", "rrf-3.6", line, problem)
    assert checked.exit_code == 0, checked.output
