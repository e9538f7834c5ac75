"""The tuning page (``shapedesign serve``) beside the command line, in one run.

1. Page load in Debian's headless Chromium: time until the page is usable (the firmware list
   read, status "ready") and until Plotly has run, on a first visit (fresh browser context, no
   cache) and a repeat visit, beside the same browser loading one small static file from the
   same server (the baseline, measured in the same run, so the ratio means something on a
   loaded machine).
2. A tune: for each firmware target (``sd.firmware.TARGETS``, read now), the page's tune over
   HTTP (upload, tune, poll) beside ``shapedesign tune FILE --firmware T --json`` run as a
   command, and whether the two JSON documents are the same (all but ``solve_time``).
3. One tune in the browser: from choosing the file to the result shown.

    python benchmarks/web.py                      # every target, ender3_x.csv
    python benchmarks/web.py --targets kalico rrf-3.6 --measurement ender3_y.csv

Prints figures; asserts nothing. Needs the web extra, playwright and Debian's chromium.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "problems" / "data"


from shapedesign.web.browser import CHROMIUM_FLAGS, chromium_path  # noqa: E402


def call(url, body=None, json_body=None):
    data, headers = body, {}
    if json_body is not None:
        data, headers = json.dumps(json_body).encode(), {"Content-Type": "application/json"}
    req = urllib.request.Request(url, data=data, headers=headers)
    with urllib.request.urlopen(req, timeout=600) as resp:
        return json.loads(resp.read())


def page_tune(url, path: Path, firmware: str):
    """Upload, tune and poll as the page does: (seconds, the JSON document)."""
    start = time.perf_counter()
    up = call(f"{url}api/upload?name={path.name}", body=path.read_bytes())
    job = call(url + "api/tune", json_body={"source": f"upload:{up['id']}", "firmware": firmware})
    while True:
        status = call(f"{url}api/jobs/{job['job']}")
        if status["state"] != "running":
            break
        time.sleep(0.05)
    took = time.perf_counter() - start
    if status["state"] != "done":
        return took, {"error": status["error"]}
    return took, status["result"]["result"]


def cli_tune(path: Path, firmware: str, out: Path):
    """``shapedesign tune NAME --firmware F --json OUT`` in the file's folder: (s, document)."""
    cmd = [sys.executable, "-m", "shapedesign", "tune", path.name, "--firmware", firmware]
    start = time.perf_counter()
    done = subprocess.run([*cmd, "--json", str(out)], cwd=path.parent, capture_output=True)
    took = time.perf_counter() - start
    if not out.exists():
        return took, {"error": done.stderr.decode()[-300:]}
    return took, json.loads(out.read_text())


def differences(a: dict, b: dict) -> list[str]:
    """Keys whose values differ between two documents, ``solve_time`` aside."""
    keys = sorted(set(a) | set(b) - {"solve_time"})
    return [k for k in keys if k != "solve_time" and a.get(k) != b.get(k)]


def launch(pw):
    """Debian's headless Chromium, with the flags that work here."""
    return pw.chromium.launch(executable_path=str(chromium_path()), args=list(CHROMIUM_FLAGS))


def load_times(pw, url, repeats: int):
    """Median seconds: baseline file, page ready and Plotly ready, first and repeat visits."""
    browser = launch(pw)
    rows = {k: [] for k in ("base", "ready1", "plotly1", "ready2", "plotly2")}
    try:
        for _ in range(repeats):
            ctx = browser.new_context()
            page = ctx.new_page()
            t = time.perf_counter()
            page.goto(url + "static/page.css")
            rows["base"].append(time.perf_counter() - t)
            for visit in ("1", "2"):
                t = time.perf_counter()
                page.goto(url)
                page.wait_for_selector("[data-testid=status].ready")
                rows["ready" + visit].append(time.perf_counter() - t)
                page.wait_for_selector("body[data-plotly=ready]")
                rows["plotly" + visit].append(time.perf_counter() - t)
            ctx.close()
    finally:
        browser.close()
    return {k: statistics.median(v) for k, v in rows.items()}


def browser_tune(pw, url, path: Path, firmware: str, after_plotly: bool) -> float:
    """Seconds from choosing the file in the page to the result shown.

    The file is chosen as soon as the page is ready, or once Plotly has run (``after_plotly``;
    on a first visit Plotly's few seconds of script hold the page's events back).
    """
    browser = launch(pw)
    try:
        page = browser.new_page()
        page.goto(url)
        page.wait_for_selector("[data-testid=status].ready")
        page.get_by_test_id("firmware").select_option(firmware)
        if after_plotly:
            page.wait_for_selector("body[data-plotly=ready]")
        t = time.perf_counter()
        page.get_by_test_id("upload").set_input_files(str(path))
        page.wait_for_selector(
            "[data-testid=status].done, [data-testid=status].failed, [data-testid=status].error",
            timeout=600_000,
        )
        return time.perf_counter() - t
    finally:
        browser.close()


def main():
    from playwright.sync_api import sync_playwright

    import shapedesign as sd
    from shapedesign.web import create_app, serving

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--targets", nargs="*", default=list(sd.firmware.TARGETS))
    parser.add_argument("--measurement", default="ender3_x.csv")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    path = DATA / args.measurement
    with serving(create_app()) as url, sync_playwright() as pw:
        lt = load_times(pw, url, args.repeats)
        print(f"page load, median of {args.repeats} (s): baseline file {lt['base']:.3f}")
        for v, name in (("1", "first visit"), ("2", "repeat visit")):
            r, p = lt["ready" + v], lt["plotly" + v]
            print(
                f"  {name:12s}: ready {r:.3f} ({r / lt['base']:.1f}x baseline), Plotly run {p:.3f}"
            )
        print(f"\ntune of {path.name} (s): page over HTTP vs `shapedesign tune --json` command")
        print("(page: upload to result; command: process start to exit, imports included;")
        print(" its solve: the tune's own solve_time in the command's JSON;")
        print(" page solve: the page's tune's own solve_time; the rest is upload, polls, figure)")
        head = f"{'target':22s} {'page':>7s} {'command':>8s} {'ratio':>6s} {'its solve':>9s}"
        print(f"{head} {'ratio':>6s} {'page solve':>10s}  same JSON")
        with tempfile.TemporaryDirectory() as tmp:
            for target in args.targets:
                tp, doc_page = page_tune(url, path, target)
                tc, doc_cli = cli_tune(path, target, Path(tmp) / f"{target}.json")
                diff = differences(doc_page, doc_cli)
                flag = "yes" if not diff else "NO: " + ", ".join(diff)
                solve = doc_cli.get("solve_time") or float("nan")
                own = doc_page.get("solve_time") or float("nan")
                print(
                    f"{target:22s} {tp:7.2f} {tc:8.2f} {tp / tc:6.2f} {solve:9.2f} "
                    f"{tp / solve:6.2f} {own:10.2f}  {flag}"
                )
        first = args.targets[0]
        print(f"\nin the browser ({first}, first visit): file chosen to result shown")
        for after in (False, True):
            tb = browser_tune(pw, url, path, first, after)
            when = "once Plotly has run" if after else "as soon as the page is ready"
            print(f"  chosen {when}: {tb:.2f} s")


if __name__ == "__main__":
    main()
