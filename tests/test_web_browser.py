"""The tuning page in a real headless Chromium (Debian's ``chromium``), driven by Playwright.

Two browser contexts (two users, nothing shared) tune at once: one uploads a shipped
measurement and must show exactly what ``shapedesign tune ... --json`` prints and writes; the
other's tab is closed mid-run, and its tune still ends with its own result while the server
keeps serving. The trade-off curve is computed and its points picked (by the list and by a
click). Then a bad file shows the command line's message. The screenshot the docs use
is taken on the way (written to ``$SHAPEDESIGN_SCREENSHOT`` when set, e.g.
``docs/guides/tune-in-the-browser.png``).

Playwright starts the browser with a fresh profile of its own (a new ``--user-data-dir``) and
the flags of :data:`shapedesign.web.browser.CHROMIUM_FLAGS`. Needs Debian's ``chromium`` and
``chromium-driver`` (``apt-get install -y chromium
chromium-driver``; ``.ci/run`` installs them): without them the test fails saying so.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from shapedesign.cli import app as cli_app
from shapedesign.web import create_app, serving
from shapedesign.web.browser import CHROMIUM_FLAGS, chromium_path

DATA = Path(__file__).resolve().parent.parent / "problems" / "data"
LAUNCH_FLAGS = list(CHROMIUM_FLAGS)
FIRMWARE = "marlin-ft"  # a release of named types (its tunes are quick: the trade-off runs too)
runner = CliRunner()
SETTLED = "[data-testid=status].done, [data-testid=status].failed, [data-testid=status].error"


def chromium():
    """Debian's Chromium, or a failure saying how to install it (never a skip)."""
    executable = chromium_path()
    if executable is None:
        pytest.fail(
            "no chromium on PATH nor at /usr/bin/chromium: the browser test needs Debian's "
            "packages, `apt-get install -y chromium chromium-driver` (README, Tests)"
        )
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is missing: pip install -e '.[dev]'")
    return sync_playwright, str(executable)


def cli_tune(folder: Path, name: str, firmware: str, out: Path):
    """``shapedesign tune NAME --firmware F --json OUT`` run in ``folder``: (stdout, document)."""
    here = Path.cwd()
    os.chdir(folder)
    try:
        result = runner.invoke(cli_app, ["tune", name, "--firmware", firmware, "--json", str(out)])
    finally:
        os.chdir(here)
    return result, (json.loads(out.read_text()) if out.exists() else None)


def printed_config(stdout: str, firmware: str) -> str:
    """The config text the command prints after ``config for FIRMWARE:``."""
    head = f"config for {firmware}:\n"
    assert head in stdout, stdout
    return stdout.split(head, 1)[1].rstrip()


def without_time(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k != "solve_time"}


def test_the_page_tunes_as_the_cli_in_chromium(tmp_path):
    sync_playwright, executable = chromium()
    result, cli_doc = cli_tune(DATA, "ender3_x.csv", FIRMWARE, tmp_path / "cli.json")
    assert result.exit_code == 0, result.output
    app = create_app()
    with serving(app) as url, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=executable, args=LAUNCH_FLAGS)
        try:
            one = browser.new_context(viewport={"width": 1200, "height": 900})
            one.grant_permissions(["clipboard-read", "clipboard-write"])
            other = browser.new_context()
            page, closing = one.new_page(), other.new_page()
            errors = []
            page.on("pageerror", lambda exc: errors.append(str(exc)))
            for p in (page, closing):
                p.goto(url)
                p.wait_for_selector("[data-testid=status].ready")
            page.get_by_test_id("firmware").select_option(FIRMWARE)
            page.get_by_test_id("upload").set_input_files(str(DATA / "ender3_x.csv"))
            # The other user tunes another measurement on another release at the same time,
            # then closes the tab mid-run.
            closing.get_by_test_id("firmware").select_option("klipper")
            with closing.expect_response("**/api/tune") as started:
                closing.get_by_test_id("measurement").select_option("ender3_y.csv")
            other_job = started.value.json()["job"]
            closing.close()

            page.wait_for_selector(SETTLED, timeout=180_000)
            check_shown(page, result, cli_doc, tmp_path)
            assert not errors
            check_tradeoff(page, app)
            shot = tmp_path / "page.png"
            page.screenshot(path=str(shot), full_page=True)
            assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            if os.environ.get("SHAPEDESIGN_SCREENSHOT"):
                save_for_docs(shot, Path(os.environ["SHAPEDESIGN_SCREENSHOT"]))

            check_closed_tab(app, other_job, other.new_page(), url)
            check_bad_file(page, tmp_path)
        finally:
            browser.close()


def check_shown(page, result, cli_doc, tmp_path):
    """The status, config, candidates and JSON download are the command line's."""
    status = page.get_by_test_id("status")
    assert "done" in status.get_attribute("class"), status.inner_text()
    assert page.get_by_test_id("config").text_content() == printed_config(result.stdout, FIRMWARE)
    rows = page.get_by_test_id("candidates").locator("tbody tr")
    assert rows.count() == len(cli_doc["candidates"])
    for i, cand in enumerate(cli_doc["candidates"]):
        row = rows.nth(i)
        assert row.get_attribute("data-name") == cand["name"]
        for attr, key in [("vibrations", "vibrations"), ("smoothing", "smoothing")]:
            assert float(row.get_attribute(f"data-{attr}")) == cand[key]
        assert float(row.get_attribute("data-max-accel")) == cand["max_accel"]
        assert int(row.get_attribute("data-impulses")) == cand["impulses"]
        assert row.locator("td").nth(3).inner_text() == f"{100 * cand['vibrations']:.3f}"
    with page.expect_download() as download:
        page.get_by_test_id("download").click()
    saved = tmp_path / "page.json"
    download.value.save_as(str(saved))
    assert without_time(json.loads(saved.read_text())) == without_time(cli_doc)
    page.wait_for_selector("#psd .main-svg")  # the figure follows once Plotly has run
    page.get_by_test_id("copy").click()
    page.wait_for_selector("[data-testid=copy]:text('Copied')")
    assert page.evaluate("navigator.clipboard.readText()") == printed_config(
        result.stdout, FIRMWARE
    )


def save_for_docs(shot: Path, target: Path) -> None:
    """The screenshot in 256 colours (about 80 kB instead of 230 kB) for the docs."""
    from PIL import Image  # matplotlib's own dependency

    with Image.open(shot) as im:
        im.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE).save(
            target, optimize=True
        )


def check_tradeoff(page, app):
    """The curve's points are tunes at their bounds; picking one shows its config and JSON."""
    page.get_by_test_id("tradeoff-start").click()
    page.wait_for_function(
        "document.getElementById('tradeoff-point').options.length > 0", timeout=300_000
    )
    page.wait_for_selector("#tradeoff .main-svg")
    assert page.get_by_test_id("tradeoff-progress").evaluate("el => el.value == el.max")
    href = page.get_by_test_id("download").get_attribute("href")
    job = app.state.jobs.get(href.split("/")[3])
    points = app.state.jobs.get(page.evaluate("state.tradeoff.id")).result["points"]
    assert [p["factor"] for p in points] == [0.5, 0.625, 0.75, 0.875, 1.0, 1.25]
    assert points[4]["payload"] is job.result  # the page's own tune is the point at factor 1
    page.get_by_test_id("tradeoff-point").select_option("0")
    low = points[0]["payload"]["result"]
    page.wait_for_function(
        "text => document.querySelector('[data-testid=config]').textContent === text",
        arg=low["config"].rstrip(),
    )
    assert page.get_by_test_id("download").get_attribute("href").endswith("?point=0")
    assert low["max_smoothing"] == points[0]["bound"] and low["smoothing"] <= low["max_smoothing"]
    page.locator("#tradeoff .scatterlayer .point").nth(4).click(force=True)
    page.wait_for_function(
        "text => document.querySelector('[data-testid=config]').textContent === text",
        arg=job.result["result"]["config"].rstrip(),
    )
    assert page.get_by_test_id("tradeoff-point").input_value() == "4"


def check_closed_tab(app, job_id, fresh, url):
    """The closed tab's tune ends with its own inputs' result; the server still serves."""
    deadline = time.monotonic() + 180
    job = app.state.jobs.get(job_id)
    while job.state == "running" and time.monotonic() < deadline:
        time.sleep(0.2)
    assert job.state == "done", job.error
    doc = job.result["result"]
    assert (doc["firmware"], doc["source"]) == ("klipper", "ender3_y.csv")
    assert "shaper_type_y" in doc["config"]  # the file's name picks the axis, as in the CLI
    fresh.goto(url)
    fresh.wait_for_selector("[data-testid=status].ready")
    assert fresh.get_by_test_id("firmware").locator("option").count() == len(
        json.loads(fresh.evaluate("fetch('/api/options').then(r => r.text())"))["targets"]
    )


def check_bad_file(page, tmp_path):
    """A file with the wrong columns: the command line's message, and no result left shown."""
    bad = tmp_path / "resonances_x.csv"
    bad.write_text("freq,psd_x,psd_y,psd_z,psd_xyz\n5,1,1,1,3\n10,1,x,1,3\n")
    here = Path.cwd()
    os.chdir(tmp_path)
    try:
        result = runner.invoke(cli_app, ["tune", bad.name, "--firmware", FIRMWARE])
    finally:
        os.chdir(here)
    assert result.exit_code == 2
    page.get_by_test_id("upload").set_input_files(str(bad))
    page.wait_for_selector("[data-testid=status].error")
    assert page.get_by_test_id("status").inner_text() == result.stderr.strip()
    assert page.get_by_test_id("config").text_content() == ""
    assert page.get_by_test_id("candidates").locator("tbody tr").count() == 0
