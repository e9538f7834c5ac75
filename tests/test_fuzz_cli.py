"""Fuzzing the command line with hypothesis: problem files mutated one field at a time.

The contract every run must keep, whatever the file holds:

- exit 0, 1 or 2 only: never 3 (an internal error) and never a crash or a hang;
- exit 2 prints one ``error:`` line naming the problem file and the field (or the YAML
  problem), and changes no file: the ``--json`` target keeps its old content and no ``--plot``
  or temporary file appears;
- exit 0 and 1 write the JSON result, whose ``success`` agrees with the exit code;
- the process stays within an address-space budget (:data:`ADDRESS_SPACE`, set with
  ``resource.setrlimit`` on a worker process that runs every example), so an input that would
  allocate past it fails the test as an exit 3 (MemoryError) or a dead worker.

The worker is this file run as a script: it reads one JSON request per line and answers with
the exit code and the output of :func:`shapedesign.cli.main`.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

#: Address space of the worker, bytes: the imported stack (numpy, scipy, CasADi, Clarabel,
#: matplotlib) maps about 0.9 GB, leaving about 2 GB for a design on a machine of 8 GB.
ADDRESS_SPACE = 3 * 2**30
#: Seconds one fuzzed run may take (a hang fails the test).
RUN_SECONDS = 300
#: Examples per run: about 30 s in CI; set SHAPEDESIGN_FUZZ_EXAMPLES for a deeper local search.
EXAMPLES = int(os.environ.get("SHAPEDESIGN_FUZZ_EXAMPLES", "50"))

# -- documents -------------------------------------------------------------------------------
# A document is a list of (key, value) pairs (so a key can be given twice); a value is a
# number, bool, None, str, list or such a pair list. RAW wraps YAML text written as is.


class Raw(str):
    """YAML text inserted verbatim (``1:30``, ``.nan``, ``yes``)."""


BAND = [("frequency", [("min", 0.8), ("max", 1.2)]), ("tolerance", 0.05)]
TEMPLATES = [
    [("name", "band"), ("modes", [BAND])],
    [("modes", [[("frequency", 2.0), ("zero_vibration", True), ("derivatives", 1)]])],
    [
        ("modes", [[("frequency", 5.0), ("zero_vibration", True)]]),
        ("sample_time", 0.01),
        ("amplitudes", [("min", -0.5), ("max", 1.0)]),
    ],
    [
        ("modes", [[("frequency", 1.0), ("damping_ratio", [("min", 0.0), ("max", 0.05)])]]),
        ("objective", "min-vibration"),
        ("max_duration", 1.0),
        ("partial_sums", [("min", 0.0), ("max", 1.0)]),
    ],
    [
        ("kind", "command"),
        ("plant", [("type", "two_mass"), ("m1", 1.0), ("m2", 1.0), ("k", 1.0)]),
        ("distance", 1.0),
        ("u_max", 1.0),
    ],
]

WEIRD = [
    Raw(text)
    for text in (
        "true", "false", "null", "~", "''", "'1:30'", "1:30", "abc", "yes", "off", "0", "-1",
        "-0.0", ".nan", ".inf", "-.inf", "[]", "{}", "017", "0x10", "2001-12-14", "[1, 2]",
        "{min: 1}", "{min: 2, max: 1}", "{min: .nan, max: 1}", "'2'", "1e3", "1.5", "8", "9",
        "0.999999", "1.0e-12", "!!binary aGVsbG8=", "&a 3", "'a:b:c'",
    )
]  # fmt: skip
# Numbers that set the size of the design grid (frequency, sample time, durations) are drawn
# from a range a design can afford within RUN_SECONDS: a min-vibration design over 9 periods
# (3 Hz, max_duration 3 s) already takes 25 s of CPU, and bounding arbitrary sizes is the
# resource model of issue 15.
MODERATE = st.floats(0.3, 2.0).map(lambda v: float(f"{v:.3g}"))
KEYS = st.sampled_from(
    ["frequency", "tolerance", "min", "max", "kind", "modes", "solver", "x", "sample_time"]
)


def values():
    return st.one_of(st.sampled_from(WEIRD), MODERATE)


def paths(doc, prefix=()):
    """Every (path, value) of a document; a path is a tuple of keys and list indices."""
    out = []
    items = doc if isinstance(doc, list) and doc and isinstance(doc[0], tuple) else None
    if items is not None:
        for i, (key, value) in enumerate(items):
            out.append(((*prefix, ("key", i, key)), value))
            out.extend(paths(value, (*prefix, ("key", i, key))))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            out.append(((*prefix, ("item", i, None)), value))
            out.extend(paths(value, (*prefix, ("item", i, None))))
    return out


def _container(doc, path):
    node = doc
    for _, i, _ in path[:-1]:
        node = node[i][1] if isinstance(node[i], tuple) else node[i]
    return node


def mutate(doc, path, action, value, key):
    """A copy of ``doc`` with one change at ``path``."""
    doc = copy.deepcopy(doc)
    parent = _container(doc, path)
    kind, i, name = path[-1]
    if action == "set":
        parent[i] = (name, value) if kind == "key" else value
    elif action == "delete":
        del parent[i]
    elif action == "duplicate" and kind == "key":
        parent.insert(i + 1, (name, value))
    elif action == "add" and kind == "key":
        parent.insert(i, (key, value))
    return doc


def render(node, indent=0) -> str:
    """YAML text of a document (block style, one key per line)."""
    pad = " " * indent
    if isinstance(node, list) and node and isinstance(node[0], tuple):
        lines = []
        for key, value in node:
            if _scalar(value):
                lines.append(f"{pad}{key}: {_text(value)}")
            else:
                lines.append(f"{pad}{key}:")
                lines.append(render(value, indent + 2))
        return "\n".join(lines)
    if isinstance(node, list):
        if not node:
            return f"{pad}[]"
        lines = []
        for value in node:
            if _scalar(value):
                lines.append(f"{pad}- {_text(value)}")
            else:
                body = render(value, indent + 2)
                lines.append(f"{pad}- {body.lstrip()}")
        return "\n".join(lines)
    return pad + _text(node)


def _scalar(value) -> bool:
    return not isinstance(value, list) or not value


def _text(value) -> str:
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return "[]"
    return json.dumps(value) if isinstance(value, str) else str(value)


@st.composite
def documents(draw):
    doc = copy.deepcopy(draw(st.sampled_from(TEMPLATES)))
    where = paths(doc)
    for _ in range(draw(st.integers(1, 2))):
        path, old = draw(st.sampled_from(where))
        if isinstance(old, (int, float)) and not isinstance(old, bool) and draw(st.booleans()):
            # Half the numbers change to other numbers: runs that design, not only refusals.
            doc = mutate(doc, path, "set", draw(MODERATE), None)
            continue
        action = draw(st.sampled_from(["set", "set", "set", "delete", "duplicate", "add"]))
        doc = mutate(doc, path, action, draw(values()), draw(KEYS))
        where = paths(doc) or where
        if not paths(doc):
            break
    return doc


# -- the worker ------------------------------------------------------------------------------
def _worker() -> None:  # pragma: no cover - runs in the subprocess
    os.environ.setdefault("MPLBACKEND", "Agg")
    from shapedesign.cli import main

    for line in sys.stdin:
        request = json.loads(line)
        out, err = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = main(request["args"])
        except BaseException as exc:  # noqa: BLE001 - the test reports it
            code, err = 99, io.StringIO(f"worker: {type(exc).__name__}: {exc}")
        reply = {"code": code, "stderr": err.getvalue(), "stdout": out.getvalue()[-2000:]}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


class Worker:
    """The worker process under :data:`ADDRESS_SPACE`; restarted after a hang or a crash."""

    def __init__(self):
        self.proc = None

    def _start(self):
        import resource

        def limit():
            resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))

        env = dict(os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
        root = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
            preexec_fn=limit,
        )

    def run(self, args: list[str], note: str = "") -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        box: list = []

        def talk():
            try:
                self.proc.stdin.write(json.dumps({"args": args}) + "\n")
                self.proc.stdin.flush()
                box.append(self.proc.stdout.readline())
            except OSError:
                box.append("")

        reader = threading.Thread(target=talk, daemon=True)
        reader.start()
        reader.join(RUN_SECONDS)
        if reader.is_alive():
            self.close(kill=True)
            pytest.fail(f"the run took over {RUN_SECONDS} s{note}")
        if not box[0]:
            code = self.proc.poll()
            self.close(kill=True)
            pytest.fail(f"the worker died (exit {code}: over the memory budget?){note}")
        return json.loads(box[0])

    def close(self, kill: bool = False):
        if self.proc is None:
            return
        if kill:
            self.proc.kill()
        with contextlib.suppress(OSError):
            self.proc.stdin.close()
        self.proc.wait(timeout=30)
        self.proc = None


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.close()


def keys_of(doc) -> set[str]:
    return {str(part[2]) for path, _ in paths(doc) for part in path if part[0] == "key"}


@settings(max_examples=EXAMPLES, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(doc=documents())
def test_fuzzed_problem_files_keep_the_cli_contract(worker, tmp_path_factory, doc):
    folder = tmp_path_factory.mktemp("fuzz")
    problem = folder / "p.yaml"
    text = render(doc) + "\n"
    problem.write_text(text)
    out, png = folder / "r.json", folder / "r.png"
    out.write_text("old\n")
    args = ["solve", str(problem), "--json", str(out), "--plot", str(png)]
    reply = worker.run(args, note=f"\n--- p.yaml ---\n{text}")
    code, stderr = reply["code"], reply["stderr"]
    event(f"exit {code}")
    note = f"\n--- p.yaml ---\n{text}--- stderr ---\n{stderr}"
    assert code in (0, 1, 2), note
    assert "Traceback" not in stderr, note
    if code == 2:
        lines = [ln for ln in stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error: "), note
        assert "p.yaml" in lines[0], note
        names = keys_of(doc) | set().union(*map(keys_of, TEMPLATES)) | {"YAML", "mapping"}
        named = [k for k in names if k in lines[0]]
        assert named or "problem file" in lines[0], note
        assert out.read_text() == "old\n", note  # nothing written ...
        assert sorted(p.name for p in folder.iterdir()) == ["p.yaml", "r.json"], note
    else:
        data = json.loads(out.read_text())
        assert data["success"] is (code == 0), note
        assert not [p for p in folder.iterdir() if p.name.startswith(".")], note


if __name__ == "__main__" and sys.argv[1:] == ["--worker"]:
    _worker()
