"""Shared test set-up: a headless matplotlib backend and hypothesis settings."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

# Plots must never need a display; set before any test imports matplotlib.
os.environ.setdefault("MPLBACKEND", "Agg")

try:  # hypothesis is a dev extra; the suite needs it, but keep conftest importable without it
    from hypothesis import HealthCheck, settings
except ImportError:  # pragma: no cover
    pass
else:
    # Under CI (CI=true) the examples are derandomised: a submission's run is reproducible and
    # equals a local `CI=true pytest`; locally every run explores new examples.
    settings.register_profile(
        "shapedesign",
        max_examples=60,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
        derandomize=bool(os.environ.get("CI")),
    )
    settings.load_profile("shapedesign")


@pytest.fixture
def close_figures():
    """Close every matplotlib figure a test opened."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture
def modules_loaded_by():
    """``modules_loaded_by(code, names)``: which of ``names`` a new interpreter has imported
    after running ``code`` (sorted), to check that an import stays light."""

    def loaded(code: str, names) -> list[str]:
        probe = f"{code}\nimport sys\nprint(*sorted(set({sorted(names)!r}) & set(sys.modules)))"
        done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout.splitlines()[-1].split()

    return loaded


@pytest.fixture(scope="session")
def dask_client():
    """One real Dask cluster for the whole suite: 2 worker processes, 1 thread each.

    Started on first use only (tests of shapedesign.batch and the sweeps), closed at the end.
    """
    pytest.importorskip("distributed")
    from shapedesign.batch.engine import local_client

    with local_client(2) as client:
        yield client
