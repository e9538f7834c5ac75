"""Output files: refused before any work when they would clobber an input, another output, a
directory or a device; written through symbolic links with permissions kept; all or nothing."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest
from cli_helpers import assert_bad_input, run, write

from shapedesign.core.atomic import OutputError, OutputPlan, check_target

ZVD = "name: zvd\nmodes:\n  - frequency: 2.0\n    zero_vibration: true\n    derivatives: 1\n"
BAND = "modes:\n  - frequency: {min: 0.8, max: 1.2}\n    tolerance: 0.05\n"


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_json_equal_to_the_problem_file_is_refused_and_the_problem_kept(tmp_path):
    problem = write(tmp_path / "p.yaml", ZVD)
    assert_bad_input(run("solve", problem, "--json", problem), "--json", "input file", "p.yaml")
    assert problem.read_text() == ZVD
    # The same through another name: a symbolic link to the problem.
    (tmp_path / "alias.json").symlink_to(problem)
    assert_bad_input(run("solve", problem, "--json", tmp_path / "alias.json"), "input file")
    assert problem.read_text() == ZVD
    assert listing(tmp_path) == ["alias.json", "p.yaml"]


def test_two_outputs_naming_one_file_are_refused(tmp_path):
    problem = write(tmp_path / "p.yaml", ZVD)
    same = tmp_path / "x.png"
    result = run("solve", problem, "--json", same, "--plot", same)
    assert_bad_input(result, "--plot", "same file as --json")
    assert listing(tmp_path) == ["p.yaml"]


def test_spectrum_csv_named_by_the_problem_is_an_input_too(tmp_path):
    csv = tmp_path / "psd.csv"
    csv.write_text("freq,psd_xyz\n10,1\n20,4\n30,1\n")
    problem = write(
        tmp_path / "w.yaml",
        "objective: min-weighted-vibration\nmax_duration: 0.1\nspectrum: {file: psd.csv}\n",
    )
    assert_bad_input(run("solve", problem, "--json", csv), "--json", "input file", "psd.csv")
    assert csv.read_text().startswith("freq,psd_xyz")


def test_export_and_verify_refuse_to_overwrite_the_shaper_they_read(tmp_path):
    shaper = tmp_path / "s.json"
    shaper.write_text('{"amplitudes": [0.5, 0.5], "times": [0, 0.25]}\n')
    before = shaper.read_text()
    assert_bad_input(run("export", shaper, "--format", "csv", "-o", shaper), "--output")
    problem = write(tmp_path / "p.yaml", ZVD)
    assert_bad_input(run("verify", shaper, problem, "--json", shaper), "--json", "input")
    assert_bad_input(run("verify", shaper, problem, "--json", problem), "--json", "input")
    assert shaper.read_text() == before and problem.read_text() == ZVD


def test_a_directory_a_fifo_and_proc_are_refused_before_any_work(tmp_path):
    problem = write(tmp_path / "p.yaml", ZVD)
    assert_bad_input(run("solve", problem, "--json", tmp_path), "--json", "is a directory")
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    assert_bad_input(run("solve", problem, "--json", fifo), "--json", "named pipe", "regular")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # still the pipe, not a regular file
    if Path("/proc/self").is_dir():
        assert_bad_input(run("solve", problem, "--json", "/proc/x"), "--json /proc/x", "/proc")
    assert listing(tmp_path) == ["p.yaml", "pipe.json"]


def test_device_is_refused_by_the_library_check():
    if not Path("/dev/null").exists():
        pytest.skip("no /dev/null")
    with pytest.raises(OutputError, match="--json /dev/null: is a character device"):
        check_target("/dev/null", "--json")


def test_a_symbolic_link_is_written_through_and_stays_a_link(tmp_path):
    problem = write(tmp_path / "p.yaml", ZVD)
    target = tmp_path / "real.json"
    target.write_text("old\n")
    link = tmp_path / "link.json"
    link.symlink_to(target.name)
    result = run("solve", problem, "--json", link)
    assert result.exit_code == 0, result.output
    assert link.is_symlink() and os.readlink(link) == "real.json"
    assert json.loads(target.read_text())["success"] is True
    # A dangling link creates its target.
    dangling = tmp_path / "new-link.json"
    dangling.symlink_to("created.json")
    assert run("solve", problem, "--json", dangling).exit_code == 0
    assert dangling.is_symlink() and json.loads((tmp_path / "created.json").read_text())


def test_permissions_of_an_existing_file_are_kept_and_new_files_follow_the_umask(tmp_path):
    problem = write(tmp_path / "p.yaml", ZVD)
    private = tmp_path / "private.json"
    private.write_text("{}\n")
    private.chmod(0o600)
    assert run("solve", problem, "--json", private).exit_code == 0
    assert stat.S_IMODE(private.stat().st_mode) == 0o600
    umask = os.umask(0o027)
    try:
        fresh = tmp_path / "fresh.json"
        assert run("solve", problem, "--json", fresh).exit_code == 0
        assert stat.S_IMODE(fresh.stat().st_mode) == 0o640
    finally:
        os.umask(umask)


@pytest.mark.parametrize("name", ["out.xyz", "out", "out.PNGX"])
def test_an_unknown_plot_format_exits_2_before_writing_the_json(tmp_path, name):
    problem = write(tmp_path / "p.yaml", ZVD)
    out = tmp_path / "r.json"
    result = run("solve", problem, "--json", out, "--plot", tmp_path / name)
    assert_bad_input(result, "--plot", name, ".png", ".pdf", ".svg")
    assert listing(tmp_path) == ["p.yaml"]


def test_an_upper_case_plot_extension_is_fine(tmp_path):
    problem = write(tmp_path / "p.yaml", ZVD)
    result = run("solve", problem, "--plot", tmp_path / "FIG.PNG")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "FIG.PNG").read_bytes()[:4] == b"\x89PNG"


def test_sweep_checks_its_plot_name_before_any_design(tmp_path):
    problem = write(tmp_path / "p.yaml", BAND)
    result = run("sweep", problem, "--tolerance", "0.05:0.1:2", "--plot", tmp_path / "s.xyz")
    assert_bad_input(result, "--plot", "s.xyz", ".png")
    result = run("sweep", problem, "--tolerance", "0.05:0.1:2", "--json", problem)
    assert_bad_input(result, "--json", "input file")
    assert listing(tmp_path) == ["p.yaml"]


# -- the transaction -------------------------------------------------------------------------
def test_a_writer_that_fails_leaves_every_target_as_it_was(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.png"
    a.write_text("old a\n")
    plan = OutputPlan()
    ta, tb = plan.claim(a, "--json"), plan.claim(b, "--plot")

    def broken(tmp):
        tmp.write_bytes(b"half")
        raise RuntimeError("figure failed")

    with pytest.raises(RuntimeError), plan.transaction() as tx:
        tx.write_text(ta, "new a\n")
        tx.write_with(tb, broken)
    assert a.read_text() == "old a\n" and listing(tmp_path) == ["a.json"]


def test_a_rename_that_fails_rolls_back_the_renames_before_it(tmp_path, monkeypatch):
    a, b, c = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "c.json"
    a.write_text("old a\n")
    plan = OutputPlan()
    targets = [plan.claim(p, f"--{p.stem}") for p in (a, b, c)]
    real = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if Path(dst) == c:
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", flaky)
    with pytest.raises(OutputError, match="--c .*c.json: cannot be written: No space left"):
        with plan.transaction() as tx:
            for target in targets:
                tx.write_text(target, f"new {target.path.name}\n")
    monkeypatch.undo()
    assert a.read_text() == "old a\n"  # restored from its backup
    assert listing(tmp_path) == ["a.json"]  # b removed again, no temporary or backup left
    assert c in [Path(p) for p in calls]


def test_an_input_declared_after_the_claim_is_still_caught(tmp_path):
    data = tmp_path / "data.csv"
    data.write_text("1\n")
    plan = OutputPlan()
    plan.claim(data, "--json")
    with pytest.raises(OutputError, match="is the input file"):
        plan.add_input(data)
