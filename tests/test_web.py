"""The tuning page (``shapedesign serve``, :mod:`shapedesign.web`) over HTTP, without a browser.

A real server on a free loopback port (:func:`shapedesign.web.serving`), called with urllib:
the firmware list is the registry's, bad uploads answer with the command line's own message and
leave nothing on disk, the upload folder goes when the server stops, and the ``serve`` command's
own checks (port, host, problem file). The browser, the tune's numbers against the command
line's and two pages at once are in ``test_web_browser.py``.
"""

from __future__ import annotations

import json
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

import shapedesign as sd
from shapedesign import web
from shapedesign.cli import app as cli_app
from shapedesign.problems import FOLDER as PROBLEMS
from shapedesign.web import jobs as web_jobs
from shapedesign.web import server as web_server
from shapedesign.web import work as web_work

DATA = Path(__file__).resolve().parent.parent / "problems" / "data"
runner = CliRunner()


def call(url: str, body: bytes | dict | None = None):
    """``(status, JSON body)`` of a GET (no body) or POST (bytes as is, a dict as JSON)."""
    headers = {}
    if isinstance(body, dict):
        body, headers = json.dumps(body).encode(), {"Content-Type": "application/json"}
    req = urllib.request.Request(url, data=body, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=60) as resp:
            return resp.status, json.loads(resp.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


@pytest.fixture(scope="module")
def page():
    """A served page (uploads of at most 1 kB, to try the size limit cheaply) and its app."""
    app = web.create_app(max_upload_bytes=1024)
    with web.serving(app) as url:
        yield url, app


def cli_error(folder: Path, name: str) -> str:
    """The ``error:`` line of ``shapedesign tune NAME --firmware kalico`` run in ``folder``."""
    import os

    here = Path.cwd()
    os.chdir(folder)
    try:
        result = runner.invoke(cli_app, ["tune", name, "--firmware", "kalico"])
    finally:
        os.chdir(here)
    assert result.exit_code == 2, result.output
    return result.stderr.strip()


def test_options_are_the_registry_and_the_shipped_measurements(page):
    url, _ = page
    status, body = call(url + "api/options")
    assert status == 200
    assert [t["name"] for t in body["targets"]] == list(sd.firmware.TARGETS)
    custom = {n: t.accepts_custom for n, t in sd.firmware.TARGETS.items()}
    assert {t["name"]: t["custom"] for t in body["targets"]} == custom
    assert body["measurements"] == sorted(p.name for p in DATA.glob("*.csv"))
    assert body["axes"] == ["xyz", "x", "y", "z"] and body["preload"] is None
    assert body["max_upload_bytes"] == 1024
    assert web_jobs.MAX_UPLOAD_BYTES == 50 * 1024 * 1024  # the page's default limit


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("empty.csv", b""),
        ("columns.csv", b"a,b,c\n1,2,3\n4,5,6\n"),
        ("ragged.csv", b"freq,psd_x,psd_y,psd_z,psd_xyz\n5,1,1,1,3\n10,1,1\n"),
        ("picture.png", b"\x89PNG\r\n\x1a\n\x00\xff\xfe"),
        ("ringdown.csv", b"time,value\n0,1\n0.01,0.5\n0.02,0.2\n0.03,0.1\n"),
    ],
)
def test_a_bad_upload_shows_the_cli_message_and_writes_nothing(page, tmp_path, name, content):
    url, app = page
    (tmp_path / name).write_bytes(content)
    expected = cli_error(tmp_path, name)
    status, body = call(f"{url}api/upload?name={name}", content)
    assert status == 400
    assert body["error"] == expected
    assert list(app.state.uploads.root.iterdir()) == []


def test_an_upload_over_the_limit_is_refused_unread(page):
    url, app = page
    status, body = call(f"{url}api/upload?name=big.csv", b"1,2\n" * 300)
    assert status == 413
    assert body["error"] == (
        "error: big.csv: 1.17 MB or more; the page reads measurements up to 0.000977 MB "
        "(run `shapedesign tune` on larger files)".replace("1.17 MB", f"{1200 / 2**20:.3g} MB")
    )
    assert list(app.state.uploads.root.iterdir()) == []


def test_a_good_upload_is_kept_under_its_own_name_and_removed_on_exit():
    app = web.create_app()
    with web.serving(app) as url:
        status, body = call(f"{url}api/upload?name=../../etc/ender3_x.csv", b"")
        assert status == 400 and body["error"] == "error: ender3_x.csv: no data rows"
        content = (DATA / "ender3_x.csv").read_bytes()
        status, body = call(f"{url}api/upload?name=dir/ender3_x.csv", content)
        assert status == 200 and body["name"] == "ender3_x.csv"
        path = app.state.uploads.path(body["id"])
        assert path.name == "ender3_x.csv" and path.read_bytes() == content
        assert path.parent.parent == app.state.uploads.root
        root = app.state.uploads.root
    assert not root.exists()


def test_unknown_sources_jobs_and_early_tradeoffs_are_refused(page):
    url, _ = page
    status, body = call(url + "api/tune", {"source": "upload:nope", "firmware": "kalico"})
    assert status == 404 and "upload it again" in body["detail"]
    status, body = call(url + "api/tune", {"source": "shipped:../crane.yaml", "firmware": "x"})
    assert status == 404
    status, body = call(url + "api/jobs/0123")
    assert status == 404 and "no job" in body["detail"]
    status, body = call(url + "api/tradeoff", {"base": "0123"})
    assert status == 409 and "tune first" in body["detail"]


def test_a_bad_release_ends_the_job_with_the_cli_message(page):
    url, _ = page
    status, body = call(url + "api/tune", {"source": "shipped:ender3_x.csv", "firmware": "rrf"})
    assert status == 200
    job = poll(url, body["job"])
    assert job["state"] == "error" and job["result"] is None
    result = runner.invoke(cli_app, ["tune", str(DATA / "ender3_x.csv"), "--firmware", "rrf"])
    assert job["error"] == result.stderr.strip()


def poll(url: str, job: str) -> dict:
    """The job's status once it is no longer running."""
    import time

    while True:
        _, body = call(f"{url}api/jobs/{job}")
        if body["state"] != "running":
            return body
        time.sleep(0.2)


def test_the_tradeoff_tunes_each_bound_with_the_page_tune(monkeypatch):
    calls = []

    def fake(**kwargs):
        calls.append(kwargs)
        bound = kwargs["max_smoothing"]
        doc = {"max_smoothing": bound, "vibrations": 1 / bound, "smoothing": bound}
        return {"result": {**doc, "success": True}}

    monkeypatch.setattr(web_work, "tune_payload", fake)
    base = {"result": {"max_smoothing": 0.1, "vibrations": 0.0, "smoothing": 0.1, "success": 1}}
    steps = []
    inputs = {"path": "m.csv", "firmware": "kalico", "axis": "x", "scv": 4.0}
    out = web_work.tradeoff_payload(base, inputs, lambda t, d, n: steps.append((d, n)))
    bounds = [p["bound"] for p in out["points"]]
    assert bounds == pytest.approx([0.1 * f for f in web_work.TRADEOFF_FACTORS])
    assert bounds == sorted(bounds)
    assert len(calls) == len(bounds) - 1  # the base tune is the point at factor 1
    assert all(c["firmware"] == "kalico" and c["scv"] == 4.0 for c in calls)
    assert [c["max_smoothing"] for c in calls] == [b for b in bounds if b != pytest.approx(0.1)]
    (one,) = [p for p in out["points"] if p["factor"] == 1.0]
    assert one["payload"] is base
    assert steps[-1] == (len(bounds), len(bounds)) and steps[0] == (0, len(bounds))
    with pytest.raises(web_work.PageInputError, match="max_smoothing"):
        web_work.tradeoff_bounds(float("nan"))


def test_jobs_survive_a_crashing_tune_and_keep_results_apart():
    store = web_jobs.JobStore(workers=2, keep=2)
    try:
        import threading

        gate = threading.Event()
        a = store.submit("tune", lambda job: (gate.wait(5), {"who": "a"})[1])
        b = store.submit("tune", lambda job: {"who": "b"})
        c = store.submit("tune", lambda job: 1 / 0)
        gate.set()
        for job in (a, b, c):
            while job.state == "running":
                gate.wait(0.01)
        assert (a.result, b.result) == ({"who": "a"}, {"who": "b"})
        assert c.state == "error" and c.error.startswith("internal error: ZeroDivisionError")
        d = store.submit("tune", lambda job: {"who": "d"})
        while d.state == "running":
            gate.wait(0.01)
        assert store.get(a.id) is None and store.get(d.id).result == {"who": "d"}
    finally:
        store.close()


@pytest.mark.parametrize(
    ("host", "loopback"),
    [
        ("127.0.0.1", True),
        ("localhost", True),
        ("::1", True),
        ("127.0.0.2", True),
        ("0.0.0.0", False),
        ("192.168.1.5", False),
        ("::", False),
        ("printer.local", False),
    ],
)
def test_only_loopback_goes_without_a_warning(host, loopback):
    assert web_server.is_loopback(host) is loopback
    assert "not loopback" in web_server.exposure_warning(host, 8000)


def test_serve_checks_its_port_and_problem_file(tmp_path):
    result = runner.invoke(cli_app, ["serve", "--port", "70000"])
    assert result.exit_code == 2 and "--port 70000: expected 0 to 65535" in result.stderr
    crane = PROBLEMS / "crane.yaml"
    result = runner.invoke(cli_app, ["serve", str(crane)])
    assert result.exit_code == 2 and "serve opens kind: tune problems" in result.stderr
    from shapedesign.cli.serve import _preload

    pre = _preload(PROBLEMS / "tunes" / "ender3_x_kalico.yaml")
    assert Path(pre["path"]) == (DATA / "ender3_x.csv").resolve()
    assert (pre["firmware"], pre["axis"], pre["scv"]) == ("kalico", "xyz", 5.0)
    app = web.create_app(pre)
    with web.serving(app) as url:
        _, body = call(url + "api/options")
    assert body["preload"]["source"] == "shipped:ender3_x.csv"
    assert body["preload"]["firmware"] == "kalico"


def test_serve_runs_on_loopback_and_removes_its_uploads_on_exit(tmp_path):
    import os
    import signal
    import subprocess
    import sys

    env = {**os.environ, "TMPDIR": str(tmp_path)}
    cmd = [sys.executable, "-m", "shapedesign", "serve", "--port", "0"]
    proc = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stderr.readline()
        assert line.startswith("shapedesign tune page at http://127.0.0.1:"), line
        url = line.split(" at ", 1)[1].split()[0]
        (folder,) = tmp_path.glob("shapedesign-serve-*")
        status, body = call(
            f"{url}api/upload?name=ender3_y.csv", (DATA / "ender3_y.csv").read_bytes()
        )
        assert status == 200 and (folder / body["id"] / "ender3_y.csv").is_file()
        with urllib.request.urlopen(url, timeout=30) as page:
            assert 'data-testid="config"' in page.read().decode()
    finally:
        proc.send_signal(signal.SIGINT)
        rest = proc.communicate(timeout=60)[1]
    assert "warning" not in line + rest
    assert list(tmp_path.glob("shapedesign-serve-*")) == []


def test_another_host_is_warned_about_before_serving(monkeypatch):
    said = []

    class Server:
        started, should_exit, servers = False, True, []

        def run(self, sockets):
            said.append(("ran", sockets))

    monkeypatch.setattr(web_server, "_server", lambda app, host, port: Server())
    monkeypatch.setattr(web_server, "listen", lambda host, port: f"socket {host}:{port}")
    app = web.create_app()
    web_server.run(app, host="0.0.0.0", port=8123, say=said.append)
    assert said[0] == web_server.exposure_warning("0.0.0.0", 8123)
    assert said[1] == ("ran", ["socket 0.0.0.0:8123"])
    assert not app.state.uploads.root.exists()


def test_a_taken_port_is_bad_input_and_leaves_no_upload_folder(tmp_path, monkeypatch):
    import socket
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]
        result = runner.invoke(cli_app, ["serve", "--port", str(port)])
    assert result.exit_code == 2, result.output
    assert f"error: --host 127.0.0.1 --port {port}: cannot listen there" in result.stderr
    assert list(tmp_path.glob("shapedesign-serve-*")) == []


def test_the_tradeoff_is_the_tune_at_each_bound(page, tmp_path, monkeypatch):
    url, _ = page
    source = {"source": "shipped:ender3_y.csv", "firmware": "marlin-ft", "axis": "y"}
    _, body = call(url + "api/tune", source)
    base = poll(url, body["job"])
    assert base["state"] == "done", base["error"]
    status, body = call(url + "api/tradeoff", {"base": base["id"], "factors": [1.0, 0.6]})
    assert status == 400 and "increasing multiples" in body["detail"]
    factors = [0.6, 1.0]  # two bounds (the page's default has six), the tune's own reused
    _, body = call(url + "api/tradeoff", {"base": base["id"], "factors": factors})
    curve = poll(url, body["job"])
    assert curve["state"] == "done", curve["error"]
    points = curve["result"]["points"]
    centre = base["result"]["result"]["max_smoothing"]
    assert [p["bound"] for p in points] == [centre * f for f in factors]
    assert points[1]["payload"] == base["result"]
    for p in points:
        doc = p["payload"]["result"]
        assert (doc["firmware"], doc["axis"], doc["max_smoothing"]) == (
            "marlin-ft",
            "y",
            p["bound"],
        )
        assert p["vibrations"] == doc["vibrations"] and p["success"] == doc["success"]
        if doc["success"]:
            assert doc["smoothing"] <= p["bound"] * (1 + 1e-9)
    # One point against the command line at the same bound, to the last digit.
    low = points[0]
    monkeypatch.chdir(DATA)
    out = tmp_path / "low.json"
    args = ["tune", "ender3_y.csv", "--firmware", "marlin-ft", "--axis", "y"]
    result = runner.invoke(
        cli_app, [*args, "--max-smoothing", repr(low["bound"]), "--json", str(out)]
    )
    assert result.exit_code in (0, 1), result.output
    cli = json.loads(out.read_text())
    page_doc = low["payload"]["result"]
    assert {k: v for k, v in cli.items() if k != "solve_time"} == {
        k: v for k, v in page_doc.items() if k != "solve_time"
    }
    _, downloaded = call(f"{url}api/jobs/{curve['id']}/json?point=0")
    assert downloaded == page_doc


@given(st.text(max_size=300))
def test_an_upload_name_is_always_a_plain_file_name(name):
    safe = web_jobs.Uploads.safe_name(name)
    assert 0 < len(safe) <= 120 and not safe.startswith(".")
    assert "/" not in safe and "\\" not in safe and Path(safe).name == safe
    assert set(safe) <= set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-")


@given(st.ip_addresses())
def test_loopback_is_exactly_the_loopback_addresses(address):
    assert web_server.is_loopback(str(address)) is address.is_loopback
