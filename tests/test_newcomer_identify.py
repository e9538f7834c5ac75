"""The shipped ring-down: its script writes it, it says it is synthetic, and ``shapedesign
identify`` recovers the model it was generated from (as the README's two commands run it)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from shapedesign.problems import FOLDER

DATA = FOLDER / "data"


def load_script():
    spec = importlib.util.spec_from_file_location("make_ringdown", DATA / "make_ringdown.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_shipped_ringdown_is_its_scripts_output_and_says_it_is_synthetic():
    script = load_script()
    shipped = (DATA / script.FILE).read_text(encoding="utf-8")
    assert shipped.splitlines()[0] == "time,value"
    assert "SYNTHETIC ring-down, not a measurement" in shipped.splitlines()[1]
    written = script.text()
    assert written.splitlines()[:4] == shipped.splitlines()[:4]
    rows = np.loadtxt(shipped.splitlines()[4:], delimiter=",")
    again = np.loadtxt(written.splitlines()[4:], delimiter=",")
    assert rows.shape == (1200, 2) and np.allclose(rows, again, rtol=0, atol=1.5e-4)
    # The noise is what the header says (the residual from the noise-free model).
    t, y = rows.T
    assert np.std(y - script.model(t)) == pytest.approx(script.NOISE, rel=0.1)
    # The model's pole form is the damped cosine sum the header and docstring state.
    cosines = script.OFFSET
    for f, z, a, p in script.MODES:
        w = 2 * np.pi * f
        cosines = cosines + a * np.exp(-z * w * t) * np.cos(w * np.sqrt(1 - z * z) * t + p)
    assert np.allclose(script.model(t), cosines, rtol=0, atol=1e-12)


def test_identify_recovers_the_model_and_its_problem_solves(tmp_path):
    env = {**os.environ, "COLUMNS": "80", "MPLBACKEND": "Agg"}
    ringdown = DATA / "ringdown_arm.csv"
    cmd = [sys.executable, "-m", "shapedesign", "identify", str(ringdown), "-o", "arm.yaml"]
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    problem = yaml.safe_load((tmp_path / "arm.yaml").read_text())
    found = sorted(problem["modes"], key=lambda m: m["frequency"]["min"])
    assert len(found) == 2
    for mode, (f, z, _, _) in zip(found, load_script().MODES, strict=True):
        assert mode["frequency"]["min"] <= f <= mode["frequency"]["max"]
        assert mode["damping_ratio"]["min"] <= z <= mode["damping_ratio"]["max"]
        assert mode["frequency"]["max"] - mode["frequency"]["min"] < 0.01 * f
    cmd = [sys.executable, "-m", "shapedesign", "solve", "arm.yaml"]
    solved = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert solved.returncode == 0, solved.stderr
    assert "verification PASSED" in solved.stdout
